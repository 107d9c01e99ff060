"""PNG plots of the comparison (matplotlib, headless)."""

from __future__ import annotations

import io
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from pipeline.io import atomic_write_bytes  # noqa: E402
from pipeline.reporting.comparison import METHOD_LABELS, SCORES  # noqa: E402


def _save(fig, path: str | Path) -> None:
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", dpi=110, bbox_inches="tight", metadata={"Software": None})
    plt.close(fig)
    atomic_write_bytes(path, buffer.getvalue())


def score_bars(methods: dict[str, dict], path: str | Path) -> None:
    """Grouped bars: Acc / nLCS / wJaccard (%) of each method on the held-out products."""
    names = [k for k, m in methods.items() if m["test"]]
    fig, ax = plt.subplots(figsize=(9, 4))
    width = 0.8 / len(SCORES)
    for j, score in enumerate(SCORES):
        values = [100 * (methods[k]["test"].get(score) or 0.0) for k in names]
        bars = ax.bar([i + (j - 1) * width for i in range(len(names))], values, width, label=score)
        ax.bar_label(bars, fmt="%.0f", fontsize=7)
    ax.set_xticks(range(len(names)), [METHOD_LABELS[k].replace(", ", ",\n") for k in names], fontsize=8)
    ax.set_ylabel("%")
    ax.set_ylim(0, 105)
    ax.set_title("Held-out products: single-hop Acc, multi-hop nLCS and wJaccard")
    ax.legend(["Acc", "nLCS", "wJaccard"], loc="upper right", fontsize=8)
    _save(fig, path)


def latency_vs_context(methods: dict[str, dict], path: str | Path) -> None:
    """Seconds a question against in-context tokens, one point a method."""
    fig, ax = plt.subplots(figsize=(6, 4))
    for k, m in methods.items():
        t = m["test"]
        if t and t.get("seconds_per_question") is not None:   # missing or None: no question was timed
            ax.scatter(t["context_tokens"], t["seconds_per_question"], s=40)
            ax.annotate(METHOD_LABELS[k], (t["context_tokens"], t["seconds_per_question"]), fontsize=7,
                        xytext=(4, 4), textcoords="offset points")
    ax.set_xlabel("in-context length (tokens)")
    ax.set_ylabel("seconds a question (batch 1)")
    ax.set_xlim(left=0)
    ax.set_ylim(bottom=0)
    ax.set_title("Latency vs. context length")
    _save(fig, path)


def sample_efficiency(curve: dict, path: str | Path) -> None:
    """Acc and nLCS (%) against training pairs (log scale): ours and the curve's baseline."""
    fig, axes = plt.subplots(1, 2, figsize=(9, 3.6), sharex=True)
    pairs = [p["pairs"] for p in curve["points"]]
    for ax, (score, label) in zip(axes, (("accuracy", "single-hop Acc"), ("nlcs", "multi-hop nLCS"))):
        for key, name in (("ours", METHOD_LABELS["ours"]), ("baseline", METHOD_LABELS[curve["baseline"]])):
            values = [100 * ((p[key] or {}).get(score) or 0.0) for p in curve["points"]]
            ax.plot(pairs, values, marker="o", label=name)
        ax.set_xscale("log")
        ax.set_xticks(pairs, [str(n) for n in pairs])
        ax.minorticks_off()
        ax.set_xlabel("training pairs (x comparison epochs)")
        ax.set_ylabel("%")
        ax.set_ylim(0, 105)
        ax.set_title(f"Held-out products: {label}", fontsize=9)
    axes[0].legend(fontsize=8)
    _save(fig, path)

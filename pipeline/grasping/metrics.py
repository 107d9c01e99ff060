"""The grasp stage's figures, from episode records (:meth:`EpisodeResult.record`).

Per (planner, perception) and per case kind (single-hop, multi-hop), over every grasp
operation and target of its episodes (DESIGN.md):

- ``opr``: optimal grasp operations / all grasp operations;
- ``avg_steps``: grasp operations per target, over the targets reached;
- ``grasp_success``: operations whose chosen object was then held / all operations;
- ``target_success``: targets reached / all targets;
- ``optimal_steps``: the shortest plan per target at its start (the scene's difficulty);
- ``fallbacks``: ``mllm`` decisions that fell back to ``geometric``, by reason.

Rates are fractions in [0, 1]; None where there is nothing to divide by.
"""

from __future__ import annotations

from collections import Counter

import numpy as np


def _rate(numerator: int, denominator: int) -> float | None:
    return round(numerator / denominator, 4) if denominator else None


def summarise_episodes(records: list[dict]) -> dict:
    """The figures of one group of episode records."""
    operations = [o for r in records for o in r["operations"]]
    targets = [(steps, reached, optimal) for r in records
               for steps, reached, optimal in zip(r["steps"], r["reached"], r["optimal_steps"], strict=True)]
    reached_steps = [steps for steps, reached, _ in targets if reached]
    fallbacks = Counter(o["fallback"] for o in operations if o["fallback"])
    return {
        "episodes": len(records),
        "targets": len(targets),
        "grasp_operations": len(operations),
        "opr": _rate(sum(o["optimal"] for o in operations), len(operations)),
        "avg_steps": round(float(np.mean(reached_steps)), 3) if reached_steps else None,
        "grasp_success": _rate(sum(o["success"] for o in operations), len(operations)),
        "target_success": _rate(sum(reached for _, reached, _ in targets), len(targets)),
        "optimal_steps": round(float(np.mean([o for _, _, o in targets])), 3) if targets else None,
        "fallbacks": sum(fallbacks.values()),
        "fallback_reasons": dict(sorted(fallbacks.items())),
        "failures": dict(sorted(Counter(o["reason"] for o in operations if not o["success"] and o["reason"]).items())),
    }


def summarise(records: list[dict]) -> dict:
    """``{"<planner>/<perception>": {"single": {...}, "multi": {...}, "all": {...}}}``."""
    settings = sorted({(r["planner"], r["perception"]) for r in records})
    out = {}
    for planner, perception in settings:
        group = [r for r in records if r["planner"] == planner and r["perception"] == perception]
        out[f"{planner}/{perception}"] = {
            kind: summarise_episodes([r for r in group if kind == "all" or r["kind"] == kind])
            for kind in ("single", "multi", "all")}
    return out


def per_class(records: list[dict]) -> dict:
    """Grasp success per chosen class (``{name: {"operations", "success"}}``), all settings."""
    counts: dict[str, list[int]] = {}
    for r in records:
        for o in r["operations"]:
            name = o["truth"] or "(nothing under the mask)"
            tally = counts.setdefault(name, [0, 0])
            tally[0] += 1
            tally[1] += int(o["success"])
    return {name: {"operations": n, "success": _rate(ok, n)} for name, (n, ok) in sorted(counts.items())}

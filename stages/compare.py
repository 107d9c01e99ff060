"""DVC stage `compare`: the paper's comparison from the align/evaluate, baseline@*, ablate@*,
efficiency@*, zero_shot and keyword_rule outputs -> reports/comparison.md, reports/comparison.json and the PNG plots
in reports/comparison/plots/."""

import json
import os
from pathlib import Path

from pipeline.alignment.inference import summarise
from pipeline.errors import ConfigError
from pipeline.io import atomic_write_json, atomic_write_text
from pipeline.orchestration import run_stage
from pipeline.params import load_params
from pipeline.qa.sampling import comparison_sample
from pipeline.reporting.comparison import build_comparison, efficiency_curve, render_markdown
from pipeline.reporting.plots import latency_vs_context, sample_efficiency, score_bars
from pipeline.reporting.provenance import file_md5, git_revision, hardware

PLOTS = ("scores", "latency", "efficiency")     # PNG files in paths.comparison_plots
RULE = "keyword_rule"             # stage keyword_rule's outputs in paths.baselines


def read_json(path: str | Path):
    try:
        return json.loads(Path(path).read_text(encoding="utf-8"))
    except (OSError, ValueError) as e:
        raise ConfigError(f"{path}: cannot read ({e}); run `dvc repro`") from None


def predictions_of(predicted: str, records: list[dict], path: str, stage: str) -> list[dict]:
    """A stage's predictions of the QA file at ``path``, checked to be of its records, in order."""
    predictions = read_json(predicted)
    if [p["input"] for p in predictions] != [r["input"] for r in records]:
        raise ConfigError(f"{predicted} does not match {path}; rerun `dvc repro {stage}`")
    return predictions


def main() -> None:
    params = load_params()
    c, paths = params.comparison, params.paths
    ours, rule, whole, sample = {}, {}, {}, []
    for name, path in {**paths.qa_files(), "handwritten": paths.handwritten}.items():
        records = read_json(path)
        mine = predictions_of(paths.prediction_file(name), records, path, "evaluate")
        rules = predictions_of(f"{paths.baselines}/{RULE}/{name}.json", records, path, RULE)
        whole[name] = {"ours": summarise(mine), RULE: summarise(rules)}
        if name == "handwritten":          # not in the paper's table: whole set only
            continue
        chosen = comparison_sample(records, getattr(c, f"{name}_questions"), params.seed, name)
        ours[name] = summarise([mine[i] for i in chosen])
        rule[name] = summarise([rules[i] for i in chosen])
        multi = sum(records[i]["kind"] == "multi" for i in chosen)
        sample.append(f"{name}: {len(chosen)} of {len(records)} questions, {multi} multi-hop")
    align_report = read_json(paths.align_report)
    baselines = {m: read_json(f"{paths.baselines}/{m}.json") for m in c.baselines}
    ablations = {n: read_json(f"{paths.ablations}/{n}.json") for n in c.ablations}
    e = c.efficiency     # the curve's point at train_pairs is ablate@full beside baseline@BASELINE
    points = [read_json(f"{paths.efficiency}/{name}.json") for name in e.shares]
    points = [{"pairs": p["pairs"], "ours": p["ours"]["test"], e.baseline: p[e.baseline]["test"]} for p in points]
    points.append({"pairs": c.train_pairs, "ours": ablations["full"]["test"],
                   e.baseline: baselines[e.baseline]["test"]})
    provenance = {"backbone": params.align.backbone.model_path, "decoder": params.align.decoder,
                  "hardware": hardware(params.align.device), "git_revision": git_revision(),
                  # the lock as the stages before this one left it (compare's own entry follows)
                  "dvc_lock_md5": file_md5("dvc.lock"), "sample": "; ".join(sample), "seed": params.seed}
    report = build_comparison(ours, {"pairs": align_report["train_pairs"], "epochs": params.align.epochs},
                              baselines, ablations, provenance, rule, whole, efficiency_curve(e.baseline, points),
                              read_json(paths.zero_shot_report))
    plots = {name: f"{paths.comparison_plots}/{name}.png" for name in PLOTS}
    score_bars(report["methods"], plots["scores"])
    latency_vs_context(report["methods"], plots["latency"])
    sample_efficiency(report["efficiency"], plots["efficiency"])
    here = os.path.dirname(paths.comparison_markdown)     # the Markdown links its plots relative to itself
    links = {name: Path(os.path.relpath(plot, here)).as_posix() for name, plot in plots.items()}
    atomic_write_text(paths.comparison_markdown, render_markdown(report, links))
    atomic_write_json(paths.comparison_report, report)


if __name__ == "__main__":
    run_stage(main)

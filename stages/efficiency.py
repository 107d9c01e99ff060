"""DVC stage `efficiency@NAME`: one point of the sample-efficiency curve. Ours (the `full`
ablation's overrides) and the text baseline comparison.efficiency.baseline, each trained on
comparison.efficiency.shares.NAME x comparison.train_pairs pairs of data/qa/train.json
(seeded, stratified, nested across budgets) for comparison.epochs and scored on the held-out
comparison sample -> reports/comparison/efficiency/NAME.json."""

import json
import sys
import tempfile
from pathlib import Path

from pipeline.alignment.flows import ablation_flow, ablation_params, read_records
from pipeline.baselines.flows import baseline_flow
from pipeline.errors import ConfigError
from pipeline.io import atomic_write_json
from pipeline.orchestration import run_stage
from pipeline.params import load_params
from pipeline.qa.sampling import training_sample


def main() -> None:
    params = load_params()
    c, paths = params.comparison, params.paths
    budgets = c.efficiency.budgets(c.train_pairs)
    if len(sys.argv) != 2 or sys.argv[1] not in budgets:
        raise ConfigError(f"usage: python stages/efficiency.py NAME (one of {', '.join(budgets)} in "
                          "comparison.efficiency.shares)")
    name = sys.argv[1]
    pairs = budgets[name]
    records = read_records(paths.qa_file("train"))
    test = {"test": paths.qa_file("test")}
    sizes = {"test": c.test_questions}
    baseline = c.efficiency.baseline
    with tempfile.TemporaryDirectory() as tmp:
        train_path = str(Path(tmp) / "train.json")
        Path(train_path).write_text(json.dumps([records[i] for i in training_sample(records, pairs, params.seed)]),
                                    encoding="utf-8")
        p = ablation_params(params.align, c.ablations["full"], None, c.epochs, "full")
        ours = ablation_flow(f"efficiency-{name}", train_path, test, sizes, paths.graph_dirs, paths.semantic,
                             paths.graph_encoder, p, params.scoring, params.seed)
        text = baseline_flow(baseline, train_path, test, paths.graph_dirs, params.ingest.documents_dir,
                             params.align, c, params.scoring, params.seed)
    atomic_write_json(f"{paths.efficiency}/{name}.json", {
        "point": name, "share": c.efficiency.shares[name], "pairs": pairs, "epochs": c.epochs, "seed": params.seed,
        "ours": {"train_pairs": ours.fit.examples, "seconds": round(ours.fit.seconds, 1), "test": ours.metrics["test"]},
        baseline: {"train_pairs": text.train_pairs, "trained_on": text.trained_on, "seconds": round(text.seconds, 1),
                   "test": text.metrics["test"]},
    })


if __name__ == "__main__":
    run_stage(main)

"""Benchmark: the simplest rule that could answer these questions, beside the model.

The rule is :class:`pipeline.baselines.keyword_rule.KeywordRule` (keywords pick the fact
category, the model's linker the entity, the graph the answer; no training). This scores
it on the evaluate stage's sets (held-out products, random graphs, the hand-written
questions) from the working tree's data, without the stage, and prints it beside
``reports/qa_metrics.json``, so the neural model's share of a figure is what it adds over
the rule. The `keyword_rule` stage scores the same rule for the comparison report.

    .venv/bin/python benchmarks/keyword_rule.py
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from pipeline.alignment.flows import graphs_by_id  # noqa: E402
from pipeline.alignment.inference import score_records  # noqa: E402
from pipeline.baselines.keyword_rule import KeywordRule  # noqa: E402
from pipeline.params import load_params  # noqa: E402
from pipeline.qa.files import read_questions  # noqa: E402


def score(records: list[dict], rule: KeywordRule, graphs: dict) -> dict:
    """The rule's figures on ``records`` as the stage computes them, in percent."""
    _, metrics = score_records(rule, records, graphs, batch_size=len(records) or 1, timed_questions=1)
    return {k: round(100 * metrics[k], 1) if metrics[k] is not None else None
            for k in ("accuracy", "nlcs", "wjaccard", "multi_hop_exact")} | {"questions": metrics["questions"]}


def main() -> int:
    params = load_params(REPO / "params.yaml")
    paths = params.paths
    graphs = graphs_by_id([str(REPO / d) for d in paths.graph_dirs])
    rule = KeywordRule(params.align.fuzzy_cutoff)
    sets = {**{name: REPO / path for name, path in paths.qa_files().items()}, "handwritten": REPO / paths.handwritten}
    metrics_file = REPO / paths.qa_metrics
    model = json.loads(metrics_file.read_text()) if metrics_file.is_file() else {}
    report = {}
    for name, path in sets.items():
        scores = score(read_questions(path), rule, graphs)
        ours = {k: (round(100 * v, 1) if isinstance(v, float) else v) for k, v in model.get(name, {}).items()
                if k in scores}
        report[name] = {"keyword_rule": scores, "model": ours or None}
    print(json.dumps(report, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

"""Benchmark: seconds a question of the trained QA model, batch 1, on this machine.

Loads the model once (default models/qa, from the last `dvc repro`), answers the first N
questions of a QA file one at a time, and prints the mean, median and 95th-percentile
seconds a question and the mean in-context length. Target (default backbone, 2 CPU cores):
mean <= 0.05 s, context <= 125 tokens.

    .venv/bin/python benchmarks/qa_latency.py [--model models/qa] [--questions data/qa/test.json] [-n 300]
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from pipeline.alignment.checkpoint import load_qa_model  # noqa: E402
from pipeline.alignment.flows import graphs_by_id  # noqa: E402
from pipeline.params import load_params  # noqa: E402


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--model", default=None, help="default: params.yaml's paths.qa_model")
    parser.add_argument("--questions", default=None, help="default: the qa stage's test.json")
    parser.add_argument("-n", type=int, default=300, help="questions to answer")
    args = parser.parse_args()
    paths = load_params(REPO / "params.yaml").paths
    records = json.loads(Path(args.questions or REPO / paths.qa_file("test")).read_text(encoding="utf-8"))[:args.n]
    graphs = graphs_by_id([str(REPO / d) for d in paths.graph_dirs])
    engine = load_qa_model(args.model or REPO / paths.qa_model)
    for g in {r["graph_id"] for r in records}:
        engine.prepare(graphs[g])
    engine.answer(graphs[records[0]["graph_id"]], records[0]["input"])     # warm-up
    answers = [engine.answer(graphs[r["graph_id"]], r["input"]) for r in records]
    seconds = sorted(a.seconds for a in answers)
    print(json.dumps({
        "questions": len(answers),
        "mean_seconds": round(statistics.mean(seconds), 4),
        "median_seconds": round(statistics.median(seconds), 4),
        "p95_seconds": round(seconds[int(0.95 * (len(seconds) - 1))], 4),
        "mean_context_tokens": round(statistics.mean(a.context_length for a in answers), 2),
    }))
    return 0


if __name__ == "__main__":
    sys.exit(main())

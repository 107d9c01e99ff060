"""Benchmark: a QA set scored one question at a time vs in batches (score_records), on this machine.

Loads the trained model (default models/qa), scores every K-th question of a QA file at
batch 1 and then batched with a batch-1 latency sample, and prints both wall times, the
speed-up and how many predictions agree (they should all: batching pads, nothing else).

    .venv/bin/python benchmarks/scoring_throughput.py [--model models/qa] [--questions data/qa/test.json]
        [--every 8] [--batch-size 32] [--timed 18]
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

from pipeline.alignment.checkpoint import load_qa_model
from pipeline.alignment.flows import graphs_by_id
from pipeline.alignment.inference import score_records
from pipeline.params import load_params


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--model", default=None, help="default: params.yaml's paths.qa_model")
    parser.add_argument("--questions", default=None, help="default: the qa stage's test.json")
    parser.add_argument("--every", type=int, default=8, help="score every K-th question")
    parser.add_argument("--batch-size", type=int, default=32)
    parser.add_argument("--timed", type=int, default=18, help="questions timed at batch 1 in the batched run")
    args = parser.parse_args()
    paths = load_params().paths
    records = json.loads(Path(args.questions or paths.qa_file("test")).read_text(encoding="utf-8"))[::args.every]
    graphs = graphs_by_id(paths.graph_dirs)
    engine = load_qa_model(args.model or paths.qa_model)
    engine.answer(graphs[records[0]["graph_id"]], records[0]["input"])     # warm-up
    start = time.perf_counter()
    one, _ = score_records(engine, records, graphs)
    one_s = time.perf_counter() - start
    start = time.perf_counter()
    many, metrics = score_records(engine, records, graphs, batch_size=args.batch_size, timed_questions=args.timed)
    many_s = time.perf_counter() - start
    same = sum(a["prediction"] == b["prediction"] for a, b in zip(one, many))
    print(f"{len(records)} questions: batch 1 {one_s:.1f} s, batched {many_s:.1f} s "
          f"({one_s / many_s:.2f}x; {metrics['timed_questions']} of them timed at batch 1, "
          f"{metrics['seconds_per_question']} s a question); {same}/{len(records)} predictions identical")
    return 0 if same == len(records) else 1


if __name__ == "__main__":
    raise SystemExit(main())

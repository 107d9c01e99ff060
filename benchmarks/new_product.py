"""Benchmark: QA models on one product's own questions and on the held-out products.

For the incremental retrain of docs/add-a-product.md: a model fine-tuned from the promoted
base (``align.init: base``) against one trained from scratch on the same pairs. The
product's questions are built the way the qa stage builds the held-out set: every fact of
its whole graph asked once, in a template drawn from all of them; the templates held out of
training (``qa.holdout_fraction``, by seed) are never in a training pair, so their share
(``held_out templates``) is the product's fair figure when it is a training product. The
held-out products' set is ``data/qa/test.json``. Figures in percent.

    .venv/bin/python benchmarks/new_product.py --product CVK08S --model scratch=DIR --model base=models/qa
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from pipeline.alignment.checkpoint import load_qa_model  # noqa: E402
from pipeline.alignment.flows import graphs_by_id, read_records  # noqa: E402
from pipeline.alignment.inference import score_records  # noqa: E402
from pipeline.params import load_params  # noqa: E402
from pipeline.qa.synthesis import exhaustive_graph_questions  # noqa: E402
from pipeline.qa.templates import split_templates  # noqa: E402

FIGURES = ("accuracy", "nlcs", "wjaccard", "multi_hop_exact")


def percent(metrics: dict) -> dict:
    out = {k: (round(100 * metrics[k], 1) if metrics.get(k) is not None else None) for k in FIGURES}
    return out | {"questions": metrics["questions"]}


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--product", required=True, help="the product whose questions are asked (its graph in "
                                                         "paths.graphs)")
    parser.add_argument("--model", action="append", required=True, metavar="NAME=DIR", help="a model to score")
    args = parser.parse_args()
    params = load_params(REPO / "params.yaml")
    graphs = graphs_by_id([str(REPO / d) for d in params.paths.graph_dirs])
    if args.product not in graphs:
        print(f"error: no graph {args.product} in {params.paths.graphs}", file=sys.stderr)
        return 1
    seen, held = split_templates(params.qa.holdout_fraction, params.seed)
    product = [dict(r) for r in exhaustive_graph_questions(graphs[args.product], seen | held, seen, params.seed,
                                                           "new-product")]
    sets = {args.product: product, "held-out products": read_records(REPO / params.paths.qa_file("test"))}
    report = {}
    for spec in args.model:
        name, _, directory = spec.partition("=")
        engine = load_qa_model(directory, "cpu")
        row = {}
        for set_name, records in sets.items():
            _, metrics = score_records(engine, records, graphs, batch_size=params.scoring.batch_size,
                                       timed_questions=1)
            row[set_name] = percent(metrics)
            held_out = metrics.get("by_template", {}).get("held_out")
            if held_out:
                row[f"{set_name}, held-out templates"] = percent(held_out)
        report[name] = row
    print(json.dumps(report, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

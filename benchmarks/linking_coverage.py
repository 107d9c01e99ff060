"""Benchmark: how often the entity linker finds the entity a question asks about.

For the hand-written test set (questions people wrote, data/handwritten.json) and the qa
stage's synthesized sets, prints the share of questions whose anchor the linker of
:mod:`pipeline.alignment.linking` finds, per set, and for the hand-written set per anchor
type (step, operation, product, named entity), with up to ``--show`` of its misses.
Needs the qa stage's outputs (``dvc repro qa``). Target: hand-written >= 92 %,
synthesized 100 %.

    .venv/bin/python benchmarks/linking_coverage.py [--show 10]
"""

from __future__ import annotations

import argparse
import json
import sys
from collections import Counter
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from pipeline.alignment.flows import graphs_by_id  # noqa: E402
from pipeline.alignment.linking import EntityLinker  # noqa: E402
from pipeline.params import load_params  # noqa: E402
from pipeline.qa.files import read_questions  # noqa: E402


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--show", type=int, default=10, help="hand-written misses to print")
    args = parser.parse_args()
    params = load_params(REPO / "params.yaml")
    graphs = graphs_by_id([str(REPO / d) for d in params.paths.graph_dirs])
    linkers: dict[str, EntityLinker] = {}
    sets = {"handwritten": REPO / params.paths.handwritten,
            **{name: REPO / params.paths.qa / f"{name}.json" for name in ("train", "test", "random")}}
    report = {}
    for name, path in sets.items():
        found, total, misses = Counter(), Counter(), []
        for record in read_questions(path):
            graph = graphs[record["graph_id"]]
            linker = linkers.setdefault(graph.graph_id, EntityLinker(graph, params.align.fuzzy_cutoff))
            kind = graph.entity_types[record["anchor"]]
            kind = kind if kind in ("step", "operation", "product") else "named"
            total[kind] += 1
            if record["anchor"] in linker.anchors(record["input"]):
                found[kind] += 1
            elif name == "handwritten" and len(misses) < args.show:
                misses.append(f"{record['anchor']}: {record['input']}")
        report[name] = {"linked": sum(found.values()), "questions": sum(total.values()),
                        "share": round(sum(found.values()) / max(sum(total.values()), 1), 4),
                        **({"by_anchor_type": {k: f"{found[k]}/{total[k]}" for k in sorted(total)}}
                           if name == "handwritten" else {})}
        if name == "handwritten":
            report[name]["misses"] = misses
    print(json.dumps(report, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())

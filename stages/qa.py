"""DVC stage `qa`: graphs + splits -> data/qa/{train,test,random}.json and per-category counts."""

from pipeline.io import atomic_directory, atomic_write_json, dumps_json
from pipeline.orchestration import run_stage
from pipeline.params import load_params
from pipeline.qa.flows import qa_flow
from pipeline.qa.synthesis import category_counts


def main() -> None:
    params = load_params()
    paths = params.paths
    data = qa_flow(paths.splits, paths.graph_dirs, params.qa, params.seed)
    with atomic_directory(paths.qa) as tmp:
        for name, records in (("train", data.train), ("test", data.test), ("random", data.random)):
            (tmp / f"{name}.json").write_text(dumps_json(records), encoding="utf-8")
    test_unseen = sum(not r["template_seen"] for r in data.test)
    atomic_write_json(paths.qa_report, {
        "pairs": {"train": len(data.train), "test": len(data.test), "random": len(data.random)},
        "templates": {"seen": len(data.seen_templates), "held_out": len(data.held_out_templates)},
        "test_unseen_template_share": round(test_unseen / max(1, len(data.test)), 4),
        "per_category": {name: category_counts(records)
                         for name, records in (("train", data.train), ("test", data.test), ("random", data.random))},
    })


if __name__ == "__main__":
    run_stage(main)

"""DVC stage `evaluate`: the trained QA model on the held-out products (data/qa/test.json) and
the random graphs (data/qa/random.json) -> reports/qa_metrics.json and, for audit,
reports/predictions/{test,random}.json."""

from pipeline.alignment.flows import evaluate_flow
from pipeline.io import atomic_directory, atomic_write_json, dumps_json
from pipeline.orchestration import run_stage
from pipeline.params import load_params

GRAPH_DIRS = ["data/graphs", "data/subgraphs", "data/random_graphs"]
QA_FILES = {"test": "data/qa/test.json", "random": "data/qa/random.json"}


def main() -> None:
    params = load_params()
    result = evaluate_flow("models/qa", QA_FILES, GRAPH_DIRS, params.align.device, params.parallel,
                           params.scoring)
    with atomic_directory("reports/predictions") as tmp:
        for name, predictions in result.predictions.items():
            (tmp / f"{name}.json").write_text(dumps_json(predictions), encoding="utf-8")
    atomic_write_json("reports/qa_metrics.json", result.metrics)


if __name__ == "__main__":
    run_stage(main)

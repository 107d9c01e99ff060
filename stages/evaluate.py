"""DVC stage `evaluate`: the trained QA model on the held-out products (data/qa/test.json) and
the random graphs (data/qa/random.json) -> reports/qa_metrics.json and, for audit,
reports/predictions/{test,random}.json."""

from pipeline.alignment.flows import evaluate_flow
from pipeline.io import atomic_directory, atomic_write_json, dumps_json
from pipeline.orchestration import run_stage
from pipeline.params import load_params


def main() -> None:
    params = load_params()
    paths = params.paths
    result = evaluate_flow(paths.qa_model, paths.qa_files(), paths.graph_dirs, params.align.device, params.parallel,
                           params.scoring)
    with atomic_directory(paths.predictions) as tmp:
        for name, predictions in result.predictions.items():
            (tmp / f"{name}.json").write_text(dumps_json(predictions), encoding="utf-8")
    atomic_write_json(paths.qa_metrics, result.metrics)


if __name__ == "__main__":
    run_stage(main)

"""DVC stage `evaluate`: the trained QA model on the held-out products (data/qa/test.json), the
random graphs (data/qa/random.json) and the hand-written questions (data/handwritten.json)
-> reports/qa_metrics.json and, for audit, reports/predictions/{test,random,handwritten}.json."""

from pipeline.alignment.flows import evaluate_flow
from pipeline.io import atomic_directory, atomic_write_json, dumps_json
from pipeline.orchestration import run_stage
from pipeline.params import load_params
from pipeline.qa.handwritten import scored_sets


def main() -> None:
    params = load_params()
    paths = params.paths
    qa_files = scored_sets(paths, params.split.test_products)   # the hand-written file checked first
    result = evaluate_flow(paths.qa_model, qa_files, paths.graph_dirs, params.align.device, params.parallel,
                           params.scoring)
    with atomic_directory(paths.predictions) as tmp:
        for name, predictions in result.predictions.items():
            (tmp / f"{name}.json").write_text(dumps_json(predictions), encoding="utf-8")
    atomic_write_json(paths.qa_metrics, result.metrics)


if __name__ == "__main__":
    run_stage(main)

"""DVC stage `evaluate`: the trained QA model on the held-out products (data/qa/test.json), the
random graphs (data/qa/random.json) and the hand-written questions (data/handwritten.json)
-> reports/qa_metrics.json and, for audit, reports/predictions/{test,random,handwritten}.json."""

from pipeline.alignment.flows import evaluate_flow
from pipeline.graphs.store import read_graphs
from pipeline.io import atomic_directory, atomic_write_json, dumps_json
from pipeline.orchestration import run_stage
from pipeline.params import load_params
from pipeline.qa.handwritten import read_handwritten


def main() -> None:
    params = load_params()
    paths = params.paths
    # the hand-written set is checked against the graphs before anything is scored
    read_handwritten(paths.handwritten, {g.graph_id: g for g in read_graphs(paths.graphs)},
                     set(params.split.test_products))
    qa_files = {**paths.qa_files(), "handwritten": paths.handwritten}
    result = evaluate_flow(paths.qa_model, qa_files, paths.graph_dirs, params.align.device, params.parallel,
                           params.scoring)
    with atomic_directory(paths.predictions) as tmp:
        for name, predictions in result.predictions.items():
            (tmp / f"{name}.json").write_text(dumps_json(predictions), encoding="utf-8")
    atomic_write_json(paths.qa_metrics, result.metrics)


if __name__ == "__main__":
    run_stage(main)

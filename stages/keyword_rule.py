"""DVC stage `keyword_rule`: the rule that needs no training (keywords -> fact category, the
graph answers; pipeline/baselines/keyword_rule.py) on every question of evaluate's sets ->
reports/comparison/baselines/keyword_rule.json and its predictions in
reports/comparison/baselines/keyword_rule/."""

from pipeline.baselines.flows import keyword_rule_flow
from pipeline.io import atomic_directory, atomic_write_json, dumps_json
from pipeline.orchestration import run_stage
from pipeline.params import load_params
from pipeline.qa.handwritten import scored_sets

METHOD = "keyword_rule"


def main() -> None:
    params = load_params()
    paths = params.paths
    qa_files = scored_sets(paths, params.split.test_products)   # the hand-written file checked first
    result = keyword_rule_flow(qa_files, paths.graph_dirs, params.align.fuzzy_cutoff, params.scoring)
    with atomic_directory(f"{paths.baselines}/{METHOD}") as tmp:
        for name, predictions in result.predictions.items():
            (tmp / f"{name}.json").write_text(dumps_json(predictions), encoding="utf-8")
    atomic_write_json(f"{paths.baselines}/{METHOD}.json", {"method": METHOD, "trained": False, **result.metrics})


if __name__ == "__main__":
    run_stage(main)

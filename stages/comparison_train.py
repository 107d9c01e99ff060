"""DVC stage `comparison_train`: the training pairs every baseline and ablation run trains
on (comparison.train_pairs of data/qa/train.json, seeded, stratified by product) ->
data/comparison/train.json."""

import json
from pathlib import Path

from pipeline.errors import ConfigError
from pipeline.io import atomic_write_json
from pipeline.orchestration import run_stage
from pipeline.params import load_params
from pipeline.qa.sampling import training_sample


def main() -> None:
    params = load_params()
    train = params.paths.qa_file("train")
    try:
        records = json.loads(Path(train).read_text(encoding="utf-8"))
    except (OSError, ValueError) as e:
        raise ConfigError(f"{train}: cannot read ({e}); run the qa stage") from None
    chosen = training_sample(records, params.comparison.train_pairs, params.seed)
    atomic_write_json(params.paths.comparison_train, [records[i] for i in chosen])


if __name__ == "__main__":
    run_stage(main)

"""params.yaml loading: typed, with clear errors (the details: tests/params/)."""

import pytest
import yaml

from pipeline.errors import ConfigError
from pipeline.params import apply_overrides, load_params
from tests.conftest import REPO


def test_repo_params_load():
    params = load_params(REPO / "params.yaml")
    assert len(params.split.test_products) == 6
    assert params.comparison.train_pairs < params.qa.train_pairs   # the comparison samples train.json


@pytest.mark.parametrize("mutate,message", [
    (lambda d: d["qa"].pop("train_pairs"), "qa.train_pairs: missing"),
    (lambda d: d["qa"].update(bogus=1), "qa.bogus: unknown key (allowed: train_pairs, "),
    (lambda d: d["split"].update(subgraphs="many"), "split.subgraphs: must be an integer, got 'many'"),
])
def test_bad_params_name_the_key(tmp_path, mutate, message):
    data = yaml.safe_load((REPO / "params.yaml").read_text())
    mutate(data)
    path = tmp_path / "params.yaml"
    path.write_text(yaml.safe_dump(data))
    with pytest.raises(ConfigError, match=message.replace("(", r"\(").replace(")", r"\)")):
        load_params(path)


def test_overrides():
    data = {"qa": {"train_pairs": 1}}
    assert apply_overrides(data, {"qa.train_pairs": 5}) == {"qa": {"train_pairs": 5}}
    assert data == {"qa": {"train_pairs": 1}}
    with pytest.raises(ConfigError):
        apply_overrides(data, {"qa.nope": 5})


@pytest.mark.parametrize("section,key,value", [
    ("graph_encoder", "batch_graphs", 0), ("text_encoder", "batch_size", 0), ("qa", "train_pairs", -1),
    ("graph_encoder", "composition", "conv"), ("qa", "holdout_fraction", 1.5), ("graph_encoder", "compare", ["x"]),
])
def test_out_of_range_params_are_config_errors(tmp_path, section, key, value):
    data = yaml.safe_load((REPO / "params.yaml").read_text())
    data[section][key] = value
    path = tmp_path / "params.yaml"
    path.write_text(yaml.safe_dump(data))
    with pytest.raises(ConfigError, match=rf"{section}\.{key}(\[0\])?: must be"):
        load_params(path)

"""pipeline.vision.detector_base: a promoted detector as the next training's start."""

from __future__ import annotations

import json

import pytest
import torch
from safetensors.torch import save_file

from pipeline.errors import ConfigError
from pipeline.io import directory_md5
from pipeline.params.vision import DetectorBaseParams
from pipeline.vision.detector_base import DetectorBase, load_detector_base, promote_detector, transfer_state
from pipeline.vision.offline import offline_ultralytics
from tests.vision.test_detector_offline import _params, _synthetic_dataset


def network(nc: int, seed: int):
    offline_ultralytics()
    from ultralytics.nn.tasks import SegmentationModel

    torch.manual_seed(seed)
    return SegmentationModel("yolo11n-seg.yaml", nc=nc, verbose=False)


def base_of(net, names: dict[int, str]) -> DetectorBase:
    return DetectorBase(None, "0" * 32, {k: v.clone() for k, v in net.state_dict().items()}, names)


def test_classes_carry_over_by_name_and_new_ones_start_fresh():
    base = base_of(network(2, seed=1), {0: "Disc", 1: "Square"})
    fresh = network(3, seed=2).state_dict()
    names = {0: "Square", 1: "Ring", 2: "Disc"}            # reordered, and one new class
    state, counts = transfer_state(base, fresh, names)
    key = "model.23.cv3.0.2.weight"
    assert torch.equal(state[key][0], base.state[key][1])   # Square's row
    assert torch.equal(state[key][2], base.state[key][0])   # Disc's row
    assert torch.equal(state[key][1], fresh[key][1])        # Ring: fresh
    assert counts["by_class"] == 6 and counts["classes_carried"] == 2 and counts["fresh"] == 0
    backbone = "model.0.conv.weight"
    assert torch.equal(state[backbone], base.state[backbone])
    assert counts["copied"] == len(fresh) - 6


def test_the_same_classes_copy_everything():
    base = base_of(network(2, seed=1), {0: "Disc", 1: "Square"})
    state, counts = transfer_state(base, network(2, seed=2).state_dict(), {0: "Disc", 1: "Square"})
    assert counts["by_class"] == 0 and counts["fresh"] == 0
    assert all(torch.equal(state[k], v) for k, v in base.state.items())


def promoted(tmp_path, nc=2, model="yolo11n-seg.yaml"):
    trained = tmp_path / "detector"
    trained.mkdir()
    save_file({k: v.contiguous() for k, v in network(nc, seed=1).state_dict().items()},
              str(trained / "weights.safetensors"))
    names = {str(i): n for i, n in enumerate(["Disc", "Square", "Ring"][:nc])}
    (trained / "detector.json").write_text(json.dumps({"model": model, "imgsz": 64, "names": names}))
    return promote_detector(trained, tmp_path / "base")


def test_a_promoted_detector_loads_only_as_named(tmp_path):
    md5 = promoted(tmp_path)
    assert md5 == directory_md5(tmp_path / "base")
    base = load_detector_base(tmp_path / "base", md5, "yolo11n-seg.yaml")
    assert base.names == {0: "Disc", 1: "Square"}
    with pytest.raises(ConfigError, match=r"its md5 is .*detector\.base\.md5 names 1{32}"):
        load_detector_base(tmp_path / "base", "1" * 32, "yolo11n-seg.yaml")
    with pytest.raises(ConfigError, match=r"the base is a yolo11n-seg\.yaml, detector\.model is yolo11s-seg\.yaml"):
        load_detector_base(tmp_path / "base", md5, "yolo11s-seg.yaml")
    with pytest.raises(ConfigError, match=r"no promoted detector here; `dvc pull"):
        load_detector_base(tmp_path / "elsewhere", md5, "yolo11n-seg.yaml")
    with pytest.raises(ConfigError, match="not a trained detector"):
        promote_detector(tmp_path / "elsewhere", tmp_path / "base2")


def test_init_base_needs_the_md5_and_no_weights():
    good = _params(None).model_dump()
    with pytest.raises(ConfigError, match=r"^params\.yaml: detector\.base\.md5: must name the promoted detector"):
        type(_params(None)).checked({**good, "init": "base"}, "params.yaml", "detector")
    with pytest.raises(ConfigError, match=r"detector\.weights: must be null with init base"):
        type(_params(None)).checked({**good, "init": "base", "weights": "x.pt",
                                     "base": {"path": "models/base/detector", "md5": "a" * 32}},
                                    "params.yaml", "detector")
    with pytest.raises(ConfigError, match=r"detector\.init: base carries a one-stage detector's classes over"):
        type(_params(None)).checked({**good, "init": "base", "design": "two_stage",
                                     "base": {"path": "models/base/detector", "md5": "a" * 32}},
                                    "params.yaml", "detector")


@pytest.mark.sim   # YOLO training
def test_training_from_a_base_with_a_new_class(tmp_path, monkeypatch):
    from pipeline.vision.detector import train_detector

    monkeypatch.chdir(tmp_path)
    md5 = promoted(tmp_path, nc=2)
    data = _synthetic_dataset(tmp_path / "dataset")
    data.write_text(data.read_text().replace('0: "Disc"\n  1: "Square"\n', '0: "Square"\n  1: "Disc"\n  2: "Ring"\n'))
    params = _params(None).model_copy(update={"init": "base",
                                              "base": DetectorBaseParams(path="base", md5=md5)})
    lines = []
    result = train_detector(data, params, seed=0, run_dir=tmp_path / "runs" / "train", log=lines.append)
    assert result["init"]["from"] == "base" and result["init"]["base_md5"] == md5
    assert result["init"]["classes_carried"] == 2 and result["init"]["by_class"] == 6
    assert any(line.startswith("started from the base base (md5 ") for line in lines)

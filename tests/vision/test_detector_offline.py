"""YOLO11-seg trains, exports and detects with the network unreachable."""

from __future__ import annotations

import ipaddress
import json
import os
import socket
import subprocess
import sys
from pathlib import Path

import cv2
import numpy as np
import pytest

from pipeline.params.vision import (
    AugmentParams,
    ClassifierParams,
    DepthProposalParams,
    DetectorBaseParams,
    DetectorParams,
)
from pipeline.vision.detector import (
    Detector,
    evaluate_detector,
    export_detector,
    keep_torch_threads,
    train_detector,
    training_curve,
)
from pipeline.vision.labels import mask_polygon, polygon_mask, yolo_line

SIZE = 96


def _synthetic_dataset(root, images_per_split: int = 6):
    """Discs (class 0) and squares (class 1) on noise, labelled from their masks; their
    depth images (mm, the shapes 20 mm nearer than the floor) in ``root/../depth`` and a
    one-view annotation each (products PA and PB in turn) in ``root/../annotations``, as the
    scenes stage lays them out; an ``unseen`` split of product PC whose images also show a
    triangle (label 2: the unseen split's labels index the catalogue Disc, Square, Triangle);
    and a ``classifier`` split (the scenes rendered for the part classifier alone)."""
    rng = np.random.default_rng(0)
    for sub in ("depth", "annotations"):
        (root.parent / sub).mkdir(parents=True, exist_ok=True)
    for split in ("train", "val", "test", "unseen", "classifier"):
        (root / "images" / split).mkdir(parents=True)
        (root / "labels" / split).mkdir(parents=True)
        for k in range(images_per_split):
            name = f"{split}_{k}"
            image = rng.integers(0, 60, size=(SIZE, SIZE, 3), dtype=np.uint8)
            lines = []
            for class_id in (0, 1, 2) if split == "unseen" else (0, 1):
                mask = np.zeros((SIZE, SIZE), np.uint8)
                x, y = (int(v) for v in rng.integers(20, SIZE - 20, size=2))
                if class_id == 0:
                    cv2.circle(mask, (x, y), 12, 1, -1)
                elif class_id == 1:
                    cv2.rectangle(mask, (x - 10, y - 10), (x + 10, y + 10), 1, -1)
                else:
                    cv2.fillPoly(mask, [np.array([[x, y - 12], [x - 12, y + 10], [x + 12, y + 10]])], 1)
                image[mask.astype(bool)] = ((40, 200, 220), (220, 80, 40), (90, 220, 90))[class_id]
                lines.append(yolo_line(class_id, mask_polygon(mask.astype(bool)), SIZE, SIZE))
            cv2.imwrite(str(root / "images" / split / f"{name}.png"), image)
            near = sum(polygon_mask(line, SIZE, SIZE)[1] for line in lines).astype(bool)
            cv2.imwrite(str(root.parent / "depth" / f"{name}.png"), np.where(near, 380, 400).astype(np.uint16))
            (root / "labels" / split / f"{name}.txt").write_text("\n".join(lines) + "\n")
            product = "PC" if split == "unseen" else ("PA", "PB")[k % 2]
            (root.parent / "annotations" / f"{name}.json").write_text(json.dumps(
                {"product": product, "views": [{"image": f"yolo/images/{split}/{name}.png"}]}))
    data = root / "data.yaml"
    data.write_text('train: images/train\nval: images/val\ntest: images/test\nnames:\n  0: "Disc"\n  1: "Square"\n')
    return data


def _params(weights, design: str = "one_stage"):
    return DetectorParams(design=design, model="yolo11n-seg.yaml", weights=weights, epochs=1, imgsz=64, batch=4,
                          nominal_batch=4,
                          warmup_epochs=0.0, workers=0, patience=10, optimizer="AdamW", lr0=0.002, mosaic=0.0,
                          close_mosaic=0, device="cpu", init="scratch",
                          augment=AugmentParams(degrees=180, flipud=0.5, fliplr=0.5, scale=0.15, translate=0.1),
                          small_part_mm=20,
                          base=DetectorBaseParams(path="models/base/detector", md5=None),
                          classifier=ClassifierParams(crop_px=16, width=4, epochs=2, batch=4, lr=0.01,
                                                      rotations=4, first_stage_masks=True),
                          depth_proposals=DepthProposalParams(enabled=True, floor_tolerance_mm=1.0, min_height_mm=1.0,
                                                              jump_mm=3.0, close_px=3, min_pixels=4, objectness=0.5,
                                                              overlap_iou=0.5))


def _loopback(host: str) -> bool:
    try:
        return ipaddress.ip_address(host).is_loopback
    except ValueError:            # a host name: a lookup would be network access
        return False


@pytest.fixture
def no_network(monkeypatch):
    """Every name lookup and every connection off this machine fails, and is recorded.
    Loopback stays open: a Prefect client of an earlier test may still be flushing to its
    (stopped) local server, which is not network access."""
    attempts = []

    def refuse(*args, **kwargs):
        attempts.append(args)
        raise OSError("network unreachable (test)")

    def refuse_connect(self, address):
        if self.family in (socket.AF_INET, socket.AF_INET6) and not _loopback(address[0]):
            attempts.append(address)
            raise OSError("network unreachable (test)")
        return real_connect(self, address)

    real_connect = socket.socket.connect
    monkeypatch.setattr(socket, "getaddrinfo", refuse)
    monkeypatch.setattr(socket, "create_connection", refuse)
    monkeypatch.setattr(socket.socket, "connect", refuse_connect)
    return attempts


@pytest.mark.sim   # YOLO training and prediction
def test_training_one_epoch_offline_attempts_no_network_access(tmp_path, no_network, monkeypatch):
    monkeypatch.chdir(tmp_path)                      # settings, font and runs go under ./.cache
    data = _synthetic_dataset(tmp_path / "dataset")
    params = _params(weights=None)
    run = tmp_path / "runs" / "train"
    result = train_detector(data, params, seed=0, run_dir=run)
    curve = training_curve(run)
    assert len(curve) == 1 and "metrics/mAP50(M)" in curve[0]
    scores = evaluate_detector(run / "weights" / "best.pt", data, params, "test", tmp_path / "runs" / "val")
    assert {"box_map50", "mask_map50", "mask_map50_95", "per_class"} <= set(scores)
    assert 0.0 <= scores["mask_map50"] <= 1.0
    out = tmp_path / "model"
    out.mkdir()
    export_detector(run / "weights" / "best.pt", params, data, out)
    detector = Detector(out)
    assert detector.names == {0: "Disc", 1: "Square"}
    detections = detector.detect(cv2.imread(str(tmp_path / "dataset" / "images" / "test" / "test_0.png")), conf=0.0)
    for d in detections:                             # an untrained net may find nothing; shapes must hold
        assert d.mask.shape == (SIZE, SIZE) and d.name in ("Disc", "Square")
    assert result["epochs"] == 1
    assert not list((tmp_path / "dataset").rglob("*.cache"))   # the stage's input is left as it was
    assert no_network == []                          # not one connection or lookup was tried
    assert (tmp_path / ".cache" / "ultralytics" / "Ultralytics" / "Arial.ttf").is_file()


@pytest.mark.sim   # YOLO training and prediction
def test_the_two_stage_detector_trains_scores_and_names_its_masks_offline(tmp_path, no_network, monkeypatch):
    from pipeline.vision.catalogue import ObjectClass
    from pipeline.vision.detector import DetectorError
    from pipeline.vision.detector_flow import build_detector, score_detector, score_unseen

    monkeypatch.chdir(tmp_path)
    data = _synthetic_dataset(tmp_path / "dataset")
    params = _params(weights=None, design="two_stage")
    out, run = tmp_path / "model", tmp_path / "runs" / "train"
    out.mkdir()
    lines = []
    built = build_detector(data, params, seed=0, run_dir=run, out=out, log=lines.append)
    matched = int(next(line for line in lines if "of the first stage's masks" in line).split()[0])
    assert "12 crops of the classifier scenes' true masks" in lines   # its split: 6 views of 2 objects
    # the train split's 12 true masks, the first stage's matched ones and the classifier split's 12
    assert built["classifier"]["train_crops"] == 12 + matched + 12 and built["classifier"]["val_crops"] == 12
    detector = Detector(out)
    assert detector.design == "two_stage" and detector.names == {0: "Disc", 1: "Square"}
    image = cv2.imread(str(tmp_path / "dataset" / "images" / "test" / "test_0.png"))
    depth = cv2.imread(str(tmp_path / "depth" / "test_0.png"), cv2.IMREAD_UNCHANGED)
    import torch

    threads = torch.get_num_threads()
    for d in detector.detect(image, conf=0.0, depth_mm=depth):   # an untrained YOLO may find nothing
        assert d.mask.shape == (SIZE, SIZE) and d.name in ("Disc", "Square") and 0.0 <= d.confidence <= 1.0
    assert torch.get_num_threads() == threads                     # ultralytics' predict left them alone
    with pytest.raises(DetectorError, match="pass the frame's depth"):
        detector.detect(image, conf=0.0)
    proposed = [f for f in detector.find(image, 0.5, depth) if f[1] == 0.5]    # the depth frame's masks
    assert proposed and all((depth[f[3]] < 400).mean() > 0.9 for f in proposed)   # over the raised objects
    scores = score_detector(out, data, "test", params, small={"Disc"}, run_dir=run)
    assert 0.0 <= scores["classifier_accuracy"] <= 1.0 and scores["yolo"]["classes_scored"] <= 1
    assert 0.0 <= scores["mask_map50"] <= 1.0 and set(scores["per_class"]) <= {"Disc", "Square"}
    assert set(scores["per_product"]) == {"PA", "PB"} and scores["per_product"]["PA"]["views"] == 3
    assert 0.0 <= scores["agnostic_mask_map50"] <= 1.0
    catalogue = [ObjectClass(k, name, "part", "disc", "steel", products, "", "", (10.0, 10.0, 10.0), 0.01)
                 for k, (name, products) in enumerate((("Disc", ("PA", "PB", "PC")), ("Square", ("PA",)),
                                                       ("Triangle", ("PC",))))]
    primed = score_detector(out, data, "test", params, small={"Disc"}, run_dir=run, catalogue=catalogue)
    assert 0.0 <= primed["product_prior"]["mask_map50"] <= 1.0     # PB's views: only discs may be named
    for d in detector.detect(image, conf=0.0, depth_mm=depth, classes={"Disc"}):
        assert d.name == "Disc"
    unseen = score_unseen(out, data, catalogue, params, small={"Disc"})
    assert unseen["views"] == 6 and unseen["known_share"] == pytest.approx(2 / 3, abs=1e-4)   # triangles: no class
    assert unseen["instances"] == 12 and set(unseen["per_product"]) == {"PC"}
    assert 0.0 <= unseen["agnostic_mask_map50"] <= 1.0
    meta = json.loads((out / "classifier.json").read_text())
    (out / "classifier.json").write_text(json.dumps({**meta, "classes": ["Square", "Disc"]}))
    with pytest.raises(DetectorError, match="classifier's classes differ"):
        Detector(out)
    (out / "classifier.json").write_text(json.dumps(meta))
    settings = json.loads((out / "detector.json").read_text())
    assert settings["depth_proposals"] == params.depth_proposals.model_dump()
    settings["depth_proposals"]["jump_mm"] = -1
    (out / "detector.json").write_text(json.dumps(settings))
    with pytest.raises(DetectorError, match="depth_proposals"):
        Detector(out)
    assert no_network == []


def test_training_keeps_the_process_torch_threads(monkeypatch):
    import torch
    from ultralytics.utils import torch_utils

    callbacks: dict[str, list] = {}

    class Model:                                     # YOLO's add_callback, recorded
        def add_callback(self, event, fn):
            callbacks.setdefault(event, []).append(fn)

    before = torch.get_num_threads()
    try:
        torch.set_num_threads(3)
        keep_torch_threads(Model())
        monkeypatch.setattr(torch_utils, "NUM_THREADS", 1)   # ultralytics on 2 cores: cpu_count - 1
        torch_utils.select_device("cpu", verbose=False)       # what the trainer's __init__ runs
        assert torch.get_num_threads() == 1
        for fn in callbacks["on_pretrain_routine_start"]:
            fn(None)
        assert torch.get_num_threads() == 3
    finally:
        torch.set_num_threads(before)


def test_ultralytics_calls_leave_the_process_torch_threads_as_they_were(monkeypatch):
    import torch
    from ultralytics.utils import torch_utils

    from pipeline.vision.offline import torch_threads_kept

    before = torch.get_num_threads()
    try:
        torch.set_num_threads(3)
        monkeypatch.setattr(torch_utils, "NUM_THREADS", 1)   # ultralytics on 2 cores
        with torch_threads_kept():
            torch_utils.select_device("cpu", verbose=False)   # what predict, val and train run
            assert torch.get_num_threads() == 1
        assert torch.get_num_threads() == 3
    finally:
        torch.set_num_threads(before)


def test_torch_imported_after_offline_ultralytics_keeps_the_machine_threads(tmp_path):
    # a fresh process, as a stage is, where ultralytics is the first to import torch; its
    # OMP_NUM_THREADS=1 default must not shrink torch's pool (the detector stage's slowdown)
    env = {k: v for k, v in os.environ.items() if k not in ("OMP_NUM_THREADS", "MKL_NUM_THREADS")}
    env["PYTHONPATH"] = str(Path(__file__).resolve().parents[2])
    probe = ("import torch; print(torch.get_num_threads())",
             "from pipeline.vision.offline import offline_ultralytics; offline_ultralytics(); "
             "import ultralytics, torch; print(torch.get_num_threads())")
    plain, after = (int(subprocess.run([sys.executable, "-c", code], env=env, cwd=tmp_path, check=True,
                                       capture_output=True, text=True).stdout.split()[-1]) for code in probe)
    assert after == plain


def test_weights_to_fine_tune_from_must_be_a_local_file(tmp_path, monkeypatch):
    from pipeline.errors import ConfigError

    monkeypatch.chdir(tmp_path)
    params = _params(weights="yolo11n-seg.pt")
    with pytest.raises(ConfigError, match="never downloaded"):
        train_detector(tmp_path / "data.yaml", params, seed=0, run_dir=tmp_path / "run")


def test_a_missing_detector_directory_is_a_clear_error(tmp_path, monkeypatch):
    from pipeline.vision.detector import DetectorError

    monkeypatch.chdir(tmp_path)
    with pytest.raises(DetectorError, match="dvc repro detector"):
        Detector(tmp_path / "nothing")


def test_a_detector_of_another_catalogue_is_refused_at_load(tmp_path):
    from pipeline.vision.detector import META_FILE, DetectorError, check_detector_classes

    (tmp_path / META_FILE).write_text(json.dumps({"model": "yolo11n-seg.yaml", "imgsz": 64,
                                                  "names": {"0": "Beaker", "1": "Valve_Body"}}))
    catalogue = {"Beaker", "Valve_Body", "Steel_Ball"}
    assert check_detector_classes(tmp_path, catalogue, {"Beaker"}) == ["Beaker", "Valve_Body"]
    with pytest.raises(DetectorError, match=r"no class for Steel_Ball \(objects of the test scenes\)"):
        check_detector_classes(tmp_path, catalogue, {"Beaker", "Steel_Ball"})
    with pytest.raises(DetectorError, match="1 detector classes are not in the object catalogue .Valve_Body."):
        check_detector_classes(tmp_path, {"Beaker", "Steel_Ball"}, {"Beaker"})
    with pytest.raises(DetectorError, match="not a trained detector"):
        check_detector_classes(tmp_path / "nothing", catalogue, set())

"""Benchmark: the detector's design choices, one at a time, on the scenes stage's dataset.

Builds the detector with the default profile's ``detector`` params on ``data/scenes/yolo``
once per variant and prints, per variant, the test split's mask mAP50 overall and over
parts smaller than ``--small-mm`` as the stage scores them (``score_detector``: native
resolution), the YOLO network's own box and mask mAP50 (ultralytics' val) and the training
seconds. A variant ``head:augment[:design]`` sets:

- ``head``: ``scenes`` (the classes the dataset's labels use: those the scenes hold) or
  ``catalogue`` (every catalogue class, the design before it; the labels are renumbered
  in a scratch copy);
- ``augment``: ``topdown`` (params.yaml's ``detector.augment``) or ``upright``
  (ultralytics' defaults: no rotation or vertical flip, zoom +-50 %);
- ``design``: ``one_stage`` (YOLO names its masks; the default when left out) or
  ``two_stage`` (class-agnostic YOLO masks named by the part classifier).

Each variant costs about a detector stage (7-10 min on 2 cores at the default's 10 epochs).

    .venv/bin/python benchmarks/detector_ablation.py [--variants scenes:topdown,scenes:topdown:two_stage]
        [--epochs 10]
"""

from __future__ import annotations

import argparse
import json
import shutil
import sys
import tempfile
from pathlib import Path

import yaml

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from pipeline.params import load_params  # noqa: E402
from pipeline.params.vision import AugmentParams  # noqa: E402
from pipeline.vision.catalogue import read_catalogue  # noqa: E402
from pipeline.vision.detector import small_class_names  # noqa: E402
from pipeline.vision.detector_flow import build_detector, score_detector  # noqa: E402

UPRIGHT = AugmentParams(degrees=0.0, flipud=0.0, fliplr=0.5, scale=0.5, translate=0.1)


def relabelled(data_yaml: Path, names: list[str], out: Path) -> Path:
    """A copy of the dataset in ``out`` whose labels number the classes as ``names`` does."""
    source = yaml.safe_load(data_yaml.read_text())["names"]
    new_id = {name: k for k, name in enumerate(names)}
    remap = {int(k): new_id[v] for k, v in source.items() if v in new_id}   # unused classes drop out
    for kind in ("images", "labels"):
        for split_dir in sorted(p for p in (data_yaml.parent / kind).iterdir() if p.is_dir()):
            (out / kind / split_dir.name).mkdir(parents=True)
            for file in sorted(split_dir.iterdir()):
                target = out / kind / split_dir.name / file.name
                if kind == "images":
                    target.symlink_to(file.resolve())
                    continue
                lines = [line.split(" ", 1) for line in file.read_text().splitlines() if line.strip()]
                target.write_text("".join(f"{remap[int(c)]} {rest}\n" for c, rest in lines))
    lines = ["train: images/train", "val: images/val", "test: images/test", "names:"]
    lines += [f"  {k}: {json.dumps(name)}" for k, name in enumerate(names)]
    (out / "data.yaml").write_text("\n".join(lines) + "\n")
    return out / "data.yaml"


def labelled_names(data_yaml: Path) -> list[str]:
    """The names of the classes the dataset's labels use, in its own order."""
    source = {int(k): str(v) for k, v in yaml.safe_load(data_yaml.read_text())["names"].items()}
    used = {int(line.split(" ", 1)[0]) for file in (data_yaml.parent / "labels").glob("*/*.txt")
            for line in file.read_text().splitlines() if line.strip()}
    return [source[k] for k in sorted(used)]


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--variants", default="scenes:topdown:one_stage,scenes:topdown:two_stage",
                        help="comma-separated head:augment[:design] variants")
    parser.add_argument("--epochs", type=int, default=None, help="default: detector.epochs")
    parser.add_argument("--small-mm", type=float, default=None, help="default: detector.small_part_mm")
    args = parser.parse_args()
    params = load_params()
    data = Path(params.paths.scenes) / "yolo" / "data.yaml"
    classes = read_catalogue(params.paths.objects)
    small = small_class_names(classes, args.small_mm or params.detector.small_part_mm)
    rows = []
    with tempfile.TemporaryDirectory() as scratch:
        for variant in args.variants.split(","):
            head, augment, *design = variant.split(":")
            names = [c.name for c in classes] if head == "catalogue" else labelled_names(data)
            root = Path(scratch) / variant.replace(":", "_")
            dataset = relabelled(data, names, root / "dataset")
            (root / "depth").symlink_to((data.parent.parent / "depth").resolve())   # beside it, as in data/scenes
            p = params.detector.model_copy(update={
                "epochs": args.epochs or params.detector.epochs, "design": design[0] if design else "one_stage",
                "augment": UPRIGHT if augment == "upright" else params.detector.augment})
            (root / "model").mkdir()
            built = build_detector(dataset, p, params.seed, root / "run", root / "model")
            test = score_detector(root / "model", dataset, "test", p, small, root / "run")
            rows.append({"variant": variant, "classes": len(names), "mask_map50": test["mask_map50"],
                         "small_mask_map50": test["small_mask_map50"], "yolo_box_map50": test["yolo"]["box_map50"],
                         "yolo_mask_map50": test["yolo"]["mask_map50"],
                         "classifier_accuracy": test.get("classifier_accuracy"),
                         "train_seconds": built["train_seconds"] + built.get("classifier", {}).get("seconds", 0.0)})
            print(json.dumps(rows[-1]), flush=True)
            shutil.rmtree(root)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

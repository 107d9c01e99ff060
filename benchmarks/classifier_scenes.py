"""Benchmark: the part classifier's accuracy against the classifier scenes it trains on.

Trains the two-stage detector's part classifier as the detector stage does (params.yaml's
``detector.classifier``, seed ``seed``) on the crops of the train split's true masks, of the
trained detector's own masks matched to them (``first_stage_masks``) and of the true masks
of the first K views of split ``classifier`` (the scenes rendered for the classifier
alone, ``scenes.classifier_scenes``), for each K of ``--scenes``; and prints per K the
training crops, seconds, val accuracy, and on the test split's true masks the accuracy and
the mean per-class accuracy. The first stage is the trained detector's (default
params.yaml's ``paths.detector``), so every K sees the same matched masks.

    .venv/bin/python benchmarks/classifier_scenes.py [--scenes 0 216 432] [--epochs N] [--crop-px PX] [--model DIR]
"""

from __future__ import annotations

import argparse
import itertools
from pathlib import Path

import numpy as np
import torch

from pipeline.params import load_params
from pipeline.vision.classifier import class_probabilities, train_classifier
from pipeline.vision.crops import iter_split_views, joined, matched_crops, split_views, view_crops
from pipeline.vision.detector import Detector, dataset_names
from pipeline.vision.detector_flow import FIRST_STAGE_CONF, FIRST_STAGE_IOU
from pipeline.vision.layout import CLASSIFIER


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--scenes", type=int, nargs="+", default=[0, 216, 432], help="classifier views to train on")
    parser.add_argument("--epochs", type=int, default=None, help="default: detector.classifier.epochs")
    parser.add_argument("--crop-px", type=int, default=None, help="default: detector.classifier.crop_px")
    parser.add_argument("--model", default=None, help="the first stage's detector (default: paths.detector)")
    args = parser.parse_args()
    params = load_params()
    c = params.detector.classifier
    if args.crop_px:
        c = c.model_copy(update={"crop_px": args.crop_px})
    epochs = args.epochs or c.epochs
    detector = Detector(Path(args.model or params.paths.detector), device=params.detector.device)
    data = Path(params.paths.scenes) / "yolo" / "data.yaml"
    classes = [name for _, name in sorted(dataset_names(data).items())]
    train_views = split_views(data.parent, "train", classes)
    base = view_crops(train_views, classes, c.crop_px)
    if c.first_stage_masks:
        base = joined(base, matched_crops(
            train_views, lambda v: [m for *_, m in detector.find(v.image_bgr, FIRST_STAGE_CONF, v.depth_mm)],
            classes, c.crop_px, FIRST_STAGE_IOU))
    del train_views
    per_view = [view_crops([v], classes, c.crop_px)
                for v in itertools.islice(iter_split_views(data.parent, CLASSIFIER, classes), max(args.scenes))]
    val, test = (view_crops(split_views(data.parent, split, classes), classes, c.crop_px) for split in ("val", "test"))
    print(f"{len(base)} train-split crops, {len(per_view)} classifier views, {len(test)} test crops; "
          f"{epochs} epochs, width {c.width}, {c.crop_px} px; {torch.get_num_threads()} torch threads")
    print("| classifier views | crops | seconds | val accuracy | test accuracy | test, mean per class |")
    print("|---|---|---|---|---|---|")
    for k in args.scenes:
        if k > len(per_view):
            print(f"| {k} | (only {len(per_view)} classifier views) | | | | |")
            continue
        crops = joined(base, *per_view[:k])
        net, report = train_classifier(crops, val, classes, c.width, epochs, c.batch, c.lr, params.seed,
                                       device=params.detector.device)
        predicted = class_probabilities(net, test, rotations=c.rotations).argmax(1)   # as the detector names
        per_class = [float((predicted[test.labels == label] == label).mean()) for label in np.unique(test.labels)]
        print(f"| {k} | {len(crops)} | {report['seconds']} | {report['val_accuracy']:.3f} | "
              f"{float((predicted == test.labels).mean()):.3f} | {np.mean(per_class):.3f} |", flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

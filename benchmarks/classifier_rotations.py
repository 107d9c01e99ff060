"""Benchmark: the part classifier's test-time rotations, paired on one trained detector.

Scores the trained two-stage detector (default params.yaml's ``paths.detector``) on the
test split as the detector stage does (one YOLO pass a view, its masks named by the
classifier, ``score_views``), once for each ``--rotations`` (quarter turns of a crop whose
probabilities are averaged, ``detector.classifier.rotations``), and prints per value the
mask mAP50, small parts, both with the product prior, the classifier's accuracy on the true
test masks (overall and mean per class) and the seconds.

    .venv/bin/python benchmarks/classifier_rotations.py [--rotations 1 4] [--model DIR]
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

from pipeline.params import load_params
from pipeline.vision.catalogue import read_catalogue
from pipeline.vision.classifier import class_probabilities
from pipeline.vision.crops import split_views, view_crops
from pipeline.vision.detector import Detector, dataset_names, small_class_names
from pipeline.vision.detector_flow import _scored
from pipeline.vision.layout import view_products


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--rotations", type=int, nargs="+", default=[1, 4], choices=range(1, 5))
    parser.add_argument("--model", default=None, help="a trained two-stage detector (default: paths.detector)")
    args = parser.parse_args()
    params = load_params()
    paths = params.paths
    detector = Detector(Path(args.model or paths.detector), device=params.detector.device)
    if detector.classifier is None:
        raise SystemExit("error: a one-stage detector has no part classifier")
    data = Path(paths.scenes) / "yolo" / "data.yaml"
    classes = [name for _, name in sorted(dataset_names(data).items())]
    catalogue = read_catalogue(paths.objects)
    small = small_class_names(catalogue, params.detector.small_part_mm)
    views = split_views(data.parent, "test", classes)
    products = view_products(data.parent.parent)
    true = view_crops(views, classes, detector.crop_px)
    print(f"{len(views)} test views, {len(true)} true masks; the detector's own rotations: {detector.rotations}")
    print("| rotations | mask mAP50 | small parts | with the product prior | small, prior | "
          "classifier accuracy | mean per class | seconds |")
    print("|---|---|---|---|---|---|---|---|")
    for rotations in args.rotations:
        detector.rotations = rotations
        start = time.perf_counter()
        s = _scored(detector, views, classes, small, products, None, catalogue=catalogue)
        predicted = class_probabilities(detector.classifier, true, rotations=rotations).argmax(1)
        per_class = [float((predicted[true.labels == c] == c).mean()) for c in np.unique(true.labels)]
        print(f"| {rotations} | {s['mask_map50']:.3f} | {s['small_mask_map50']:.3f} | "
              f"{s['product_prior']['mask_map50']:.3f} | {s['product_prior']['small_mask_map50']:.3f} | "
              f"{float((predicted == true.labels).mean()):.3f} | {np.mean(per_class):.3f} | "
              f"{time.perf_counter() - start:.0f} |", flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

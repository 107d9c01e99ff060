"""Benchmark: where the two-stage detector's masks come from, the YOLO network, the depth frame or both.

Scores the trained detector (default params.yaml's paths.detector) on the scenes stage's
test split with three first stages, the same part classifier naming every mask:

- ``yolo``: the class-agnostic YOLO network's masks alone (the detector before depth proposals);
- ``depth``: the depth proposals alone (:mod:`pipeline.vision.depth_proposals`);
- ``both``: the two joined (:func:`pipeline.vision.depth_proposals.with_proposals`), the stage's default.

and prints per variant the masks a view, the class-agnostic mask mAP50 (is each object
found at all), the named mask mAP50, over small parts, with the product prior, and the
seconds a view of finding the masks. The depth proposals' settings are the detector's own
(``detector.json``) or, for a detector trained without them, params.yaml's
``detector.depth_proposals``; ``--set key=value`` overrides one (e.g. ``--set jump_mm=4``).

    .venv/bin/python benchmarks/depth_proposals.py [--model models/detector] [--split test] [--set KEY=VALUE ...]
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np
import yaml

from pipeline.params import load_params
from pipeline.vision.catalogue import family_classes, read_catalogue
from pipeline.vision.crops import split_views
from pipeline.vision.depth_proposals import depth_proposals, with_proposals
from pipeline.vision.detector import Detector, dataset_names, objects_of, predicted_masks, small_class_names
from pipeline.vision.detector_flow import SCORE_CONF, agnostic_scores
from pipeline.vision.layout import view_products
from pipeline.vision.mask_scoring import score_views

VARIANTS = ("yolo", "depth", "both")


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--model", default=None, help="default: params.yaml's paths.detector")
    parser.add_argument("--split", default="test")
    parser.add_argument("--set", nargs="*", default=[], metavar="KEY=VALUE", help="a depth-proposal setting")
    args = parser.parse_args()
    params = load_params()
    detector = Detector(args.model or params.paths.detector)
    settings = detector.proposals or params.detector.depth_proposals
    if args.set:
        changes = {key: yaml.safe_load(text) for key, _, text in (item.partition("=") for item in args.set)}
        settings = type(settings)(**{**settings.model_dump(), **changes})
    data = Path(params.paths.scenes) / "yolo" / "data.yaml"
    classes = [name for _, name in sorted(dataset_names(data).items())]
    views = split_views(data.parent, args.split, classes)
    catalogue = read_catalogue(params.paths.objects)
    small = small_class_names(catalogue, params.detector.small_part_mm)
    products = view_products(data.parent.parent)
    print(f"{len(views)} {args.split} views; depth proposals: {settings}")

    found = {v: {} for v in VARIANTS}
    seconds = dict.fromkeys(VARIANTS, 0.0)
    for view in views:
        start = time.perf_counter()
        yolo = predicted_masks(detector.model, view.image_bgr, detector.imgsz, SCORE_CONF, detector.device)
        seconds["yolo"] += time.perf_counter() - start
        start = time.perf_counter()
        proposals = depth_proposals(view.depth_mm, settings)
        seconds["depth"] += time.perf_counter() - start
        start = time.perf_counter()
        both = with_proposals(yolo, proposals, settings.objectness, settings.overlap_iou)
        seconds["both"] += time.perf_counter() - start      # the join; both also pays for the two above
        found["yolo"][view.name] = yolo
        found["depth"][view.name] = [(0, settings.objectness, box, mask) for box, mask in proposals]
        found["both"][view.name] = both
    seconds["both"] += seconds["yolo"] + seconds["depth"]

    print(f"{'variant':8} {'masks/view':>10} {'agnostic':>9} {'named':>7} {'small':>7} {'prior':>7} "
          f"{'prior small':>11} {'s/view':>7}")
    for variant in VARIANTS:
        named, primed = {}, {}
        for view in views:
            masks = found[variant][view.name]
            p = detector.probabilities(masks, view.image_bgr, view.depth_mm)
            named[view.name] = detector.name(masks, view.image_bgr, view.depth_mm, SCORE_CONF, probabilities=p)
            primed[view.name] = detector.name(masks, view.image_bgr, view.depth_mm, SCORE_CONF, probabilities=p,
                                              classes=family_classes(catalogue, products[view.name]))
        agnostic = agnostic_scores(views, {k: objects_of(f) for k, f in found[variant].items()})
        plain = score_views(views, lambda v: named[v.name], classes, small)
        prior = score_views(views, lambda v: primed[v.name], classes, small)
        per_view = np.mean([len(f) for f in found[variant].values()])
        print(f"{variant:8} {per_view:10.1f} {agnostic['mask_map50']:9.3f} {plain['mask_map50']:7.3f} "
              f"{plain['small_mask_map50']:7.3f} {prior['mask_map50']:7.3f} {prior['small_mask_map50']:11.3f} "
              f"{seconds[variant] / len(views):7.3f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

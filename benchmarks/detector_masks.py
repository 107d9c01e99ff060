"""Benchmark: the trained detector's masks inside their boxes vs ultralytics' native masks, on this machine.

Loads the trained detector (default models/detector) twice and runs every K-th test view
of the scenes stage's dataset through ultralytics' own ``retina_masks`` prediction and
through ``Detector.find`` (``pipeline/vision/box_masks.py``) at the scoring's confidence
floor, and prints the seconds a view of each, the masks a view and how many mask pixels
differ (there should be none). Also prints torch's thread count after each one's first
call (where ultralytics sets its predictor up), which ``Detector.find`` must leave as it was.

    .venv/bin/python benchmarks/detector_masks.py [--model models/detector] [--every 4] [--conf 0.01]
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import cv2
import numpy as np

from pipeline.params import load_params
from pipeline.vision.detector import Detector
from pipeline.vision.detector_flow import SCORE_CONF
from pipeline.vision.offline import offline_ultralytics


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--model", default=None, help="default: params.yaml's paths.detector")
    parser.add_argument("--every", type=int, default=4, help="every K-th test view")
    parser.add_argument("--conf", type=float, default=SCORE_CONF)
    args = parser.parse_args()
    offline_ultralytics()
    import torch

    paths = load_params().paths
    model = args.model or paths.detector
    ours, theirs = Detector(model), Detector(model)       # each keeps its own ultralytics predictor
    images = [cv2.imread(str(p)) for p in sorted((Path(paths.scenes) / "yolo" / "images" / "test").glob("*.png"))]
    images = images[::args.every]
    threads = torch.get_num_threads()
    # warm-up: ultralytics sets its predictor up (and torch's threads) on the first call
    ours.find(images[0], args.conf)
    ours_left = torch.get_num_threads()
    theirs.model.predict(images[0], imgsz=theirs.imgsz, conf=args.conf, verbose=False, retina_masks=True)
    native_left = torch.get_num_threads()
    torch.set_num_threads(threads)
    native_s = boxed_s = 0.0
    masks = differing = pixels = 0
    for image in images:
        start = time.perf_counter()
        result = theirs.model.predict(image, imgsz=theirs.imgsz, conf=args.conf, verbose=False, retina_masks=True)[0]
        native = [] if result.masks is None else [m for m in result.masks.data.numpy() > 0.5 if m.any()]
        native_s += time.perf_counter() - start
        start = time.perf_counter()
        boxed = ours.find(image, args.conf)
        boxed_s += time.perf_counter() - start
        if len(native) != len(boxed):
            print(f"{len(native)} native masks, {len(boxed)} boxed: the detections differ")
            return 1
        masks += len(boxed)
        differing += sum(int(np.count_nonzero(a != b[3])) for a, b in zip(native, boxed, strict=True))
        pixels += sum(int(np.count_nonzero(a)) for a in native)
    n = len(images)
    print(f"{n} test views at confidence {args.conf}, {masks / n:.0f} masks a view, torch {threads} threads: "
          f"ultralytics' native masks {native_s / n:.2f} s a view (its first call left torch {native_left} threads), "
          f"inside their boxes {boxed_s / n:.2f} s ({native_s / boxed_s:.1f}x; Detector.find left {ours_left}); "
          f"{differing} of {pixels} mask pixels differ")
    return 0 if differing == 0 else 1


if __name__ == "__main__":
    raise SystemExit(main())

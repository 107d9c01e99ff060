"""Benchmark: the geometric planner's perceived "lies on" relation against the simulator's.

For each scene of ``--splits`` (the scenes stage's; default train and test), the scene is
rebuilt as an episode starts (settled, the arm at the place pose) and its first picture
taken. The ground-truth masks (the simulator's segmentation, as the planner gets them with
``perception: ground_truth``) and the picture's heights give the perceived relation
(:func:`pipeline.grasping.occlusion.perceived_relation`), once per variant of
``grasp.occlusion`` (``key=value``); the simulator's weight-bearing relation (the one
optimal plans are scored against) is the truth. Per split and variant it prints:

- ``pairs``: precision and recall of the perceived pairs over the true pairs between
  objects in view;
- ``decisions``: every object in view taken as the target once, whether the planner's
  next pick (:func:`~pipeline.grasping.occlusion.next_removal` over the perceived
  relation) is on a shortest removal plan (:func:`~pipeline.grasping.occlusion.optimal_next`
  over the truth): over all targets, and over the buried ones (something lies on them),
  with Wilson 95 % intervals. The simplest rule, "nothing lies on anything" (always pick
  the target), is the ``none`` row: right on every free target, wrong on every buried one.

``--perception detector`` takes the trained detector's masks instead (at
``grasp.detector_conf``, no product prior: the relation does not read names); a mask over
no object is a target for no decision. The first decision of each planning episode under
the perfect-grasp executor is one of these; this scores the rule on every object of every
scene instead of the cases' targets. About 1 s a scene on 2 cores (mostly the settling);
tune on train, report on test.

    .venv/bin/python benchmarks/perceived_relation.py [--splits train test] [--variants none default
        height_margin_mm=4,max_step_mm=1000,min_overlap=0.3]
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import yaml

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from pipeline.grasping.episode import MIN_PIXELS, capture  # noqa: E402
from pipeline.grasping.grasp_flow import _runner  # noqa: E402
from pipeline.grasping.intervals import wilson  # noqa: E402
from pipeline.grasping.occlusion import (  # noqa: E402
    blockers,
    next_removal,
    optimal_next,
    pair_agreement,
    perceived_relation,
    top_heights,
)
from pipeline.grasping.perception import detector_percepts, ground_truth_percepts, objects_in_view  # noqa: E402
from pipeline.params import load_params  # noqa: E402
from pipeline.params.grasp import OcclusionParams  # noqa: E402
from pipeline.vision.catalogue import read_catalogue  # noqa: E402


@dataclass
class View:
    """One scene's first picture: the perceived masks, the object under each (None: none),
    the heights of every pixel, the objects in view (the simulator's segmentation) and the
    simulator's relation (object indices)."""

    scene: str
    masks: list[np.ndarray]
    truth: list[int | None]
    heights: np.ndarray
    in_view: set[int]
    relation: set[tuple[int, int]]


def views(runner, annotations: list[dict], detector_conf: float | None = None) -> list[View]:
    """The first picture of each scene, with the simulator's masks or (``detector_conf``
    given) the runner's detector's masks at that confidence."""
    out = []
    for annotation in annotations:
        runner.start(annotation)
        observation = capture(runner.env)
        percepts = (ground_truth_percepts(observation, runner.base.names, MIN_PIXELS) if detector_conf is None
                    else detector_percepts(observation, runner.detector, detector_conf, MIN_PIXELS))
        out.append(View(annotation["scene"], [p.mask for p in percepts], [p.truth for p in percepts],
                        observation.points()[..., 2], objects_in_view(observation, MIN_PIXELS),
                        set(runner.base.support())))
    return out


def rate(hits: int, n: int) -> float | None:
    return round(hits / n, 3) if n else None


def score(scenes: list[View], params: OcclusionParams | None) -> dict:
    """Pair precision/recall and decision accuracy of the perceived relation under
    ``params`` (None: the empty relation, "nothing lies on anything")."""
    hits = perceived_n = true_n = 0
    right = total = buried_right = buried = 0
    for view in scenes:
        truth = view.relation
        local = set() if params is None else perceived_relation(view.masks, view.heights, params)
        counts = pair_agreement({(view.truth[i], view.truth[j]) for i, j in local}, truth, view.in_view)
        perceived_n, true_n, hits = perceived_n + counts[0], true_n + counts[1], hits + counts[2]
        height = top_heights(view.masks, view.heights)
        for k, target in enumerate(view.truth):
            if target is None:
                continue                    # a detector's mask over no object
            chosen = next_removal(local, [k], height)
            ok = view.truth[chosen] in optimal_next(truth, [target])
            total += 1
            right += ok
            if blockers(truth, target):
                buried += 1
                buried_right += ok
    return {"pairs": {"true": true_n, "perceived": perceived_n, "precision": rate(hits, perceived_n),
                      "recall": rate(hits, true_n)},
            "decisions": {"targets": total, "right": [rate(right, total), wilson(right, total)],
                          "buried": buried, "buried_right": [rate(buried_right, buried), wilson(buried_right, buried)]}}


def variant(params: OcclusionParams, spec: str) -> OcclusionParams | None:
    """``params`` with the ``key=value`` pairs of ``spec`` changed (comma-separated);
    ``default``: as they are; ``none``: the empty relation."""
    if spec == "none":
        return None
    if spec == "default":
        return params
    for change in spec.split(","):
        key, _, text = change.partition("=")
        if key not in OcclusionParams.model_fields:
            raise SystemExit(f"error: {key}: not a grasp.occlusion key")
        params = params.model_copy(update={key: yaml.safe_load(text)})
    return params


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--splits", nargs="+", default=["train", "test"])
    parser.add_argument("--variants", nargs="+", default=["none", "default", "max_step_mm=1000",
                                                                 "height_margin_mm=4,max_step_mm=1000,min_overlap=0.3"])
    parser.add_argument("--limit", type=int, default=None, help="at most this many scenes a split")
    parser.add_argument("--perception", choices=("ground_truth", "detector"), default="ground_truth")
    parser.add_argument("--detector", default=None, help="a trained detector (default: paths.detector)")
    args = parser.parse_args()
    params = load_params()
    paths, grasp = params.paths, params.grasp
    annotations = [json.loads(p.read_text()) for p in sorted((Path(paths.scenes) / "annotations").glob("*.json"))]
    detector = (args.detector or paths.detector) if args.perception == "detector" else None
    runner = _runner(read_catalogue(paths.objects), paths.objects, params.scenes, grasp, detector)
    conf = grasp.detector_conf if detector else None
    for split in args.splits:
        start = time.perf_counter()
        scenes = views(runner, [a for a in annotations if a["split"] == split][:args.limit], conf)
        seconds = round(time.perf_counter() - start, 1)
        for spec in args.variants:
            print(json.dumps({"split": split, "scenes": len(scenes), "perception": args.perception, "variant": spec,
                              **score(scenes, variant(grasp.occlusion, spec)), "seconds": seconds}), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())

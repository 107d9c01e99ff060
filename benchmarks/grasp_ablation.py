"""Benchmark: the grasp recipe's parts, one at a time, in the grasp loop.

Runs the default profile's planning cases (every run of each, as the grasp stage does) with
the geometric planner, ground-truth perception (``--perception detector``: the trained
detector in ``--detector``, default params.yaml's paths.detector) and the physical executor (``--executor
teleport``: the perfect grasp), once per variant of ``grasp`` params (``key=value[,key=value]`` over
``grasp.gripper``, ``grasp.occlusion`` or ``grasp``), and prints per
variant the grasp operations, grasp success, target success and OPR with their 95 %
intervals (the share of clearing picks and the decision OPR too), the failure tally,
operations and success per grasp family, and seconds.
``default`` is params.yaml as it stands. Needs the scenes and evaluate outputs
(``dvc repro evaluate scenes``).

    .venv/bin/python benchmarks/grasp_ablation.py [--variants default sim_hz=100 sim_hz=200 tilt_deg=0 antipodal_deg=90]
        [--perception ground_truth|detector] [--detector models/detector] [--executor physical|teleport]
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import yaml

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from pipeline.grasping.cases import (  # noqa: E402
    clutter_cases,
    isolated_cases,
    planning_cases,
    read_predictions,
    scenes_for_case,
)
from pipeline.grasping.choices import EXECUTORS  # noqa: E402
from pipeline.grasping.grasp_flow import _runner, plan_episodes, reset_worker  # noqa: E402
from pipeline.grasping.metrics import per_family, pick_benchmark_figures, summarise_episodes  # noqa: E402
from pipeline.grasping.planners import ChosenObjectPlanner, GeometricPlanner  # noqa: E402
from pipeline.params import load_params  # noqa: E402
from pipeline.params.grasp import GraspParams  # noqa: E402
from pipeline.vision.catalogue import read_catalogue  # noqa: E402

SECTIONS = ("gripper", "occlusion")   # grasp's sub-sections a variant's key may name


def variant(grasp: GraspParams, spec: str) -> GraspParams:
    """``grasp`` with the ``key=value`` pairs of ``spec`` changed (comma-separated; a key of
    a :data:`SECTIONS` sub-section, else a grasp key)."""
    if spec == "default":
        return grasp
    for change in spec.split(","):
        key, _, text = change.partition("=")
        value = yaml.safe_load(text)
        section = next((s for s in SECTIONS if key in GraspParams.model_fields[s].annotation.model_fields), None)
        if section is not None:
            grasp = grasp.model_copy(update={section: getattr(grasp, section).model_copy(update={key: value})})
        elif key in GraspParams.model_fields:
            grasp = grasp.model_copy(update={key: value})
        else:
            raise SystemExit(f"error: {key}: not a grasp, grasp.gripper or grasp.occlusion key")
    return grasp


def bench(runner, name: str, cases: list, annotations: list[dict], grasp: GraspParams, seed: int) -> dict:
    """The stage's ``clutter`` or ``isolated`` grasp benchmark (the test scenes the planning
    cases run in, as :func:`pipeline.grasping.grasp_flow.grasp_flow` picks them) under ``grasp``."""
    worked = {spec.scene for spec in plan_episodes(cases, annotations, grasp, seed)}
    benched = [a for a in annotations if f"{a['scene']}.json" in worked]
    if name == "clutter":
        chosen = clutter_cases(benched, grasp.clutter_picks, seed)
        records = [runner.run(case, scene, ChosenObjectPlanner(case.object), "ground_truth").record()
                   for case, scene in chosen]
    else:
        planner = GeometricPlanner(grasp.occlusion)
        records = [runner.run(case, scene, planner, "ground_truth").record()
                   for case, scene in isolated_cases(benched, grasp.isolated_poses, seed)]
    figures = pick_benchmark_figures(records)
    return {"picks": figures["picks"], "first_pick_success": [figures["first_pick_success"],
                                                              figures["first_pick_success_ci95"]],
            "failure_tally": figures["failure_tally"],
            "per_family": {f: [v["operations"], v["success"]] for f, v in per_family(records).items()}}


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--variants", nargs="+", default=["default", "sim_hz=100", "sim_hz=200", "tilt_deg=0",
                                                                 "antipodal_deg=90"])
    parser.add_argument("--perception", choices=("ground_truth", "detector"), default="ground_truth")
    parser.add_argument("--detector", default=None, help="a trained detector (default: paths.detector)")
    parser.add_argument("--executor", choices=EXECUTORS, default="physical", help="how chosen objects leave the tray")
    parser.add_argument("--bench", choices=("planning", "clutter", "isolated"), default="planning",
                        help="the planning episodes, or one of the stage's grasp benchmarks")
    args = parser.parse_args()
    params = load_params()
    paths = params.paths
    annotations = [json.loads(p.read_text()) for p in sorted((Path(paths.scenes) / "annotations").glob("*.json"))]
    cases = planning_cases(read_predictions(paths.prediction_file("test")), annotations, params.grasp.cases,
                           params.seed)
    classes = read_catalogue(paths.objects)
    for spec in args.variants:
        grasp = variant(params.grasp, spec)
        reset_worker()
        detector = (args.detector or paths.detector) if args.perception == "detector" else None
        runner = _runner(classes, paths.objects, params.scenes, grasp, detector)
        start = time.perf_counter()
        if args.bench != "planning":
            print(json.dumps({"variant": spec, "bench": args.bench, **bench(runner, args.bench, cases, annotations,
                                                                              grasp, params.seed),
                              "seconds": round(time.perf_counter() - start, 1)}), flush=True)
            continue
        planner = GeometricPlanner(grasp.occlusion)
        records = [runner.run(case, scene, planner, args.perception, args.executor).record() for case in cases
                   for scene in scenes_for_case(case, annotations, grasp.cases, params.seed)]
        m = summarise_episodes(records, grasp.max_grasps_per_target)
        print(json.dumps({"variant": spec, "perception": args.perception, "executor": args.executor,
                          "detector": detector,
                          "episodes": m["episodes"], "grasp_operations": m["grasp_operations"],
                          **{k: [m[k], m[f"{k}_ci95"]] for k in ("grasp_success", "clearing", "target_success", "opr",
                                                                 "opr_decision", "target_recall")},
                          "failure_tally": m["failure_tally"],
                          "per_family": {f: [v["operations"], v["success"]] for f, v in per_family(records).items()},
                          "seconds": round(time.perf_counter() - start, 1)}),
              flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())

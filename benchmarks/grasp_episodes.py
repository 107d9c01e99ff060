"""Benchmark: grasp-loop speed (seconds an episode and a grasp operation, one process).

Runs the default profile's first ``-n`` planning cases once each (geometric planner,
ground-truth perception, the physical executor or ``--executor``) in one
``AssemMateBinPick-v1`` env, after a warm-up episode (shader compilation), and prints
seconds an episode, a grasp operation and a control step. It bounds the grasp stage:
episodes x seconds / workers. Needs the scenes, detector and evaluate outputs (``dvc repro evaluate detector``).

    .venv/bin/python benchmarks/grasp_episodes.py [-n 4] [--executor teleport]
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from pipeline.grasping.cases import planning_cases, read_predictions, scenes_for_case  # noqa: E402
from pipeline.grasping.choices import EXECUTORS  # noqa: E402
from pipeline.grasping.grasp_flow import _runner  # noqa: E402
from pipeline.grasping.planners import GeometricPlanner  # noqa: E402
from pipeline.params import load_params  # noqa: E402
from pipeline.vision.catalogue import read_catalogue  # noqa: E402


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("-n", type=int, default=4, help="planning cases to run")
    parser.add_argument("--executor", default="physical", choices=EXECUTORS, help="how chosen objects leave the tray")
    args = parser.parse_args()
    params = load_params()
    grasp, paths = params.grasp, params.paths
    annotations = [json.loads(p.read_text()) for p in sorted((Path(paths.scenes) / "annotations").glob("*.json"))]
    cases = planning_cases(read_predictions(paths.prediction_file("test")), annotations, grasp.cases, params.seed)
    runner = _runner(read_catalogue(paths.objects), paths.objects, params.scenes, grasp, None)
    planner = GeometricPlanner(grasp.occlusion)
    scenes = {c.id: scenes_for_case(c, annotations, grasp.cases, params.seed)[0] for c in cases[:args.n]}
    runner.run(cases[0], scenes[cases[0].id], planner, "ground_truth")      # warm-up
    start = time.perf_counter()
    operations = steps = 0
    for case in cases[:args.n]:
        result = runner.run(case, scenes[case.id], planner, "ground_truth", args.executor)
        operations += len(result.operations)
        steps += sum(o.steps for o in result.operations)
    seconds = time.perf_counter() - start
    print(json.dumps({"episodes": args.n, "grasp_operations": operations,
                      "seconds_per_episode": round(seconds / args.n, 2),
                      "seconds_per_operation": round(seconds / max(operations, 1), 2),
                      "ms_per_control_step": round(1000 * seconds / max(steps, 1), 2)}))
    return 0


if __name__ == "__main__":
    sys.exit(main())

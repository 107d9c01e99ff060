"""Benchmark: why the loop found "no reachable grasp", the tray's walls against the neighbours.

For each object the grasp stage's planning episodes (``reports/grasp/episodes.json``;
geometric planner, ground truth, physical executor) failed with "no reachable grasp", rebuilds its
test scene as an episode starts (settled, the arm at the place pose), takes the object's
grasp candidates at an unlimited contact tolerance for each lean of ``--tilts`` and counts
the scene points inside the open gripper twice: the tray's (the camera's segmentation: no
object) and the other objects'. Prints per object and lean the candidates, those touching
no tray point, those touching nothing, the fewest tray points touched, and whether the
``--check`` candidates touching the tray least have a collision-free arm pose at the grasp
(``Executor.reachable``, mplib with the walls in its world). The scene is the start of the
episode: an object moved by earlier picks is not where it failed.

    .venv/bin/python benchmarks/grasp_walls.py [--tilts 20 30 40 50] [--check 4]
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from pipeline.grasping.cases import PLANNING_KINDS  # noqa: E402
from pipeline.grasping.episode import FLOOR_POINT_M, MIN_PIXELS, capture  # noqa: E402
from pipeline.grasping.grasp_flow import _runner  # noqa: E402
from pipeline.grasping.grasp_pose import grasp_candidates, gripper_collisions  # noqa: E402
from pipeline.grasping.perception import ground_truth_percepts  # noqa: E402
from pipeline.params import load_params  # noqa: E402
from pipeline.vision.catalogue import read_catalogue  # noqa: E402

UNREACHABLE = "no reachable grasp"


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--tilts", type=float, nargs="+", default=[20, 30, 40, 50], help="leans of the approach (deg)")
    parser.add_argument("--check", type=int, default=4, help="candidates a lean tested for an arm pose")
    args = parser.parse_args()
    params = load_params()
    grasp, paths = params.grasp, params.paths
    episodes = json.loads((Path(paths.grasp_episodes) / "episodes.json").read_text())   # planning episodes: their
    # scene field names a test scene's annotation (the grasp benchmarks' embed their own)
    failed = sorted({(e["scene"], o["truth_id"]) for e in episodes if e["kind"] in PLANNING_KINDS
                     and (e["planner"], e["perception"], e["executor"]) == ("geometric", "ground_truth", "physical")
                     for o in e["operations"] if o["reason"] == UNREACHABLE and o["truth_id"] is not None})
    runner = _runner(read_catalogue(paths.objects), paths.objects, params.scenes, grasp, None)
    env, base = runner.env, runner.env.unwrapped
    print("| scene | object | lean | candidates | touching no tray point | touching nothing | fewest tray points "
          "| reachable of those checked |")
    print("|---|---|---|---|---|---|---|---|")
    for scene, truth in failed:
        annotation = json.loads((Path(paths.scenes) / "annotations" / f"{scene}.json").read_text())
        runner.start(annotation)
        executor = runner.executor
        observation = capture(env)
        points = observation.points()
        mine = [p for p in ground_truth_percepts(observation, base.names, MIN_PIXELS) if p.truth == truth]
        if not mine:
            print(f"| {scene} | {base.names[truth]} | not in view at the start | | | | | |")
            continue
        valid = observation.depth_m > 0
        others = ~mine[0].mask & valid & (points[..., 2] > FLOOR_POINT_M)
        tray, objects = (points[others & side][::4] for side in (observation.segmentation < 0,
                                                                 observation.segmentation >= 0))
        for tilt in args.tilts:
            gripper = grasp.gripper.model_copy(update={"max_contact_points": len(points.reshape(-1, 3)),
                                                       "tilt_deg": tilt})
            ranked = grasp_candidates(points[mine[0].mask & valid], points[others][::4], gripper, enough=10 ** 6)
            if not ranked:
                print(f"| {scene} | {base.names[truth]} | {tilt:g} | 0 | | | | |")
                continue
            poses = [np.stack([getattr(r, k) for r in ranked]) for k in ("centre", "closing", "approach")]
            widths = np.array([r.width for r in ranked])
            on_tray, on_objects = (gripper_collisions(cloud, poses[0], poses[1], widths, gripper, poses[2])
                                   for cloud in (tray, objects))
            order = np.argsort(on_tray * (on_objects.max() + 1) + on_objects)[:args.check]
            reachable = sum(executor.reachable(ranked[i]) is not None for i in order)
            print(f"| {scene} | {base.names[truth]} | {tilt:g} | {len(ranked)} | {int((on_tray == 0).sum())} | "
                  f"{int(((on_tray == 0) & (on_objects == 0)).sum())} | {int(on_tray.min())} | "
                  f"{reachable} of {len(order)} |", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())

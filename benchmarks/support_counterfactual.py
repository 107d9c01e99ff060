"""Benchmark: the "lies on" relation against a counterfactual test, on the scenes stage's scenes.

For each scene (default: the test split) the settled objects are put back at their poses
in a fresh physics world and simulated ``--settle`` s, and the relation is read. Then, in a
copy of that scene per object j, j is lifted ``--lift-mm`` over ``--lift-s`` (kinematic)
and every other object that moves more than ``--move-mm`` is one that j holds up, directly
or through others: the counterfactual truth of "must go before j can be lifted". It is
compared with the blockers each relation predicts (the objects above j, transitively, as
the optimal plans read them), over every (scene, object) pair:

- ``weight``: the world's relation (:func:`pipeline.vision.world.support_pairs`: j's
  contacts hold up a tenth of i's weight or more, oriented by the force);
- ``touch``: the rule before it, as the simplest baseline (any touching contact within
  ``scenes.support_normal_deg`` of vertical, the higher centre of mass on top).

"Moved" is any displacement over ``--move-mm`` (objects j holds up, but also neighbours its
lift drags or tips); ``--carried`` counts only the objects carried up at least half the
lift (what lies wholly on j). The two bracket the truth. An object that moves with nothing
lifted (still settling) is left out. Prints precision and recall of each relation; about
9 s a scene on 2 cores.

    .venv/bin/python benchmarks/support_counterfactual.py [--split test] [--lift-mm 10]
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from pipeline.grasping.occlusion import blockers  # noqa: E402
from pipeline.params import load_params  # noqa: E402
from pipeline.vision.catalogue import read_catalogue  # noqa: E402
from pipeline.vision.scene import ScenePlan, StackedScene, Studio  # noqa: E402
from pipeline.vision.vulkan import ensure_vulkan  # noqa: E402
from pipeline.vision.world import MIN_WEIGHT_SHARE, G, support_pairs  # noqa: E402


def touch_pairs(contacts, index: dict[int, int], heights: dict[int, float], normal_deg: float) -> set:
    """The rule before the weight-bearing one: i lies on j when they touch with a positive
    impulse at a contact within ``normal_deg`` of vertical and i's centre of mass is higher."""
    cos_limit = np.cos(np.deg2rad(normal_deg))
    pairs = set()
    for contact in contacts:
        a, b = (index.get(body.entity.per_scene_id) for body in contact.bodies)
        if a is None or b is None or a == b:
            continue
        if any(abs(p.normal[2]) >= cos_limit and np.linalg.norm(p.impulse) > 0 for p in contact.points):
            pairs.add((a, b) if heights[a] > heights[b] else (b, a))
    return pairs


def placed(studio: Studio, annotation: dict, classes, objects_dir: str, params, settle_steps: int) -> StackedScene:
    """The scene's objects back at their settled poses in a fresh world, simulated a little."""
    records = annotation["objects"]
    plan = ScenePlan(0, annotation["family"], tuple(r["class_id"] for r in records), annotation["seed"],
                     annotation["split"])
    scene = StackedScene(studio, plan, classes, Path(objects_dir), params)
    for k, r in enumerate(records):
        if r["pose"] is not None:
            scene.place(k, r["pose"])
    for _ in range(settle_steps):
        scene.physics.step()
    return scene


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--split", default="test", help="the scenes of this split (all: every scene)")
    parser.add_argument("--settle", type=float, default=0.25, help="seconds simulated before the relation is read")
    parser.add_argument("--lift-mm", type=float, default=15.0)
    parser.add_argument("--lift-s", type=float, default=0.25)
    parser.add_argument("--move-mm", type=float, default=3.0, help="an object moved this far was held up")
    parser.add_argument("--carried", action="store_true",
                        help="count only the objects carried up (at least half the lift), not every one disturbed")
    parser.add_argument("--normal-deg", type=float, default=None, help="default: scenes.support_normal_deg")
    parser.add_argument("--min-share", type=float, default=MIN_WEIGHT_SHARE, help="of i's weight j must hold up")
    args = parser.parse_args()
    import sapien

    params = load_params()
    p = params.scenes
    ensure_vulkan()
    classes = read_catalogue(params.paths.objects)
    studio = Studio(p)
    hz = p.physics_hz
    files = sorted((Path(params.paths.scenes) / "annotations").glob("*.json"))
    annotations = [json.loads(f.read_text()) for f in files]
    annotations = [a for a in annotations if args.split == "all" or a["split"] == args.split]
    counts = {name: {"tp": 0, "fp": 0, "fn": 0} for name in ("weight", "touch")}
    start = time.perf_counter()
    pairs_total = drifted = 0
    for annotation in annotations:
        base = placed(studio, annotation, classes, params.paths.objects, p, int(args.settle * hz))
        live = [k for k, a in enumerate(base.actors) if a is not None]
        index = {base.actors[k].per_scene_id: k for k in live}
        heights = {k: float(base._centre_of_mass(base.actors[k])[2]) for k in live}
        normal_deg = args.normal_deg or p.support_normal_deg
        weights = {k: b.mass * G / hz for k, b in enumerate(base._bodies()) if b is not None}
        contacts = base.physics.get_contacts()
        relations = {"weight": set(support_pairs(contacts, index, weights, normal_deg, args.min_share)),
                     "touch": touch_pairs(contacts, index, heights, normal_deg)}
        base.clear()
        steps = int(args.lift_s * hz)

        def moved_when(j: int | None) -> set:
            """The objects that move more than ``--move-mm`` while j (None: nothing) is lifted."""
            scene = placed(studio, annotation, classes, params.paths.objects, p, int(args.settle * hz))
            before = {k: np.asarray(scene.actors[k].pose.p) for k in live}
            if j is not None:
                body = scene.actors[j].find_component_by_type(sapien.physx.PhysxRigidDynamicComponent)
                body.set_kinematic(True)
                pose = scene.actors[j].pose
            for s in range(1, steps + 1):
                if j is not None:
                    body.set_kinematic_target(sapien.Pose(pose.p + np.array([0, 0, args.lift_mm * 1e-3 * s / steps]),
                                                          pose.q))
                scene.physics.step()
            shift = {k: np.asarray(scene.actors[k].pose.p) - before[k] for k in live if k != j}
            if args.carried:
                moved = {k for k, d in shift.items() if d[2] >= args.lift_mm * 1e-3 / 2}
            else:
                moved = {k for k, d in shift.items() if np.linalg.norm(d) > args.move_mm * 1e-3}
            scene.clear()
            return moved

        drifting = moved_when(None)        # still settling: neither counted nor predicted
        drifted += len(drifting)
        for j in live:
            if j in drifting:
                continue
            moved = moved_when(j) - drifting
            pairs_total += 1
            for name, relation in relations.items():
                predicted = blockers(relation, j) - drifting
                counts[name]["tp"] += len(predicted & moved)
                counts[name]["fp"] += len(predicted - moved)
                counts[name]["fn"] += len(moved - predicted)
    out = {"scenes": len(annotations), "objects_lifted": pairs_total, "drifting": drifted,
           "seconds": round(time.perf_counter() - start, 1)}
    for name, c in counts.items():
        out[name] = {"precision": round(c["tp"] / max(c["tp"] + c["fp"], 1), 3),
                     "recall": round(c["tp"] / max(c["tp"] + c["fn"], 1), 3), **c}
    print(json.dumps(out))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

"""Making room for a grasp: when the grasp chosen for an object would push a neighbour (its
open gripper touches more than ``grasp.clear_above_contacts`` of the other objects'
points), the robot first picks the neighbour in the way, if that one can be picked cleanly.

Why: in the grasp loop a grasp whose open gripper touches a neighbour rarely holds. At
94ef34c (``reports/grasp/episodes.json``, the physical planning episodes' picks)
collision-free picks held 84 % (148 of 177) and touching ones 18 % (23 of 127); in the
in-clutter benchmark 86 % (31 of 36) and 12 % (5 of 43). The finger lands on the
neighbour or pushes the part away before closing. A neighbour lying free beside the object
is usually a clean pick itself, and once it is gone the object's grasp is collision-free.

A clearing pick is not on the paper's optimal removal plan (the neighbour does not lie on
the target), so it counts against OPR as any other detour does; the episode records it
(``clears``), and the metrics report its share.
"""

from __future__ import annotations

import numpy as np

from pipeline.grasping.grasp_pose import GraspPose, touched
from pipeline.grasping.perception import Percept
from pipeline.params.grasp import GripperParams

MIN_OBSTRUCTION_POINTS = 5   # fewer of a neighbour's points in the gripper are depth noise at its outline


def obstructing(points: np.ndarray, percepts: list[Percept], chosen: int, grasp: GraspPose,
                params: GripperParams, allowed: set[int]) -> list[int]:
    """The percepts in ``allowed`` (indices, the chosen one never) with at least
    :data:`MIN_OBSTRUCTION_POINTS` of their pixels' points ``points`` (H, W, 3; world,
    metres) inside ``grasp``'s open gripper, the most touched first (ties: lower index)."""
    hit = touched(points.reshape(-1, 3), grasp, params).reshape(points.shape[:2])   # (H, W)
    counts = {k: int((hit & percepts[k].mask).sum()) for k in sorted(allowed - {chosen})}
    return sorted((k for k, n in counts.items() if n >= MIN_OBSTRUCTION_POINTS), key=lambda k: (-counts[k], k))

"""Making room for a grasp: the neighbours whose points lie in the open gripper."""

from __future__ import annotations

import numpy as np

from pipeline.grasping.clearing import obstructing
from pipeline.grasping.grasp_pose import GraspPose, gripper_collisions, touched
from pipeline.grasping.perception import Percept
from tests.grasping.test_grasp_pose import GRIPPER, MM

SIZE_PX = 160                       # a 160 x 160 mm patch of tray seen from above, 1 mm a pixel
BOXES = {                           # name: (x0, x1, y0, y1) in mm from the patch centre, all 20 mm tall
    "target": (-10, 10, -10, 10),
    "right": (16, 36, -10, 10),     # where the +x finger goes down: 20 mm of it across the finger
    "left": (-36, -16, -3, 3),      # where the -x finger goes down: 6 mm of it across the finger
    "far": (-75, -55, 40, 60),      # out of the gripper's reach
}


def tray_patch(boxes: dict = BOXES) -> tuple[np.ndarray, list[Percept]]:
    """An (H, W, 3) world-point image of the tray floor with the ``boxes``' tops, and a percept each."""
    mm = np.arange(SIZE_PX) - SIZE_PX / 2 + 0.5
    y, x = np.meshgrid(mm, mm, indexing="ij")
    z = np.zeros_like(x)
    percepts = []
    for name, (x0, x1, y0, y1) in boxes.items():
        mask = (x >= x0) & (x <= x1) & (y >= y0) & (y <= y1)
        z[mask] = 20.0
        percepts.append(Percept(name, name, mask, 1.0, None))
    return np.stack([x, y, z], axis=-1) * MM, percepts


def _grasp_on_target() -> GraspPose:
    """Closing along x across the 20 mm target, the fingertips 15 mm below its top."""
    return GraspPose(np.array([0.0, 0.0, (20 - 15 + GRIPPER.tip_below_tcp_mm) * MM]), np.array([1.0, 0.0, 0.0]),
                     np.array([0.0, 0.0, -1.0]), 0.020, 0.0)


def test_touched_marks_each_point_the_collision_check_counts():
    points, _ = tray_patch()
    cloud = points.reshape(-1, 3)
    grasp = _grasp_on_target()
    hit = touched(cloud, grasp, GRIPPER)
    assert hit.any() and not hit.all()
    # the same boxes: every touched point is counted, no untouched one is
    count = gripper_collisions(cloud, grasp.centre[None], grasp.closing[None], np.array([grasp.width]), GRIPPER)[0]
    assert hit.sum() <= count
    assert gripper_collisions(cloud[~hit], grasp.centre[None], grasp.closing[None], np.array([grasp.width]),
                              GRIPPER)[0] == 0


def test_the_neighbours_under_the_fingers_are_in_the_way_most_touched_first():
    points, percepts = tray_patch()
    names = [p.name for p in percepts]
    chosen = names.index("target")
    everyone = set(range(len(percepts)))
    found = obstructing(points, percepts, chosen, _grasp_on_target(), GRIPPER, everyone)
    assert [names[k] for k in found] == ["right", "left"]


def test_only_allowed_neighbours_are_offered_and_never_the_chosen_object():
    points, percepts = tray_patch()
    names = [p.name for p in percepts]
    chosen = names.index("target")
    only_left = {chosen, names.index("left"), names.index("far")}
    assert [names[k] for k in obstructing(points, percepts, chosen, _grasp_on_target(), GRIPPER, only_left)] == ["left"]
    turned = GraspPose(np.array([0.0, 0.0, 0.0145]), np.array([0.0, 1.0, 0.0]), np.array([0.0, 0.0, -1.0]), 0.020, 0.0)
    assert obstructing(points, percepts, chosen, turned, GRIPPER, set(range(len(percepts)))) == []

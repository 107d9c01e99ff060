"""Grasp poses from object points, collision-checked against the scene cloud."""

from __future__ import annotations

import numpy as np

from pipeline.grasping.grasp_pose import grasp_candidates, gripper_collisions, plan_grasp
from pipeline.params.grasp import GripperParams

MM = 1e-3
GRIPPER = GripperParams(max_width_mm=76, finger_depth_mm=[15, 8], finger_width_mm=22, finger_thickness_mm=16,
                        finger_step_mm=15, finger_upper_thickness_mm=26,
                        clearance_mm=1, tip_below_tcp_mm=9.5, floor_gap_mm=0.3, max_contact_points=0, angles=16,
                        offsets=5)


def box_points(centre_xy, size_mm, step_mm: float = 1.0) -> np.ndarray:
    """Points on the top face and the four sides of a box standing on the floor (z = 0)."""
    sx, sy, sz = (s * MM for s in size_mm)
    xs = np.arange(-sx / 2, sx / 2 + 1e-9, step_mm * MM)
    ys = np.arange(-sy / 2, sy / 2 + 1e-9, step_mm * MM)
    zs = np.arange(0, sz + 1e-9, step_mm * MM)
    top = np.array([(x, y, sz) for x in xs for y in ys])
    sides = [(x, y, z) for z in zs for x in xs for y in (-sy / 2, sy / 2)]
    sides += [(x, y, z) for z in zs for y in ys for x in (-sx / 2, sx / 2)]
    return np.concatenate([top, np.array(sides)]) + [centre_xy[0], centre_xy[1], 0.0]


def test_a_lone_box_is_grasped_across_its_short_side():
    box = box_points((0.0, 0.0), (60, 20, 30))
    grasp = plan_grasp(box, np.zeros((0, 3)), GRIPPER)
    assert grasp is not None and grasp.contacts == 0
    assert abs(grasp.closing[1]) > 0.95                  # closing along y, the 20 mm side
    assert abs(grasp.width - 0.020) < 0.002
    assert np.allclose(grasp.centre[:2], 0.0, atol=0.004)
    # fingertips 15 mm below the top, the TCP 9.5 mm above the fingertips
    assert abs(grasp.centre[2] - (0.030 - 0.015 + 0.0095)) < 1e-3
    assert np.allclose(grasp.approach, [0, 0, -1])


def test_a_tall_neighbour_along_the_long_side_turns_the_grasp_and_it_stays_collision_free():
    box = box_points((0.0, 0.0), (60, 20, 30))
    neighbour = box_points((0.0, 0.034), (80, 20, 50))    # 14 mm beside the box's long side
    floor = np.array([(x, y, 0.0) for x in np.linspace(-0.1, 0.1, 41) for y in np.linspace(-0.1, 0.1, 41)])
    scene = np.concatenate([neighbour, floor])
    grasp = plan_grasp(box, scene, GRIPPER)
    assert grasp is not None
    assert gripper_collisions(scene, grasp.centre[None], grasp.closing[None], np.array([grasp.width]), GRIPPER)[0] == 0
    assert abs(grasp.closing[0]) > 0.95                  # now along x: the fingers stay clear of the neighbour
    assert abs(grasp.width - 0.060) < 0.003


def test_no_grasp_when_the_box_is_wider_than_the_hand_or_walled_in():
    assert plan_grasp(box_points((0, 0), (90, 90, 20)), np.zeros((0, 3)), GRIPPER) is None
    box = box_points((0.0, 0.0), (30, 30, 30))
    walls = np.concatenate([box_points((0.0, y), (120, 10, 60)) for y in (-0.03, 0.03)]
                           + [box_points((x, 0.0), (10, 120, 60)) for x in (-0.03, 0.03)])
    assert grasp_candidates(box, walls, GRIPPER) == []


def test_collisions_count_points_in_each_finger_box_and_the_palm_for_every_grasp_at_once():
    # a grasp at the origin closing along x, fingers 40 mm apart; TCP 9.5 mm above the tips
    tip = -9.5 * MM
    finger_x = (20 + 1 + 8) * MM                         # half width + clearance + half the tip part
    inside = np.array([
        [finger_x, 0.0, tip + 7 * MM], [-finger_x, 0.0, tip + 7 * MM],      # the two tip parts
        [(20 + 1 + 13) * MM, 0.0, tip + 40 * MM],                          # one upper finger part
        [0.0, 0.0, tip + 55 * MM + 50 * MM],                               # the palm
    ])
    outside = np.array([
        [finger_x, 0.0, tip - 1 * MM],                   # under a fingertip
        [0.0, 0.0, 0.0],                                 # between the fingers, on what they close on
        [finger_x, 13 * MM, tip + 7 * MM],               # beside a finger, across the closing axis
    ])
    scene = np.concatenate([inside, outside])
    centres = np.zeros((2, 3))
    closings = np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])   # the second grasp turned by 90 degrees
    counts = gripper_collisions(scene, centres, closings, np.array([0.040, 0.040]), GRIPPER)
    assert counts[0] == len(inside)
    turned = scene[:, [1, 0, 2]]                         # the same points turned with the grasp
    assert gripper_collisions(turned, centres[1:], closings[1:], np.array([0.040]), GRIPPER)[0] == len(inside)
    assert counts[1] < len(inside)                       # the first grasp's finger points miss a turned gripper


def test_every_grip_depth_is_measured_from_the_objects_top():
    # a 12 mm flat box: the 15 mm grip stops at the floor gap, the 8 mm one 4 mm above the floor
    box = box_points((0.0, 0.0), (60, 20, 12))
    tips = {round((g.centre[2] - GRIPPER.tip_below_tcp_mm * MM) / MM, 1)
            for g in grasp_candidates(box, np.zeros((0, 3)), GRIPPER, enough=1000)}
    assert {0.3, 4.0} <= tips

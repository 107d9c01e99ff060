"""Grasp poses from object points, collision-checked against the scene cloud."""

from __future__ import annotations

import numpy as np
import pytest

from pipeline.grasping.grasp_pose import (
    GraspPose,
    antipodal_angle,
    by_family,
    clear_of,
    finger_opening,
    footprint,
    grasp_candidates,
    gripper_collisions,
    in_walls,
    plan_grasp,
    shortlist,
    tilted,
)
from pipeline.params.grasp import GripperParams

MM = 1e-3
GRIPPER = GripperParams(max_width_mm=76, finger_depth_mm=[15, 8], finger_width_mm=22, finger_thickness_mm=16,
                        finger_step_mm=15, finger_upper_thickness_mm=26, clearance_mm=1, preshape_margin_mm=0,
                        tip_below_tcp_mm=9.5, floor_gap_mm=0.3, max_contact_points=0, angles=16, offsets=5,
                        antipodal_deg=30, tilt_deg=0)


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


def cylinder_points(radius_mm: float, height_mm: float, step_mm: float = 0.7, bore_mm: float = 0.0) -> np.ndarray:
    """Points on the top face (a disc, or a ring with a ``bore_mm`` radius hole) and the
    outer side of an upright cylinder on the floor at the origin."""
    r, h, s = radius_mm * MM, height_mm * MM, step_mm * MM
    grid = np.arange(-r, r + 1e-9, s)
    top = np.array([(x, y, h) for x in grid for y in grid if bore_mm * MM <= np.hypot(x, y) <= r])
    angles = np.linspace(0, 2 * np.pi, int(2 * np.pi * r / s), endpoint=False)
    side = np.array([(r * np.cos(a), r * np.sin(a), z) for a in angles for z in np.arange(0, h + 1e-9, s)])
    return np.concatenate([top, side])


def _tips_mm(grasps) -> set[float]:
    return {round((g.centre[2] - GRIPPER.tip_below_tcp_mm * MM) / MM, 1) for g in grasps}


def test_antipodal_candidates_on_a_box_close_square_to_its_faces_and_not_on_a_wedges_slopes():
    box = box_points((0.0, 0.0), (40, 24, 20))
    for closing in (np.array([1.0, 0.0]), np.array([0.0, 1.0])):
        angle = antipodal_angle(footprint(box)[0], np.zeros(2), closing, *_span(box[:, :2], closing), 0.011)
        assert angle is not None and np.degrees(angle) < 5
    # a wedge 40 mm wide, 16 deep: its slopes face 51 deg off a closing line along x
    step = 0.5 * MM
    wedge = np.array([(x, y, 0.010) for x in np.arange(-0.02, 0.02, step) for y in np.arange(-0.008, 0.008, step)
                      if y <= 0.008 - 0.8 * abs(x)])
    along_x = antipodal_angle(footprint(wedge)[0], np.zeros(2), np.array([1.0, 0.0]),
                              *_span(wedge[:, :2], np.array([1.0, 0.0]), 0.003), 0.003)
    assert along_x is not None and np.degrees(along_x) > 40
    # thin fingers meet the slopes (wide pads would close on the base corners, which holds)
    thin = GRIPPER.model_copy(update={"offsets": 1, "finger_width_mm": 4})
    grasps = grasp_candidates(wedge, np.zeros((0, 3)), thin, enough=1000)
    assert grasps and not [g for g in grasps if abs(g.closing[0]) > 0.9]


def _span(xy: np.ndarray, closing: np.ndarray, half_width: float = 0.011) -> tuple[float, float]:
    across = np.abs(xy @ np.array([-closing[1], closing[0]])) <= half_width
    along = xy[across] @ closing
    return float(along.min()), float(along.max())


def test_antipodal_candidates_on_a_cylinder_close_through_its_axis_from_any_side():
    cylinder = cylinder_points(12, 25)
    grasps = grasp_candidates(cylinder, np.zeros((0, 3)), GRIPPER, enough=1000)
    through_axis = [g for g in grasps if np.linalg.norm(g.centre[:2]) < 0.002]
    assert len({round(float(np.arctan2(g.closing[1], g.closing[0])), 2) for g in through_axis}) >= 8
    assert all(abs(g.width - 0.024) < 0.002 for g in through_axis)
    # a closing line 9 mm off the axis meets the round side at about 48 degrees: rejected
    closing = np.array([1.0, 0.0])
    off = np.array([0.0, 0.009])
    angle = antipodal_angle(footprint(cylinder)[0], off, closing, *_span(cylinder[:, :2] - off, closing, 0.002), 0.002)
    assert angle is not None and np.degrees(angle) > 30


def test_antipodal_candidates_on_a_flat_ring_pinch_its_outer_rim_at_the_floor():
    ring = cylinder_points(19, 1.5, bore_mm=10)      # the graphite gasket: 38 mm across, 1.5 mm thick
    grasps = grasp_candidates(ring, np.zeros((0, 3)), GRIPPER, enough=1000)
    assert grasps and all(g.family == "floor" for g in grasps)
    assert _tips_mm(grasps) == {0.3}
    best = grasps[0]
    assert abs(best.width - 0.038) < 0.002 and np.linalg.norm(best.centre[:2]) < 0.003


def test_the_collision_check_puts_the_fingers_where_the_executor_opens_them():
    # a neighbour 2 mm beyond the 20 mm box's side: clear at the span, hit with a 4 mm preshape margin
    box = box_points((0.0, 0.0), (60, 20, 30))
    neighbour = box_points((0.0, 0.0305), (60, 1, 30))
    tight = GRIPPER.model_copy(update={"angles": 2, "offsets": 1})
    margin = tight.model_copy(update={"preshape_margin_mm": 4.0})
    assert finger_opening(0.020, margin) == pytest.approx(0.010 + 0.005)
    at_span = [g for g in grasp_candidates(box, neighbour, tight) if abs(g.closing[1]) > 0.9]
    opened = [g for g in grasp_candidates(box, neighbour, margin) if abs(g.closing[1]) > 0.9]
    assert at_span and not opened


def test_tilted_grasps_lean_about_the_closing_axis_and_are_checked_in_their_own_frame():
    closing = np.array([1.0, 0.0, 0.0])
    approach = tilted(np.array([0.0, 0.0, -1.0]), closing, 20, 1.0)
    assert abs(approach @ closing) < 1e-9 and np.isclose(np.linalg.norm(approach), 1.0)
    assert np.isclose(np.degrees(np.arccos(-approach[2])), 20)
    # a point beside the upright palm is inside the palm when the hand leans towards it
    point = np.array([[0.0, 0.050, 0.095]])        # beside the upright palm (35 mm half width), at its height
    upright = gripper_collisions(point, np.zeros((1, 3)), closing[None], np.array([0.02]), GRIPPER)
    leaning = [gripper_collisions(point, np.zeros((1, 3)), closing[None], np.array([0.02]), GRIPPER,
                                  tilted(np.array([0.0, 0.0, -1.0]), closing, 20, side)[None])[0] for side in (-1, 1)]
    assert upright[0] == 0 and sorted(leaning) == [0, 1]


def test_a_tall_neighbour_close_beside_a_low_part_leaves_only_grasps_leaning_away():
    part = box_points((0.0, 0.0), (40, 14, 12))
    neighbour = box_points((0.0, 0.032), (120, 6, 70))       # 22 mm beside the part's long side, 70 mm tall
    upright_only = grasp_candidates(part, neighbour, GRIPPER)
    with_tilt = grasp_candidates(part, neighbour, GRIPPER.model_copy(update={"tilt_deg": 25}))
    assert not [g for g in upright_only if g.contacts == 0]
    free = [g for g in with_tilt if g.contacts == 0]
    assert free and {g.family for g in free} == {"tilted"}
    assert all(g.approach[1] > 0 for g in free)              # the palm leans away from the neighbour (-y)


def test_retries_move_to_the_next_family_then_to_each_familys_next_grasp():
    def grasp(family: str, score: float) -> GraspPose:
        return GraspPose(np.zeros(3), np.array([1.0, 0, 0]), np.array([0, 0, -1.0]), 0.02, score, family=family)

    ranked = [grasp("top", 0.1), grasp("top", 0.2), grasp("tilted", 0.3), grasp("top", 0.4), grasp("floor", 0.5)]
    picks = [by_family(ranked, k) for k in range(6)]
    assert [(g.family, g.score) for g in picks] == [("top", 0.1), ("tilted", 0.3), ("floor", 0.5),
                                                    ("top", 0.2), ("tilted", 0.3), ("floor", 0.5)]
    assert [g.score for g in shortlist(ranked, 2)] == [0.1, 0.2, 0.3, 0.5]


def test_wall_points_are_told_from_the_pile_and_grasps_reordered_by_the_wall_points_they_touch():
    tray = [360, 270, 45]                                   # inner x 0.18, y 0.135 half-sizes, 45 mm walls
    wall = np.array([[-0.181, y, z] for y in np.linspace(-0.05, 0.05, 21) for z in np.linspace(0.0, 0.045, 10)])
    pile = box_points((-0.15, 0.0), (20, 20, 20))
    assert in_walls(wall, tray).all() and not in_walls(pile, tray).any()
    assert in_walls(np.array([[-0.178, 0.0, 0.02]]), tray).all()           # within the 3 mm margin
    assert not in_walls(np.array([[-0.17, 0.0, 0.02], [0.0, 0.0, 0.02]]), tray).any()
    # a 20 mm box 20 mm from the wall: closing across the wall puts a finger in it, along it does not
    into = GraspPose(np.array([-0.15, 0.0, 0.02]), np.array([1.0, 0.0, 0.0]), np.array([0.0, 0.0, -1.0]), 0.02, 0.0)
    along = GraspPose(np.array([-0.15, 0.0, 0.02]), np.array([0.0, 1.0, 0.0]), np.array([0.0, 0.0, -1.0]), 0.02, 1.0)
    assert gripper_collisions(wall, np.stack([into.centre]), np.stack([into.closing]), np.array([0.02]), GRIPPER)[0] > 0
    assert [g.score for g in clear_of([into, along], wall, GRIPPER)] == [1.0, 0.0]
    assert [g.score for g in clear_of([into, along], np.zeros((0, 3)), GRIPPER)] == [0.0, 1.0]   # equals keep order
    assert clear_of([], wall, GRIPPER) == []

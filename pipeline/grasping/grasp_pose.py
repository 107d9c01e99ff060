"""Grasp: a top-down two-finger grasp for one object from its points, collision-checked
against the rest of the scene cloud.

Candidates are oriented-bounding-box style: centres along the object's long axis (from
PCA of its points in the floor plane), closing directions every ``180 / angles`` degrees, and
each of the ``finger_depth`` grip depths. For each, the object points in the fingers'
sweep (a strip ``finger_width`` wide along the closing axis) give the span the fingers
must close on; the fingers then stand just outside it, their tips ``finger_depth`` below
the object's local top and below the middle of its seen height (never closer to the floor
than ``floor_gap``). A candidate is kept when the span fits ``max_width`` and no scene
point (other objects, tray) lies inside either finger's box or the palm's, grown by
``clearance``. In clutter there may be none: then candidates touching at most
``max_contact_points`` scene points (a finger brushing a neighbour's edge, which the
fingers push aside) are kept too, ranked after every collision-free one. Among equals the
best is the one nearest the object's centre, closing across the long axis, narrowest.

Frames: world (z up, tray floor at z = ``floor_z``); the pose is the tool centre point
(TCP) of a Panda hand: approach along -z, fingers closing along ``closing``.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from pipeline.params.grasp import GripperParams

MM = 1e-3
FINGER_LENGTH = 0.055   # m, a Panda finger from its tip up to the palm
PALM = (0.21, 0.07, 0.10)   # m, the hand's extent along closing, across it, and up


@dataclass(frozen=True)
class GraspPose:
    """A grasp: TCP ``centre`` (3,), unit ``closing`` direction in the floor plane (3,),
    ``approach`` (3,) (downwards), the object span ``width`` (m) the fingers close on, its
    ``score`` (lower is better) and ``contacts``."""

    centre: np.ndarray
    closing: np.ndarray
    approach: np.ndarray
    width: float
    score: float
    contacts: int = 0      # scene points the open gripper would touch (0: collision-free)


def _inside(points: np.ndarray, centre: np.ndarray, axes: np.ndarray, half: np.ndarray) -> int:
    """How many of ``points`` (N, 3) lie in the box at ``centre`` with rows of ``axes``
    (3, 3) as its axes and half extents ``half`` (3,)."""
    local = (points - centre) @ axes.T
    return int((np.abs(local) <= half).all(axis=1).sum())


def gripper_collisions(scene: np.ndarray, centre: np.ndarray, closing: np.ndarray, width: float,
                       params: GripperParams) -> int:
    """Scene points inside the open gripper, for a grasp at TCP ``centre`` closing along
    ``closing`` with the fingers ``width`` apart: each finger is two boxes (the tip part,
    ``finger_thickness`` thick up to ``finger_step`` above the tip, then
    ``finger_upper_thickness`` up to the palm), the palm a third; all grown by ``clearance``."""
    across = np.cross(closing, [0.0, 0.0, 1.0])
    axes = np.stack([closing, across, [0.0, 0.0, 1.0]])
    clearance = params.clearance_mm * MM
    z_tip = centre[2] - params.tip_below_tcp_mm * MM
    step = params.finger_step_mm * MM
    half_width = params.finger_width_mm * MM / 2 + clearance
    count = 0
    for thickness, z0, z1 in ((params.finger_thickness_mm * MM, z_tip, z_tip + step),
                              (params.finger_upper_thickness_mm * MM, z_tip + step, z_tip + FINGER_LENGTH)):
        half = np.array([thickness / 2 + clearance, half_width, (z1 - z0) / 2])
        for side in (-1.0, 1.0):
            offset = side * (width / 2 + clearance + thickness / 2) * closing
            count += _inside(scene, np.array([*(centre[:2] + offset[:2]), (z0 + z1) / 2]), axes, half)
    palm_centre = np.array([*centre[:2], z_tip + FINGER_LENGTH + PALM[2] / 2])
    return count + _inside(scene, palm_centre, axes, np.array([PALM[0] / 2, PALM[1] / 2, PALM[2] / 2]))


def plan_grasp(points: np.ndarray, scene: np.ndarray, params: GripperParams, floor_z: float = 0.0) -> GraspPose | None:
    """The best collision-free grasp of the object ``points`` (N, 3) among ``scene`` (M, 3)
    points (everything else the camera sees), or None when no candidate fits."""
    ranked = grasp_candidates(points, scene, params, floor_z)
    return ranked[0] if ranked else None


def grasp_candidates(points: np.ndarray, scene: np.ndarray, params: GripperParams, floor_z: float = 0.0,
                     enough: int = 8) -> list[GraspPose]:
    """Candidate grasps of ``points`` within the contact tolerance, collision-free ones
    first, each group best (lowest score) first; the search stops once ``enough``
    collision-free candidates are found."""
    if len(points) < 10:
        return []
    xy = points[:, :2]
    mean = xy.mean(axis=0)
    _, vectors = np.linalg.eigh(np.cov((xy - mean).T))
    major = vectors[:, 1]                             # long axis in the floor plane
    along = (xy - mean) @ major
    length = float(np.percentile(along, 95) - np.percentile(along, 5))
    tip = params.tip_below_tcp_mm * MM
    half_width = params.finger_width_mm * MM / 2
    reach = params.max_width_mm * MM / 2 + params.finger_thickness_mm * MM
    offsets = np.linspace(-length / 4, length / 4, params.offsets) if params.offsets > 1 else np.zeros(1)
    found: list[GraspPose] = []
    depths = sorted(params.finger_depth_mm, reverse=True)
    for offset in offsets:
        centre_xy = mean + offset * major
        rel = xy - centre_xy
        for k in range(params.angles):
            theta = np.pi * k / params.angles
            closing = np.array([np.cos(theta), np.sin(theta), 0.0])
            across = np.array([-closing[1], closing[0]])
            # the object under the fingers' sweep: its local top sets how deep they go
            swept = (np.abs(rel @ across) <= half_width) & (np.abs(rel @ closing[:2]) <= reach)
            if swept.sum() < 10:
                continue
            top, low = (float(v) for v in np.percentile(points[swept, 2], [95, 5]))
            for rank, depth in enumerate(depths):
                # below the middle of what is seen of it too: squeezed above its middle, a
                # round part is pressed down and out of the fingers
                z_tip = max(min(top - depth * MM, (top + low) / 2), floor_z + params.floor_gap_mm * MM)
                span = rel[swept & (points[:, 2] >= z_tip - 1e-3)] @ closing[:2]
                if len(span) < 3:
                    continue
                low, high = float(span.min()), float(span.max())
                width = high - low
                if width > params.max_width_mm * MM:
                    continue
                centre = np.array([*(centre_xy + (low + high) / 2 * closing[:2]), z_tip + tip])
                alignment = abs(float(closing[:2] @ major))    # 0 when closing across the long axis
                score = (abs(offset) / max(length, 1e-3) + 0.5 * alignment + 0.2 * width / (params.max_width_mm * MM)
                         + 0.3 * rank)
                found.append(GraspPose(centre, closing, np.array([0.0, 0.0, -1.0]), width, score))
    # collision checks in score order, until `enough` collision-free candidates are found
    near = scene[np.linalg.norm(scene[:, :2] - mean, axis=1) <= length / 2 + PALM[0] / 2 + reach]
    kept: list[GraspPose] = []
    free = 0
    for grasp in sorted(found, key=lambda g: g.score):
        hits = gripper_collisions(near, grasp.centre, grasp.closing, grasp.width, params)
        if hits <= params.max_contact_points:
            kept.append(dataclasses.replace(grasp, contacts=hits))
            free += hits == 0
            if free >= enough:
                break
    return sorted(kept, key=lambda g: (g.contacts > 0, g.score))

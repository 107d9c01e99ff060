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
_CHECK_CHUNK = 32          # candidates collision-checked together (in score order, so the early stop is kept)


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


def gripper_collisions(scene: np.ndarray, centres: np.ndarray, closings: np.ndarray, widths: np.ndarray,
                       params: GripperParams) -> np.ndarray:
    """Scene points (N, 3) inside the open gripper for each of K grasps at TCP ``centres``
    (K, 3) closing along ``closings`` (K, 3) with the fingers ``widths`` (K,) apart -> (K,)
    counts. Each finger is two boxes (the tip part, ``finger_thickness`` thick up to
    ``finger_step`` above the tip, then ``finger_upper_thickness`` up to the palm), the palm
    a third; all grown by ``clearance``; a point in two boxes counts twice.

    In the gripper's frame (x along closing, y across it, z up from the TCP) every box is
    axis-aligned, so one projection of the scene a grasp serves all five boxes. Points
    outside every grasp's reach (below the fingertips, above the palm, beyond its half
    length) are dropped first: in a bin most of the cloud is tray floor under the tips."""
    clearance = params.clearance_mm * MM
    z_tip = -params.tip_below_tcp_mm * MM
    thickest = max(params.finger_thickness_mm, params.finger_upper_thickness_mm) * MM
    reach = np.hypot(max(PALM[0] / 2, float(widths.max()) / 2 + 2 * clearance + thickest),
                     max(PALM[1] / 2, params.finger_width_mm * MM / 2 + clearance)) + 1e-6
    lo = centres.min(axis=0) - [reach, reach, -z_tip + 1e-6]
    hi = centres.max(axis=0) + [reach, reach, z_tip + FINGER_LENGTH + PALM[2] + 1e-6]
    scene = scene[((scene >= lo) & (scene <= hi)).all(axis=1)]
    rel = scene[None, :, :] - centres[:, None, :]                              # [K, N, 3]
    x = np.einsum("knd,kd->kn", rel[..., :2], closings[:, :2])                 # [K, N]
    y = np.abs(rel[..., 0] * closings[:, None, 1] - rel[..., 1] * closings[:, None, 0])
    z = rel[..., 2]
    step = params.finger_step_mm * MM
    half_width = params.finger_width_mm * MM / 2 + clearance
    counts = np.zeros(len(centres), dtype=np.int64)
    for thickness, z0, z1 in ((params.finger_thickness_mm * MM, z_tip, z_tip + step),
                              (params.finger_upper_thickness_mm * MM, z_tip + step, z_tip + FINGER_LENGTH)):
        in_band = (y <= half_width) & (np.abs(z - (z0 + z1) / 2) <= (z1 - z0) / 2)
        offset = (widths / 2 + clearance + thickness / 2)[:, None]               # [K, 1]
        for side in (-1.0, 1.0):
            counts += (in_band & (np.abs(x - side * offset) <= thickness / 2 + clearance)).sum(axis=1)
    palm_z = z_tip + FINGER_LENGTH + PALM[2] / 2
    counts += ((np.abs(x) <= PALM[0] / 2) & (y <= PALM[1] / 2) & (np.abs(z - palm_z) <= PALM[2] / 2)).sum(axis=1)
    return counts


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
            top, bottom = (float(v) for v in np.percentile(points[swept, 2], [95, 5]))
            for rank, depth in enumerate(depths):
                # below the middle of what is seen of it too: squeezed above its middle, a
                # round part is pressed down and out of the fingers
                z_tip = max(min(top - depth * MM, (top + bottom) / 2), floor_z + params.floor_gap_mm * MM)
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
    ranked = sorted(found, key=lambda g: g.score)
    for start in range(0, len(ranked), _CHECK_CHUNK):
        chunk = ranked[start:start + _CHECK_CHUNK]
        hits = gripper_collisions(near, np.stack([g.centre for g in chunk]), np.stack([g.closing for g in chunk]),
                                  np.array([g.width for g in chunk]), params)
        for grasp, n in zip(chunk, hits.tolist()):
            if n <= params.max_contact_points:
                kept.append(dataclasses.replace(grasp, contacts=n))
                free += n == 0
                if free >= enough:
                    return sorted(kept, key=lambda g: (g.contacts > 0, g.score))
    return sorted(kept, key=lambda g: (g.contacts > 0, g.score))

"""Grasp: two-finger grasps for one object from its points, antipodal on the object's
outline and collision-checked at the executed opening against the rest of the scene cloud.

Candidates: centres along the object's long axis (from PCA of its points in the floor
plane), closing directions every ``180 / angles`` degrees, and each of the
``finger_depth_mm`` grip depths. For each, the object points in the fingers' sweep (a strip
``finger_width`` wide along the closing axis) above the fingertips give the span the
fingers close on; the fingertips stand ``finger_depth`` below the object's local top and
below the middle of its seen height, never closer to the floor than ``floor_gap``.

A candidate is *antipodal* when the outline's normal at each of the two contacts lies
within ``antipodal_deg`` of the closing line (a friction cone): the fingers then squeeze
rather than push the part out sideways. The outline is the footprint of the object's points
the pads close on (a ``FOOTPRINT_CELL_M`` grid in the floor plane); its normal at a contact
is the direction from the centroid of the footprint within ``CONTACT_PATCH_M`` of it to the
contact (radial on a round part, square to a flat side, the bisector at a corner, where a
flat pad holds anyway).

Families, so a failed pick can be retried another way:

- ``top``: approach straight down;
- ``floor``: straight down with the fingertips at the floor gap (a floor pinch, for flat
  parts and the lowest grips);
- ``tilted``: the approach leans ``tilt_deg`` to either side of the closing axis (the
  fingers close the same way), so the palm and finger roots clear a tall neighbour.

A candidate is kept when its span fits ``max_width`` and no scene point (other objects,
tray) lies inside either finger's box or the palm's, at the opening the executor opens the
hand to (:func:`finger_opening`), grown by ``clearance``. In clutter there may be none:
then candidates touching at most ``max_contact_points`` scene points (a finger brushing a
neighbour's edge, which the fingers push aside) are kept too, ranked after every
collision-free one, the fewest touched points first (at 94ef34c touching grasps held 5 of
10 picks under 50 points, 23 of 160 above). Among equals the best is the one nearest the
object's centre, closing across the long axis, most antipodal, narrowest, deepest, upright.

Frames: world (z up, tray floor at z = ``floor_z``); the pose is the tool centre point
(TCP) of a Panda hand: approach along ``approach`` (-z upright), fingers closing along
``closing`` (in the floor plane).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from pipeline.params.grasp import GripperParams
from pipeline.vision.world import tray_boxes

MM = 1e-3
FINGER_LENGTH = 0.055   # m, a Panda finger from its tip up to the palm
PALM = (0.21, 0.07, 0.10)   # m, the hand's extent along closing, across it, and up
CONTACT_PATCH_M = 0.003     # object points this near a contact give the outline's normal there ...
FOOTPRINT_CELL_M = 0.0005   # ... counted once a cell of this size (a steep side seen from above stacks its points)
WALL_MARGIN_M = 0.003       # a point this near a wall's box is the wall's (the depth camera's noise, 1 mm steps)
FAMILIES = ("top", "floor", "tilted")
_CHECK_CHUNK = 32          # candidates collision-checked together (in score order, so the early stop is kept)
_DOWN = np.array([0.0, 0.0, -1.0])


@dataclass(frozen=True)
class GraspPose:
    """A grasp: TCP ``centre`` (3,), unit ``closing`` direction in the floor plane (3,),
    unit ``approach`` (3,) (downwards, upright or tilted about ``closing``), the object
    span ``width`` (m) the fingers close on, its ``score`` (lower is better), ``contacts``
    and ``family`` (one of :data:`FAMILIES`)."""

    centre: np.ndarray
    closing: np.ndarray
    approach: np.ndarray
    width: float
    score: float
    contacts: int = 0      # scene points the open gripper would touch (0: collision-free)
    family: str = "top"


def finger_opening(width: float | np.ndarray, params: GripperParams) -> float | np.ndarray:
    """How far (m) each finger's inner face stands from the grasp centre when the hand
    opens for an object span ``width``: the collision check and the executor both use it."""
    return width / 2 + (params.clearance_mm + params.preshape_margin_mm) * MM


def gripper_collisions(scene: np.ndarray, centres: np.ndarray, closings: np.ndarray, widths: np.ndarray,
                       params: GripperParams, approaches: np.ndarray | None = None) -> np.ndarray:
    """Scene points (N, 3) inside the open gripper for each of K grasps at TCP ``centres``
    (K, 3) closing along ``closings`` (K, 3), approaching along ``approaches`` (K, 3;
    default straight down), opened for object spans ``widths`` (K,) -> (K,) counts.

    Each finger is two boxes (the tip part, ``finger_thickness`` thick up to
    ``finger_step`` above the tip, then ``finger_upper_thickness`` up to the palm), with
    its inner face at :func:`finger_opening`; the palm is a third; all are grown by
    ``clearance``, and a point in two boxes counts twice (:func:`_boxes_hit`).

    Points outside every grasp's reach are dropped first: in a bin most of the cloud is
    tray floor under the tips."""
    if approaches is None:
        approaches = np.broadcast_to(_DOWN, centres.shape)
    clearance = params.clearance_mm * MM
    openings = np.asarray(finger_opening(widths, params), dtype=float)                 # [K]
    thickest = max(params.finger_thickness_mm, params.finger_upper_thickness_mm) * MM
    reach = np.linalg.norm([max(PALM[0] / 2, float(openings.max()) + clearance + thickest),
                            max(PALM[1] / 2, params.finger_width_mm * MM / 2 + clearance),
                            FINGER_LENGTH + PALM[2] + params.tip_below_tcp_mm * MM]) + 1e-6
    scene = scene[((scene >= centres.min(axis=0) - reach) & (scene <= centres.max(axis=0) + reach)).all(axis=1)]
    return _boxes_hit(scene, centres, closings, openings, approaches, params).sum(axis=1)


def touched(scene: np.ndarray, grasp: GraspPose, params: GripperParams) -> np.ndarray:
    """Which scene points (N, 3) lie inside ``grasp``'s open gripper -> (N,) bool: the
    boxes of :func:`gripper_collisions`, point by point (what its fingers would push)."""
    openings = np.atleast_1d(np.asarray(finger_opening(grasp.width, params), dtype=float))
    return _boxes_hit(scene, grasp.centre[None], grasp.closing[None], openings, grasp.approach[None], params)[0] > 0


def _boxes_hit(scene: np.ndarray, centres: np.ndarray, closings: np.ndarray, openings: np.ndarray,
               approaches: np.ndarray, params: GripperParams) -> np.ndarray:
    """In how many of the open gripper's five boxes each of N scene points lies, for K
    grasps whose fingers' inner faces stand ``openings`` (K,) from the TCP -> (K, N) ints.
    In the gripper's frame (x along closing, y across it, z up the fingers from the TCP)
    every box is axis-aligned, so one projection of the scene a grasp serves all five."""
    clearance = params.clearance_mm * MM
    z_tip = -params.tip_below_tcp_mm * MM
    ups = -approaches                                                            # [K, 3]
    acrosses = np.cross(ups, closings)                                           # [K, 3]
    rel = scene[None, :, :] - centres[:, None, :]                                # [K, N, 3]
    x = np.einsum("knd,kd->kn", rel, closings)                                   # [K, N]
    y = np.abs(np.einsum("knd,kd->kn", rel, acrosses))
    z = np.einsum("knd,kd->kn", rel, ups)
    step = params.finger_step_mm * MM
    half_width = params.finger_width_mm * MM / 2 + clearance
    hits = np.zeros(x.shape, dtype=np.int64)
    for thickness, z0, z1 in ((params.finger_thickness_mm * MM, z_tip, z_tip + step),
                              (params.finger_upper_thickness_mm * MM, z_tip + step, z_tip + FINGER_LENGTH)):
        in_band = (y <= half_width) & (np.abs(z - (z0 + z1) / 2) <= (z1 - z0) / 2)
        offset = (openings + thickness / 2)[:, None]                             # [K, 1]
        for side in (-1.0, 1.0):
            hits += in_band & (np.abs(x - side * offset) <= thickness / 2 + clearance)
    palm_z = z_tip + FINGER_LENGTH + PALM[2] / 2
    hits += (np.abs(x) <= PALM[0] / 2) & (y <= PALM[1] / 2) & (np.abs(z - palm_z) <= PALM[2] / 2)
    return hits


def contact_normal(points_xy: np.ndarray, contact: np.ndarray) -> np.ndarray | None:
    """The outline's outward normal (2,) at ``contact`` (2,) of the region ``points_xy``
    (N, 2): from the centroid of the points within ``CONTACT_PATCH_M`` to the contact.
    None when too few points lie near it to tell."""
    near = points_xy[np.linalg.norm(points_xy - contact, axis=1) <= CONTACT_PATCH_M]
    if len(near) < 4:
        return None
    outward = contact - near.mean(axis=0)
    length = float(np.linalg.norm(outward))
    return outward / length if length > 1e-5 else None


def footprint(points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The ``FOOTPRINT_CELL_M`` cells of the floor plane that ``points`` (N, 3) fall in, as
    cell coordinates (K, 2; m, sorted), and each cell's highest point (K,): the footprint
    above a height is the cells whose highest point reaches it."""
    cells, inverse = np.unique(np.round(points[:, :2] / FOOTPRINT_CELL_M), axis=0, return_inverse=True)
    top = np.full(len(cells), -np.inf)
    np.maximum.at(top, inverse.ravel(), points[:, 2])
    return cells * FOOTPRINT_CELL_M, top


def antipodal_angle(points_xy: np.ndarray, centre_xy: np.ndarray, closing_xy: np.ndarray, low: float,
                    high: float, across_half_width: float) -> float | None:
    """The larger angle (rad) between the closing line and the outline's normals at the two
    contacts of a grasp closing along ``closing_xy`` (2,) on the footprint cells
    ``points_xy`` (N, 2; :func:`footprint`), whose span along it runs from ``low`` to
    ``high`` (m from ``centre_xy``) inside the fingers' strip; None when a normal cannot be
    told."""
    rel = points_xy - centre_xy
    along = rel @ closing_xy
    across = rel @ np.array([-closing_xy[1], closing_xy[0]])
    strip = np.abs(across) <= across_half_width
    worst = 0.0
    for bound, sign in ((low, -1.0), (high, 1.0)):
        at = strip & (np.abs(along - bound) <= 1e-3)          # the points the finger pad meets first
        if not at.any():
            return None
        contact = points_xy[at].mean(axis=0)
        normal = contact_normal(points_xy, contact)
        if normal is None:
            return None
        worst = max(worst, float(np.arccos(np.clip(sign * normal @ closing_xy, -1.0, 1.0))))
    return worst


def tilted(approach_up: np.ndarray, closing: np.ndarray, degrees: float, side: float) -> np.ndarray:
    """The approach (3,) turned ``degrees`` about ``closing`` (3,) from ``approach_up``
    (straight down), to the ``side`` (+1 or -1) of the closing axis."""
    angle = np.radians(degrees) * side
    across = np.cross(np.array([0.0, 0.0, 1.0]), closing)
    return np.cos(angle) * approach_up + np.sin(angle) * across


def plan_grasp(points: np.ndarray, scene: np.ndarray, params: GripperParams, floor_z: float = 0.0) -> GraspPose | None:
    """The best collision-free grasp of the object ``points`` (N, 3) among ``scene`` (M, 3)
    points (everything else the camera sees), or None when no candidate fits."""
    ranked = grasp_candidates(points, scene, params, floor_z)
    return ranked[0] if ranked else None


def grasp_candidates(points: np.ndarray, scene: np.ndarray, params: GripperParams, floor_z: float = 0.0,
                     enough: int = 8) -> list[GraspPose]:
    """Antipodal candidate grasps of ``points`` within the contact tolerance: collision-free
    ones first, then the fewest touched scene points first, equals best (lowest score)
    first; the search stops once every family has ``enough`` collision-free candidates."""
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
    floor_tip = floor_z + params.floor_gap_mm * MM
    # a tilted finger's lower corner dips by this much below its tip's middle
    dip = half_width * np.sin(np.radians(params.tilt_deg))
    cone = np.radians(params.antipodal_deg)
    cells, cell_top = footprint(points)               # once: every grip's footprint is a subset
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
                z_tip = max(min(top - depth * MM, (top + bottom) / 2), floor_tip)
                grip = points[:, 2] >= z_tip - 1e-3                   # what the pads close on
                span = rel[swept & grip] @ closing[:2]
                if len(span) < 3:
                    continue
                low, high = float(span.min()), float(span.max())
                width = high - low
                if width > params.max_width_mm * MM:
                    continue
                angle = antipodal_angle(cells[cell_top >= z_tip - 1e-3], centre_xy, closing[:2], low, high,
                                        half_width)
                if angle is None or angle > cone:
                    continue
                middle = centre_xy + (low + high) / 2 * closing[:2]
                alignment = abs(float(closing[:2] @ major))    # 0 when closing across the long axis
                score = (abs(offset) / max(length, 1e-3) + 0.5 * alignment + 0.3 * angle / max(cone, 1e-6)
                         + 0.2 * width / (params.max_width_mm * MM) + 0.3 * rank)
                family = "floor" if z_tip <= floor_tip + 1e-6 else "top"
                found.append(GraspPose(np.array([*middle, z_tip + tip]), closing, _DOWN.copy(), width, score,
                                       family=family))
                if params.tilt_deg > 0:
                    tip_middle = np.array([*middle, max(z_tip, floor_tip + dip)])
                    for side in (-1.0, 1.0):
                        approach = tilted(_DOWN, closing, params.tilt_deg, side)
                        found.append(GraspPose(tip_middle - tip * approach, closing, approach, width, score + 0.5,
                                               family="tilted"))
    # collision checks in score order, until every family has `enough` collision-free candidates
    near = scene[np.linalg.norm(scene[:, :2] - mean, axis=1) <= length / 2 + PALM[0] / 2 + reach]
    kept: list[GraspPose] = []
    free = dict.fromkeys({g.family for g in found}, 0)
    ranked = sorted(found, key=lambda g: g.score)
    for start in range(0, len(ranked), _CHECK_CHUNK):
        chunk = ranked[start:start + _CHECK_CHUNK]
        hits = gripper_collisions(near, np.stack([g.centre for g in chunk]), np.stack([g.closing for g in chunk]),
                                  np.array([g.width for g in chunk]), params, np.stack([g.approach for g in chunk]))
        for grasp, n in zip(chunk, hits.tolist()):
            if n <= params.max_contact_points:
                kept.append(dataclasses.replace(grasp, contacts=n))
                free[grasp.family] += n == 0
        if min(free.values()) >= enough:
            break
    return sorted(kept, key=lambda g: (g.contacts, g.score))


def in_walls(points: np.ndarray, tray_mm: list[float], margin_m: float = WALL_MARGIN_M) -> np.ndarray:
    """Which points (N, 3) lie in the tray's walls (:func:`pipeline.vision.world.tray_boxes`
    without the floor), grown by ``margin_m`` -> (N,) bool: what the camera sees of the
    walls, which a finger cannot push aside as it pushes a neighbour."""
    inside = np.zeros(len(points), dtype=bool)
    for half, centre in tray_boxes(tray_mm)[1:]:
        inside |= (np.abs(points - np.asarray(centre)) <= np.asarray(half) + margin_m).all(axis=1)
    return inside


def clear_of(ranked: list[GraspPose], cloud: np.ndarray, params: GripperParams) -> list[GraspPose]:
    """``ranked`` reordered by the points of ``cloud`` (M, 3) inside each open gripper,
    fewest first, stable (equals keep their order)."""
    if not ranked:
        return []
    hits = gripper_collisions(cloud, np.stack([g.centre for g in ranked]), np.stack([g.closing for g in ranked]),
                              np.array([g.width for g in ranked]), params, np.stack([g.approach for g in ranked]))
    return [ranked[k] for k in np.argsort(hits, kind="stable")]


def shortlist(ranked: list[GraspPose], per_family: int) -> list[GraspPose]:
    """The first ``per_family`` grasps of each family in ``ranked``, in its order."""
    seen: dict[str, int] = {}
    out = []
    for grasp in ranked:
        seen[grasp.family] = seen.get(grasp.family, 0) + 1
        if seen[grasp.family] <= per_family:
            out.append(grasp)
    return out


def by_family(ranked: list[GraspPose], attempt: int) -> GraspPose:
    """The grasp for the ``attempt``-th pick at one spot (0: the first) from ``ranked``
    (best first): each retry moves to the next family present, in the order of their best
    candidates, and after a round of families to each one's next candidate."""
    families: dict[str, list[GraspPose]] = {}
    for grasp in ranked:
        families.setdefault(grasp.family, []).append(grasp)
    order = list(families.values())
    group = order[attempt % len(order)]
    return group[(attempt // len(order)) % len(group)]

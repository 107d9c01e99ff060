"""Reason: which object to remove next to reach a target, from an "on top of" relation.

Two sources of the relation, one removal rule:

- :func:`perceived_relation` estimates it from masks and depth (the ``geometric`` planner);
- the simulator's support contacts give the ground truth (the ``oracle`` and the scoring).

A relation is a set of pairs ``(i, j)``: object i lies on (covers) object j, so j can be
picked only once i is gone. The blockers of a target are everything above it, directly or
through others (the transitive closure); the shortest removal plan removes exactly the
blockers, each only once nothing lies on it, then takes the target.
"""

from __future__ import annotations

from collections.abc import Collection, Hashable, Iterable

import cv2
import numpy as np

from pipeline.params.grasp import OcclusionParams


def blockers(relation: Iterable[tuple[Hashable, Hashable]], target: Hashable) -> set:
    """Every object above ``target``: lying on it, or on one of those, and so on."""
    above: dict[Hashable, set] = {}
    for i, j in relation:
        above.setdefault(j, set()).add(i)
    found: set = set()
    frontier = [target]
    while frontier:
        for i in above.get(frontier.pop(), ()):
            if i not in found and i != target:
                found.add(i)
                frontier.append(i)
    return found


def free(relation: Iterable[tuple[Hashable, Hashable]], objects: Iterable[Hashable]) -> list:
    """The ``objects`` nothing lies on."""
    covered = {j for _, j in relation}
    return [o for o in objects if o not in covered]


def next_removal(relation: set[tuple[Hashable, Hashable]], instances: list[Hashable],
                 height: dict[Hashable, float]) -> Hashable | None:
    """The next object to pick for the target with the fewest blockers among its
    ``instances`` (copies of the target class): the target itself once nothing lies on
    it, else its topmost free blocker (``height`` ranks them; with a cycle in a perceived
    relation, the topmost blocker). None when there is no instance."""
    if not instances:
        return None
    target = min(instances, key=lambda t: (len(blockers(relation, t)), -height.get(t, 0.0)))
    above = blockers(relation, target)
    if not above:
        return target
    candidates = free(relation, above) or sorted(above, key=str)
    return max(candidates, key=lambda o: (height.get(o, 0.0), str(o)))


def optimal_next(relation: set[tuple[Hashable, Hashable]], instances: list[Hashable]) -> set:
    """Every object whose pick lies on a shortest removal plan for the target: the free
    members of (blockers + instance) of each instance with the fewest blockers."""
    if not instances:
        return set()
    plans = {t: blockers(relation, t) for t in instances}
    shortest = min(len(b) for b in plans.values())
    return {o for t, b in plans.items() if len(b) == shortest for o in free(relation, [*b, t])}


def _ring(mask: np.ndarray, radius: int) -> np.ndarray:
    kernel = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (2 * radius + 1, 2 * radius + 1))
    return cv2.dilate(mask.astype(np.uint8), kernel).astype(bool)


def _hull(mask: np.ndarray) -> np.ndarray:
    ys, xs = np.nonzero(mask)
    hull = cv2.convexHull(np.stack([xs, ys], axis=1).astype(np.int32))
    filled = np.zeros(mask.shape, np.uint8)
    cv2.fillConvexPoly(filled, hull, 1)
    return filled.astype(bool)


def perceived_relation(masks: list[np.ndarray], heights: np.ndarray, params: OcclusionParams) -> set[tuple[int, int]]:
    """``(i, j)``: mask i lies on mask j, estimated from a near top-down view.

    ``heights`` is the (H, W) world height of every pixel. Masks i and j are in the
    relation when (1) they touch (within ``border_px``), (2) along their shared border i is
    higher than j by more than ``height_margin_mm`` and at most ``max_step_mm`` (median
    heights of the two border bands; higher, i bridges over j, resting elsewhere, or is a
    tall neighbour), and (3) at least ``min_overlap`` of i's pixels lie within the convex
    hull of j's, so i is over j's footprint rather than standing beside it.
    """
    n = len(masks)
    margin, step = params.height_margin_mm * 1e-3, params.max_step_mm * 1e-3
    rings = [_ring(m, params.border_px) for m in masks]
    hulls: dict[int, np.ndarray] = {}
    relation: set[tuple[int, int]] = set()
    for i in range(n):
        for j in range(i + 1, n):
            band_i, band_j = masks[i] & rings[j], masks[j] & rings[i]
            if not band_i.any() or not band_j.any():
                continue
            zi, zj = float(np.median(heights[band_i])), float(np.median(heights[band_j]))
            if not margin < abs(zi - zj) <= step:
                continue
            upper, lower = (i, j) if zi > zj else (j, i)
            if lower not in hulls:
                hulls[lower] = _hull(masks[lower])
            overlap = (masks[upper] & hulls[lower]).sum() / max(int(masks[upper].sum()), 1)
            if overlap >= params.min_overlap:
                relation.add((upper, lower))
    return relation


def pair_agreement(perceived: Iterable[tuple[Hashable, Hashable]], truth: Iterable[tuple[Hashable, Hashable]],
                   in_view: Collection[Hashable]) -> tuple[int, int, int]:
    """``(perceived, true, both)`` pair counts of a perceived relation against the true one,
    both over objects (a perceived pair naming None, a mask over no object, is never true):
    the true pairs between objects ``in_view``, and those among them perceived. Precision
    is both / perceived, recall both / true."""
    perceived, true = set(perceived), {(i, j) for i, j in truth if i in in_view and j in in_view}
    return len(perceived), len(true), len(perceived & true)


def top_heights(masks: list[np.ndarray], heights: np.ndarray) -> dict[int, float]:
    """The 90th-percentile height of each mask (its top, robust to edge pixels)."""
    return {k: float(np.percentile(heights[m], 90)) if m.any() else 0.0 for k, m in enumerate(masks)}

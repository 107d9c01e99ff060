"""Object masks from a depth frame alone: whatever stands above the tray floor, cut where
the depth jumps.

The camera looks down into a tray whose floor is the largest plane in view. A plane
``n . X = d`` seen by a pinhole camera has an inverse depth affine in the pixel
coordinates, ``1 / z(u, v) = a u + b v + c``, so the floor is fitted (RANSAC, then least
squares on its inliers) to ``1 / z`` without the camera's intrinsics or pose, and every
pixel gets its height above the floor along the ray, ``z_floor - z`` (mm). The tray's
inside is the convex hull of the floor's pixels (the walls and whatever lies outside are
not floor). A proposal is a connected region of pixels more than ``min_height_mm`` above
the floor inside the tray, after cutting it along depth jumps of more than ``jump_mm``
between neighbouring pixels (an object lying on or against another stands apart in depth),
closing gaps of ``close_px`` (a spring's coils) and filling holes (a ring or washer is one
object, as the YOLO labels' polygons have no holes).

The YOLO network of the two-stage detector misses what it saw too little of in training
(an 8 mm ball at 320 px, thin rings, tools of other products); the depth finds every part
that stands clear of its neighbours, named or not. :func:`with_proposals` joins both sets:
a proposal and a YOLO mask of the same object (IoU ``overlap_iou`` or more) are one
detection, the more confident one.
"""

from __future__ import annotations

import cv2
import numpy as np

from pipeline.params.vision import DepthProposalParams
from pipeline.vision.mask_scoring import mask_iou

Found = tuple[int, float, tuple[float, float, float, float], np.ndarray]   # Detector.find's (class, conf, box, mask)

RANSAC_SAMPLE = 6000       # pixels the floor's plane is fitted on
RANSAC_ITERATIONS = 200    # three-pixel hypotheses; the floor holds most of a tray view's pixels
EDGE_GROWTH = 3            # px: the cut's edge pixels are at most this far from a region (a jump marks both sides)


def floor_height(depth_mm: np.ndarray, tolerance_mm: float, seed: int = 0) -> np.ndarray:
    """(H, W) float32 height in mm of each pixel above the largest plane of the (H, W) depth
    frame ``depth_mm`` (z along the optical axis; 0 where none), measured along the optical
    axis; NaN where there is no depth. A pixel within ``tolerance_mm`` of the plane counts
    as on it (RANSAC's inlier band). ``seed`` fixes the RANSAC draws."""
    z = depth_mm.astype(np.float64)
    height, width = z.shape
    rows, cols = np.nonzero(z > 0)
    if len(rows) < 3:
        return np.full(z.shape, np.nan, np.float32)
    rng = np.random.default_rng(seed)
    pick = rng.choice(len(rows), min(RANSAC_SAMPLE, len(rows)), replace=False)
    u, v, depth = cols[pick].astype(np.float64), rows[pick].astype(np.float64), z[rows[pick], cols[pick]]
    design = np.stack([u, v, np.ones_like(u)], axis=1)       # (S, 3): 1/z = design @ (a, b, c)
    best, best_inliers = None, -1
    for _ in range(RANSAC_ITERATIONS):
        three = rng.choice(len(u), 3, replace=False)
        try:
            plane = np.linalg.solve(design[three], 1.0 / depth[three])
        except np.linalg.LinAlgError:        # collinear pixels
            continue
        inliers = np.count_nonzero(np.abs(_plane_depth(design, plane) - depth) < tolerance_mm)
        if inliers > best_inliers:
            best, best_inliers = plane, inliers
    if best is None:
        return np.full(z.shape, np.nan, np.float32)
    on_plane = np.abs(_plane_depth(design, best) - depth) < tolerance_mm
    best = np.linalg.lstsq(design[on_plane], 1.0 / depth[on_plane], rcond=None)[0]
    grid_v, grid_u = np.mgrid[0:height, 0:width]
    floor = _plane_depth(np.stack([grid_u, grid_v, np.ones_like(grid_u)], axis=-1).astype(np.float64), best)
    return np.where(z > 0, floor - z, np.nan).astype(np.float32)


def _plane_depth(design: np.ndarray, plane: np.ndarray) -> np.ndarray:
    """Depth of the plane ``1/z = design @ plane`` at each row of ``design`` (..., 3); a
    plane behind the camera (1/z <= 0) is infinitely far."""
    inverse = design @ plane
    return np.where(inverse > 1e-12, 1.0 / np.maximum(inverse, 1e-12), np.inf)


def tray_inside(height_mm: np.ndarray, tolerance_mm: float) -> np.ndarray:
    """(H, W) bool: inside the convex hull of the floor's pixels (``height_mm`` within
    ``tolerance_mm`` of 0; specks under 5 x 5 px left out), i.e. inside the tray's walls."""
    floor = (np.abs(np.nan_to_num(height_mm, nan=np.inf)) < tolerance_mm).astype(np.uint8)
    points = cv2.findNonZero(cv2.morphologyEx(floor, cv2.MORPH_OPEN, np.ones((5, 5), np.uint8)))
    inside = np.zeros(floor.shape, np.uint8)
    if points is not None:
        cv2.fillConvexPoly(inside, cv2.convexHull(points), 1)
    return cv2.erode(inside, np.ones((3, 3), np.uint8)) > 0


def depth_proposals(depth_mm: np.ndarray, params: DepthProposalParams) -> list[tuple[tuple, np.ndarray]]:
    """``(box, mask)`` of every object the (H, W) depth frame ``depth_mm`` shows in the tray
    (module docstring): box (x0, y0, x1, y1) pixels, mask (H, W) bool, holes filled;
    regions under ``params.min_pixels`` are dropped. Deterministic (the floor's RANSAC is
    seeded)."""
    height = floor_height(depth_mm, params.floor_tolerance_mm)
    standing = np.nan_to_num(height, nan=0.0) > params.min_height_mm
    standing &= tray_inside(height, params.floor_tolerance_mm)
    if params.close_px > 1:
        kernel = np.ones((params.close_px, params.close_px), np.uint8)
        standing = cv2.morphologyEx(standing.astype(np.uint8), cv2.MORPH_CLOSE, kernel) > 0
    z = depth_mm.astype(np.float32)
    jump_x = np.abs(np.diff(z, axis=1)) > params.jump_mm     # (H, W-1): between pixel (r, c) and (r, c+1)
    jump_y = np.abs(np.diff(z, axis=0)) > params.jump_mm     # (H-1, W)
    edge = np.zeros(z.shape, bool)
    edge[:, 1:] |= jump_x
    edge[:, :-1] |= jump_x
    edge[1:, :] |= jump_y
    edge[:-1, :] |= jump_y
    count, labels = cv2.connectedComponents((standing & ~edge).astype(np.uint8), connectivity=4)
    labels = labels.astype(np.int32)
    for _ in range(EDGE_GROWTH):      # give the cut's edge pixels back to the regions beside them
        grown = cv2.dilate(labels.astype(np.float32), np.ones((3, 3), np.uint8)).astype(np.int32)
        free = (labels == 0) & standing & (grown > 0)
        labels[free] = grown[free]
    proposals = []
    for k in range(1, count):
        mask = labels == k
        rows, cols = np.nonzero(mask)
        if len(rows) < params.min_pixels:
            continue
        y0, y1, x0, x1 = rows.min(), rows.max() + 1, cols.min(), cols.max() + 1
        mask[y0:y1, x0:x1] = _holes_filled(mask[y0:y1, x0:x1])
        proposals.append(((float(x0), float(y0), float(x1), float(y1)), mask))
    return proposals


def _holes_filled(mask: np.ndarray) -> np.ndarray:
    """``mask`` (h, w bool) with every region the outside cannot reach filled in."""
    padded = np.pad(mask.astype(np.uint8), 1)
    outside = np.zeros((padded.shape[0] + 2, padded.shape[1] + 2), np.uint8)
    cv2.floodFill(padded, outside, (0, 0), 2)
    return padded[1:-1, 1:-1] != 2


def with_proposals(found: list[Found], proposals: list[tuple[tuple, np.ndarray]], objectness: float,
                   overlap_iou: float) -> list[Found]:
    """The YOLO network's ``found`` masks and the depth ``proposals`` (class 0, confidence
    ``objectness``) as one list, most confident first: a proposal and a YOLO mask over the
    same object (mask IoU >= ``overlap_iou``) are kept once, the more confident (a YOLO
    mask wins a tie)."""
    iou = mask_iou([m for _, m in proposals], [m for *_, m in found])       # (P, F)
    stronger = np.array([s >= objectness for _, s, _, _ in found], bool)     # (F,)
    same = iou >= overlap_iou
    kept_found = [f for f, dropped in zip(found, (same & ~stronger[None, :]).any(axis=0), strict=True)
                  if not dropped]
    kept_proposals = [(0, objectness, box, mask) for (box, mask), dropped
                      in zip(proposals, (same & stronger[None, :]).any(axis=1), strict=True) if not dropped]
    return sorted(kept_found + kept_proposals, key=lambda f: -f[1])

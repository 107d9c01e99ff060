"""Instance masks <-> YOLO segmentation labels.

A YOLO-seg label line is ``class x1 y1 x2 y2 ...``: one polygon, coordinates normalised
by the image width and height. A mask split in pieces by an occluder becomes one polygon
through ultralytics' own ``merge_multi_segment`` (thin bridges between the pieces, as its
COCO converter does). Polygons have no holes: an O-ring's label covers its hole.
"""

from __future__ import annotations

import cv2
import numpy as np


def mask_polygon(mask: np.ndarray, min_area: float = 2.0) -> np.ndarray | None:
    """The (N, 2) pixel polygon (x, y) outlining ``mask`` (H, W bool), None when empty."""
    contours, _ = cv2.findContours(mask.astype(np.uint8), cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)
    pieces = []
    for contour in contours:
        if cv2.contourArea(contour) < min_area or len(contour) < 3:
            continue
        simple = cv2.approxPolyDP(contour, 0.7, closed=True).reshape(-1, 2)
        if len(simple) >= 3:
            pieces.append(simple.astype(np.float64))
    if not pieces:
        return None
    if len(pieces) == 1:
        return pieces[0]
    from pipeline.vision.offline import offline_ultralytics

    offline_ultralytics()   # before ultralytics is first imported (it checks the network on import)
    from ultralytics.data.converter import merge_multi_segment

    pieces.sort(key=lambda c: -cv2.contourArea(c.astype(np.float32)))
    return np.concatenate(merge_multi_segment([c.reshape(-1).tolist() for c in pieces]), axis=0)


def yolo_line(class_id: int, polygon: np.ndarray, width: int, height: int) -> str:
    """One label line; pixel-edge coordinates (x + 0.5 for the pixel's centre) normalised."""
    xy = (polygon + 0.5) / np.array([width, height])
    xy = np.clip(xy, 0.0, 1.0)
    return " ".join([str(class_id), *(f"{v:.5f}" for v in xy.reshape(-1))])


def polygon_mask(line: str, width: int, height: int) -> tuple[int, np.ndarray]:
    """The class id and (H, W) bool mask a label line describes (the inverse of yolo_line)."""
    values = line.split()
    xy = np.array(values[1:], dtype=np.float64).reshape(-1, 2) * np.array([width, height]) - 0.5
    mask = np.zeros((height, width), np.uint8)
    cv2.fillPoly(mask, [np.round(xy * 16).astype(np.int32)], 1, shift=4)
    return int(values[0]), mask.astype(bool)


def filled(mask: np.ndarray) -> np.ndarray:
    """``mask`` with its holes filled (what a hole-free polygon can describe)."""
    contours, _ = cv2.findContours(mask.astype(np.uint8), cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)
    out = np.zeros(mask.shape, np.uint8)
    cv2.drawContours(out, contours, -1, 1, thickness=cv2.FILLED)
    return out.astype(bool)

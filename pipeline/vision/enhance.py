"""Vision enhancement (the paper's annotated image for the planner): every detected object
gets a text label with its name, placed on the background and joined to the object's
centre by an arrow.

Placement is a scanning-circle search: for each object, circles of growing radius around
its centre are scanned at evenly spaced angles, and the label goes to the first position
whose box lies inside the image and covers no object mask (grown by ``margin``) and no
label placed before. An integral image makes each test O(1). When no free position
exists within ``max_radius`` the label is left out (and reported), never drawn over an
object.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

FONT = cv2.FONT_HERSHEY_SIMPLEX


@dataclass(frozen=True)
class Label:
    """A placed label: ``box`` = (x0, y0, x1, y1) in pixels (exclusive ends); ``anchor`` =
    (x, y) the object point its arrow ends at."""

    text: str
    box: tuple[int, int, int, int]
    anchor: tuple[int, int]


def object_anchor(mask: np.ndarray) -> tuple[int, int]:
    """The point deepest inside ``mask`` (its centre for a convex blob; on the ring, not in
    the hole, for an O-ring)."""
    distance = cv2.distanceTransform(np.pad(mask.astype(np.uint8), 1), cv2.DIST_L2, 3)[1:-1, 1:-1]
    y, x = np.unravel_index(int(np.argmax(distance)), distance.shape)
    return int(x), int(y)


def _text_box(text: str, scale: float, thickness: int, pad: int) -> tuple[int, int]:
    (w, h), baseline = cv2.getTextSize(text, FONT, scale, thickness)
    return w + 2 * pad, h + baseline + 2 * pad


def place_labels(masks: list[np.ndarray], texts: list[str], scale: float = 0.4, thickness: int = 1,
                 margin: int = 2, pad: int = 2, radius_step: int = 6, angles: int = 24,
                 max_radius: int | None = None) -> tuple[list[Label], list[str]]:
    """Labels for objects ``masks[k]`` (each (H, W) bool) named ``texts[k]``; returns the
    placed labels and the texts that found no free place."""
    if not masks:
        return [], []
    height, width = masks[0].shape
    occupied = np.any(np.stack(masks), axis=0).astype(np.uint8)
    if margin:
        occupied = cv2.dilate(occupied, np.ones((2 * margin + 1, 2 * margin + 1), np.uint8))
    max_radius = max_radius or int(np.hypot(height, width))
    placed, missing = [], []
    for mask, text in zip(masks, texts, strict=True):
        if not mask.any():
            missing.append(text)
            continue
        integral = cv2.integral(occupied)            # (H + 1, W + 1)
        box_w, box_h = _text_box(text, scale, thickness, pad)
        cx, cy = object_anchor(mask)
        spot = None
        for radius in range(0, max_radius, radius_step):
            steps = 1 if radius == 0 else angles
            for a in np.linspace(0, 2 * np.pi, steps, endpoint=False):
                x0 = int(round(cx + radius * np.cos(a) - box_w / 2))
                y0 = int(round(cy + radius * np.sin(a) - box_h / 2))
                x1, y1 = x0 + box_w, y0 + box_h
                if x0 < 0 or y0 < 0 or x1 > width or y1 > height:
                    continue
                if integral[y1, x1] - integral[y0, x1] - integral[y1, x0] + integral[y0, x0] == 0:
                    spot = (x0, y0, x1, y1)
                    break
            if spot:
                break
        if spot is None:
            missing.append(text)
            continue
        placed.append(Label(text, spot, (cx, cy)))
        occupied[spot[1]:spot[3], spot[0]:spot[2]] = 1
    return placed, missing


def draw_labels(image: np.ndarray, labels: list[Label], scale: float = 0.4, thickness: int = 1,
                pad: int = 2) -> np.ndarray:
    """A copy of ``image`` (H, W, 3 uint8, BGR) with each label: a white box with black
    text and a red arrow from the box's nearest edge point to the object."""
    out = image.copy()
    for label in labels:
        x0, y0, x1, y1 = label.box
        start = (int(np.clip(label.anchor[0], x0, x1 - 1)), int(np.clip(label.anchor[1], y0, y1 - 1)))
        if start != label.anchor:
            cv2.arrowedLine(out, start, label.anchor, (0, 0, 230), 1, cv2.LINE_AA, tipLength=0.15)
        cv2.rectangle(out, (x0, y0), (x1 - 1, y1 - 1), (255, 255, 255), cv2.FILLED)
        cv2.rectangle(out, (x0, y0), (x1 - 1, y1 - 1), (0, 0, 230), 1)
        (_, h), baseline = cv2.getTextSize(label.text, FONT, scale, thickness)
        cv2.putText(out, label.text, (x0 + pad, y0 + pad + h), FONT, scale, (0, 0, 0), thickness, cv2.LINE_AA)
    return out


def enhance(image: np.ndarray, masks: list[np.ndarray], names: list[str]) -> tuple[np.ndarray, list[Label], list[str]]:
    """The vision-enhanced image of ``image`` with objects ``masks`` named ``names``; also
    the labels and the names left unlabelled."""
    labels, missing = place_labels(masks, names)
    return draw_labels(image, labels), labels, missing

"""Perceive: one RGB-D picture from the scene camera, turned into labelled object masks.

Two sources behind one result type, :class:`Percept`:

- ``ground_truth``: the simulator's segmentation (what the detector would ideally say);
- ``detector``: the trained YOLO11-seg net of the detector stage (classes and masks).

Either way ``Percept.truth`` names the simulated object under the mask (the object index
with most pixels in it, or None): the planner never reads it, the scoring does.
"""

from __future__ import annotations

from collections.abc import Collection
from dataclasses import dataclass

import numpy as np


@dataclass
class Observation:
    """One picture of the scene camera. ``segmentation`` holds, per pixel, the object index
    of the scene object seen there or -1 (tray, floor, robot)."""

    rgb: np.ndarray           # (H, W, 3) uint8, RGB
    depth_m: np.ndarray       # (H, W) float32, distance along the optical axis; 0 where nothing
    intrinsic: np.ndarray     # (3, 3) OpenCV
    cam2world: np.ndarray     # (4, 4) OpenCV camera axes -> world
    segmentation: np.ndarray  # (H, W) int32

    def points(self) -> np.ndarray:
        """(H, W, 3) world coordinates of every pixel (metres)."""
        return world_points(self.depth_m, self.intrinsic, self.cam2world)


@dataclass
class Percept:
    """One perceived object: class ``name``, unique display ``label`` (the name, or
    ``name 2``, ``name 3`` for repeats), (H, W) bool ``mask``, ``confidence`` and the
    simulated object under it (``truth``, for scoring only)."""

    name: str
    label: str
    mask: np.ndarray
    confidence: float
    truth: int | None


def world_points(depth_m: np.ndarray, intrinsic: np.ndarray, cam2world: np.ndarray) -> np.ndarray:
    """Back-project a depth image: pixel (i, j) centred at (j + 0.5, i + 0.5) at depth d
    is ``cam2world @ (d K^-1 [u, v, 1])``. Returns (H, W, 3)."""
    height, width = depth_m.shape
    v, u = np.mgrid[0:height, 0:width].astype(np.float32)
    fx, fy, cx, cy = intrinsic[0, 0], intrinsic[1, 1], intrinsic[0, 2], intrinsic[1, 2]
    camera = np.stack([(u + 0.5 - cx) / fx * depth_m, (v + 0.5 - cy) / fy * depth_m, depth_m], axis=-1)
    return camera @ cam2world[:3, :3].T + cam2world[:3, 3]


def _labels(names: list[str]) -> list[str]:
    seen: dict[str, int] = {}
    labels = []
    for name in names:
        seen[name] = seen.get(name, 0) + 1
        labels.append(name if seen[name] == 1 else f"{name} {seen[name]}")
    return labels


def _truth(mask: np.ndarray, segmentation: np.ndarray) -> int | None:
    under = segmentation[mask]
    under = under[under >= 0]
    if not under.size:
        return None
    values, counts = np.unique(under, return_counts=True)
    return int(values[np.argmax(counts)])


def ground_truth_percepts(observation: Observation, names: list[str], min_pixels: int) -> list[Percept]:
    """One percept per scene object with at least ``min_pixels`` visible pixels."""
    seg = observation.segmentation
    found = [(int(k), seg == k) for k in np.unique(seg) if k >= 0]
    found = [(k, m) for k, m in found if m.sum() >= min_pixels]
    labels = _labels([names[k] for k, _ in found])
    return [Percept(names[k], label, mask, 1.0, k) for (k, mask), label in zip(found, labels, strict=True)]


def detector_percepts(observation: Observation, detector, conf: float, min_pixels: int, target: str | None = None,
                      target_conf: float | None = None, classes: Collection[str] | None = None) -> list[Percept]:
    """The detector's masks (``detector`` is a :class:`pipeline.vision.detector.Detector`)
    at confidence ``conf`` or more, most confident first; a mask mostly inside a more
    confident one is dropped (the same object seen twice). ``classes``: the only names the
    detector may give (the product prior; None: any of its classes).

    Target-aware (``target`` and ``target_conf`` given): when no kept mask is of the
    ``target`` class, its most confident mask down to ``target_conf`` is kept too, and
    replaces the kept masks it mostly covers (the same object, taken for another class)."""
    floor = conf if target is None or target_conf is None else min(conf, target_conf)
    detections = sorted(detector.detect(observation.rgb[..., ::-1].copy(), conf=floor,
                                        depth_mm=observation.depth_m * 1000.0, classes=classes),
                        key=lambda d: -d.confidence)
    kept = []
    for d in detections:
        area = int(d.mask.sum())
        if d.confidence < conf or area < min_pixels or any((d.mask & k.mask).sum() > 0.5 * area for k in kept):
            continue
        kept.append(d)
    if target is not None and target_conf is not None and not any(d.name == target for d in kept):
        weak = next((d for d in detections if d.name == target and d.mask.sum() >= min_pixels), None)
        if weak is not None:
            area = int(weak.mask.sum())
            kept = [k for k in kept if (weak.mask & k.mask).sum() <= 0.5 * min(area, int(k.mask.sum()))] + [weak]
    labels = _labels([d.name for d in kept])
    return [Percept(d.name, label, d.mask, d.confidence, _truth(d.mask, observation.segmentation))
            for d, label in zip(kept, labels, strict=True)]


def target_seen(observation: Observation, percepts: list[Percept], target: str, copies: list[int],
                min_pixels: int) -> tuple[bool, bool]:
    """``(visible, found)`` for the ``target`` class whose scene objects are ``copies``: a
    copy shows at least ``min_pixels`` pixels in the simulator's segmentation of the frame;
    a percept named ``target`` lies over a visible copy. Target recall is found / visible."""
    visible = objects_in_view(observation, min_pixels) & set(copies)
    return bool(visible), any(p.name == target and p.truth in visible for p in percepts)


def objects_in_view(observation: Observation, min_pixels: int) -> set[int]:
    """The scene objects showing at least ``min_pixels`` pixels in the simulator's
    segmentation of the frame."""
    ids, counts = np.unique(observation.segmentation, return_counts=True)
    return {int(k) for k, n in zip(ids, counts, strict=True) if k >= 0 and n >= min_pixels}

"""Mask mAP of any detector on labelled views, at the camera's native resolution.

Both detector designs (one-stage YOLO11-seg, and class-agnostic masks named by the part
classifier) are scored by this one function, so their figures compare like for like:
predicted masks against the views' true masks (the scenes' instance maps under the YOLO
labels' rule, holes filled), matched and averaged by ultralytics' own routines
(``BaseValidator.match_predictions``: a detection, most confident first, claims the unclaimed
true mask of its class it overlaps most, at each IoU threshold 0.50:0.05:0.95;
``ap_per_class``: COCO-style interpolated AP per class present in the truth).
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from types import SimpleNamespace
from typing import TYPE_CHECKING

import numpy as np

from pipeline.vision.offline import offline_ultralytics

if TYPE_CHECKING:
    from pipeline.vision.crops import LabelledView

IOU_THRESHOLDS = np.linspace(0.5, 0.95, 10)


def mask_iou(truth: list[np.ndarray], predicted: list[np.ndarray]) -> np.ndarray:
    """(len(truth), len(predicted)) IoU of (H, W) bool masks. Only pairs whose bounding boxes
    meet are intersected, over their common box (a view's few hundred detections overlap
    a true mask's few neighbours); a mask given twice (one mask under several classes) is
    measured once."""
    out = np.zeros((len(truth), len(predicted)))
    if not truth or not predicted:
        return out
    unique: dict[int, int] = {}
    for m in predicted:
        unique.setdefault(id(m), len(unique))
    masks = list({id(m): m for m in predicted}.values())
    t_box, t_area = _boxes(truth)                 # (M, 4) y0, y1, x0, x1 (exclusive ends), (M,)
    p_box, p_area = _boxes(masks)                 # (U, 4), (U,)
    y0 = np.maximum(t_box[:, None, 0], p_box[None, :, 0])
    y1 = np.minimum(t_box[:, None, 1], p_box[None, :, 1])
    x0 = np.maximum(t_box[:, None, 2], p_box[None, :, 2])
    x1 = np.minimum(t_box[:, None, 3], p_box[None, :, 3])
    iou = np.zeros((len(truth), len(masks)))
    for i, j in zip(*np.nonzero((y1 > y0) & (x1 > x0)), strict=True):
        a, b, c, d = y0[i, j], y1[i, j], x0[i, j], x1[i, j]
        inter = np.count_nonzero(truth[i][a:b, c:d] & masks[j][a:b, c:d])
        iou[i, j] = inter / max(t_area[i] + p_area[j] - inter, 1)
    return iou[:, [unique[id(m)] for m in predicted]]


def _boxes(masks: list[np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
    """Each (H, W) bool mask's bounding box (y0, y1, x0, x1; ends exclusive; an empty mask
    an empty box) and its area."""
    boxes = np.zeros((len(masks), 4), np.int64)
    areas = np.zeros(len(masks), np.int64)
    for k, m in enumerate(masks):
        rows, cols = np.flatnonzero(m.any(axis=1)), np.flatnonzero(m.any(axis=0))
        if len(rows):
            boxes[k] = rows[0], rows[-1] + 1, cols[0], cols[-1] + 1
            areas[k] = np.count_nonzero(m)
    return boxes, areas


def score_views(views: list["LabelledView"], detect: Callable[[LabelledView], list], classes: list[str],
                small: set[str] = frozenset(), confusion_dir: Path | None = None) -> dict:
    """Mask mAP50 and mAP50-95 over ``views``, per class present in the truth, and the mean
    mask mAP50 over the classes named in ``small`` (None when none is present).

    ``detect(view)`` returns the view's detections (objects with ``name``, ``confidence``
    and an (H, W) bool ``mask``), ideally at a low confidence floor (AP integrates over
    confidence). ``confusion_dir``: ultralytics' confusion-matrix plot (normalised by true
    class, a background row and column) at IoU 0.5 and confidence 0.25 is drawn there."""
    offline_ultralytics()
    import torch
    from ultralytics.engine.validator import BaseValidator
    from ultralytics.utils.metrics import ConfusionMatrix, ap_per_class

    index = {name: k for k, name in enumerate(classes)}
    thresholds = SimpleNamespace(iouv=torch.from_numpy(IOU_THRESHOLDS))   # what match_predictions reads of self
    confusion = ConfusionMatrix(names=dict(enumerate(classes)))
    correct, confidences, predicted, truth = [], [], [], []
    for view in views:
        detections = sorted((d for d in detect(view) if d.name in index), key=lambda d: -d.confidence)
        true_classes = np.array([index[n] for n in view.names], np.int64)
        pred_classes = np.array([index[d.name] for d in detections], np.int64)
        iou = mask_iou(view.masks, [d.mask for d in detections])
        correct.append(BaseValidator.match_predictions(thresholds, torch.from_numpy(pred_classes),
                                                       torch.from_numpy(true_classes), torch.from_numpy(iou)).numpy())
        confidences.append(np.array([d.confidence for d in detections], np.float64))
        predicted.append(pred_classes)
        truth.append(true_classes)
        _confuse(confusion.matrix, iou, true_classes, pred_classes, confidences[-1], len(classes))
    true_all = np.concatenate(truth) if truth else np.zeros(0, np.int64)
    if not len(true_all):
        return {"mask_map50": None, "mask_map50_95": None, "small_mask_map50": None, "small_classes": [],
                "classes_scored": 0, "views": len(views), "instances": 0, "per_class": {}}
    results = ap_per_class(np.concatenate(correct), np.concatenate(confidences), np.concatenate(predicted), true_all)
    ap, present = results[5], results[6]   # (classes present, 10), their indices
    per_class = {classes[int(c)]: {"mask_map50": round(float(ap[k, 0]), 4),
                                   "mask_map50_95": round(float(ap[k].mean()), 4),
                                   "instances": int((true_all == c).sum())} for k, c in enumerate(present)}
    small_scores = [v["mask_map50"] for name, v in per_class.items() if name in small]
    if confusion_dir is not None:
        confusion_dir.mkdir(parents=True, exist_ok=True)
        confusion.plot(normalize=True, save_dir=confusion_dir)
    return {
        "mask_map50": round(float(ap[:, 0].mean()), 4), "mask_map50_95": round(float(ap.mean()), 4),
        "small_mask_map50": round(float(np.mean(small_scores)), 4) if small_scores else None,
        "small_classes": sorted(name for name in per_class if name in small),
        "classes_scored": len(per_class), "views": len(views), "instances": int(len(true_all)),
        "per_class": per_class,
    }


def _confuse(matrix: np.ndarray, iou: np.ndarray, true_classes: np.ndarray, pred_classes: np.ndarray,
             confidences: np.ndarray, background: int, conf: float = 0.25, threshold: float = 0.5) -> None:
    """Add one view to a [predicted, true] confusion matrix: each true mask goes to the class
    of the most-overlapping detection (IoU >= ``threshold``, confidence >= ``conf``) or to
    the background row; a detection that overlaps no true mask goes to the background column."""
    kept = confidences >= conf
    iou = np.where(kept[None, :], iou, 0.0)
    for t, c in enumerate(true_classes):
        j = int(iou[t].argmax()) if iou.shape[1] else -1
        matrix[pred_classes[j] if j >= 0 and iou[t, j] >= threshold else background, c] += 1
    for j in np.flatnonzero(kept):
        if not (iou[:, j] >= threshold).any():
            matrix[pred_classes[j], background] += 1

"""Mask mAP on hand-worked views."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pytest

from pipeline.vision.crops import LabelledView
from pipeline.vision.mask_scoring import mask_iou, score_views


@dataclass
class Found:
    name: str
    confidence: float
    mask: np.ndarray


def _box(x0, y0, x1, y1, shape=(40, 60)):
    mask = np.zeros(shape, bool)
    mask[y0:y1, x0:x1] = True
    return mask


A, B = _box(0, 0, 10, 10), _box(30, 20, 50, 40)
VIEW = LabelledView(np.zeros((40, 60, 3), np.uint8), np.zeros((40, 60), np.uint16), ["Ball", "Nut"], [A, B])


def test_mask_iou_of_boxes():
    iou = mask_iou([A, B], [_box(0, 0, 10, 5), B])
    assert iou[0, 0] == pytest.approx(0.5) and iou[1, 1] == pytest.approx(1.0) and iou[0, 1] == 0.0


def test_mask_iou_equals_the_dense_computation_on_random_masks():
    rng = np.random.default_rng(0)

    def blob():
        m = np.zeros((48, 64), bool)
        y, x = rng.integers(0, 48), rng.integers(0, 64)
        m[y:y + rng.integers(1, 20), x:x + rng.integers(1, 20)] = True
        return m & (rng.random((48, 64)) < 0.8)

    truth = [blob() for _ in range(6)] + [np.zeros((48, 64), bool)]
    shared = blob()
    predicted = [blob() for _ in range(10)] + [shared, shared, np.zeros((48, 64), bool)]   # one mask, two classes
    t = np.stack(truth).reshape(len(truth), -1).astype(float)
    p = np.stack(predicted).reshape(len(predicted), -1).astype(float)
    inter = t @ p.T
    dense = inter / np.maximum(t.sum(1)[:, None] + p.sum(1)[None, :] - inter, 1)
    assert np.allclose(mask_iou(truth, predicted), dense)


def test_perfect_detections_score_one_and_a_miss_scores_its_class_zero():
    perfect = score_views([VIEW], lambda v: [Found("Ball", 0.9, A), Found("Nut", 0.8, B)], ["Ball", "Nut"])
    assert perfect["mask_map50"] == pytest.approx(1.0, abs=0.01) and perfect["classes_scored"] == 2
    wrong = score_views([VIEW], lambda v: [Found("Ball", 0.9, A), Found("Ball", 0.8, B)], ["Ball", "Nut"],
                        small={"Nut"})
    assert wrong["per_class"]["Ball"]["mask_map50"] == pytest.approx(1.0, abs=0.01)
    assert wrong["per_class"]["Nut"]["mask_map50"] == 0.0 and wrong["small_mask_map50"] == 0.0
    assert wrong["mask_map50"] == pytest.approx(0.5, abs=0.01)


def test_a_half_overlap_counts_at_iou_050_only():
    half = score_views([VIEW], lambda v: [Found("Ball", 0.9, _box(0, 0, 10, 5)), Found("Nut", 0.8, B)],
                       ["Ball", "Nut"])
    ball = half["per_class"]["Ball"]
    assert ball["mask_map50"] == pytest.approx(1.0, abs=0.01)       # IoU 0.5 passes the 0.50 threshold ...
    assert ball["mask_map50_95"] == pytest.approx(0.1, abs=0.01)    # ... and none of the nine above it


def test_a_confident_false_alarm_ranks_below_the_truth_and_costs_precision():
    alarm = _box(15, 0, 25, 10)
    scores = score_views([VIEW], lambda v: [Found("Ball", 0.95, alarm), Found("Ball", 0.6, A), Found("Nut", 0.8, B)],
                         ["Ball", "Nut"])
    assert 0.4 < scores["per_class"]["Ball"]["mask_map50"] < 0.8     # found at precision 1/2


def test_the_confusion_matrix_counts_true_masks_by_the_class_they_were_taken_for(tmp_path):
    from pipeline.vision import mask_scoring

    matrix = np.zeros((3, 3))
    iou = mask_iou([A, B], [A, B, _box(15, 0, 25, 10)])
    mask_scoring._confuse(matrix, iou, np.array([0, 1]), np.array([0, 0, 1]), np.array([0.9, 0.8, 0.7]), 2)
    assert matrix[0, 0] == 1 and matrix[0, 1] == 1        # the ball as a ball, the nut taken for a ball
    assert matrix[1, 2] == 1 and matrix.sum() == 3        # a nut where nothing lies: background
    score_views([VIEW], lambda v: [Found("Ball", 0.9, A)], ["Ball", "Nut"], confusion_dir=tmp_path)
    assert (tmp_path / "confusion_matrix_normalized.png").is_file()

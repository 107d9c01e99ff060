"""Mask -> YOLO polygon round trips, and label placement that never covers an object."""

from __future__ import annotations

import cv2
import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from pipeline.vision.enhance import draw_labels, object_anchor, place_labels
from pipeline.vision.labels import filled, mask_polygon, polygon_mask, yolo_line

W, H = 160, 120


def _iou(a, b):
    return (a & b).sum() / (a | b).sum()


def _round_trip(mask):
    line = yolo_line(4, mask_polygon(mask), W, H)
    class_id, back = polygon_mask(line, W, H)
    assert class_id == 4
    return back


def test_a_blob_round_trips_through_a_yolo_polygon():
    mask = np.zeros((H, W), np.uint8)
    cv2.ellipse(mask, (70, 60), (30, 18), 25, 0, 360, 1, -1)
    mask = mask.astype(bool)
    assert _iou(_round_trip(mask), mask) > 0.93


def test_an_occluded_object_in_two_pieces_is_one_bridged_polygon():
    mask = np.zeros((H, W), bool)
    mask[40:70, 20:60] = True
    mask[40:70, 90:140] = True                   # the same object, cut by an occluder
    back = _round_trip(mask)
    assert back[55, 30] and back[55, 120]        # both pieces are covered
    assert _iou(back, mask) > 0.85


def test_a_ring_polygon_matches_the_mask_with_its_hole_filled():
    mask = np.zeros((H, W), np.uint8)
    cv2.circle(mask, (80, 60), 30, 1, -1)
    cv2.circle(mask, (80, 60), 15, 0, -1)
    mask = mask.astype(bool)
    assert _iou(_round_trip(mask), filled(mask)) > 0.93
    assert object_anchor(mask) != (80, 60) and mask[object_anchor(mask)[::-1]]   # the anchor is on the ring


def test_an_empty_mask_has_no_polygon():
    assert mask_polygon(np.zeros((H, W), bool)) is None


@settings(max_examples=40, deadline=None)
@given(st.lists(st.tuples(st.integers(0, 600), st.integers(0, 440), st.integers(6, 70), st.integers(6, 70)),
                min_size=1, max_size=14))
def test_labels_never_cover_an_object_or_each_other(rects):
    masks = []
    for x, y, w, h in rects:
        m = np.zeros((480, 640), bool)
        m[y:y + h, x:x + w] = True
        masks.append(m)
    names = [f"Object_{k}_Name" for k in range(len(masks))]
    labels, missing = place_labels(masks, names)
    assert len(labels) + len(missing) == len(masks)
    union = np.any(np.stack(masks), axis=0)
    for k, label in enumerate(labels):
        x0, y0, x1, y1 = label.box
        assert 0 <= x0 < x1 <= 640 and 0 <= y0 < y1 <= 480
        assert not union[y0:y1, x0:x1].any()
        for other in labels[k + 1:]:
            a0, b0, a1, b1 = other.box
            assert x1 <= a0 or a1 <= x0 or y1 <= b0 or b1 <= y0
    image = draw_labels(np.zeros((480, 640, 3), np.uint8), labels)
    assert image.shape == (480, 640, 3)


def test_a_label_goes_to_the_free_side_of_a_crowded_image():
    left = np.zeros((H, W), bool)
    left[:, :110] = True                         # everything but a strip on the right is covered
    (label,), missing = place_labels([left], ["Nut"], scale=0.3)
    assert missing == [] and label.box[0] >= 110

"""Object crops: window, channels, scale, and the split reader's errors."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from pipeline.vision.crops import CropError, object_crop, split_views, view_crops
from pipeline.vision.labels import mask_polygon, yolo_line


def _disc(centre, radius, shape=(120, 160)):
    mask = np.zeros(shape, np.uint8)
    cv2.circle(mask, centre, radius, 1, -1)
    return mask.astype(bool)


def test_a_crop_centres_the_object_with_its_mask_relief_and_scale():
    image = np.zeros((120, 160, 3), np.uint8)
    mask = _disc((100, 40), 8)
    image[mask] = (10, 200, 30)                               # B, G, R
    depth = np.full((120, 160), 400.0, np.float32)
    depth[mask] = 380.0                                       # 20 mm above the floor around it
    crop, scale = object_crop(image, depth, mask, size=32)
    assert crop.shape == (5, 32, 32) and crop.dtype == np.float32
    centre = crop[:, 16, 16]
    assert np.allclose(centre[:3], np.array([10, 200, 30]) / 255.0, atol=0.02)
    assert centre[3] == pytest.approx(1.0) and crop[3, 0, 0] == pytest.approx(0.0)
    # relief: 0 on the object (its own median), the floor 20 mm below it = -1 unit
    assert centre[4] == pytest.approx(0.0) and crop[4, 0, 0] == pytest.approx(-1.0)
    side = 17 * 1.25 + 6                                      # the disc's box is 17 px
    assert scale == pytest.approx(np.log(side / 32.0))


def test_a_crop_keeps_the_size_in_its_scale_not_in_its_pixels():
    image = np.full((120, 160, 3), 90, np.uint8)
    depth = np.full((120, 160), 400.0, np.float32)
    small, s_small = object_crop(image, depth, _disc((80, 60), 10), size=32)
    large, s_large = object_crop(image, depth, _disc((80, 60), 21), size=32)
    for crop, box in ((small, 21), (large, 43)):              # the disc spans box / side of the crop ...
        width = (crop[3, 16] > 0.5).sum() / 32
        assert width == pytest.approx(box / (box * 1.25 + 6), abs=0.05)
    assert s_large - s_small == pytest.approx(np.log((43 * 1.25 + 6) / (21 * 1.25 + 6)))   # ... its size in the scale


def _dataset(root, lines):
    (root / "yolo" / "images" / "test").mkdir(parents=True)
    (root / "yolo" / "labels" / "test").mkdir(parents=True)
    (root / "depth").mkdir()
    cv2.imwrite(str(root / "yolo" / "images" / "test" / "scene_0000_v0.png"), np.zeros((120, 160, 3), np.uint8))
    cv2.imwrite(str(root / "depth" / "scene_0000_v0.png"), np.full((120, 160), 400, np.uint16))
    (root / "yolo" / "labels" / "test" / "scene_0000_v0.txt").write_text("\n".join(lines) + "\n")


def test_the_split_reader_gives_the_labels_masks_and_crops(tmp_path):
    mask = _disc((50, 50), 10)
    _dataset(tmp_path, [yolo_line(1, mask_polygon(mask), 160, 120)])
    [view] = split_views(tmp_path / "yolo", "test", ["Beaker", "Steel_Ball"])
    assert view.names == ["Steel_Ball"] and view.depth_mm.dtype == np.uint16
    assert (view.masks[0] & mask).sum() / (view.masks[0] | mask).sum() > 0.9
    crops = view_crops([view], ["Beaker", "Steel_Ball"], size=16)
    assert len(crops) == 1 and crops.labels.tolist() == [1] and crops.images.shape == (1, 5, 16, 16)


def test_a_label_of_an_unknown_class_names_the_file_and_line(tmp_path):
    mask = _disc((50, 50), 10)
    _dataset(tmp_path, [yolo_line(0, mask_polygon(mask), 160, 120), yolo_line(7, mask_polygon(mask), 160, 120)])
    with pytest.raises(CropError, match=r"scene_0000_v0\.txt:2: not a YOLO-seg label of the 2 classes"):
        split_views(tmp_path / "yolo", "test", ["Beaker", "Steel_Ball"])


def test_a_view_without_its_depth_is_a_clear_error(tmp_path):
    _dataset(tmp_path, [])
    (tmp_path / "depth" / "scene_0000_v0.png").unlink()
    with pytest.raises(CropError, match="depth.*run `dvc repro scenes`"):
        split_views(tmp_path / "yolo", "test", ["Beaker"])


def test_first_stage_masks_take_the_class_of_the_true_mask_they_overlap(tmp_path):
    from pipeline.vision.crops import joined, matched_crops

    ball, nut = _disc((40, 40), 10), _disc((110, 70), 12)
    _dataset(tmp_path, [yolo_line(0, mask_polygon(ball), 160, 120), yolo_line(1, mask_polygon(nut), 160, 120)])
    views = split_views(tmp_path / "yolo", "test", ["Ball", "Nut"])
    shifted = np.roll(nut, 3, axis=1)                         # IoU with the nut about 0.8: kept, a nut
    stray = _disc((40, 100), 8)                               # over nothing: left out
    crops = matched_crops(views, lambda v: [shifted, stray], ["Ball", "Nut"], size=16, min_iou=0.5)
    assert crops.labels.tolist() == [1]
    both = joined(view_crops(views, ["Ball", "Nut"], size=16), crops)
    assert both.labels.tolist() == [0, 1, 1] and both.images.shape == (3, 5, 16, 16)

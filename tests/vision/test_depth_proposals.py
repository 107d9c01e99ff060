"""Object masks from depth alone: a tilted tray floor, blocks standing on it, a ring, a
block lying on a block, rendered as a pinhole camera sees them (whole millimetres, as the
scenes stage stores depth)."""

import numpy as np
import pytest

from pipeline.params.vision import DepthProposalParams
from pipeline.vision.depth_proposals import depth_proposals, floor_height, with_proposals

H, W, F = 240, 320, 260.0          # px; focal length px
FLOOR_MM, TILT = 370.0, np.deg2rad(6)
PARAMS = DepthProposalParams(enabled=True, floor_tolerance_mm=1.0, min_height_mm=1.0, jump_mm=3.0, close_px=3,
                             min_pixels=20, objectness=0.5, overlap_iou=0.5)


def _scene(tops: dict[str, tuple[np.ndarray, float]], wall_px: int = 12, rounded: bool = True) -> np.ndarray:
    """Depth (mm) of a floor plane ``FLOOR_MM`` from the camera, tilted by ``TILT``, with a
    tray wall ``wall_px`` wide at the border, 40 mm high, and flat tops parallel to the
    floor: name -> (region mask, height mm), later names over earlier ones."""
    v, u = np.mgrid[0:H, 0:W].astype(np.float64)
    normal_dot_ray = np.cos(TILT) + np.sin(TILT) * (v - H / 2) / F      # n . (x/F, y/F, 1)
    heights = np.zeros((H, W))
    wall = np.zeros((H, W), bool)
    wall[:wall_px], wall[-wall_px:], wall[:, :wall_px], wall[:, -wall_px:] = True, True, True, True
    heights[wall] = 40.0
    for region, height in tops.values():
        heights[region] = height
    depth = (FLOOR_MM - heights) / normal_dot_ray
    return np.round(depth) if rounded else depth


def _box(y0, y1, x0, x1) -> np.ndarray:
    mask = np.zeros((H, W), bool)
    mask[y0:y1, x0:x1] = True
    return mask


def _ring(cy, cx, inner, outer) -> np.ndarray:
    v, u = np.mgrid[0:H, 0:W]
    r = np.hypot(v - cy, u - cx)
    return (r >= inner) & (r <= outer)


def _iou(a, b) -> float:
    return (a & b).sum() / (a | b).sum()


def test_the_floor_of_a_tilted_view_is_at_height_zero_and_a_block_at_its_height():
    block = _box(100, 140, 150, 200)
    height = floor_height(_scene({"block": (block, 12.0)}, rounded=False), tolerance_mm=1.0)
    floor = ~block & ~_box(0, 12, 0, W) & ~_box(H - 12, H, 0, W) & ~_box(0, H, 0, 12) & ~_box(0, H, W - 12, W)
    assert np.abs(height[floor]).max() < 0.05
    assert np.allclose(height[block], 12.0, atol=0.3)     # along the optical axis: 12 / (n . ray)


def test_blocks_a_ring_and_a_block_on_a_block_are_each_one_proposal_and_the_walls_none():
    objects = {
        "plate": (_box(40, 120, 40, 160), 8.0),
        "block on the plate": (_box(60, 90, 60, 100), 20.0),   # 12 mm above the plate: a jump all round
        "block": (_box(150, 200, 200, 260), 15.0),
        "ring": (_ring(180, 90, 9, 14), 2.0),                  # an O-ring's 2 mm cord, lying flat
        "ball": (_ring(60, 250, 0, 5), 6.0),                   # 11 px across
    }
    proposals = depth_proposals(_scene(objects), PARAMS)
    truth = {name: region for name, (region, _) in objects.items()}
    truth["plate"] = truth["plate"] & ~truth["block on the plate"]     # what the camera sees of it
    truth["ring"] = _ring(180, 90, 0, 14)                             # holes filled, as the YOLO labels'
    assert len(proposals) == len(truth)
    for name, region in truth.items():
        best = max(_iou(region, mask) for _, mask in proposals)
        assert best > 0.8, name
    for (x0, y0, x1, y1), mask in proposals:
        rows, cols = np.nonzero(mask)
        assert (x0, y0, x1, y1) == (cols.min(), rows.min(), cols.max() + 1, rows.max() + 1)


def test_an_empty_tray_and_specks_give_no_proposal():
    assert depth_proposals(_scene({}), PARAMS) == []
    assert depth_proposals(_scene({"speck": (_box(100, 103, 100, 104), 5.0)}), PARAMS) == []   # 12 px < 20


def test_a_proposal_is_the_same_frame_after_frame():
    scene = _scene({"block": (_box(100, 140, 150, 200), 12.0)})
    first, second = depth_proposals(scene, PARAMS), depth_proposals(scene, PARAMS)
    assert [b for b, _ in first] == [b for b, _ in second]
    assert np.array_equal(floor_height(scene, 1.0), floor_height(scene, 1.0))   # the RANSAC draws are seeded


@pytest.mark.parametrize(("yolo_conf", "kept"), [(0.8, "yolo"), (0.3, "proposal")])
def test_a_yolo_mask_and_a_proposal_of_one_object_are_kept_once_the_more_confident(yolo_conf, kept):
    same = _box(10, 40, 10, 40)
    other = _box(100, 120, 100, 120)
    found = [(0, yolo_conf, (10.0, 10.0, 40.0, 40.0), same)]
    proposals = [((10.0, 10.0, 40.0, 41.0), _box(10, 40, 10, 41)), ((100.0, 100.0, 120.0, 120.0), other)]
    merged = with_proposals(found, proposals, objectness=0.5, overlap_iou=0.5)
    assert [f[1] for f in merged] == sorted([f[1] for f in merged], reverse=True)
    assert len(merged) == 2
    over_same = [f for f in merged if f[3][20, 20]]
    assert len(over_same) == 1 and over_same[0][1] == (yolo_conf if kept == "yolo" else 0.5)
    assert any(f[3][110, 110] and f[1] == 0.5 for f in merged)

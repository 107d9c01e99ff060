"""Masks computed inside their boxes against ultralytics' native masks."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from pipeline.vision.box_masks import box_masks
from pipeline.vision.offline import offline_ultralytics


def _random_detections(n: int, h: int, w: int, seed: int) -> tuple[torch.Tensor, torch.Tensor]:
    g = torch.Generator().manual_seed(seed)
    coefficients = torch.randn(n, 32, generator=g) * 0.3
    centres = torch.rand(n, 2, generator=g) * torch.tensor([w * 1.2, h * 1.2]) - torch.tensor([w * 0.1, h * 0.1])
    sizes = torch.rand(n, 2, generator=g) * 150
    boxes = torch.cat([centres - sizes / 2, centres + sizes / 2], dim=1)   # some reach past the image
    boxes[0] = torch.tensor([10.5, 20.25, 10.5, 40.0])                    # an empty box
    return coefficients, boxes


@pytest.mark.parametrize("protos_shape, image_shape", [((80, 80), (480, 640)), ((60, 80), (480, 640)),
                                                       ((64, 80), (480, 640)), ((80, 64), (640, 480)),
                                                       ((40, 52), (333, 421))])
def test_box_masks_equal_ultralytics_native_masks(protos_shape, image_shape):
    offline_ultralytics()
    from ultralytics.utils import ops

    h, w = image_shape
    coefficients, boxes = _random_detections(120, h, w, seed=sum(protos_shape))
    protos = torch.randn(32, *protos_shape, generator=torch.Generator().manual_seed(1))
    expected = ops.process_mask_native(protos, coefficients, boxes.clone(), image_shape).numpy().astype(bool)
    ours = box_masks(protos, coefficients, boxes, image_shape)
    assert len(ours) == len(expected) and all(m.shape == image_shape and m.dtype == bool for m in ours)
    assert np.array_equal(np.stack(ours), expected)
    assert not ours[0].any() and expected[1:].any()


def test_a_mask_is_false_outside_its_box():
    protos = torch.ones(32, 80, 80)             # every logit positive: the mask is its box's pixels
    coefficients = torch.ones(2, 32)
    boxes = torch.tensor([[100.2, 50.0, 180.0, 90.7], [-20.0, -5.0, 30.0, 12.0]])
    first, second = box_masks(protos, coefficients, boxes, (480, 640))
    assert first[50:91, 101:180].all() and first.sum() == 41 * 79      # rows 50..90, columns 101..179
    assert second[:12, :30].all() and second.sum() == 12 * 30

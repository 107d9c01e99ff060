"""Native-resolution YOLO-seg masks computed only inside their boxes.

ultralytics' native masks (``retina_masks=True``, ``ops.process_mask_native``) upsample every
detection's prototype mask to the whole image, threshold it, then zero it outside its box:
with the ~260 detections of a low confidence floor on a 640 x 480 frame that is ~80 M
interpolated pixels a frame (0.69 s a view against 0.10 here, 2 threads:
``benchmarks/detector_masks.py``). The upsampling
is linear and separable, so the same logits inside a box are

    L_box = R[y0:y1] @ (c @ P) @ C[x0:x1]^T

with ``P`` the (K, mh, mw) prototypes, ``c`` a detection's (K,) coefficients and ``R``
(H, mh), ``C`` (W, mw) the row and column interpolation matrices, which are read off
ultralytics' own upsampling applied to basis images (cached per shape). The box crop keeps
the pixels ``x1 <= col < x2`` and ``y1 <= row < y2`` as ``ops.crop_mask`` does. The masks
equal ultralytics' (``tests/vision/test_box_masks.py``; a logit within float rounding of 0
could in principle fall on the other side).
"""

from __future__ import annotations

import math
from functools import lru_cache

import numpy as np
import torch
import torch.nn.functional as F


def box_masks(protos: torch.Tensor, coefficients: torch.Tensor, boxes: torch.Tensor,
              shape: tuple[int, int]) -> list[np.ndarray]:
    """Each detection's (H, W) bool mask at the image ``shape`` (H, W), False outside its box.

    ``protos`` (K, mh, mw), ``coefficients`` (N, K), ``boxes`` (N, 4) x0, y0, x1, y1 in image
    pixels, as ``ops.process_mask_native`` takes them."""
    k, mh, mw = protos.shape
    h, w = shape
    rows, cols = _interpolation(mh, mw, h, w)                          # (H, mh), (W, mw)
    logits = (coefficients.float() @ protos.float().reshape(k, -1)).reshape(-1, mh, mw).cpu()   # (N, mh, mw)
    spans = _pixel_spans(boxes.cpu().double(), h, w)                   # (N, 4) y0, y1, x0, x1
    out = []
    for m, (y0, y1, x0, x1) in zip(logits, spans.tolist(), strict=True):
        mask = np.zeros((h, w), bool)
        if y1 > y0 and x1 > x0:
            mask[y0:y1, x0:x1] = (rows[y0:y1] @ m @ cols[x0:x1].T > 0).numpy()
        out.append(mask)
    return out


def _pixel_spans(boxes: torch.Tensor, h: int, w: int) -> torch.Tensor:
    """(N, 4) integer y0, y1, x0, x1 (ends exclusive) of the pixels ``ops.crop_mask`` keeps:
    index ``r`` with ``x1 <= r < x2`` is ``ceil(x1) .. ceil(x2) - 1``."""
    x0, y0, x1, y1 = boxes.ceil().long().unbind(1)
    return torch.stack([y0.clamp(0, h), y1.clamp(0, h), x0.clamp(0, w), x1.clamp(0, w)], dim=1)


@lru_cache(maxsize=8)
def _interpolation(mh: int, mw: int, h: int, w: int) -> tuple[torch.Tensor, torch.Tensor]:
    """The (H, mh) row and (W, mw) column matrices of :func:`_native_upsample` from
    (mh, mw) prototype logits to an (H, W) image: basis images constant along one axis."""
    eye_rows = torch.eye(mh)[:, :, None].expand(mh, mh, mw)[None]     # (1, mh, mh, mw): image k = row k
    eye_cols = torch.eye(mw)[:, None, :].expand(mw, mh, mw)[None]     # (1, mw, mh, mw): image k = column k
    rows = _native_upsample(eye_rows, h, w)[0, :, :, 0].T.contiguous()   # (H, mh)
    cols = _native_upsample(eye_cols, h, w)[0, :, 0, :].T.contiguous()   # (W, mw)
    return rows, cols


def _native_upsample(logits: torch.Tensor, h: int, w: int) -> torch.Tensor:
    """(1, N, mh, mw) prototype-resolution logits -> (1, N, H, W), as ``ops.process_mask_native``
    upsamples them before its threshold: by the smallest factor that crops the letterbox's
    padding on whole pixels, then ``ops.scale_masks`` (crop the padding, bilinear to the image)."""
    from ultralytics.utils import ops

    mh, mw = logits.shape[2:]
    gain = min(4 * mh / h, 4 * mw / w)
    pad = (4 * mh - max(round(h * gain), 1)) | (4 * mw - max(round(w * gain), 1))
    f = 4 // math.gcd(4, pad | pad // 2)
    upsampled = F.interpolate(logits, scale_factor=f, mode="bilinear") if f > 1 else logits
    return ops.scale_masks(upsampled, (h, w))


@lru_cache(maxsize=1)
def box_mask_predictor() -> type:
    """An ultralytics ``SegmentationPredictor`` whose results carry ``box_masks`` (the list
    :func:`box_masks` returns, in the order of ``boxes``) instead of ``masks``; for
    ``model.predict(..., predictor=box_mask_predictor())`` (one class, so ultralytics keeps
    the predictor it set up between calls)."""
    from ultralytics.engine.results import Results
    from ultralytics.models.yolo.segment import SegmentationPredictor
    from ultralytics.utils import ops

    class BoxMaskPredictor(SegmentationPredictor):
        def construct_result(self, pred, img, orig_img, img_path, proto):   # noqa: ANN001, ANN202 (ultralytics')
            pred[:, :4] = ops.scale_boxes(img.shape[2:], pred[:, :4], orig_img.shape)
            result = Results(orig_img, path=img_path, names=self.model.names, boxes=pred[:, :6])
            result.box_masks = box_masks(proto, pred[:, 6:], pred[:, :4], orig_img.shape[:2]) if len(pred) else []
            return result

    return BoxMaskPredictor

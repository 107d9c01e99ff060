"""Object crops: the input of the part classifier (:mod:`pipeline.vision.classifier`).

A crop is a square window around one object's mask at the camera's native resolution,
``side = max(box width, box height) * CROP_MARGIN + CROP_PAD_PX`` pixels (at least
``CROP_MIN_PX``), resampled to ``size x size``, with five channels:

- 0-2: the image's B, G, R in [0, 1] (the neighbours' pixels too: context);
- 3:   the object's mask in [0, 1];
- 4:   height above the object's median depth, in units of ``DEPTH_UNIT_MM``, clipped to
       +-3 (shape in relief: a ball's dome, a nut's bore; the camera's distance drops out).

The resampling throws away the object's size, which tells many parts apart (a washer
from a gasket); it comes back as the crop's scale ``log(side / 32 px)``, a feature
beside the image.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np

from pipeline.errors import AssemMateError
from pipeline.vision.labels import polygon_mask
from pipeline.vision.mask_scoring import mask_iou

CROP_MARGIN = 1.25     # the window is this much larger than the mask's box ...
CROP_PAD_PX = 6        # ... plus this many pixels
CROP_MIN_PX = 24       # and at least this wide
DEPTH_UNIT_MM = 20.0   # the depth channel's unit


class CropError(AssemMateError):
    """A scenes split the crops cannot be read from."""


@dataclass(frozen=True)
class Crops:
    """Crops of many objects: ``images`` (N, 5, size, size) float32, ``scales`` (N,)
    float32, ``labels`` (N,) int64 (class indices; -1 where unknown)."""

    images: np.ndarray
    scales: np.ndarray
    labels: np.ndarray

    def __len__(self) -> int:
        return len(self.labels)


def object_crop(image_bgr: np.ndarray, depth_mm: np.ndarray, mask: np.ndarray, size: int) -> tuple[np.ndarray, float]:
    """The (5, size, size) crop of the object under ``mask`` ((H, W) bool, not empty) and
    its scale; ``image_bgr`` (H, W, 3) uint8, ``depth_mm`` (H, W) distances in millimetres."""
    rows, cols = np.flatnonzero(mask.any(axis=1)), np.flatnonzero(mask.any(axis=0))
    x0, x1, y0, y1 = cols[0], cols[-1] + 1, rows[0], rows[-1] + 1
    side = max(max(x1 - x0, y1 - y0) * CROP_MARGIN + CROP_PAD_PX, CROP_MIN_PX)
    zoom = size / side
    # only the window the warp samples (its side, 2 px more for the interpolation), cut at the frame
    height, width = mask.shape
    wx0, wy0 = max(int((x0 + x1 - side) / 2) - 2, 0), max(int((y0 + y1 - side) / 2) - 2, 0)
    wx1, wy1 = min(int((x0 + x1 + side) / 2) + 3, width), min(int((y0 + y1 + side) / 2) + 3, height)
    # pixel centres: the window's centre maps to the crop's centre
    warp = np.float32([[zoom, 0, size / 2 - ((x0 + x1) / 2 - wx0) * zoom],
                       [0, zoom, size / 2 - ((y0 + y1) / 2 - wy0) * zoom]])
    window = mask[wy0:wy1, wx0:wx1]
    rgb = cv2.warpAffine(np.ascontiguousarray(image_bgr[wy0:wy1, wx0:wx1]), warp, (size, size),
                         flags=cv2.INTER_AREA, borderValue=(0, 0, 0))
    inside = cv2.warpAffine(window.astype(np.float32), warp, (size, size), flags=cv2.INTER_LINEAR)
    depth = depth_mm[wy0:wy1, wx0:wx1].astype(np.float32)
    median = float(np.median(depth[window]))
    relief = cv2.warpAffine(depth, warp, (size, size), flags=cv2.INTER_LINEAR, borderValue=median)
    relief = np.clip((median - relief) / DEPTH_UNIT_MM, -3.0, 3.0)
    crop = np.concatenate([rgb.astype(np.float32) / 255.0, inside[..., None], relief[..., None]], axis=-1)
    return crop.transpose(2, 0, 1), float(np.log(side / 32.0))


def stack_crops(crops: list[tuple[np.ndarray, float]], labels: list[int], size: int) -> Crops:
    """:class:`Crops` from :func:`object_crop`'s results (none: empty arrays)."""
    if not crops:
        return Crops(np.zeros((0, 5, size, size), np.float32), np.zeros(0, np.float32), np.zeros(0, np.int64))
    return Crops(np.stack([c for c, _ in crops]).astype(np.float32), np.array([s for _, s in crops], np.float32),
                 np.array(labels, np.int64))


@dataclass(frozen=True)
class LabelledView:
    """One view of a scenes split: its image, depth (mm) and the YOLO labels' class names
    with their masks (the polygons filled in at the image's size)."""

    image_bgr: np.ndarray
    depth_mm: np.ndarray
    names: list[str]
    masks: list[np.ndarray]
    name: str = ""              # the view's file stem, ``scene_NNNN_vK``


def split_views(dataset: Path, split: str, classes: list[str]) -> list[LabelledView]:
    """Every view of ``split`` in the YOLO dataset directory ``dataset`` (the scenes stage's
    ``data/scenes/yolo``): its images and labels (``images/<split>``, ``labels/<split>``,
    class ids indexing ``classes``) and their depth images, in ``dataset/../depth``."""
    return list(iter_split_views(dataset, split, classes))


def iter_split_views(dataset: Path, split: str, classes: list[str]) -> Iterator[LabelledView]:
    """:func:`split_views` one view at a time (a view's masks take ~6 MB: a large split's
    need not be held together)."""
    depth_dir = dataset.parent / "depth"
    for image_path in sorted((dataset / "images" / split).glob("*.png")):
        image = cv2.imread(str(image_path))
        depth = cv2.imread(str(depth_dir / image_path.name), cv2.IMREAD_UNCHANGED)
        if image is None or depth is None:
            raise CropError(f"{image_path}: the image or its depth ({depth_dir / image_path.name}) "
                            f"is missing or unreadable; run `dvc repro scenes`")
        height, width = depth.shape
        label_path = dataset / "labels" / split / f"{image_path.stem}.txt"
        lines = label_path.read_text().splitlines() if label_path.is_file() else []
        names, masks = [], []
        for number, line in enumerate(lines, 1):
            try:
                class_id, mask = polygon_mask(line, width, height)
                names.append(classes[class_id])
            except (ValueError, IndexError):
                raise CropError(f"{label_path}:{number}: not a YOLO-seg label of the {len(classes)} classes "
                                f"({line[:40]!r})") from None
            masks.append(mask)
        yield LabelledView(image, depth, names, masks, image_path.stem)


def view_crops(views: Iterable[LabelledView], classes: list[str], size: int) -> Crops:
    """The crops of every labelled object of ``views``, labelled by index in ``classes``."""
    index = {name: k for k, name in enumerate(classes)}
    crops, labels = [], []
    for view in views:
        for name, mask in zip(view.names, view.masks, strict=True):
            crops.append(object_crop(view.image_bgr, view.depth_mm, mask, size))
            labels.append(index[name])
    return stack_crops(crops, labels, size)


def matched_crops(views: list[LabelledView], predict: Callable[[LabelledView], list[np.ndarray]], classes: list[str],
                  size: int, min_iou: float) -> Crops:
    """Crops of the masks ``predict(view)`` finds, each labelled with the class of the true
    mask it overlaps most when their IoU is at least ``min_iou`` (the others are left out):
    the classifier then also learns from masks as the first stage draws them (ragged,
    grown into a neighbour, cut by an occluder), not only from the true ones."""
    index = {name: k for k, name in enumerate(classes)}
    crops, labels = [], []
    for view in views:
        predicted = predict(view)
        iou = mask_iou(view.masks, predicted)           # (true, predicted)
        for j, mask in enumerate(predicted):
            if iou.shape[0] and iou[:, j].max() >= min_iou:
                crops.append(object_crop(view.image_bgr, view.depth_mm, mask, size))
                labels.append(index[view.names[int(iou[:, j].argmax())]])
    return stack_crops(crops, labels, size)


def joined(*parts: Crops) -> Crops:
    """The crops of ``parts`` one after another."""
    return Crops(np.concatenate([p.images for p in parts]), np.concatenate([p.scales for p in parts]),
                 np.concatenate([p.labels for p in parts]))

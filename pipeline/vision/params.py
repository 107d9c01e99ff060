"""Typed ``scenes`` and ``detector`` sections of ``params.yaml`` (the vision stages).

They arrive in :attr:`pipeline.config.Params.extra` (the sections of later stages) and are
checked here like every other section: unknown, missing or mistyped keys and values out
of range are a :class:`ConfigError` naming the key.
"""

from __future__ import annotations

from dataclasses import dataclass, fields, is_dataclass
from typing import Any

from pipeline.config import Params, _device_ok, checked_section
from pipeline.errors import ConfigError


@dataclass(frozen=True)
class CameraParams:
    fovy_deg: float
    height_m: list[float]
    tilt_deg: float
    roll_deg: float
    target_jitter_mm: float


@dataclass(frozen=True)
class LightingParams:
    ambient: list[float]
    intensity: list[float]


@dataclass(frozen=True)
class ScenesParams:
    products: list[str] | None
    scenes: int
    views_per_scene: int
    objects_per_scene: int
    image_width: int
    image_height: int
    tray_mm: list[float]
    drop_height_mm: list[float]
    drop_area: float
    drop_wave_size: int
    drop_wave_s: float
    physics_hz: int
    settle_s: float
    settle_max_s: float
    rest_speed_mm_s: float
    contact_offset_mm: float
    support_normal_deg: float
    colour_jitter: float
    shadows: bool
    camera: CameraParams
    lighting: LightingParams
    val_fraction: float
    test_fraction: float
    min_visible_fraction: float
    min_pixels: int
    cover_fraction: float
    workers: int
    scenes_per_task: int
    retries: int
    enhanced_examples: int


@dataclass(frozen=True)
class DetectorParams:
    model: str
    weights: str | None
    epochs: int
    imgsz: int
    batch: int
    nominal_batch: int
    warmup_epochs: float
    workers: int
    patience: int
    optimizer: str
    lr0: float
    mosaic: float
    close_mosaic: int
    device: str


# (section, key) -> (test, what it must be); applied after the type checks.
CHECKS: dict[tuple[str, str], tuple[Any, str]] = {
    ("scenes", "scenes"): (lambda v: v >= 1, ">= 1"),
    ("scenes", "views_per_scene"): (lambda v: v >= 1, ">= 1"),
    ("scenes", "objects_per_scene"): (lambda v: 1 <= v <= 254, "in [1, 254] (8-bit instance maps)"),
    ("scenes", "image_width"): (lambda v: v >= 32, ">= 32"),
    ("scenes", "image_height"): (lambda v: v >= 32, ">= 32"),
    ("scenes", "tray_mm"): (lambda v: len(v) == 3 and min(v) > 0, "[length, width, wall height] > 0"),
    ("scenes", "drop_height_mm"): (lambda v: len(v) == 2 and 0 <= v[0] <= v[1], "[low, high], 0 <= low <= high"),
    ("scenes", "drop_area"): (lambda v: 0 < v <= 1, "in (0, 1]"),
    ("scenes", "drop_wave_size"): (lambda v: v >= 1, ">= 1"),
    ("scenes", "drop_wave_s"): (lambda v: v >= 0, ">= 0"),
    ("scenes", "physics_hz"): (lambda v: v >= 60, ">= 60"),
    ("scenes", "settle_s"): (lambda v: v > 0, "> 0"),
    ("scenes", "rest_speed_mm_s"): (lambda v: v > 0, "> 0"),
    ("scenes", "enhanced_examples"): (lambda v: v >= 0, ">= 0"),
    ("scenes", "contact_offset_mm"): (lambda v: v > 0, "> 0"),
    ("scenes", "support_normal_deg"): (lambda v: 0 < v < 90, "in (0, 90)"),
    ("scenes", "colour_jitter"): (lambda v: 0 <= v <= 1, "in [0, 1]"),
    ("scenes", "val_fraction"): (lambda v: 0 <= v < 1, "in [0, 1)"),
    ("scenes", "test_fraction"): (lambda v: 0 <= v < 1, "in [0, 1)"),
    ("scenes", "min_visible_fraction"): (lambda v: 0 <= v <= 1, "in [0, 1]"),
    ("scenes", "cover_fraction"): (lambda v: 0 < v <= 1, "in (0, 1]"),
    ("scenes", "workers"): (lambda v: v >= 1, ">= 1"),
    ("scenes", "scenes_per_task"): (lambda v: v >= 1, ">= 1"),
    ("scenes", "retries"): (lambda v: v >= 0, ">= 0"),
    ("camera", "height_m"): (lambda v: len(v) == 2 and 0 < v[0] <= v[1], "[low, high] > 0"),
    ("camera", "fovy_deg"): (lambda v: 10 <= v <= 120, "in [10, 120]"),
    ("lighting", "ambient"): (lambda v: len(v) == 2 and 0 <= v[0] <= v[1], "[low, high] >= 0"),
    ("lighting", "intensity"): (lambda v: len(v) == 2 and 0 <= v[0] <= v[1], "[low, high] >= 0"),
    ("detector", "model"): (lambda v: v.endswith(".yaml"), "an ultralytics model yaml (yolo11n-seg.yaml)"),
    ("detector", "epochs"): (lambda v: v >= 1, ">= 1"),
    ("detector", "imgsz"): (lambda v: v >= 32 and v % 32 == 0, "a multiple of 32"),
    ("detector", "batch"): (lambda v: v >= 1, ">= 1"),
    ("detector", "nominal_batch"): (lambda v: v >= 1, ">= 1"),
    ("detector", "warmup_epochs"): (lambda v: v >= 0, ">= 0"),
    ("detector", "workers"): (lambda v: v >= 0, ">= 0"),
    ("detector", "optimizer"): (lambda v: v in ("SGD", "AdamW", "Adam", "auto"), "SGD, AdamW, Adam or auto"),
    ("detector", "mosaic"): (lambda v: 0 <= v <= 1, "in [0, 1]"),
    ("detector", "lr0"): (lambda v: v > 0, "> 0"),
    ("detector", "device"): (lambda v: _device_ok(v), "cpu, or cuda[:N] on a machine with CUDA"),
}


def _check(section: Any, where: str) -> None:
    name = where.rsplit(".", 1)[-1]
    for f in fields(section):
        value = getattr(section, f.name)
        if is_dataclass(value):
            _check(value, f"{where}.{f.name}")
            continue
        check = CHECKS.get((name, f.name))
        if check and not check[0](value):
            raise ConfigError(f"params: '{where}.{f.name}' must be {check[1]}, got {value!r}")


def _section(params: Params, key: str, cls: type) -> Any:
    if key not in params.extra:
        raise ConfigError(f"params: missing section '{key}' in params.yaml")
    section = checked_section(cls, params.extra[key], f"params.yaml.{key}")
    _check(section, f"params.yaml.{key}")
    return section


def _require(ok: bool, message: str) -> None:
    if not ok:
        raise ConfigError(f"params: {message}")


def scenes_params(params: Params) -> ScenesParams:
    p = _section(params, "scenes", ScenesParams)
    _require(p.val_fraction + p.test_fraction < 1, "scenes.val_fraction + scenes.test_fraction must be < 1")
    _require(p.settle_max_s >= p.settle_s, "scenes.settle_max_s must be >= scenes.settle_s")
    return p


def detector_params(params: Params) -> DetectorParams:
    return _section(params, "detector", DetectorParams)

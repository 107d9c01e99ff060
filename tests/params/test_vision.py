"""pipeline.params.vision: scenes (camera, lighting, rules across keys) and detector."""

from __future__ import annotations

import pytest

from tests.params.conftest import error_of


@pytest.mark.parametrize("mutate, message", [
    (lambda d: d["scenes"].update(val_fraction=0.5, test_fraction=0.5),
     "scenes.test_fraction: must leave training scenes: val_fraction + test_fraction must be < 1, got 0.5 + 0.5"),
    (lambda d: d["scenes"].update(settle_max_s=1.0), "scenes.settle_max_s: must be >= settle_s (1.5), got 1.0"),
    (lambda d: d["scenes"].update(objects_per_scene=300), "scenes.objects_per_scene: must be in [1, 254], got 300"),
    (lambda d: d["scenes"].update(tray_mm=[360, 270]), "scenes.tray_mm: must have exactly 3 items, got [360, 270]"),
    (lambda d: d["scenes"].update(tray_mm=[360, 0, 45]), "scenes.tray_mm[1]: must be > 0, got 0"),
    (lambda d: d["scenes"].update(drop_height_mm=[60, 10]),
     "scenes.drop_height_mm: must be [low, high] with 0 <= low <= high, got [60, 10]"),
    (lambda d: d["scenes"]["camera"].update(height_m=[0, 0.4]),
     "scenes.camera.height_m: must be [low, high] with 0 < low <= high, got [0, 0.4]"),
    (lambda d: d["scenes"]["camera"].update(fovy_deg=5), "scenes.camera.fovy_deg: must be in [10, 120], got 5"),
    (lambda d: d["scenes"]["lighting"].update(ambient=[0.5]),
     "scenes.lighting.ambient: must be [low, high] with 0 <= low <= high, got [0.5]"),
    (lambda d: d["scenes"].update(support_normal_deg=90), "scenes.support_normal_deg: must be in (0, 90), got 90"),
    (lambda d: d["scenes"].update(products=["HTRV16M_B0A", 7]), "scenes.products[1]: must be a string, got 7"),
    (lambda d: d["scenes"].update(physics_hz=30), "scenes.physics_hz: must be >= 60, got 30"),
    (lambda d: d["scenes"].update(unseen_products=["CR06A", "HTRV16M_B0A"]),
     "scenes.unseen_products: must not hold split.test_products (the grasp loop's products, which the detector "
     "must learn): HTRV16M_B0A"),
    (lambda d: d["scenes"].update(products=["CR06A"], unseen_products=["CR06A"]),
     "scenes.unseen_products: must be some, not all, of scenes.products (CR06A), got CR06A"),
    (lambda d: d["scenes"].update(products=["CR06A"], unseen_products=["PRV10M"]),
     "scenes.unseen_products: must be some, not all, of scenes.products (CR06A), got PRV10M"),
    (lambda d: d["detector"].update(imgsz=300), "detector.imgsz: must be a multiple of 32, got 300"),
    (lambda d: d["detector"].update(imgsz=0), "detector.imgsz: must be >= 32, got 0"),
    (lambda d: d["detector"].update(model="yolo11n-seg.pt"),
     "detector.model: must be an ultralytics model yaml (yolo11n-seg.yaml), got 'yolo11n-seg.pt'"),
    (lambda d: d["detector"].update(optimizer="adamw"),
     "detector.optimizer: must be 'SGD', 'AdamW', 'Adam' or 'auto', got 'adamw'"),
    (lambda d: d["detector"].update(mosaic=1.5), "detector.mosaic: must be in [0, 1], got 1.5"),
])
def test_vision_sections_are_checked(mutate, message):
    assert error_of(mutate) == f"params.yaml: {message}"


def test_every_product_is_null(raw):
    from pipeline.params import validate_params

    raw["scenes"]["products"] = None
    assert validate_params(raw, "params.yaml").scenes.products is None

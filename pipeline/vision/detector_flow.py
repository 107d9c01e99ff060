"""Prefect flow of the ``detector`` stage: train, export and score YOLO11-seg, and the
vision-enhanced examples drawn from its detections."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import cv2

from pipeline.errors import ConfigError
from pipeline.orchestration import get_run_logger, stage_flow
from pipeline.params.vision import DetectorParams
from pipeline.vision.catalogue import read_catalogue
from pipeline.vision.detector import (
    Detector,
    evaluate_detector,
    export_detector,
    small_class_names,
    train_detector,
    training_curve,
)
from pipeline.vision.enhance import enhance


@dataclass
class DetectorResult:
    metrics: dict             # reports/detector.json
    curve: list[dict]         # reports/detector_curve.csv rows


PLOTS = {"confusion_matrix_normalized.png": "confusion_matrix.png",   # ultralytics' val plots -> reports
         "val_batch0_pred.jpg": "test_predictions.jpg"}
PLOT_WIDTH = 1500   # px: ultralytics draws its confusion matrix 3000 px wide


@stage_flow("detector")
def detector_flow(data_yaml: str, objects_dir: str, params: DetectorParams, seed: int, run_dir: str,
                  out: str) -> DetectorResult:
    """Train on the scenes' YOLO dataset, export to ``out``, score val and test (per class,
    and over the catalogue's parts smaller than ``params.small_part_mm``). ultralytics' plots
    of the scored split (its confusion matrix, predicted and true masks on a batch) are left
    in ``run_dir``'s sibling ``val_<split>`` (:data:`PLOTS`)."""
    logger = get_run_logger()
    data = Path(data_yaml)
    if not data.is_file():
        raise ConfigError(f"{data}: no YOLO dataset (run `dvc repro scenes`)")
    images = {split: len(list((data.parent / "images" / split).glob("*.png"))) for split in ("train", "val", "test")}
    if not images["train"] or not images["val"]:
        raise ConfigError(f"{data.parent}: the train and val splits need images, found {images}")
    logger.info("training %s on %d images (imgsz %d, %d epochs, %s)", params.model, images["train"],
                params.imgsz, params.epochs, params.device)
    trained = train_detector(data, params, seed, Path(run_dir), log=logger.info)
    best = Path(trained["best"])
    export_detector(best, params, data, Path(out))
    small = small_class_names(read_catalogue(objects_dir), params.small_part_mm)
    scored = "test" if images["test"] else "val"
    scores = {split: evaluate_detector(best, data, params, split, Path(run_dir).with_name(f"val_{split}"),
                                       small=small, plots=split == scored)
              for split in ("val", "test") if images[split]}
    test = scores[scored]
    metrics = {
        "model": params.model, "imgsz": params.imgsz, "epochs": params.epochs, "device": params.device,
        "images": images, "train_seconds": trained["seconds"], "init": trained["init"],
        "box_map50": test["box_map50"], "box_map50_95": test["box_map50_95"],
        "mask_map50": test["mask_map50"], "mask_map50_95": test["mask_map50_95"],
        "small_part_mm": params.small_part_mm, "small_mask_map50": test["small_mask_map50"],
        "scored_split": test["split"], "splits": scores,
    }
    return DetectorResult(metrics, training_curve(Path(run_dir)))


def copy_plots(run_dir: str, split: str, reports: Path) -> list[str]:
    """ultralytics' plots of ``split`` (:data:`PLOTS`) into ``reports`` under stable names, at
    most ``PLOT_WIDTH`` wide (they go into git and into the report page)."""
    written = []
    for source, name in PLOTS.items():
        image = cv2.imread(str(Path(run_dir).with_name(f"val_{split}") / source))
        if image is None:
            continue
        if image.shape[1] > PLOT_WIDTH:
            height = round(image.shape[0] * PLOT_WIDTH / image.shape[1])
            image = cv2.resize(image, (PLOT_WIDTH, height), interpolation=cv2.INTER_AREA)
        cv2.imwrite(str(reports / name), image)
        written.append(name)
    return written


def write_detection_examples(detector_dir: Path, dataset: Path, count: int, reports: Path) -> list[str]:
    """Vision-enhanced images from the trained detector's masks on ``count`` test images."""
    reports.mkdir(parents=True, exist_ok=True)
    detector = Detector(detector_dir)
    images = sorted((dataset / "images" / "test").glob("*_v0.png"))[:count]
    written = []
    for k, path in enumerate(images):
        image = cv2.imread(str(path))
        detections = detector.detect(image)
        enhanced, _, _ = enhance(image, [d.mask for d in detections], [d.name for d in detections])
        cv2.imwrite(str(reports / f"detected_{k}.png"), enhanced)
        written.append(f"detected_{k}.png")
    return written

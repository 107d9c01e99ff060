"""DVC stage `detector`: data/scenes/yolo -> models/detector/ (YOLO11-seg weights as
safetensors + detector.json), reports/detector.json (box and mask mAP on the held-out
scenes, per class and over small parts), the training curve reports/detector_curve.csv,
and in reports/detector/ detection examples, the confusion matrix and a batch of images
with the predicted masks (of the scored split: test, or val without test scenes)."""

import csv
import io
from pathlib import Path

from pipeline.io import atomic_directory, atomic_write_json, atomic_write_text
from pipeline.orchestration import run_stage
from pipeline.params import load_params
from pipeline.vision.detector_flow import copy_plots, detector_flow, write_detection_examples

RUN_DIR = ".cache/ultralytics/runs/detector"   # ultralytics' scratch run (checkpoints, csv)
CURVE_COLUMNS = {"epoch": "epoch", "train/box_loss": "box_loss", "train/seg_loss": "seg_loss",
                 "train/cls_loss": "cls_loss", "metrics/mAP50(B)": "box_map50", "metrics/mAP50(M)": "mask_map50",
                 "metrics/mAP50-95(M)": "mask_map50_95"}


def main() -> None:
    params = load_params()
    paths = params.paths
    dataset = Path(paths.scenes) / "yolo"     # the YOLO dataset the scenes stage wrote
    # the model replaces the last one only once its examples are drawn
    with atomic_directory(paths.detector) as model, atomic_directory(paths.detector_examples) as examples:
        result = detector_flow(str(dataset / "data.yaml"), paths.objects, params.detector, params.seed, RUN_DIR,
                               str(model))
        write_detection_examples(model, dataset, params.scenes.enhanced_examples, examples)
        copy_plots(RUN_DIR, result.metrics["scored_split"], examples)
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    writer.writerow(CURVE_COLUMNS.values())
    for row in result.curve:
        writer.writerow([int(row["epoch"]), *(round(row.get(k, float("nan")), 5) for k in list(CURVE_COLUMNS)[1:])])
    atomic_write_text(paths.detector_curve, buffer.getvalue())
    atomic_write_json(paths.detector_report, result.metrics)


if __name__ == "__main__":
    run_stage(main)

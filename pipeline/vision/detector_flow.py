"""Prefect flow of the ``detector`` stage: train, export and score YOLO11-seg, and the
vision-enhanced examples drawn from its detections."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import cv2

from pipeline.errors import ConfigError
from pipeline.orchestration import get_run_logger, stage_flow
from pipeline.params.vision import DetectorParams
from pipeline.vision.catalogue import ObjectClass, family_classes, read_catalogue
from pipeline.vision.classifier import classifier_accuracy, save_classifier, train_classifier
from pipeline.vision.crops import LabelledView, iter_split_views, joined, matched_crops, split_views, view_crops
from pipeline.vision.detector import (
    Detector,
    dataset_names,
    evaluate_detector,
    export_detector,
    found_masks,
    objects_of,
    small_class_names,
    train_detector,
    training_curve,
)
from pipeline.vision.enhance import enhance
from pipeline.vision.layout import CLASSIFIER, SPLITS, UNSEEN, view_products
from pipeline.vision.mask_scoring import score_views
from pipeline.vision.offline import offline_ultralytics


@dataclass
class DetectorResult:
    metrics: dict             # reports/detector.json
    curve: list[dict]         # reports/detector_curve.csv rows


PLOTS = {"confusion/confusion_matrix_normalized.png": "confusion_matrix.png",   # score_views' plot -> reports
         "val_{split}/val_batch0_pred.jpg": "test_predictions.jpg"}                # ultralytics' val plot
FIRST_STAGE_CONF = 0.1   # the first stage's masks the classifier also trains on: this confident ...
FIRST_STAGE_IOU = 0.5    # ... and over a true mask by this IoU (whose class they take)
SCORE_CONF = 0.01    # the confidence floor of the scored detections (AP integrates over confidence; 0.001,
                     # ultralytics' val floor, doubles the scoring time for the last 1-2 % of recall)
PLOT_WIDTH = 1500   # px: ultralytics draws its confusion matrix 3000 px wide


def build_detector(data: Path, params: DetectorParams, seed: int, run_dir: Path, out: Path,
                   log: Callable[[str], None] = lambda s: None) -> dict:
    """Train the detector of ``params.design`` on the YOLO dataset ``data`` (its depth
    images in ``../depth`` of the dataset's directory) and export it to ``out``: YOLO11-seg
    (class-agnostic for the two-stage design) and, two-stage, the part classifier on the
    crops of the train split's true masks, of the first stage's own masks matched to them
    and of the true masks of the scenes rendered for the classifier alone (split
    :data:`CLASSIFIER`, ``scenes.classifier_scenes``); its val split gives the per-epoch
    accuracy. Returns what the report keeps of training: ``{"train_seconds", "init"}``
    and, two-stage, ``"classifier"`` (its training figures)."""
    offline_ultralytics()
    from ultralytics import YOLO

    two_stage = params.design == "two_stage"
    trained = train_detector(data, params, seed, run_dir, log=log, class_agnostic=two_stage)
    export_detector(Path(trained["best"]), params, data, out)
    report = {"train_seconds": trained["seconds"], "init": trained["init"]}
    if two_stage:
        c = params.classifier
        classes = [name for _, name in sorted(dataset_names(data).items())]
        views = {split: split_views(data.parent, split, classes) for split in ("train", "val")}
        crops = {split: view_crops(v, classes, c.crop_px) for split, v in views.items()}
        if c.first_stage_masks:
            first_stage = YOLO(trained["best"])   # our own run's checkpoint, just written by the trainer
            proposals = params.depth_proposals if params.depth_proposals.enabled else None
            found = matched_crops(views["train"], lambda v: [m for *_, m in found_masks(
                first_stage, v.image_bgr, params.imgsz, FIRST_STAGE_CONF, params.device, v.depth_mm, proposals)],
                classes, c.crop_px, FIRST_STAGE_IOU)
            log(f"{len(found)} of the first stage's masks on the train split match a true one")
            crops["train"] = joined(crops["train"], found)
        extra = view_crops(iter_split_views(data.parent, CLASSIFIER, classes), classes, c.crop_px)
        log(f"{len(extra)} crops of the classifier scenes' true masks")
        crops["train"] = joined(crops["train"], extra)
        log(f"training the part classifier on {len(crops['train'])} crops ({c.crop_px} px, width {c.width}, "
            f"{c.epochs} epochs)")
        net, report["classifier"] = train_classifier(crops["train"], crops["val"], classes, c.width, c.epochs,
                                                     c.batch, c.lr, seed, device=params.device, log=log)
        save_classifier(net, classes, c.crop_px, c.width, out, rotations=c.rotations)
    return report


def score_detector(detector_dir: Path, data: Path, split: str, params: DetectorParams, small: set[str],
                   run_dir: Path, plots: bool = False, catalogue: list[ObjectClass] | None = None) -> dict:
    """The detector in ``detector_dir`` scored on ``split`` of the YOLO dataset ``data`` by
    :func:`score_views` (native resolution, per class, small parts), and per product the
    split's scenes were built for (``per_product``), with its YOLO network's masks scored
    class-agnostic (``agnostic_mask_map50``: are the objects found at all), its own
    ultralytics val under ``"yolo"`` and, two-stage, the classifier's accuracy on the
    split's true crops. ``plots``: the confusion matrix goes to ``run_dir``'s sibling
    ``confusion``, ultralytics' plots to ``val_<split>``."""
    classes = [name for _, name in sorted(dataset_names(data).items())]
    views = split_views(data.parent, split, classes)
    detector = Detector(detector_dir, device=params.device)
    scores = _scored(detector, views, classes, small, view_products(data.parent.parent),
                     run_dir.with_name("confusion") if plots else None, catalogue=catalogue)
    two_stage = detector.classifier is not None
    best = run_dir / "weights" / "best.pt"
    scores["yolo"] = {k: v for k, v in evaluate_detector(best, data, params, split, run_dir.with_name(f"val_{split}"),
                                                         small=small, plots=plots,
                                                         class_agnostic=two_stage).items() if k != "per_class"}
    if two_stage:
        scores["classifier_accuracy"] = classifier_accuracy(detector.classifier,
                                                            view_crops(views, classes, detector.crop_px),
                                                            rotations=detector.rotations)
    return scores


def score_unseen(detector_dir: Path, data: Path, catalogue: list[ObjectClass], params: DetectorParams,
                 small: set[str]) -> dict | None:
    """The detector on the unseen products' scenes (split :data:`UNSEEN`, labels indexing
    the ``catalogue``), None when there are none. Their objects of classes outside
    the detector's head cannot be named: ``mask_map50`` scores the known classes' objects
    (a known class's mask over an unknown part is a false alarm, as the robot would take it),
    ``agnostic_mask_map50`` every object; ``known_share``: the share of the objects whose
    class the head has."""
    views = split_views(data.parent, UNSEEN, [c.name for c in catalogue])
    if not views:
        return None
    detector = Detector(detector_dir, device=params.device)
    head = [detector.names[k] for k in sorted(detector.names)]
    known = [_only(v, set(head)) for v in views]
    scores = _scored(detector, known, head, small, view_products(data.parent.parent), None, agnostic_views=views,
                     catalogue=catalogue)
    instances = sum(len(v.names) for v in views)
    scores["known_share"] = round(sum(len(v.names) for v in known) / instances, 4) if instances else None
    return scores


def _only(view: LabelledView, names: set[str]) -> LabelledView:
    """``view`` with only its true masks of the classes in ``names``."""
    kept = [(n, m) for n, m in zip(view.names, view.masks, strict=True) if n in names]
    return LabelledView(view.image_bgr, view.depth_mm, [n for n, _ in kept], [m for _, m in kept], view.name)


def _scored(detector: Detector, views: list[LabelledView], classes: list[str], small: set[str],
            products: dict[str, str], confusion_dir: Path | None,
            agnostic_views: list[LabelledView] | None = None, catalogue: list[ObjectClass] | None = None) -> dict:
    """:func:`score_views` of ``detector`` on ``views`` (one YOLO pass a view), with
    ``per_product`` (``products``: view stem -> its scene's product), the class-agnostic
    ``agnostic_mask_map50`` of its masks on ``agnostic_views`` (default: ``views``) and, given
    the ``catalogue``, ``product_prior``: the figures when a view's masks may only be named
    as the classes of its product's family (what the robot knows it assembles,
    ``grasp.product_prior``)."""
    found, objects, primed = {}, {}, {}
    for v in agnostic_views or views:     # the same images (the agnostic views keep every true mask)
        masks = detector.find(v.image_bgr, SCORE_CONF, v.depth_mm)   # one YOLO pass for every figure ...
        named = {} if detector.classifier is None else {      # ... and one classifier pass
            "probabilities": detector.probabilities(masks, v.image_bgr, v.depth_mm)}
        found[v.name] = detector.name(masks, v.image_bgr, v.depth_mm, conf=SCORE_CONF, **named)
        objects[v.name] = objects_of(masks)
        if catalogue is not None:
            primed[v.name] = detector.name(masks, v.image_bgr, v.depth_mm, conf=SCORE_CONF,
                                           classes=family_classes(catalogue, products[v.name]), **named)
    scores = score_views(views, lambda v: found[v.name], classes, small, confusion_dir)
    scores["agnostic_mask_map50"] = agnostic_scores(agnostic_views or views, objects)["mask_map50"]
    if catalogue is not None:
        prior = score_views(views, lambda v: primed[v.name], classes, small)
        scores["product_prior"] = {k: prior[k] for k in ("mask_map50", "mask_map50_95", "small_mask_map50")}
    scores["per_product"] = {}
    for product in sorted({products[v.name] for v in views}):
        mine = [v for v in views if products[v.name] == product]
        figures = score_views(mine, lambda v: found[v.name], classes, small)
        scores["per_product"][product] = {
            **{k: figures[k] for k in ("mask_map50", "small_mask_map50", "views", "instances", "classes_scored")},
            "agnostic_mask_map50": agnostic_scores([v for v in agnostic_views or views if products[v.name] == product],
                                             objects)["mask_map50"]}
    return scores


def agnostic_scores(views: list[LabelledView], objects: dict[str, list]) -> dict:
    """Class-agnostic mask AP: every true mask and every found object as class ``object``."""
    plain = [LabelledView(v.image_bgr, v.depth_mm, ["object"] * len(v.names), v.masks, v.name) for v in views]
    return score_views(plain, lambda v: objects[v.name], ["object"])


@stage_flow("detector")
def detector_flow(data_yaml: str, objects_dir: str, params: DetectorParams, seed: int, run_dir: str,
                  out: str) -> DetectorResult:
    """Train (:func:`build_detector`) on the scenes' YOLO dataset, export to ``out``, score
    the test split, or val without test scenes (:func:`score_detector`: per class, per
    product, and over the catalogue's parts smaller than ``params.small_part_mm``), and the
    unseen products' scenes apart (:func:`score_unseen`); its plots are left beside
    ``run_dir`` (:data:`PLOTS`). Val picks YOLO's best epoch and tracks the classifier."""
    logger = get_run_logger()
    data = Path(data_yaml)
    if not data.is_file():
        raise ConfigError(f"{data}: no YOLO dataset (run `dvc repro scenes`)")
    images = {split: len(list((data.parent / "images" / split).glob("*.png")))
              for split in (*SPLITS, UNSEEN, CLASSIFIER)}
    if not images["train"] or not images["val"]:
        raise ConfigError(f"{data.parent}: the train and val splits need images, found {images}")
    logger.info("training %s on %d images (imgsz %d, %d epochs, %s, %s)", params.model, images["train"],
                params.imgsz, params.epochs, params.device, params.design)
    built = build_detector(data, params, seed, Path(run_dir), Path(out), log=logger.info)
    catalogue = read_catalogue(objects_dir)
    small = small_class_names(catalogue, params.small_part_mm)
    scored = "test" if images["test"] else "val"
    scores = {scored: score_detector(Path(out), data, scored, params, small, Path(run_dir), plots=True,
                                     catalogue=catalogue)}
    test = scores[scored]
    unseen = score_unseen(Path(out), data, catalogue, params, small)
    metrics = {
        "design": params.design, "model": params.model, "imgsz": params.imgsz, "epochs": params.epochs,
        "device": params.device, "images": images, "train_seconds": built["train_seconds"], "init": built["init"],
        "mask_map50": test["mask_map50"], "mask_map50_95": test["mask_map50_95"],
        "small_part_mm": params.small_part_mm, "small_mask_map50": test["small_mask_map50"],
        "agnostic_mask_map50": test["agnostic_mask_map50"],
        "product_prior_mask_map50": test["product_prior"]["mask_map50"],
        "product_prior_small_mask_map50": test["product_prior"]["small_mask_map50"],
        "yolo_mask_map50": test["yolo"]["mask_map50"], "yolo_box_map50": test["yolo"]["box_map50"],
        "per_product": {p: {k: v[k] for k in ("mask_map50", "small_mask_map50", "agnostic_mask_map50")}
                        for p, v in test["per_product"].items()},
        "scored_split": scored, "splits": scores,
    }
    if unseen is not None:
        metrics["unseen"] = {"products": sorted(unseen["per_product"]), "images": unseen["views"],
                             **{k: unseen[k] for k in ("mask_map50", "small_mask_map50", "agnostic_mask_map50",
                                                       "product_prior", "known_share", "instances",
                                                       "classes_scored", "per_product")}}
    if "classifier" in built:
        metrics["classifier"] = {**built["classifier"], "test_accuracy": test["classifier_accuracy"]}
    return DetectorResult(metrics, training_curve(Path(run_dir)))


def copy_plots(run_dir: str, split: str, reports: Path) -> list[str]:
    """ultralytics' plots of ``split`` (:data:`PLOTS`) into ``reports`` under stable names, at
    most ``PLOT_WIDTH`` wide (they go into git and into the report page)."""
    written = []
    for source, name in PLOTS.items():
        image = cv2.imread(str(Path(run_dir).parent / source.format(split=split)))
        if image is None:
            continue
        if image.shape[1] > PLOT_WIDTH:
            height = round(image.shape[0] * PLOT_WIDTH / image.shape[1])
            image = cv2.resize(image, (PLOT_WIDTH, height), interpolation=cv2.INTER_AREA)
        cv2.imwrite(str(reports / name), image)
        written.append(name)
    return written


def write_detection_examples(detector_dir: Path, dataset: Path, count: int, reports: Path) -> list[str]:
    """Vision-enhanced images from the trained detector's masks (each under its best class)
    on ``count`` test images of the YOLO dataset ``dataset`` (their depth beside it, in
    ``../depth``)."""
    reports.mkdir(parents=True, exist_ok=True)
    detector = Detector(detector_dir)
    images = sorted((dataset / "images" / "test").glob("*_v0.png"))[:count]
    written = []
    for k, path in enumerate(images):
        image = cv2.imread(str(path))
        depth = cv2.imread(str(dataset.parent / "depth" / path.name), cv2.IMREAD_UNCHANGED)
        detections = detector.detect(image, depth_mm=depth, top_classes=1)
        enhanced, _, _ = enhance(image, [d.mask for d in detections], [d.name for d in detections])
        cv2.imwrite(str(reports / f"detected_{k}.png"), enhanced)
        written.append(f"detected_{k}.png")
    return written

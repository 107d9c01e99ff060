"""Stage ``detector``: YOLO11 segmentation trained on the scenes' YOLO dataset, offline.

``train_detector`` runs ultralytics' own trainer from the architecture yaml (or fine-tunes
a local checkpoint, or starts from a promoted detector: ``detector_base``); the result is
stored as ``weights.safetensors`` (the state dict) plus ``detector.json`` (architecture,
class names, image size), and :class:`Detector` rebuilds the network from the yaml and
loads that state dict, so using the trained detector never unpickles a file.
``evaluate_detector`` scores box and mask mAP on a split, per class.
"""

from __future__ import annotations

import csv
import json
import shutil
import time
from collections.abc import Callable, Collection
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from pipeline.errors import AssemMateError
from pipeline.params.vision import DepthProposalParams, DetectorParams
from pipeline.progress import Progress
from pipeline.vision.box_masks import box_mask_predictor
from pipeline.vision.catalogue import ObjectClass
from pipeline.vision.depth_proposals import depth_proposals, with_proposals
from pipeline.vision.detector_base import from_base_trainer, load_detector_base
from pipeline.vision.offline import load_weights, offline_ultralytics, torch_threads_kept

WEIGHTS_FILE = "weights.safetensors"
META_FILE = "detector.json"


class DetectorError(AssemMateError):
    """A missing or malformed trained detector, or a dataset it cannot use."""


def dataset_names(data_yaml: Path) -> dict[int, str]:
    """The class names of a YOLO dataset's data.yaml, by id."""
    import yaml

    return {int(k): str(v) for k, v in yaml.safe_load(data_yaml.read_text())["names"].items()}


def scratch_dataset(data_yaml: Path, scratch: Path) -> Path:
    """A view of the dataset in ``scratch`` (replaced) whose files link to the originals, and
    its data.yaml. ultralytics writes label caches (``labels/<split>.cache``) beside the
    labels; through this view they land in ``scratch``, never in the stage's input."""
    if scratch.exists():
        shutil.rmtree(scratch)
    source = data_yaml.parent.resolve()
    for kind in ("images", "labels"):
        for split_dir in sorted(p for p in (source / kind).iterdir() if p.is_dir()):
            target = scratch / kind / split_dir.name
            target.mkdir(parents=True)
            for file in sorted(split_dir.iterdir()):
                (target / file.name).symlink_to(file)
    shutil.copyfile(data_yaml, scratch / "data.yaml")
    return scratch / "data.yaml"


class TrainingProgress:
    """ultralytics trainer callbacks that report through :class:`pipeline.progress.Progress`
    (ultralytics itself runs with ``verbose=False``): the batches of each epoch and the
    epochs done (validation included), each with its rate and time left, at most every 30 s.
    They only read the trainer's counters: no random numbers drawn, no training state touched."""

    def __init__(self, log: Callable[[str], None], epochs: int, clock: Callable[[], float] | None = None):
        self._log = log
        self._clock = {} if clock is None else {"clock": clock}
        self.epochs = Progress(epochs, "detector", log, unit="epoch", **self._clock)
        self.batches: Progress | None = None

    def attach(self, model: Any) -> None:
        model.add_callback("on_train_epoch_start", self.on_train_epoch_start)
        model.add_callback("on_train_batch_end", self.on_train_batch_end)
        model.add_callback("on_train_epoch_end", self.on_train_epoch_end)
        model.add_callback("on_fit_epoch_end", self.on_fit_epoch_end)
        model.add_callback("on_train_end", self.on_train_end)

    def on_train_epoch_start(self, trainer: Any) -> None:
        # an epoch restarted (ultralytics' out-of-memory or NaN recovery) starts a new count
        self.batches = Progress(len(trainer.train_loader), f"detector epoch {trainer.epoch + 1}/{trainer.epochs}",
                                self._log, unit="batch", final=False, **self._clock)

    def on_train_batch_end(self, trainer: Any) -> None:
        if self.batches is not None:
            self.batches.update()

    def on_train_epoch_end(self, trainer: Any) -> None:
        self.batches = None

    def on_fit_epoch_end(self, trainer: Any) -> None:     # after the epoch's validation
        self.epochs.reached(trainer.epoch + 1, trainer.epochs)

    def on_train_end(self, trainer: Any = None) -> None:   # also early stopping (patience)
        self.epochs.close()


def keep_torch_threads(model: Any) -> None:
    """Train with this process's torch threads. ultralytics' ``select_device`` sets them to
    ``cpu_count - 1`` for CPU training (1 on 2 cores, leaving a core to its dataloader, which
    sits mostly idle here): measured on 2 cores, 2 threads train an epoch in 61 s, 1 thread
    in 91 s, with the same losses. The callback runs after the trainer chose its device and
    before the first batch."""
    import torch

    threads = torch.get_num_threads()
    model.add_callback("on_pretrain_routine_start", lambda trainer: torch.set_num_threads(threads))


def train_detector(data_yaml: Path, params: DetectorParams, seed: int, run_dir: Path,
                   log: Callable[[str], None] = lambda s: None, class_agnostic: bool = False) -> dict:
    """Train in ``run_dir`` (replaced), with one class for every object when
    ``class_agnostic`` (ultralytics' ``single_cls``: the two-stage design's masks); returns
    ``{"seconds", "epochs", "best", "init"}`` where
    ``best`` is the ultralytics checkpoint of the best epoch (by its fitness on val) and
    ``init`` where training started (``detector.init``: the base's md5 and what carried over,
    :mod:`pipeline.vision.detector_base`).
    ``log`` gets the training's progress (:class:`TrainingProgress`)."""
    offline_ultralytics()
    from ultralytics import YOLO

    if run_dir.exists():
        shutil.rmtree(run_dir)
    extra: dict[str, Any] = {}
    init: dict[str, Any] = {"from": "scratch"}
    if params.weights:
        extra["pretrained"] = str(load_weights(params.weights))
    if params.init == "base":
        base = load_detector_base(params.base.path, params.base.md5, params.model)
        init = {"from": "base", "base": params.base.path, "base_md5": base.md5}
        extra["trainer"] = from_base_trainer(base, dataset_names(data_yaml), init)
    data_yaml = scratch_dataset(data_yaml, run_dir.with_name(run_dir.name + "_dataset"))
    model = YOLO(params.model, task="segment")
    progress = TrainingProgress(log, params.epochs)
    progress.attach(model)
    keep_torch_threads(model)
    start = time.perf_counter()
    with torch_threads_kept():
        model.train(data=str(data_yaml.resolve()), epochs=params.epochs, imgsz=params.imgsz, batch=params.batch,
                    nbs=params.nominal_batch, warmup_epochs=params.warmup_epochs,
                    workers=params.workers, patience=params.patience, optimizer=params.optimizer, lr0=params.lr0,
                    mosaic=params.mosaic, **params.augment.model_dump(),
                    close_mosaic=params.close_mosaic, device=params.device, seed=seed, deterministic=True,
                    project=str(run_dir.parent.resolve()), name=run_dir.name, exist_ok=True, plots=False,
                    verbose=False, single_cls=class_agnostic, **extra)
    progress.on_train_end()
    best = run_dir / "weights" / "best.pt"
    if not best.is_file():
        raise DetectorError(f"{run_dir}: training wrote no best.pt")
    if init["from"] == "base":
        log(f"started from the base {params.base.path} (md5 {init['base_md5']}): {init['copied']} tensors copied, "
            f"{init['by_class']} by class name ({init['classes_carried']} classes carried over), "
            f"{init['fresh']} fresh")
    return {"seconds": round(time.perf_counter() - start, 1), "epochs": params.epochs, "best": str(best),
            "init": init}


def export_detector(checkpoint: Path, params: DetectorParams, data_yaml: Path, out: Path) -> None:
    """Write the checkpoint's weights as safetensors + ``detector.json`` into ``out``:
    the architecture, image size, design and the detector's class names (the dataset's;
    a two-stage detector's YOLO has one class, its classifier these)."""
    offline_ultralytics()
    from safetensors.torch import save_file
    from ultralytics import YOLO

    model = YOLO(str(checkpoint))   # our own run's checkpoint, just written by the trainer
    state = {k: v.detach().float().contiguous() for k, v in model.model.state_dict().items()}
    save_file(state, str(out / WEIGHTS_FILE))
    names = dataset_names(data_yaml)
    proposals = params.depth_proposals
    (out / META_FILE).write_text(json.dumps({
        "model": params.model, "imgsz": params.imgsz, "design": params.design,
        "names": {str(k): v for k, v in names.items()},
        "depth_proposals": proposals.model_dump() if params.design == "two_stage" and proposals.enabled else None,
    }, indent=1) + "\n")


def check_detector_classes(directory: str | Path, catalogue: set[str], needed: set[str]) -> list[str]:
    """The class names of the trained detector in ``directory``, checked against the object
    catalogue: every class must be a catalogue class, and every class in ``needed`` (the
    objects of the scenes it will look at) must be one of its classes. A detector trained
    on another catalogue is refused here, before any episode runs."""
    path = Path(directory) / META_FILE
    try:
        names = [str(v) for v in json.loads(path.read_text())["names"].values()]
    except (OSError, ValueError, KeyError, AttributeError) as e:
        raise DetectorError(f"{path}: not a trained detector ({e}); run `dvc repro detector`") from None
    unknown = sorted(set(names) - catalogue)
    if unknown:
        raise DetectorError(f"{path}: {len(unknown)} detector classes are not in the object catalogue "
                            f"({', '.join(unknown[:5])}{', ...' if len(unknown) > 5 else ''}): it was trained on "
                            f"another catalogue; run `dvc repro detector`")
    missing = sorted(needed - set(names))
    if missing:
        raise DetectorError(f"{path}: the detector has no class for {', '.join(missing[:5])}"
                            f"{', ...' if len(missing) > 5 else ''} (objects of the test scenes); "
                            f"run `dvc repro detector`")
    return names


@dataclass(frozen=True)
class Detection:
    """One detected object: class id and name, confidence, box (x0, y0, x1, y1) pixels and
    its (H, W) bool mask at the input image's size."""

    class_id: int
    name: str
    confidence: float
    box: tuple[float, float, float, float]
    mask: np.ndarray


TOP_CLASSES = 3   # two-stage: a mask is reported under its classifier's best classes, each scored apart


class Detector:
    """The trained detector of a ``models/detector`` directory, safely loaded.

    ``one_stage``: YOLO11-seg names its masks. ``two_stage``: a class-agnostic YOLO11-seg
    finds the masks and the part classifier (:mod:`pipeline.vision.classifier`) names each
    from its native-resolution RGB-D crop; a mask is reported under its :data:`TOP_CLASSES`
    most probable classes, confidence = objectness x class probability (a target-aware
    planner can then take a weaker class hypothesis for the same mask)."""

    def __init__(self, directory: str | Path, device: str = "cpu"):
        offline_ultralytics()
        import torch
        from safetensors.torch import load_file
        from ultralytics import YOLO

        directory = Path(directory)
        try:
            meta = json.loads((directory / META_FILE).read_text())
            state = load_file(str(directory / WEIGHTS_FILE))
        except (OSError, ValueError) as e:
            raise DetectorError(f"{directory}: not a trained detector ({e}); run `dvc repro detector`") from None
        self.names = {int(k): v for k, v in meta["names"].items()}
        self.design = meta.get("design", "one_stage")
        self.imgsz = int(meta["imgsz"])
        mask_names = self.names if self.design == "one_stage" else {0: "object"}
        self.model = YOLO(meta["model"], task="segment")
        from ultralytics.nn.tasks import SegmentationModel

        net = SegmentationModel(meta["model"], nc=len(mask_names), verbose=False)
        missing, unexpected = net.load_state_dict({k: v for k, v in state.items()}, strict=False)
        if missing or unexpected:
            raise DetectorError(f"{directory}: weights do not fit {meta['model']} with {len(mask_names)} classes")
        net.names = mask_names
        self.model.model = net.to(torch.device(device)).eval()
        self.device = device
        self.classifier = None
        self.rotations = 1           # two-stage: quarter turns the classifier averages
        if self.design == "two_stage":
            from pipeline.vision.classifier import load_classifier

            saved = load_classifier(directory)
            self.classifier, self.crop_px, self.rotations = saved.net, saved.crop_px, saved.rotations
            self.classifier.to(torch.device(device))
            if saved.classes != [self.names[k] for k in sorted(self.names)]:
                raise DetectorError(f"{directory}: the part classifier's classes differ from {META_FILE}'s names")
        self.proposals = None
        if meta.get("depth_proposals"):
            try:
                self.proposals = DepthProposalParams(**meta["depth_proposals"])
            except (TypeError, ValueError) as e:
                raise DetectorError(f"{directory / META_FILE}: depth_proposals: {e}") from None

    def detect(self, image_bgr: np.ndarray, conf: float = 0.25, depth_mm: np.ndarray | None = None,
               top_classes: int = TOP_CLASSES, classes: Collection[str] | None = None) -> list[Detection]:
        """Detections in an (H, W, 3) uint8 BGR image, masks at the image's size, confidence
        ``conf`` or more. The two-stage design also needs the frame's (H, W) depth in
        millimetres, and reports a mask under up to ``top_classes`` classes. ``classes``:
        only these may be reported (the classifier's probabilities renormalised over them;
        a one-stage detector's other detections dropped), e.g. the classes of the product
        family the robot assembles (:func:`pipeline.vision.catalogue.family_classes`)."""
        return self.name(self.find(image_bgr, conf, depth_mm), image_bgr, depth_mm, conf, top_classes, classes)

    def find(self, image_bgr: np.ndarray, conf: float = 0.25,
             depth_mm: np.ndarray | None = None) -> list[tuple[int, float, tuple, np.ndarray]]:
        """The ``(class id, confidence, box, mask)`` of the objects found, most confident first,
        for :meth:`name`: the YOLO network's (:func:`predicted_masks`; two-stage: class 0, the
        confidence its objectness) and, for a two-stage detector trained with depth proposals
        and given the frame's (H, W) ``depth_mm``, the depth frame's
        (:func:`pipeline.vision.depth_proposals.with_proposals`)."""
        return found_masks(self.model, image_bgr, self.imgsz, conf, self.device, depth_mm, self.proposals)

    def name(self, found: list[tuple[int, float, tuple, np.ndarray]], image_bgr: np.ndarray,
             depth_mm: np.ndarray | None = None, conf: float = 0.25, top_classes: int = TOP_CLASSES,
             classes: Collection[str] | None = None, probabilities: np.ndarray | None = None) -> list[Detection]:
        """:meth:`find`'s masks of ``image_bgr`` as :meth:`detect` reports them; two-stage,
        ``probabilities`` (:meth:`probabilities` of the same masks) saves classifying them again."""
        allowed = None if classes is None else np.array([self.names[k] in classes for k in sorted(self.names)])
        if self.classifier is None:
            return [Detection(c, self.names[c], s, b, m) for c, s, b, m in found
                    if s >= conf and (allowed is None or allowed[c])]
        if probabilities is None:
            probabilities = self.probabilities(found, image_bgr, depth_mm)
        if allowed is not None:
            probabilities = probabilities * allowed[None, :]
            probabilities = probabilities / np.maximum(probabilities.sum(axis=1, keepdims=True), 1e-12)
        detections = []
        for (_, objectness, box, mask), p in zip(found, probabilities, strict=True):
            for c in np.argsort(-p)[:top_classes]:
                if p[c] > 0 and objectness * p[c] >= conf:     # a class ruled out is never reported
                    detections.append(Detection(int(c), self.names[int(c)], float(objectness * p[c]), box, mask))
        return detections

    def probabilities(self, found: list[tuple[int, float, tuple, np.ndarray]], image_bgr: np.ndarray,
                      depth_mm: np.ndarray | None) -> np.ndarray:
        """Two-stage: the part classifier's (N, classes) probabilities for :meth:`find`'s N
        masks, from their RGB-D crops of the frame (``depth_mm`` (H, W) millimetres),
        averaged over the classifier's stored quarter turns."""
        if self.classifier is None:
            raise DetectorError("a one-stage detector has no part classifier")
        if depth_mm is None:
            raise DetectorError("the two-stage detector names its masks from RGB-D crops: pass the frame's depth")
        from pipeline.vision.classifier import class_probabilities
        from pipeline.vision.crops import object_crop, stack_crops

        crops = stack_crops([object_crop(image_bgr, depth_mm, m, self.crop_px) for _, _, _, m in found],
                            [-1] * len(found), self.crop_px)
        return class_probabilities(self.classifier, crops, rotations=self.rotations)


def objects_of(found: list[tuple[int, float, tuple, np.ndarray]]) -> list[Detection]:
    """:meth:`Detector.find`'s masks with the network's own confidence, each as one class
    ``object`` (two-stage: the first stage's objectness, before any naming): what a
    class-agnostic score of the masks reads."""
    return [Detection(0, "object", s, b, m) for _, s, b, m in found]


def predicted_masks(model: Any, image_bgr: np.ndarray, imgsz: int, conf: float,
                    device: str = "cpu") -> list[tuple[int, float, tuple[float, float, float, float], np.ndarray]]:
    """``(class id, confidence, box, mask)`` of each non-empty mask an ultralytics YOLO-seg
    ``model`` predicts in an (H, W, 3) BGR image at ``imgsz``, confidence ``conf`` or more;
    masks (H, W) bool at the image's size, ultralytics' native masks (``retina_masks``) computed
    inside their boxes only (:mod:`pipeline.vision.box_masks`)."""
    with torch_threads_kept():
        result = model.predict(image_bgr, imgsz=imgsz, conf=conf, device=device, verbose=False,
                               predictor=box_mask_predictor())[0]
    boxes = result.boxes
    return [(int(c), float(s), tuple(float(x) for x in b), m)
            for c, s, b, m in zip(boxes.cls.tolist(), boxes.conf.tolist(), boxes.xyxy.tolist(), result.box_masks,
                                  strict=True)
            if m.any()]


def found_masks(model: Any, image_bgr: np.ndarray, imgsz: int, conf: float, device: str = "cpu",
                depth_mm: np.ndarray | None = None,
                proposals: DepthProposalParams | None = None) -> list[tuple[int, float, tuple, np.ndarray]]:
    """:func:`predicted_masks` of the YOLO-seg ``model`` joined, given the (H, W) ``depth_mm``
    and ``proposals`` settings, with the depth frame's object masks (confidence
    ``proposals.objectness``, kept when at least ``conf``): what :meth:`Detector.find` reports."""
    found = predicted_masks(model, image_bgr, imgsz, conf, device)
    if proposals is None or depth_mm is None or proposals.objectness < conf:
        return found
    return with_proposals(found, depth_proposals(depth_mm, proposals), proposals.objectness, proposals.overlap_iou)


def small_class_names(classes: list[ObjectClass], limit_mm: float) -> set[str]:
    """The names of the catalogue classes whose longest side is shorter than ``limit_mm``."""
    return {c.name for c in classes if max(c.size_mm) < limit_mm}


def evaluate_detector(checkpoint: Path, data_yaml: Path, params: DetectorParams, split: str, out_dir: Path,
                      small: set[str] = frozenset(), plots: bool = False, class_agnostic: bool = False) -> dict:
    """ultralytics' own val of the YOLO network: box and mask mAP50 / mAP50-95 on ``split``
    (at the training size), overall and per class present there, and the mean mask mAP50
    over the classes named in ``small`` (None when none is present). ``class_agnostic``:
    every object counts as one class, ``object`` (the two-stage design's YOLO).
    ``plots``: ultralytics also draws its confusion matrices and prediction mosaics into
    ``out_dir``."""
    offline_ultralytics()
    from ultralytics import YOLO

    data_yaml = scratch_dataset(data_yaml, out_dir.with_name(out_dir.name + "_dataset"))
    model = YOLO(str(checkpoint))
    with torch_threads_kept():
        metrics = model.val(data=str(data_yaml.resolve()), split=split, imgsz=params.imgsz, batch=params.batch,
                            device=params.device, plots=plots, verbose=False, project=str(out_dir.parent.resolve()),
                            name=out_dir.name, exist_ok=True, single_cls=class_agnostic)
    names = {0: "object"} if class_agnostic else dataset_names(data_yaml)
    per_class = {}
    for k, class_id in enumerate(metrics.box.ap_class_index):
        per_class[names[int(class_id)]] = {
            "box_map50": round(float(metrics.box.ap50[k]), 4), "box_map50_95": round(float(metrics.box.ap[k]), 4),
            "mask_map50": round(float(metrics.seg.ap50[k]), 4), "mask_map50_95": round(float(metrics.seg.ap[k]), 4),
        }
    small_scores = [v["mask_map50"] for name, v in per_class.items() if name in small]
    return {
        "split": split,
        "box_map50": round(float(metrics.box.map50), 4), "box_map50_95": round(float(metrics.box.map), 4),
        "mask_map50": round(float(metrics.seg.map50), 4), "mask_map50_95": round(float(metrics.seg.map), 4),
        "small_mask_map50": round(float(np.mean(small_scores)), 4) if small_scores else None,
        "small_classes": sorted(name for name in per_class if name in small),
        "classes_scored": len(per_class),
        "per_class": per_class,
    }


def training_curve(run_dir: Path) -> list[dict]:
    """ultralytics' results.csv as rows of floats (epoch, losses, val metrics)."""
    with open(run_dir / "results.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    return [{k.strip(): float(v) for k, v in row.items()} for row in rows]

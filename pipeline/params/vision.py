"""The vision stages' sections of params.yaml: ``scenes`` (stacked bins rendered in SAPIEN,
with a randomised ``camera`` and ``lighting`` per view) and ``detector`` (ultralytics
YOLO11 segmentation, fully offline)."""

from __future__ import annotations

from typing import Annotated, Literal

from pydantic import Field, model_validator

from pipeline.params.base import INITS, Device, FieldError, Md5, Section, low_high, rule
from pipeline.params.paths import RepoPath

OPTIMIZERS = ("SGD", "AdamW", "Adam", "auto")   # ultralytics' optimizer names
DESIGNS = ("one_stage", "two_stage")           # pipeline.vision.detector.Detector


class CameraParams(Section):
    """A top-down-ish camera, randomised per view."""

    fovy_deg: Annotated[float, Field(ge=10, le=120)]
    height_m: Annotated[list[float], low_high(0, above=True)]   # above the tray floor
    tilt_deg: float                    # off vertical, at a random azimuth
    roll_deg: float                    # about the optical axis
    target_jitter_mm: float            # the look-at point around the tray centre


class LightingParams(Section):
    ambient: Annotated[list[float], low_high(0)]
    intensity: Annotated[list[float], low_high(0)]   # directional light, up to about 40 deg off vertical


class ScenesParams(Section):
    products: list[str] | None         # a scene holds one product's objects, filled up from its family (null: all)
    unseen_products: list[str]         # of those, products no train/val/test scene shows: split ``unseen``
    scenes: Annotated[int, Field(ge=1)]            # settled scenes (split train/val/test by scene)
    views_per_scene: Annotated[int, Field(ge=1)]   # randomised camera + lights per settled scene
    classifier_scenes: Annotated[int, Field(ge=0)]   # more scenes, one view each, for the part classifier only
    objects_per_scene: Annotated[int, Field(ge=1, le=254)]   # 8-bit instance maps
    image_width: Annotated[int, Field(ge=32)]
    image_height: Annotated[int, Field(ge=32)]
    tray_mm: Annotated[list[Annotated[float, Field(gt=0)]], Field(min_length=3, max_length=3)]  # length, width, wall
    drop_height_mm: Annotated[list[float], low_high(0)]   # an object starts this high above the pile so far ...
    drop_area: Annotated[float, Field(gt=0, le=1)]        # ... over this middle share of the tray
    drop_wave_size: Annotated[int, Field(ge=1)]           # objects dropped together ...
    drop_wave_s: Annotated[float, Field(ge=0)]            # ... and simulated this long before the next wave
    physics_hz: Annotated[int, Field(ge=60)]              # simulation steps a second
    settle_s: Annotated[float, Field(gt=0)]               # simulate at least this long ...
    settle_max_s: float                                   # ... and at most this long (>= settle_s) ...
    rest_speed_mm_s: Annotated[float, Field(gt=0)]        # ... until every object is slower than this
    contact_offset_mm: Annotated[float, Field(gt=0)]      # PhysX contact offset
    support_normal_deg: Annotated[float, Field(gt=0, lt=90)]   # a contact this near vertical is a support
    colour_jitter: Annotated[float, Field(ge=0, le=1)]    # +- on each RGB channel of an object's colour
    shadows: bool                                         # shadow maps (costly on the CPU renderer)
    camera: CameraParams
    lighting: LightingParams
    val_fraction: Annotated[float, Field(ge=0, lt=1)]     # share of scenes in each held-out split
    test_fraction: Annotated[float, Field(ge=0, lt=1)]
    min_visible_fraction: Annotated[float, Field(ge=0, le=1)]   # labelled for YOLO when this share is seen ...
    min_pixels: int                                       # ... and at least this many pixels
    cover_fraction: Annotated[float, Field(gt=0, le=1)]   # i covers j when it hides this share of j's silhouette
    workers: Annotated[int, Field(ge=1)]                  # parallel render processes
    scenes_per_task: Annotated[int, Field(ge=1)]          # scenes a task renders (shaders compile once a process)
    retries: Annotated[int, Field(ge=0)]                  # a failed task is retried this often
    enhanced_examples: Annotated[int, Field(ge=0)]        # vision-enhanced example images in reports/scenes/

    @model_validator(mode="after")
    def _splits_and_settling(self) -> ScenesParams:
        if self.val_fraction + self.test_fraction >= 1:
            raise FieldError("test_fraction", f"must leave training scenes: val_fraction + test_fraction must be "
                                              f"< 1, got {self.val_fraction} + {self.test_fraction}")
        if self.settle_max_s < self.settle_s:
            raise FieldError("settle_max_s", f"must be >= settle_s ({self.settle_s}), got {self.settle_max_s}")
        return self


class DetectorBaseParams(Section):
    """``detector.init: base``: fine-tune the promoted detector at ``path`` (its classes
    carried over by name, :mod:`pipeline.vision.detector_base`)."""

    path: RepoPath                     # a models/detector copy (`assemmate promote detector`)
    md5: Md5 | None                    # its md5, printed by promote; init base needs it


class AugmentParams(Section):
    """ultralytics' training augmentation, fit for a camera looking down on a tray."""

    degrees: Annotated[float, Field(ge=0, le=180)]      # random rotation +- (a top view has no up)
    flipud: Annotated[float, Field(ge=0, le=1)]         # vertical flip probability
    fliplr: Annotated[float, Field(ge=0, le=1)]         # horizontal flip probability
    scale: Annotated[float, Field(ge=0, lt=1)]          # zoom gain +- (0.5 shrinks an 8 mm ball below a stride)
    translate: Annotated[float, Field(ge=0, le=0.5)]    # shift, a share of the image


class ClassifierParams(Section):
    """The two-stage design's part classifier (:mod:`pipeline.vision.classifier`), trained on
    native-resolution RGB-D crops of the scenes' labelled objects."""

    crop_px: Annotated[int, Field(ge=16)]    # a crop is resampled to crop_px x crop_px (4 poolings: >= 16)
    width: Annotated[int, Field(ge=4)]                       # channels of the first conv block (then 2x, 4x, 4x)
    epochs: Annotated[int, Field(ge=1)]
    batch: Annotated[int, Field(ge=1)]
    lr: Annotated[float, Field(gt=0)]                        # peak of the one-cycle schedule (AdamW)
    rotations: Annotated[int, Field(ge=1, le=4)]             # quarter turns of a crop averaged at inference
    first_stage_masks: bool            # also train on the first stage's own masks of the train split (matched
                                       # to a true mask), not only on the true masks


class DepthProposalParams(Section):
    """The two-stage detector's masks from the depth frame (:mod:`pipeline.vision.depth_proposals`)."""

    enabled: bool                      # false: the YOLO network's masks only
    floor_tolerance_mm: Annotated[float, Field(gt=0)]   # a pixel this close to the floor's plane is floor
    min_height_mm: Annotated[float, Field(ge=0)]        # a pixel higher than this above the floor is an object's
    jump_mm: Annotated[float, Field(gt=0)]              # a depth step this large between neighbours cuts a region
    close_px: Annotated[int, Field(ge=0)]               # gaps this wide are closed (0 or 1: none)
    min_pixels: Annotated[int, Field(ge=1)]             # smaller regions are dropped
    objectness: Annotated[float, Field(gt=0, le=1)]     # a proposal's confidence, against the YOLO masks'
    overlap_iou: Annotated[float, Field(gt=0, le=1)]    # a proposal and a YOLO mask this alike are one object


class DetectorParams(Section):
    design: Literal[DESIGNS]           # one_stage: YOLO names the masks | two_stage: class-agnostic YOLO masks,
                                       # named by the part classifier
    model: Annotated[str, rule(lambda v: v.endswith(".yaml"), "an ultralytics model yaml (yolo11n-seg.yaml)")]
    weights: str | None                # a local .pt to fine-tune from (never downloaded); null: from scratch
    epochs: Annotated[int, Field(ge=1)]
    imgsz: Annotated[int, Field(ge=32, multiple_of=32)]   # training and prediction size
    batch: Annotated[int, Field(ge=1)]
    nominal_batch: Annotated[int, Field(ge=1)]     # ultralytics steps the optimiser every nominal_batch images
    warmup_epochs: Annotated[float, Field(ge=0)]
    workers: Annotated[int, Field(ge=0)]           # dataloader processes
    patience: int                                  # early stopping (epochs without improvement)
    optimizer: Literal[OPTIMIZERS]
    lr0: Annotated[float, Field(gt=0)]
    mosaic: Annotated[float, Field(ge=0, le=1)]    # mosaic augmentation probability
    close_mosaic: int                              # last epochs without mosaic
    augment: AugmentParams
    small_part_mm: Annotated[float, Field(gt=0)]   # a part this small (longest side) counts in the small-part mAP
    device: Device
    init: Literal[INITS]               # scratch: from the yaml (or weights) | base: from the promoted detector
    base: DetectorBaseParams
    classifier: ClassifierParams       # two_stage only
    depth_proposals: DepthProposalParams   # two_stage only

    @model_validator(mode="after")
    def _one_start(self) -> DetectorParams:
        if self.init == "base" and self.base.md5 is None:
            raise FieldError("base.md5", "must name the promoted detector with init base (`assemmate promote "
                                         "detector` prints it), got null")
        if self.init == "base" and self.design == "two_stage":
            raise FieldError("init", "base carries a one-stage detector's classes over by name; the two-stage design "
                                     "trains from scratch (init scratch) or set design one_stage")
        if self.init == "base" and self.weights is not None:
            raise FieldError("weights", f"must be null with init base (one starting point), got {self.weights!r}")
        return self

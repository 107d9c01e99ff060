"""The typed ``grasp`` section of ``params.yaml`` (the grasp stage).

It arrives in :attr:`pipeline.config.Params.extra` and is checked like every other section
(unknown, missing or mistyped keys are a :class:`ConfigError` naming the key); the range
checks live in each dataclass's ``__post_init__``.
"""

from __future__ import annotations

from dataclasses import dataclass

from pipeline.config import Params, checked_section
from pipeline.errors import ConfigError

PLANNERS = ("geometric", "mllm", "oracle")
PERCEPTIONS = ("ground_truth", "detector")
SIM_BACKENDS = ("physx_cpu", "physx_cuda")


def _require(ok: bool, key: str, what: str, value: object) -> None:
    if not ok:
        raise ConfigError(f"params: 'params.yaml.grasp.{key}' must be {what}, got {value!r}")


@dataclass(frozen=True)
class CasesParams:
    single: int                # single-hop planning cases (one target part)
    multi: int                 # multi-hop planning cases (an ordered target sequence)
    runs: int                  # runs a case, each in another held-out scene
    max_targets: int           # a multi-hop case keeps at most this many targets
    prefer_buried: bool        # rank a case's scenes by how buried its first target is
    answers: str               # predicted (the QA model's answers) | gold (the reference answers)

    def __post_init__(self) -> None:
        for key in ("single", "multi"):
            _require(getattr(self, key) >= 0, f"cases.{key}", ">= 0", getattr(self, key))
        _require(self.runs >= 1, "cases.runs", ">= 1", self.runs)
        _require(self.max_targets >= 2, "cases.max_targets", ">= 2", self.max_targets)
        _require(self.answers in ("predicted", "gold"), "cases.answers", "predicted or gold", self.answers)


@dataclass(frozen=True)
class GripperParams:
    max_width_mm: float        # widest object span the fingers close on (Panda opens 80 mm)
    finger_depth_mm: list[float]  # how far the fingertips reach below an object's top, deepest
                               # preferred (a shallower grip fits between neighbours)
    finger_width_mm: float     # a finger's extent across the closing axis
    finger_thickness_mm: float # ... and along it, from the tip up to finger_step_mm ...
    finger_step_mm: float
    finger_upper_thickness_mm: float  # ... and above that (a Panda finger widens outwards)
    clearance_mm: float        # free space wanted around each finger
    tip_below_tcp_mm: float    # the fingertips' lowest point below the tool centre point
    floor_gap_mm: float        # the fingertips stop this far above the tray floor (< 0: pressed onto it)
    max_contact_points: int    # a grasp touching more scene points than this is in collision
    angles: int                # closing directions tried (over 180 deg)
    offsets: int               # grasp centres tried along the object's long axis

    def __post_init__(self) -> None:
        _require(bool(self.finger_depth_mm) and min(self.finger_depth_mm) > 0, "gripper.finger_depth_mm",
                 "a non-empty list of depths > 0", self.finger_depth_mm)
        for key in ("max_width_mm", "finger_width_mm", "finger_thickness_mm", "finger_step_mm",
                    "finger_upper_thickness_mm"):
            _require(getattr(self, key) > 0, f"gripper.{key}", "> 0", getattr(self, key))
        _require(self.floor_gap_mm > -5, "gripper.floor_gap_mm", "> -5", self.floor_gap_mm)
        for key in ("clearance_mm", "tip_below_tcp_mm"):
            _require(getattr(self, key) >= 0, f"gripper.{key}", ">= 0", getattr(self, key))
        _require(self.max_contact_points >= 0, "gripper.max_contact_points", ">= 0", self.max_contact_points)
        _require(self.angles >= 1, "gripper.angles", ">= 1", self.angles)
        _require(self.offsets >= 1 and self.offsets % 2 == 1, "gripper.offsets", "odd and >= 1", self.offsets)


@dataclass(frozen=True)
class OcclusionParams:
    border_px: int             # masks closer than this many pixels touch
    height_margin_mm: float    # an object is above another when higher by this at their border
    min_overlap: float         # ... and this share of its points lie over the other's footprint

    def __post_init__(self) -> None:
        _require(self.border_px >= 1, "occlusion.border_px", ">= 1", self.border_px)
        _require(self.height_margin_mm >= 0, "occlusion.height_margin_mm", ">= 0", self.height_margin_mm)
        _require(0 <= self.min_overlap <= 1, "occlusion.min_overlap", "in [0, 1]", self.min_overlap)


@dataclass(frozen=True)
class MllmParams:
    endpoint: str | None       # OpenAI-compatible base URL (".../v1"); null: the mllm planner is off
    model: str
    api_key_env: str           # environment variable holding the key (never logged, may be unset)
    timeout_s: float
    max_reply_bytes: int

    def __post_init__(self) -> None:
        if self.endpoint is not None:
            _require(self.endpoint.startswith(("http://", "https://")), "mllm.endpoint", "an http(s) URL",
                     self.endpoint)
        _require(self.timeout_s > 0, "mllm.timeout_s", "> 0", self.timeout_s)
        _require(self.max_reply_bytes >= 256, "mllm.max_reply_bytes", ">= 256", self.max_reply_bytes)


@dataclass(frozen=True)
class GraspParams:
    robot: str
    sim_backend: str
    sim_hz: int
    control_hz: int
    contact_offset_mm: float
    robot_base_xyz_m: list[float]
    place_xyz_m: list[float]
    camera_height_m: float
    lift_m: float
    settle_s: float
    perception: list[str]
    planners: list[str]
    detector_conf: float
    max_grasps_per_target: int
    max_attempts_per_object: int
    cases: CasesParams
    gripper: GripperParams
    occlusion: OcclusionParams
    mllm: MllmParams
    workers: int
    frame_strips: int

    def __post_init__(self) -> None:
        _require(self.robot == "panda", "robot", "panda (the arm shipped with ManiSkill)", self.robot)
        _require(self.sim_backend in SIM_BACKENDS, "sim_backend", " or ".join(SIM_BACKENDS), self.sim_backend)
        _require(self.sim_hz >= 60, "sim_hz", ">= 60", self.sim_hz)
        _require(self.control_hz >= 1 and self.sim_hz % self.control_hz == 0, "control_hz",
                 "a divisor of sim_hz", self.control_hz)
        _require(self.contact_offset_mm > 0, "contact_offset_mm", "> 0", self.contact_offset_mm)
        for key in ("robot_base_xyz_m", "place_xyz_m"):
            _require(len(getattr(self, key)) == 3, key, "[x, y, z]", getattr(self, key))
        _require(self.camera_height_m > 0, "camera_height_m", "> 0", self.camera_height_m)
        _require(self.lift_m > 0, "lift_m", "> 0", self.lift_m)
        _require(self.settle_s >= 0, "settle_s", ">= 0", self.settle_s)
        _require(bool(self.perception) and set(self.perception) <= set(PERCEPTIONS), "perception",
                 f"a non-empty list of {', '.join(PERCEPTIONS)}", self.perception)
        _require(bool(self.planners) and set(self.planners) <= set(PLANNERS), "planners",
                 f"a non-empty list of {', '.join(PLANNERS)}", self.planners)
        _require("mllm" not in self.planners or self.mllm.endpoint is not None, "mllm.endpoint",
                 "set when planners lists mllm", self.mllm.endpoint)
        _require(0 < self.detector_conf < 1, "detector_conf", "in (0, 1)", self.detector_conf)
        _require(self.max_grasps_per_target >= 1, "max_grasps_per_target", ">= 1", self.max_grasps_per_target)
        _require(self.max_attempts_per_object >= 1, "max_attempts_per_object", ">= 1", self.max_attempts_per_object)
        _require(self.workers >= 1, "workers", ">= 1", self.workers)
        _require(self.frame_strips >= 0, "frame_strips", ">= 0", self.frame_strips)

    def settings(self) -> list[tuple[str, str]]:
        """The (planner, perception) pairs evaluated. The oracle reads the simulator's
        relation, so it runs with ground-truth perception only."""
        return [(planner, perception) for planner in self.planners for perception in self.perception
                if not (planner == "oracle" and perception != "ground_truth")]


def grasp_params(params: Params) -> GraspParams:
    if "grasp" not in params.extra:
        raise ConfigError("params: missing section 'grasp' in params.yaml")
    return checked_section(GraspParams, params.extra["grasp"], "params.yaml.grasp")

"""The ``grasp`` section of params.yaml: QA answers -> grasp plans run by a Panda in
ManiSkill, with its planning ``cases``, the ``gripper`` geometry, the geometric planner's
``occlusion`` estimate and the optional ``mllm`` planner."""

from __future__ import annotations

from typing import Annotated, Literal

from pydantic import Field, model_validator

from pipeline.grasping.choices import ANSWERS, EXECUTORS, PERCEPTIONS, PLANNERS, ROBOTS, SIM_BACKENDS
from pipeline.params.base import FieldError, Section, rule

Positive = Annotated[float, Field(gt=0)]
XYZ = Annotated[list[float], Field(min_length=3, max_length=3)]   # [x, y, z]


class CasesParams(Section):
    single: Annotated[int, Field(ge=0)]        # single-hop planning cases (one target part)
    multi: Annotated[int, Field(ge=0)]         # multi-hop planning cases (an ordered target sequence)
    runs: Annotated[int, Field(ge=1)]          # runs a case, each in another held-out scene
    max_targets: Annotated[int, Field(ge=2)]   # a multi-hop case keeps at most this many targets
    prefer_buried: bool                        # rank a case's scenes by how buried its first target is
    answers: Literal[ANSWERS]                  # predicted (the QA model's answers) | gold (the reference answers)


class GripperParams(Section):
    """Antipodal grasps, upright and tilted (geometry from the Panda hand's collision shapes)."""

    max_width_mm: Positive             # widest object span the fingers close on (Panda opens 80 mm)
    finger_depth_mm: Annotated[list[Positive], Field(min_length=1)]   # reach below an object's top, deepest
                                       # preferred (a shallower grip fits between neighbours)
    finger_width_mm: Positive          # a finger's extent across the closing axis
    finger_thickness_mm: Positive      # ... and along it, from the tip up to finger_step_mm ...
    finger_step_mm: Positive
    finger_upper_thickness_mm: Positive   # ... and above that (a Panda finger widens outwards)
    clearance_mm: Annotated[float, Field(ge=0)]       # free space wanted around each finger
    preshape_margin_mm: Annotated[float, Field(ge=0)]  # each finger opens this much wider than span + clearance
    tip_below_tcp_mm: Annotated[float, Field(ge=0)]   # the fingertips' lowest point below the tool centre point
    floor_gap_mm: Annotated[float, Field(gt=-5)]      # fingertips stop this far above the floor (< 0: pressed)
    max_contact_points: Annotated[int, Field(ge=0)]   # a grasp touching more scene points is in collision
    angles: Annotated[int, Field(ge=1)]               # closing directions tried (over 180 deg)
    offsets: Annotated[int, Field(ge=1), rule(lambda v: v % 2 == 1, "odd")]   # centres along the long axis
    antipodal_deg: Annotated[float, Field(gt=0, le=90)]   # a contact's outline normal within this of the closing line
    tilt_deg: Annotated[float, Field(ge=0, lt=60)]        # tilted family: approach this far off vertical (0: none)


class OcclusionParams(Section):
    """The geometric planner's "lies on" estimate from masks and depth."""

    border_px: Annotated[int, Field(ge=1)]            # masks closer than this many pixels touch
    height_margin_mm: Annotated[float, Field(ge=0)]   # an object is above another when higher by this ...
    max_step_mm: Annotated[float, Field(gt=0)]        # ... but by no more (higher, it bridges over it) ...
    min_overlap: Annotated[float, Field(ge=0, le=1)]  # ... and this share of its points lie over the other


class MllmParams(Section):
    """The mllm planner (off unless grasp.planners lists it)."""

    endpoint: Annotated[str, rule(lambda v: v.startswith(("http://", "https://")), "an http(s) URL")
                        ] | None       # OpenAI-compatible base URL (".../v1"); null: the planner is off
    model: str
    api_key_env: str                   # environment variable holding the key (never logged, may be unset)
    timeout_s: Positive
    max_reply_bytes: Annotated[int, Field(ge=256)]


class GraspParams(Section):
    robot: Literal[ROBOTS]             # ships with ManiSkill (docs/grasping.md)
    sim_backend: Literal[SIM_BACKENDS]  # physx_cuda: the detector runs on CUDA too
    sim_hz: Annotated[int, Field(ge=60)]      # physics steps a second
    control_hz: Annotated[int, Field(ge=1)]   # arm commands a second (pd_joint_pos); divides sim_hz
    contact_offset_mm: Positive        # PhysX contact offset in the task
    robot_base_xyz_m: XYZ              # the Panda's base, facing +x
    place_xyz_m: XYZ                   # where picked objects are released
    camera_height_m: Positive          # overhead RGB-D camera above the tray centre
    lift_m: Positive                   # a pick lifts this far above the tray walls
    settle_s: Annotated[float, Field(ge=0)]   # simulated before the first picture
    perception: Annotated[list[Literal[PERCEPTIONS]], Field(min_length=1)]
    planners: Annotated[list[Literal[PLANNERS]], Field(min_length=1)]
    executors: Annotated[list[Literal[EXECUTORS]], Field(min_length=1)]   # physical: the arm grasps | teleport:
                                       # the chosen object is removed without a grasp (planning apart from grasping)
    detector_conf: Annotated[float, Field(gt=0, lt=1)]   # detections below this confidence are ignored ...
    target_conf: Annotated[float, Field(gt=0, lt=1)] | None   # ... but the target's best one down to this (null: off)
    product_prior: bool               # the detector names masks among the case's product family's classes only
    max_grasps_per_target: Annotated[int, Field(ge=1)]   # grasps a target may take before it is not reached
    max_attempts_per_object: Annotated[int, Field(ge=1)]  # failed picks at one spot before giving it up
    clear_above_contacts: Annotated[int, Field(ge=0)] | None   # pick a free neighbour first when the chosen
                                       # object's grasp would touch more scene points than this (null: never)
    isolated_poses: Annotated[int, Field(ge=0)]   # the isolated-grasp benchmark: rest poses a class alone (0: off)
    clutter_picks: Annotated[int, Field(ge=0)] | None   # the in-clutter benchmark: free objects of a class in the
                                       # test scenes picked once each (0: off; null: every free object)
    cases: CasesParams
    gripper: GripperParams
    occlusion: OcclusionParams
    mllm: MllmParams
    workers: Annotated[int, Field(ge=1)]      # parallel simulation processes
    frame_strips: Annotated[int, Field(ge=0)]  # episodes a setting drawn as frame strips

    @model_validator(mode="after")
    def _across_keys(self) -> GraspParams:
        if self.sim_hz % self.control_hz:
            raise FieldError("control_hz", f"must divide sim_hz ({self.sim_hz}), got {self.control_hz}")
        for key in ("perception", "planners", "executors"):
            values = getattr(self, key)
            if len(set(values)) < len(values):
                raise FieldError(key, f"names a value more than once, got {values}")
        if self.target_conf is not None and self.target_conf >= self.detector_conf:
            raise FieldError("target_conf", f"must be below detector_conf ({self.detector_conf}), got "
                                            f"{self.target_conf}")
        margin, step = self.occlusion.height_margin_mm, self.occlusion.max_step_mm
        if step <= margin:
            raise FieldError("occlusion.max_step_mm",
                             f"must be above occlusion.height_margin_mm ({margin}), got {step}")
        if "mllm" in self.planners and self.mllm.endpoint is None:
            raise FieldError("mllm.endpoint", "must be set when planners lists mllm, got None")
        return self

    def settings(self) -> list[tuple[str, str, str]]:
        """The (planner, perception, executor) triples evaluated. The oracle reads the
        simulator's relation, so it runs with ground-truth perception only."""
        return [(planner, perception, executor) for executor in self.executors for planner in self.planners
                for perception in self.perception if not (planner == "oracle" and perception != "ground_truth")]


def setting_name(planner: str, perception: str, executor: str) -> str:
    """``geometric/ground_truth`` (the physical executor), ``oracle/ground_truth@teleport``."""
    return f"{planner}/{perception}" + ("" if executor == "physical" else f"@{executor}")

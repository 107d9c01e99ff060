"""pipeline.params.grasp: nested sections, rules across keys, settings(); choices from
pipeline.grasping.choices."""

from __future__ import annotations

import pytest

from pipeline.grasping.choices import ANSWERS, PERCEPTIONS, PLANNERS, ROBOTS, SIM_BACKENDS
from pipeline.params import CasesParams, GraspParams, validate_params
from tests.params.conftest import error_of


def test_the_choices_are_the_grasping_packages_own():
    fields = GraspParams.model_fields
    assert fields["robot"].annotation.__args__ == ROBOTS
    assert fields["sim_backend"].annotation.__args__ == SIM_BACKENDS
    assert CasesParams.model_fields["answers"].annotation.__args__ == ANSWERS
    assert set(PLANNERS) == {"geometric", "mllm", "oracle"} and set(PERCEPTIONS) == {"ground_truth", "detector"}


@pytest.mark.parametrize("mutate, message", [
    (lambda d: d["grasp"].update(control_hz=30), "grasp.control_hz: must divide sim_hz (400), got 30"),
    (lambda d: d["grasp"].update(planners=["geometric", "mllm"]),
     "grasp.mllm.endpoint: must be set when planners lists mllm, got None"),
    (lambda d: d["grasp"].update(planners=["telepathy"]),
     "grasp.planners[0]: must be 'geometric', 'mllm' or 'oracle', got 'telepathy'"),
    (lambda d: d["grasp"].update(perception=[]), "grasp.perception: must have at least 1 item, got []"),
    (lambda d: d["grasp"].update(robot="ur3"), "grasp.robot: must be 'panda', got 'ur3'"),
    (lambda d: d["grasp"].update(robot_base_xyz_m=[0, 0]), "grasp.robot_base_xyz_m: must have exactly 3 items"),
    (lambda d: d["grasp"].update(detector_conf=1), "grasp.detector_conf: must be in (0, 1), got 1"),
    (lambda d: d["grasp"].update(target_conf=0.3), "grasp.target_conf: must be below detector_conf (0.25), got 0.3"),
    (lambda d: d["grasp"]["cases"].update(max_targets=1), "grasp.cases.max_targets: must be >= 2, got 1"),
    (lambda d: d["grasp"]["cases"].update(answers="oracle"), "grasp.cases.answers: must be 'predicted' or 'gold'"),
    (lambda d: d["grasp"]["cases"].update(runs="3"), "grasp.cases.runs: must be an integer, got '3'"),
    (lambda d: d["grasp"]["gripper"].update(offsets=4), "grasp.gripper.offsets: must be odd, got 4"),
    (lambda d: d["grasp"]["gripper"].update(offsets=-1), "grasp.gripper.offsets: must be >= 1, got -1"),
    (lambda d: d["grasp"]["gripper"].update(finger_depth_mm=[]), "grasp.gripper.finger_depth_mm: must have at least 1"),
    (lambda d: d["grasp"]["gripper"].update(finger_depth_mm=[15, -8]),
     "grasp.gripper.finger_depth_mm[1]: must be > 0, got -8"),
    (lambda d: d["grasp"]["gripper"].update(floor_gap_mm=-5), "grasp.gripper.floor_gap_mm: must be > -5, got -5"),
    (lambda d: d["grasp"]["occlusion"].update(min_overlap=2), "grasp.occlusion.min_overlap: must be in [0, 1], got 2"),
    (lambda d: d["grasp"]["occlusion"].update(max_step_mm=2),
     "grasp.occlusion.max_step_mm: must be above occlusion.height_margin_mm (3.0), got 2"),
    (lambda d: d["grasp"]["mllm"].update(endpoint="127.0.0.1:8000"),
     "grasp.mllm.endpoint: must be an http(s) URL, got '127.0.0.1:8000'"),
    (lambda d: d["grasp"]["mllm"].update(max_reply_bytes=100), "grasp.mllm.max_reply_bytes: must be >= 256, got 100"),
    (lambda d: d["grasp"].update(executors=["magic"]), "grasp.executors[0]: must be 'physical' or 'teleport', "
                                                       "got 'magic'"),
    (lambda d: d["grasp"].update(executors=[]), "grasp.executors: must have at least 1 item, got []"),
    (lambda d: d["grasp"].update(executors=["teleport", "teleport"]),
     "grasp.executors: names a value more than once, got ['teleport', 'teleport']"),
])
def test_grasp_is_checked(mutate, message):
    assert error_of(mutate).startswith(f"params.yaml: {message}")


def test_the_mllm_planner_with_an_endpoint_and_the_settings(raw):
    raw["grasp"].update(planners=["mllm", "oracle"], perception=["detector", "ground_truth"], executors=["physical"])
    raw["grasp"]["mllm"]["endpoint"] = "http://127.0.0.1:8000/v1"
    grasp = validate_params(raw, "params.yaml").grasp
    assert grasp.settings() == [("mllm", "detector", "physical"), ("mllm", "ground_truth", "physical"),
                                ("oracle", "ground_truth", "physical")]

"""One short episode in the registered ManiSkill task: the Panda grasps and lifts a lone
object (a flat gasket too, and with a tilted approach), a one-pick clutter case aims at its
object, and the task reproduces a scene's settled poses."""

from __future__ import annotations

import numpy as np
import pytest

from pipeline.grasping.cases import PlanningCase
from pipeline.grasping.episode import FLOOR_POINT_M, EpisodeRunner, capture
from pipeline.grasping.execution import Executor
from pipeline.grasping.grasp_pose import grasp_candidates
from pipeline.grasping.planners import ChosenObjectPlanner, GeometricPlanner, OraclePlanner
from pipeline.grasping.task import BinPickConfig, make_env
from pipeline.params import load_params
from pipeline.vision.catalogue import read_catalogue
from pipeline.vision.vulkan import ensure_vulkan
from tests.conftest import REPO

pytestmark = pytest.mark.sim   # ManiSkill episodes, mplib


@pytest.fixture(scope="module")
def env(objects_dir):
    ensure_vulkan()
    params = load_params(REPO / "params.yaml")
    config = BinPickConfig.from_params(read_catalogue(objects_dir), str(objects_dir), params.scenes, params.grasp)
    env = make_env(config, params.grasp.sim_backend)
    yield env
    env.close()


def lone(name: str, z: float, extra: list | None = None) -> dict:
    objects = [{"object": 0, "class_id": 0, "name": name, "pose": [0.02, -0.01, z, 1.0, 0.0, 0.0, 0.0]}]
    return {"scene": "lone", "family": "HTRV", "split": "test", "seed": 3, "objects": objects + (extra or []),
            "on": []}


@pytest.mark.parametrize("planner, executor", [(OraclePlanner(), "physical"), (None, "physical"),
                                               (None, "teleport")])
def test_one_short_episode_grasps_and_lifts_a_lone_object(env, planner, executor):
    params = load_params(REPO / "params.yaml").grasp
    planner = planner or GeometricPlanner(params.occlusion)
    case = PlanningCase("lone", "single", "Which part?", "HTRV16M_B0A", ("Valve_Body",), "Valve_Body")
    result = EpisodeRunner(env, params).run(case, lone("Valve_Body", 0.03), planner, "ground_truth", executor,
                                            frames=True)
    assert result.reached == [True] and result.steps == [1] and result.optimal_steps == [1]
    assert result.record()["executor"] == executor and result.record()["budget"] == params.max_grasps_per_target
    (operation,) = result.operations
    assert operation.success and operation.optimal and operation.lifted == "Valve_Body"
    assert operation.truth_id == 0 and operation.attempt == 0
    assert operation.held_at_close is (True if executor == "physical" else None)
    assert env.unwrapped.in_scene == []                  # placed outside the tray: out of the scene
    assert len(result.frames) == 2 and result.frames[0].shape == (240, 320, 3)


def test_a_flat_gasket_is_pinched_at_the_floor_and_lifted(env):
    # 1.5 mm thick: at sim_hz 100 the closing fingers rode over its edge every time
    params = load_params(REPO / "params.yaml").grasp
    case = PlanningCase("gasket", "single", "Which part?", "HTRV16M_B0A", ("Graphite_Gasket",), "Graphite_Gasket")
    result = EpisodeRunner(env, params).run(case, lone("Graphite_Gasket", 0.001), GeometricPlanner(params.occlusion),
                                            "ground_truth")
    assert result.reached == [True] and result.steps == [1]             # the first pick holds it
    assert result.operations[0].family == "floor"


def test_a_tilted_grasp_reaches_lifts_and_places_a_lone_object(env):
    params = load_params(REPO / "params.yaml").grasp
    env.reset(seed=0, options={"reconfigure": True, "scene": lone("Valve_Body", 0.03)})
    executor = Executor(env, params.place_xyz_m, params.lift_m, params.gripper)
    executor.go_to_place()
    observation = capture(env)
    points = observation.points()
    mine = observation.segmentation == 0
    others = ~mine & (observation.depth_m > 0) & (points[..., 2] > FLOOR_POINT_M)
    ranked = grasp_candidates(points[mine], points[others][::4], params.gripper)
    leaning = [g for g in ranked if g.family == "tilted" and g.contacts == 0]
    grasp = next(r for r in map(executor.reachable, leaning) if r is not None)
    assert abs(grasp.approach[2]) < np.cos(np.radians(params.gripper.tilt_deg - 1))
    outcome = executor.pick(grasp, 0)
    assert outcome.lifted == 0 and outcome.held_at_close


def test_every_executor_draws_the_same_ik_restarts_whatever_ran_before(env):
    # mplib's IK takes its random restarts from the C library's rand(), which every IK call
    # advances: unseeded, which grasps passed the reachability test depended on the episodes
    # the process had run before
    params = load_params(REPO / "params.yaml").grasp
    env.reset(seed=0, options={"reconfigure": True, "scene": lone("Valve_Body", 0.03)})
    model = Executor(env, params.place_xyz_m, params.lift_m, params.gripper).solver.planner.pinocchio_model
    first = [model.get_random_configuration() for _ in range(3)]
    model.get_random_configuration()
    model = Executor(env, params.place_xyz_m, params.lift_m, params.gripper).solver.planner.pinocchio_model
    assert np.array_equal([model.get_random_configuration() for _ in range(3)], first)


def test_a_clutter_case_takes_one_pick_at_its_own_object(env):
    params = load_params(REPO / "params.yaml").grasp
    scene = lone("Valve_Body", 0.03, [{"object": 1, "class_id": 1, "name": "Beaker",
                                      "pose": [-0.07, 0.05, 0.03, 1.0, 0.0, 0.0, 0.0]}])
    case = PlanningCase("clutter_Beaker_0", "clutter", "", "HTRV16M_B0A", ("Beaker",), "Beaker", object=1, budget=1)
    result = EpisodeRunner(env, params).run(case, scene, ChosenObjectPlanner(1), "ground_truth")
    (operation,) = result.operations
    assert operation.truth_id == 1 and result.record()["budget"] == 1
    assert result.reached == [operation.success]


def test_the_task_loads_a_scene_at_its_poses_and_sees_it(env):
    env.reset(seed=0, options={"reconfigure": True, "scene": lone("Valve_Body", 0.02)})
    base = env.unwrapped
    assert base.names == ["Valve_Body"]
    assert np.allclose(base.objects[0].pose.p[0].numpy(), [0.02, -0.01, 0.02], atol=1e-6)
    base.agent.robot.set_qpos(base.agent.robot.get_qpos() * 0 + np.array([0, -1.2, 0, -2.8, 0, 1.6, 0.8, 0.04, 0.04]))
    observation = capture(env)
    seen = observation.segmentation == 0
    assert seen.sum() > 500                              # the body, seen from above
    points = observation.points()[seen]
    assert np.allclose(np.median(points[:, :2], axis=0), [0.02, -0.01], atol=0.01)
    assert abs(np.median(observation.points()[observation.segmentation == -1][:, 2])) < 2e-3   # the tray floor

"""The episode runner's grasp decisions without a simulator (an executor stand-in): clearing
a neighbour out of a grasp's way."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np

from pipeline.grasping.episode import EpisodeRunner, FailureMemory
from pipeline.grasping.grasp_pose import GraspPose
from pipeline.params import load_params
from tests.conftest import REPO
from tests.grasping.test_clearing import tray_patch

BOXED_IN = {   # a 20 mm target with a 20 mm box 6 mm off each side: no finger fits beside it, while
               # each outer box leaves the fingers room at its far ends
    "target": (-10, 10, -10, 10), "east": (16, 36, -10, 10), "west": (-36, -16, -10, 10),
    "north": (-10, 10, 16, 36), "south": (-10, 10, -36, -16)}


class _Executor:
    """Every grasp has an arm pose."""

    @staticmethod
    def reachable(grasp: GraspPose) -> GraspPose:
        return grasp


def _runner(executor: _Executor) -> EpisodeRunner:
    runner = EpisodeRunner(SimpleNamespace(unwrapped=None), load_params(REPO / "params.yaml").grasp)
    runner.executor = executor
    return runner


def _observation(points: np.ndarray) -> SimpleNamespace:
    return SimpleNamespace(depth_m=np.ones(points.shape[:2], np.float32))


def test_a_boxed_in_target_makes_the_runner_pick_a_free_neighbour_with_a_clean_grasp_first():
    runner = _runner(_Executor())
    points, percepts = tray_patch(BOXED_IN)
    observation, target = _observation(points), 0
    index, grasp, reason, clears = runner._room_for(points, observation, percepts, target, FailureMemory(), None)
    assert index == target and grasp is not None and grasp.contacts > 0      # without clearing: a touching grasp
    above = runner._room_for(points, observation, percepts, target, FailureMemory(), grasp.contacts)
    assert above[0] == target and above[3] is None                           # touching no more than the limit
    index, grasp, reason, clears = runner._room_for(points, observation, percepts, target, FailureMemory(), 0)
    assert index != target and percepts[index].name in ("east", "west", "north", "south")
    assert grasp is not None and grasp.contacts == 0 and reason == "" and clears == "target"


def test_clearing_leaves_the_cases_later_targets_in_the_tray_for_their_turn():
    runner = _runner(_Executor())
    points, percepts = tray_patch(BOXED_IN)
    observation, target, memory = _observation(points), 0, FailureMemory()
    index, _, _, clears = runner._room_for(points, observation, percepts, target, memory, 0, {"east", "west", "north"})
    assert percepts[index].name == "south" and clears == "target"
    index, grasp, _, clears = runner._room_for(points, observation, percepts, target, memory, 0,
                                               {"east", "west", "north", "south"})
    assert index == target and clears is None and grasp.contacts > 0

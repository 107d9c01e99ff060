"""The removal rule and the geometric planner on hand-made stacks (masks + heights)."""

from __future__ import annotations

import random

import numpy as np
import pytest

from pipeline.grasping.occlusion import blockers, next_removal, optimal_next, pair_agreement, perceived_relation
from pipeline.grasping.perception import Observation, Percept
from pipeline.grasping.planners import GeometricPlanner, OraclePlanner, PlanningState
from pipeline.params.grasp import OcclusionParams

PARAMS = OcclusionParams(border_px=3, height_margin_mm=3.0, max_step_mm=20.0, min_overlap=0.05)
SHAPE = (120, 160)


def render(boxes: dict[str, tuple[int, int, int, int, float]]) -> tuple[list[Percept], np.ndarray]:
    """A top view of axis-aligned boxes ``name: (row0, col0, row1, col1, top height m)``:
    each pixel shows the highest box over it (its visible mask) at that box's height."""
    heights = np.zeros(SHAPE)
    owner = np.full(SHAPE, -1)
    names = list(boxes)
    for k, name in sorted(enumerate(names), key=lambda item: boxes[item[1]][4]):
        r0, c0, r1, c1, top = boxes[name]
        heights[r0:r1, c0:c1] = top
        owner[r0:r1, c0:c1] = k
    percepts = [Percept(name, name, owner == k, 1.0, k) for k, name in enumerate(names) if (owner == k).any()]
    return percepts, heights


def state(boxes: dict, target: str) -> PlanningState:
    percepts, heights = render(boxes)
    observation = Observation(np.zeros((*SHAPE, 3), np.uint8), np.ones(SHAPE, np.float32), np.eye(3), np.eye(4),
                              np.full(SHAPE, -1, np.int32))
    return PlanningState(observation, percepts, target, heights)


def removal_order(boxes: dict, target: str) -> list[str]:
    """Let the geometric planner pick until it picks the target; each pick removes the box."""
    boxes = dict(boxes)
    planner = GeometricPlanner(PARAMS)
    order = []
    while len(order) < 10:
        s = state(boxes, target)
        name = s.percepts[planner.choose(s).index].name
        order.append(name)
        if name == target:
            return order
        del boxes[name]
    raise AssertionError(f"no end: {order}")


def test_two_object_stack_removes_the_top_one_first():
    boxes = {"base": (30, 30, 90, 130, 0.030), "nut": (45, 60, 70, 95, 0.045)}
    assert perceived_relation([p.mask for p in state(boxes, "base").percepts], render(boxes)[1], PARAMS) == {(1, 0)}
    assert removal_order(boxes, "base") == ["nut", "base"]
    assert removal_order(boxes, "nut") == ["nut"]


def test_three_object_stack_in_order_and_a_tall_neighbour_is_left_alone():
    boxes = {"plate": (20, 20, 100, 110, 0.010),       # on the floor
             "block": (35, 35, 85, 95, 0.025),         # on the plate
             "cap": (50, 50, 70, 80, 0.040),           # on the block
             "tower": (20, 112, 100, 150, 0.080)}      # beside the plate, taller, touching it
    assert removal_order(boxes, "plate") == ["cap", "block", "plate"]
    assert removal_order(boxes, "block") == ["cap", "block"]


def test_a_long_bar_across_a_small_block_lies_on_it():
    """A seventh of the bar lies over the block's footprint: the rule before
    (``min_overlap`` 0.3 of the upper object's pixels) took it for a neighbour."""
    boxes = {"block": (50, 60, 70, 80, 0.030), "bar": (55, 10, 65, 150, 0.040)}
    masks, heights = [p.mask for p in state(boxes, "block").percepts], render(boxes)[1]
    assert perceived_relation(masks, heights, PARAMS) == {(1, 0)}
    assert perceived_relation(masks, heights, PARAMS.model_copy(update={"min_overlap": 0.3})) == set()
    assert removal_order(boxes, "block") == ["bar", "block"]


def test_a_bar_far_above_a_block_bridges_it():
    """30 mm over the block along their border: the bar rests elsewhere (on a tall part
    out of the picture), so the block is free."""
    boxes = {"block": (50, 60, 70, 80, 0.010), "bar": (55, 10, 65, 150, 0.040)}
    masks, heights = [p.mask for p in state(boxes, "block").percepts], render(boxes)[1]
    assert perceived_relation(masks, heights, PARAMS) == set()
    assert perceived_relation(masks, heights, PARAMS.model_copy(update={"max_step_mm": 40.0})) == {(1, 0)}
    assert removal_order(boxes, "block") == ["block"]


def test_a_hidden_target_makes_the_planner_dig_under_the_largest_free_object():
    boxes = {"cover": (20, 20, 100, 110, 0.05), "small": (10, 120, 30, 140, 0.01)}
    s = state(boxes, "ball")                      # the ball is not seen at all
    assert s.percepts[GeometricPlanner(PARAMS).choose(s).index].name == "cover"


def test_blockers_are_transitive_and_optimal_picks_are_the_free_ones():
    relation = {("cap", "block"), ("block", "plate"), ("pin", "plate")}
    assert blockers(relation, "plate") == {"cap", "block", "pin"}
    assert optimal_next(relation, ["plate"]) == {"cap", "pin"}
    # two copies of the target: only the shortest plan counts
    assert optimal_next(relation | {("x", "plate2")}, ["plate", "plate2"]) == {"x"}
    assert next_removal(relation, ["plate"], {"cap": 0.06, "block": 0.04, "pin": 0.02}) == "cap"
    assert next_removal(set(), ["plate"], {}) == "plate"
    assert next_removal(relation, [], {}) is None


@pytest.mark.parametrize("scene_names, expected", [({0: "plate", 1: "block", 2: "cap"}, "cap")])
def test_the_oracle_follows_the_simulators_relation(scene_names, expected):
    boxes = {"plate": (20, 20, 100, 110, 0.01), "block": (35, 35, 85, 95, 0.04), "cap": (50, 50, 70, 80, 0.055)}
    s = state(boxes, "plate")
    s.true_relation = {(2, 1), (1, 0)}
    s.true_heights = {0: 0.005, 1: 0.025, 2: 0.05}
    s.scene_names = scene_names
    assert s.percepts[OraclePlanner().choose(s).index].name == expected


def test_the_oracle_removes_an_unseen_choice_only_under_the_perfect_executor():
    boxes = {"plate": (20, 20, 100, 110, 0.01), "block": (35, 35, 85, 95, 0.04)}
    s = state(boxes, "plate")
    s.true_relation = {(1, 0), (2, 0)}            # object 2 lies on the plate, seen by no percept
    s.true_heights = {0: 0.005, 1: 0.025, 2: 0.05}
    s.scene_names = {0: "plate", 1: "block", 2: "cap"}     # render's truths: 0 plate, 1 block
    physical = OraclePlanner().choose(s)
    assert s.percepts[physical.index].name == "block" and physical.object is None    # the visible free blocker
    s.unseen_ok = True
    teleport = OraclePlanner().choose(s)
    assert teleport.index is None and teleport.object == 2
    assert teleport.object in optimal_next(s.true_relation, [0])


def test_the_oracles_pick_is_always_optimal_on_random_stacks():
    """By construction (the perfect executor's 100 %): next_removal is in optimal_next for
    any acyclic relation (objects lie on lower ones), whatever the copies of the target."""
    rng = random.Random(0)
    for _ in range(300):
        n = rng.randint(2, 9)
        heights = {k: rng.random() for k in range(n)}
        relation = {(i, j) for i in range(n) for j in range(n) if heights[i] > heights[j] and rng.random() < 0.3}
        copies = rng.sample(range(n), rng.randint(1, min(3, n)))
        assert next_removal(relation, copies, heights) in optimal_next(relation, copies)


def test_pair_agreement_counts_true_pairs_in_view_only():
    truth = {(1, 0), (2, 1), (5, 4)}                  # object 5 lies on 4, which is out of view
    perceived = {(1, 0), (0, 2), (None, 1)}           # one right, one wrong, one mask over no object
    assert pair_agreement(perceived, truth, in_view={0, 1, 2}) == (3, 2, 1)
    assert pair_agreement(set(), truth, in_view={0, 1, 2, 4, 5}) == (0, 3, 0)

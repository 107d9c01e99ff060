"""Planning cases from QA answers, the scenes they run in, the figures, and the params."""

from __future__ import annotations

import copy
import json

import pytest

from pipeline.errors import ConfigError
from pipeline.grasping.cases import (
    PredictionsError,
    clutter_cases,
    isolated_cases,
    planning_cases,
    read_predictions,
    scenes_for_case,
)
from pipeline.grasping.intervals import bootstrap_mean, wilson
from pipeline.grasping.metrics import (
    DROPPED,
    FAILURES,
    failure_kind,
    per_class,
    per_family,
    pick_benchmark_figures,
    summarise,
    summarise_episodes,
)
from pipeline.params import CasesParams, GraspParams, load_params
from tests.conftest import REPO

CASES = CasesParams(single=5, multi=5, runs=2, max_targets=3, prefer_buried=True, answers="predicted")


def scene(name: str, objects: list[str], on: list[list[int]], split: str = "test", family: str = "HTRV") -> dict:
    return {"scene": name, "split": split, "family": family, "on": on, "seed": 7,
            "objects": [{"object": k, "name": n, "pose": [0, 0, 0, 1, 0, 0, 0]} for k, n in enumerate(objects)]}


SCENES = [scene("scene_0001", ["Valve_Body", "Spring_Seat", "Locknut"], [[1, 0]]),
          scene("scene_0002", ["Valve_Body", "Spring_Seat", "Locknut"], [[1, 0], [2, 1]]),
          scene("scene_0003", ["Valve_Body", "Torque_Wrench"], [], split="train")]


def prediction(question: str, answer: str, kind: str, product: str = "HTRV16M_B0A") -> dict:
    return {"input": question, "prediction": answer, "output": answer, "graph_id": product, "kind": kind}


PREDICTIONS = [
    prediction("Which part is inserted first?", "Valve_Body", "single"),
    prediction("Which part again?", "Valve_Body", "single"),                  # same target: one case
    prediction("Which tool?", "Torque_Wrench", "single"),                    # only in a training scene
    prediction("Which step?", "HTRV16M_B0A_Step2", "single"),                # not an object
    prediction("Which parts?", "Spring_Seat, HTRV16M_B0A_Step2, Valve_Body, Spring_Seat, Locknut", "multi"),
    prediction("Which parts of the CV?", "Valve_Body, Spring_Seat", "multi", product="CV01S"),   # no CV scenes
    prediction("Tools and parts?", "Valve_Body, Torque_Wrench", "single"),   # a list as a single answer
]


def test_cases_come_from_answers_naming_objects_of_held_out_scenes():
    cases = planning_cases(PREDICTIONS, SCENES, CASES, seed=0)
    assert [(c.kind, c.targets) for c in cases] == [
        ("single", ("Valve_Body",)), ("multi", ("Spring_Seat", "Valve_Body", "Locknut"))]
    assert cases[0].question == "Which part is inserted first?" and cases[0].id == "single_0"


def test_gold_answers_can_drive_the_cases_instead_of_the_predicted_ones():
    wrong = [{**PREDICTIONS[0], "prediction": "HTRV16M_B0A_Step2"}]     # the model named no object
    assert planning_cases(wrong, SCENES, CASES, seed=0) == []
    gold = CASES.model_copy(update={"answers": "gold"})
    assert [c.targets for c in planning_cases(wrong, SCENES, gold, seed=0)] == [("Valve_Body",)]


def test_runs_prefer_the_scenes_where_the_target_is_most_buried():
    case = planning_cases(PREDICTIONS, SCENES, CASES, seed=0)[0]
    runs = scenes_for_case(case, SCENES, CASES, seed=0)
    assert [s["scene"] for s in runs] == ["scene_0002", "scene_0001"]   # 2 objects on the body, then 1
    three = scenes_for_case(case, SCENES, CASES.model_copy(update={"single": 1, "multi": 1, "runs": 3}), seed=0)
    assert [s["scene"] for s in three] == ["scene_0002", "scene_0001"]     # each scene once: a rerun repeats it


def test_read_predictions_names_the_file_and_record(tmp_path):
    path = tmp_path / "test.json"
    path.write_text(json.dumps([PREDICTIONS[0], {"input": "q", "kind": "single"}]))
    with pytest.raises(PredictionsError, match=r"test.json: record 1: missing prediction, output, graph_id"):
        read_predictions(path)
    path.write_text("{")
    with pytest.raises(PredictionsError, match="not JSON"):
        read_predictions(path)
    with pytest.raises(PredictionsError, match="dvc repro evaluate"):
        read_predictions(tmp_path / "missing.json")


def operation(optimal: bool, success: bool, fallback: str = "", reason: str = "", attempt: int = 0,
              lifted: str | None = None, held_at_close: bool | None = None) -> dict:
    return {"optimal": optimal, "success": success, "fallback": fallback, "reason": reason, "truth": "x",
            "attempt": attempt, "lifted": "x" if success else lifted, "held_at_close": held_at_close}


def test_figures_on_a_hand_worked_pair_of_episodes():
    single = {"planner": "geometric", "perception": "ground_truth", "kind": "single", "reached": [True],
              "steps": [3], "optimal_steps": [2],
              "operations": [operation(True, True), operation(False, True), operation(True, True)]}
    multi = {"planner": "geometric", "perception": "ground_truth", "kind": "multi", "reached": [True, False],
             "steps": [1, 2], "optimal_steps": [1, 1],
             "operations": [operation(True, True), operation(True, False, "not a JSON object", "no path"),
                            operation(False, False)]}
    both = summarise_episodes([single, multi], budget=8)
    assert both["opr"] == round(4 / 6, 4) and both["grasp_success"] == round(4 / 6, 4)
    assert both["avg_steps"] == 2.0                      # (3 + 1) / 2 targets reached
    assert both["avg_steps_all"] == round((3 + 1 + 8) / 3, 3)    # the unreached target at the budget
    assert both["target_success"] == round(2 / 3, 4)
    assert both["fallbacks"] == 1 and both["failures"] == {"another object lifted": 1, "no path": 1}
    assert both["opr_ci95"] == wilson(4, 6) and both["opr_ci95"][0] < both["opr"] < both["opr_ci95"][1]
    assert sum(both["failure_tally"].values()) == 2 == both["grasp_operations"] - 4
    by_kind = summarise([single, multi])["geometric/ground_truth"]
    assert by_kind["single"]["opr"] == round(2 / 3, 4) and by_kind["multi"]["target_success"] == 0.5
    assert summarise_episodes([])["opr"] is None and summarise_episodes([])["opr_ci95"] is None


def test_decision_opr_counts_each_spots_first_pick_only():
    episode = {"kind": "single", "reached": [True], "steps": [4], "optimal_steps": [1], "budget": 8,
               "operations": [operation(True, False), operation(True, False, attempt=1),
                              operation(False, True), operation(True, True)]}
    m = summarise_episodes([episode])
    assert m["decisions"] == 3 and m["opr_decision"] == round(2 / 3, 4) and m["opr"] == 0.75


def test_clearing_picks_count_apart_and_as_not_optimal():
    # a neighbour in the way of the target's grasp picked first (not optimal), then the target
    clearing = {**operation(False, True), "clears": "Valve_Body"}
    episode = {"kind": "single", "reached": [True], "steps": [2], "optimal_steps": [1], "budget": 8,
               "operations": [clearing, operation(True, True)]}
    m = summarise_episodes([episode])
    assert m["clearing"] == 0.5 and m["clearing_ci95"] == wilson(1, 2)
    assert m["opr"] == 0.5 and m["grasp_success"] == 1.0
    assert summarise_episodes([{**episode, "operations": [operation(True, True)]}])["clearing"] == 0.0


def test_every_failure_is_tallied_once_by_what_went_wrong():
    cases = {"blocked": operation(False, False, reason="no collision-free grasp"),
             "unreachable": operation(False, False, reason="no path down to the grasp"),
             "wrong object": operation(False, False, lifted="y"),
             "slipped": operation(False, False, reason="nothing held after the lift", held_at_close=True),
             "missed": operation(False, False, reason="nothing held after the lift", held_at_close=False)}
    for kind, op in cases.items():
        assert failure_kind(op) == kind
    assert failure_kind(operation(True, True)) == ""
    assert failure_kind(operation(False, False, reason="pinned under another object")) == "blocked"
    assert failure_kind({**operation(False, False, reason="nothing under the mask"), "truth": None}) == "missed"
    assert failure_kind(operation(False, False, reason=DROPPED)) == "slipped"     # fell back on the way out
    m = summarise_episodes([{"kind": "single", "reached": [False], "steps": [5], "optimal_steps": [1],
                             "operations": list(cases.values())}], budget=8)
    assert m["failure_tally"] == dict.fromkeys(FAILURES, 1)


def test_teleport_settings_are_named_apart_and_per_class_is_physical_only():
    physical = {"planner": "oracle", "perception": "ground_truth", "kind": "single", "reached": [True],
                "steps": [1], "optimal_steps": [1], "operations": [operation(True, False)]}
    teleport = {**physical, "executor": "teleport", "operations": [operation(True, True)]}
    summary = summarise([teleport, physical], budget=8)
    assert list(summary) == ["oracle/ground_truth", "oracle/ground_truth@teleport"]
    assert summary["oracle/ground_truth@teleport"]["all"]["opr"] == 1.0
    assert per_class([physical, teleport])["x"]["operations"] == 1


def test_per_family_counts_physical_grasps_that_ran_and_their_retries_apart():
    def op(family, attempt, success, contacts=0):
        return {**operation(True, success), "family": family, "attempt": attempt, "contacts": contacts}

    physical = {"planner": "geometric", "perception": "ground_truth", "kind": "single", "reached": [True],
                "steps": [4], "optimal_steps": [1],
                "operations": [op("top", 0, False, 12), op("tilted", 1, True), op("top", 0, True), op(None, 0, False)]}
    teleport = {**physical, "executor": "teleport", "operations": [op("top", 0, True)]}
    figures = per_family([physical, teleport])
    assert set(figures) == {"top", "tilted"}
    assert figures["top"]["operations"] == 2 and figures["top"]["success"] == 0.5 and figures["top"]["retries"] == 0
    assert figures["top"]["retry_success"] is None
    assert figures["tilted"]["retries"] == 1 and figures["tilted"]["retry_success"] == 1.0
    assert figures["top"]["touching"] == 1 and figures["top"]["touching_success"] == 0.0
    assert figures["tilted"]["touching"] == 0 and figures["tilted"]["touching_success"] is None


def test_intervals():
    assert wilson(0, 10) == [0.0, 0.2775] and wilson(5, 10) == [0.2366, 0.7634] and wilson(0, 0) is None
    assert wilson(10, 10)[1] == 1.0
    groups = [[1, 2], [3], [2, 2, 2], [5]]
    low, high = bootstrap_mean(groups)
    assert low < 2.43 < high and bootstrap_mean(groups) == [low, high]        # seeded
    assert bootstrap_mean([[1.0]]) is None and bootstrap_mean([]) is None


def test_grasp_params_are_checked():
    grasp = load_params(REPO / "params.yaml").grasp
    assert grasp.settings() == [(planner, perception, executor) for executor in ("physical", "teleport")
                                for planner, perception in (("geometric", "ground_truth"), ("geometric", "detector"),
                                                            ("oracle", "ground_truth"))]
    raw = grasp.model_dump()

    def check(data):
        return GraspParams.checked(data, "params.yaml", "grasp")

    bad = copy.deepcopy(raw)
    bad["planners"] = ["geometric", "mllm"]
    with pytest.raises(ConfigError, match="grasp.mllm.endpoint: must be set when planners lists mllm"):
        check(bad)
    bad["planners"] = ["telepathy"]
    with pytest.raises(ConfigError, match=r"grasp.planners\[0\]: must be 'geometric', 'mllm' or 'oracle'"):
        check(bad)
    bad = copy.deepcopy(raw)
    bad["gripper"]["offsets"] = 4
    with pytest.raises(ConfigError, match="grasp.gripper.offsets: must be odd, got 4"):
        check(bad)
    bad = copy.deepcopy(raw)
    del bad["cases"]["runs"]
    with pytest.raises(ConfigError, match="grasp.cases.runs: missing"):
        check(bad)


def test_isolated_cases_put_each_test_class_alone_at_its_floor_rest_poses():
    cases = isolated_cases(SCENES, poses=2, seed=0)
    by_class = {}
    for case, annotation in cases:
        by_class.setdefault(case.targets[0], []).append(annotation)
        assert case.kind == "isolated" and len(annotation["objects"]) == 1 and annotation["on"] == []
        assert annotation["objects"][0]["object"] == 0 and annotation["objects"][0]["name"] == case.targets[0]
    # Spring_Seat lies on the body in both test scenes, the locknut on the seat in one; the
    # wrench is only in a training scene
    assert {name: len(a) for name, a in by_class.items()} == {"Locknut": 1, "Valve_Body": 2}
    assert {a["scene"][:10] for a in by_class["Valve_Body"]} == {"scene_0001", "scene_0002"}
    assert by_class["Locknut"][0]["scene"] == "scene_0001_Locknut_alone_0"
    assert isolated_cases(SCENES, poses=2, seed=0) == cases and isolated_cases(SCENES, 0, 0) == []


def test_clutter_cases_pick_each_free_object_of_the_test_scenes_once_in_its_scene():
    cases = clutter_cases(SCENES, per_class=None, seed=0)
    aimed = sorted((annotation["scene"], case.targets[0], case.object) for case, annotation in cases)
    # scene_0001: the seat lies on the body, so the seat and the locknut are free; scene_0002:
    # the seat is under the locknut too, so only the locknut is; the training scene is not used
    assert aimed == [("scene_0001", "Locknut", 2), ("scene_0001", "Spring_Seat", 1), ("scene_0002", "Locknut", 2)]
    for case, annotation in cases:
        assert case.kind == "clutter" and case.budget == 1 and annotation in SCENES
        assert annotation["objects"][case.object]["name"] == case.targets[0]
    capped = clutter_cases(SCENES, per_class=1, seed=0)
    assert sorted(c.targets[0] for c, _ in capped) == ["Locknut", "Spring_Seat"]
    assert clutter_cases(SCENES, per_class=1, seed=0) == capped and clutter_cases(SCENES, 0, 0) == []


def test_the_chosen_object_planner_takes_its_object_or_nothing():
    import numpy as np

    from pipeline.grasping.perception import Percept
    from pipeline.grasping.planners import ChosenObjectPlanner, PlanningState

    mask = np.zeros((4, 4), bool)
    percepts = [Percept("Valve_Body", "Valve_Body", mask, 1.0, 0), Percept("Locknut", "Locknut", mask, 1.0, 2)]
    state = PlanningState(None, percepts, "Locknut", np.zeros((4, 4)))
    assert ChosenObjectPlanner(2).choose(state).index == 1
    assert ChosenObjectPlanner(1).choose(state).index is None


def test_pick_benchmark_figures_per_class_and_over_all():
    def alone(name, *ops, reached=None):
        return {"kind": "isolated", "targets": [name], "reached": [any(o["success"] for o in ops) if reached is None
                                                                    else reached], "operations": list(ops)}
    records = [alone("Ball", operation(True, False, reason="nothing held after the lift", held_at_close=True),
                     operation(True, True)),
               alone("Ball", reached=False),                   # never picked: too little of it in view
               alone("Body", operation(True, True))]
    m = pick_benchmark_figures(records)
    assert (m["poses"], m["picks"], m["first_pick_success"], m["held"]) == (3, 3, round(1 / 3, 4), round(2 / 3, 4))
    ball = m["classes"]["Ball"]
    assert ball["first_pick_success"] == 0.0 and ball["held"] == 0.5 and ball["failure_tally"]["slipped"] == 1
    assert m["held_ci95"] == wilson(2, 3)
    assert pick_benchmark_figures([])["first_pick_success"] is None


def test_target_recall_is_found_over_visible_frames():
    seen = [{**operation(True, True), "target_visible": True, "target_found": True},
            {**operation(False, False), "target_visible": True, "target_found": False},
            {**operation(False, False), "target_visible": False, "target_found": False},   # buried: not counted
            operation(True, True)]                                     # a record from before the fields
    m = summarise_episodes([{"kind": "single", "reached": [True], "steps": [4], "optimal_steps": [1], "budget": 8,
                             "operations": seen}])
    assert m["target_recall"] == 0.5 and m["target_recall_ci95"] == wilson(1, 2)
    assert summarise_episodes([])["target_recall"] is None


def test_relation_precision_and_recall_sum_the_pairs_over_operations():
    ops = [{**operation(True, True), "relation_pairs": [2, 3, 1]},     # 2 perceived, 3 true, 1 of them both
           {**operation(False, True), "relation_pairs": [1, 0, 0]},    # a pair where nothing lies on anything
           {**operation(True, True), "relation_pairs": [0, 1, 0]},     # a pair missed
           operation(True, True)]                                      # a record from before the field
    m = summarise_episodes([{"kind": "single", "reached": [True], "steps": [4], "optimal_steps": [1], "budget": 8,
                             "operations": ops}])
    assert m["relation_precision"] == round(1 / 3, 4) and m["relation_precision_ci95"] == wilson(1, 3)
    assert m["relation_recall"] == 0.25 and m["relation_recall_ci95"] == wilson(1, 4)
    assert summarise_episodes([])["relation_precision"] is None

"""Planning cases: QA answers on the held-out products turned into grasp targets.

A case is one held-out question whose answer names graspable objects that the scenes stage
put in held-out scenes. The answer is the *predicted* one by default (the evaluate stage's
``reports/predictions/test.json``, what the assistant would tell the robot), or the
reference one with ``cases.answers: gold``:

- single-hop: a single-hop question answered with exactly one graspable entity;
- multi-hop: a multi-hop question whose answer lists two or more, kept in answer order
  (first occurrences, at most ``max_targets``).

Each case runs ``runs`` times, each in another test-split scene holding all its targets:
with ``prefer_buried`` the scenes where the first target has most objects on it first, else
in seeded random order; with fewer such scenes than runs, once in each (a run again in the
same scene would repeat the same simulation, not add a sample).
"""

from __future__ import annotations

import json
import zlib
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from pipeline.errors import AssemMateError
from pipeline.grasping.occlusion import blockers
from pipeline.params.grasp import CasesParams
from pipeline.vision.catalogue import product_family

PREDICTION_KEYS = ("input", "prediction", "output", "graph_id", "kind")
PLANNING_KINDS = ("single", "multi")   # cases from QA answers (the grasp benchmarks' are isolated and clutter)


class PredictionsError(AssemMateError):
    """A predictions file that is not the evaluate stage's records."""


def read_predictions(path: str | Path) -> list[dict]:
    """The evaluate stage's ``reports/predictions/test.json``: a list of records with at
    least :data:`PREDICTION_KEYS` (``kind`` single or multi)."""
    path = Path(path)
    try:
        records = json.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise PredictionsError(f"{path}: not found; run `dvc repro evaluate`") from None
    except ValueError as e:
        raise PredictionsError(f"{path}: not JSON ({e})") from None
    if not isinstance(records, list):
        raise PredictionsError(f"{path}: must be a list of prediction records")
    for i, record in enumerate(records):
        missing = [k for k in PREDICTION_KEYS if not isinstance(record, dict) or k not in record]
        if missing:
            raise PredictionsError(f"{path}: record {i}: missing {', '.join(missing)}")
        if record["kind"] not in PLANNING_KINDS:
            raise PredictionsError(f"{path}: record {i}: kind must be single or multi, got {record['kind']!r}")
    return records


@dataclass(frozen=True)
class PlanningCase:
    id: str
    kind: str                      # single | multi (from a QA answer) | isolated | clutter (the grasp benchmarks)
    question: str
    product: str
    targets: tuple[str, ...]       # grasp targets, in order
    gold: str                      # the reference answer (for the record)
    object: int | None = None      # clutter: the scene object the one pick is aimed at
    budget: int | None = None      # grasp operations a target may take (None: grasp.max_grasps_per_target)


def _graspable(answer: str, present: set[str]) -> list[str]:
    seen: list[str] = []
    for entity in (e.strip() for e in answer.split(",")):
        if entity in present and entity not in seen:
            seen.append(entity)
    return seen


def planning_cases(predictions: list[dict], scenes: list[dict], params: CasesParams, seed: int) -> list[PlanningCase]:
    """The cases, ``params.single`` single-hop then ``params.multi`` multi-hop, drawn with
    ``seed`` from the eligible questions (one case per distinct target sequence)."""
    test_scenes = [s for s in scenes if s["split"] == "test"]
    families = {s["family"] for s in test_scenes}
    eligible: dict[str, dict[tuple[str, ...], dict]] = {"single": {}, "multi": {}}
    for record in predictions:
        family = product_family(record["graph_id"])
        if family not in families:
            continue
        contents = [{o["name"] for o in s["objects"] if o["pose"] is not None} for s in test_scenes
                    if s["family"] == family]
        answer = record["prediction"] if params.answers == "predicted" else record["output"]
        targets = tuple(_graspable(answer, set().union(*contents)))
        named = [e for e in answer.split(",") if e.strip()]
        kind = record["kind"]
        if kind == "single" and (len(named) != 1 or len(targets) != 1) or kind == "multi" and len(targets) < 2:
            continue
        targets = targets[:params.max_targets]
        if not any(set(targets) <= c for c in contents):
            continue
        eligible[kind].setdefault(targets, record)
    rng = np.random.default_rng(seed)
    cases: list[PlanningCase] = []
    for kind, count in (("single", params.single), ("multi", params.multi)):
        keys = sorted(eligible[kind])
        for n, i in enumerate(sorted(rng.permutation(len(keys))[:count])):
            record = eligible[kind][keys[i]]
            cases.append(PlanningCase(f"{kind}_{n}", kind, record["input"], record["graph_id"], keys[i],
                                      record["output"]))
    return cases


def _buried(scene: dict, target: str) -> int:
    """The most objects on any copy of ``target`` in a scene annotation."""
    relation = [tuple(pair) for pair in scene["on"]]
    return max((len(blockers(relation, o["object"])) for o in scene["objects"]
                if o["name"] == target and o["pose"] is not None), default=0)


def scenes_for_case(case: PlanningCase, scenes: list[dict], params: CasesParams, seed: int) -> list[dict]:
    """The ``params.runs`` test scenes a case runs in (see the module docstring)."""
    fitting = [s for s in scenes if s["split"] == "test" and s["family"] == product_family(case.product)
               and set(case.targets) <= {o["name"] for o in s["objects"] if o["pose"] is not None}]
    if not fitting:
        return []
    order = np.random.default_rng([seed, zlib.crc32(case.id.encode())]).permutation(len(fitting))
    ranked = [fitting[i] for i in order]
    if params.prefer_buried:
        ranked.sort(key=lambda s: -_buried(s, case.targets[0]))
    return ranked[:params.runs]


def _test_objects(scenes: list[dict], left_out: Callable[[dict], set[int]]) -> dict[str, list[tuple[dict, dict]]]:
    """Per class, the ``(scene, object)`` pairs of the test-split scenes (in scene order)
    whose object settled in the tray and is not in ``left_out(scene)``."""
    found: dict[str, list[tuple[dict, dict]]] = {}
    for scene in sorted((s for s in scenes if s["split"] == "test"), key=lambda s: s["scene"]):
        skip = left_out(scene)
        for o in scene["objects"]:
            if o["pose"] is not None and o["object"] not in skip:
                found.setdefault(o["name"], []).append((scene, o))
    return found


def _drawn(found: dict[str, list[tuple[dict, dict]]], limit: int | None, seed: int,
           salt: str) -> Iterator[tuple[str, int, dict, dict]]:
    """``(class, k, scene, object)``: up to ``limit`` pairs of each class (None: all) in an
    order seeded by ``seed``, the class and ``salt``."""
    for name, pairs in sorted(found.items()):
        order = np.random.default_rng([seed, zlib.crc32(f"{salt}{name}".encode())]).permutation(len(pairs))
        for k, i in enumerate(order if limit is None else order[:limit]):
            yield (name, k, *pairs[i])


def isolated_cases(scenes: list[dict], poses: int, seed: int) -> list[tuple[PlanningCase, dict]]:
    """The isolated-grasp benchmark: every class of the test-split scenes alone in the tray,
    in up to ``poses`` of its settled poses there (objects that lie on nothing but the
    tray floor: a real rest pose, at its place in the tray), chosen in seeded order.

    Returns ``(case, annotation)`` pairs: a one-target case ``isolated_<class>_<k>`` of kind
    ``isolated`` and a one-object scene annotation (the scenes stage's format, ``on`` empty).
    A class with no such pose in the test scenes has no case.
    """
    resting = _test_objects(scenes, lambda scene: {i for i, _ in scene["on"]})
    out = []
    for name, k, scene, o in _drawn(resting, poses, seed, ""):
        annotation = {"scene": f"{scene['scene']}_{name}_alone_{k}", "family": scene["family"], "split": "test",
                      "seed": scene["seed"], "objects": [{**o, "object": 0}], "on": []}
        out.append((PlanningCase(f"isolated_{name}_{k}", "isolated", "", scene["family"], (name,), name), annotation))
    return out


def clutter_cases(scenes: list[dict], per_class: int | None, seed: int) -> list[tuple[PlanningCase, dict]]:
    """The in-clutter grasp benchmark: free objects of the test-split scenes (in the scene,
    nothing lies on them), each picked once from the scene's initial state; up to
    ``per_class`` of each class (None: every one), chosen in seeded order.

    Returns ``(case, annotation)`` pairs: a one-target case ``clutter_<class>_<k>`` of kind
    ``clutter`` aimed at the scene object ``object`` with a budget of one pick, and the
    scene's own annotation.
    """
    free = _test_objects(scenes, lambda scene: {j for _, j in scene["on"]})
    return [(PlanningCase(f"clutter_{name}_{k}", "clutter", "", scene["family"], (name,), name, object=o["object"],
                          budget=1), scene) for name, k, scene, o in _drawn(free, per_class, seed, "clutter ")]

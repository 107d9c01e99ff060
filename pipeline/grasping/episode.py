"""One episode of the grasp loop: perceive -> reason -> grasp -> execute, until every target
of a planning case is held (or its grasp budget is spent).

Scoring (DESIGN.md): a *grasp operation* is one pick the planner asked for. It is
*optimal* when the simulated object under the chosen mask is one an optimal removal plan
would pick now (:func:`pipeline.grasping.occlusion.optimal_next` over the simulator's
support relation at that moment); *successful* when that object is then held above the
tray. A target counts as reached when a copy of it is held; its *steps* are the grasp
operations spent on it. Objects that end up outside the tray (placed or knocked out) leave
the scene.

Two executors: ``physical`` (the Panda grasps, :mod:`pipeline.grasping.execution`) and
``teleport``, the perfect grasp: the chosen object leaves the tray without a grasp, so the
planner and the perception are scored apart from grasping. Under it the oracle's every
choice is optimal (it may remove an object no percept shows).
"""

from __future__ import annotations

from collections.abc import Collection
from dataclasses import dataclass, field

import cv2
import numpy as np
import torch

from pipeline.grasping.cases import PLANNING_KINDS, PlanningCase
from pipeline.grasping.clearing import obstructing
from pipeline.grasping.execution import Executor
from pipeline.grasping.grasp_pose import GraspPose, by_family, clear_of, grasp_candidates, in_walls, shortlist
from pipeline.grasping.metrics import DROPPED
from pipeline.grasping.occlusion import blockers, free, optimal_next, pair_agreement, perceived_relation
from pipeline.grasping.perception import (
    Observation,
    Percept,
    detector_percepts,
    ground_truth_percepts,
    objects_in_view,
    target_seen,
)
from pipeline.grasping.planners import Planner, PlanningState
from pipeline.grasping.task import CAMERA
from pipeline.params.grasp import GraspParams
from pipeline.vision.catalogue import family_classes

MIN_PIXELS = 15        # smaller masks are noise (a steel ball seen whole is about 95 pixels)
REACH_CHECKS = 6        # best grasp candidates of each family tested for a collision-free arm pose
CLEARING_TRIES = 2      # neighbours in the way of a grasp tried for a clean pick of their own (clearing.py)
FLOOR_POINT_M = 0.001   # scene points lower than this are the tray floor
SAME_SPOT_M = 0.015     # a mask centred this close to a failed pick is taken for the same object
TELEPORT_SETTLE_S = 1.0  # simulated after a teleported removal, before the next picture (a pick's lift, move
                         # and release give the pile a few seconds to settle)


def capture(env) -> Observation:
    """Render the scene camera (RGB, depth, segmentation) and its calibration."""
    base = env.unwrapped
    base.scene.update_render()
    camera = base.scene.sensors[CAMERA]
    camera.capture()
    images = camera.get_obs(rgb=True, depth=True, position=False, segmentation=True)
    params = camera.get_params()
    extrinsic = np.eye(4)
    extrinsic[:3, :4] = params["extrinsic_cv"][0].cpu().numpy()[:3, :4]
    ids = base.segmentation_ids()
    raw = images["segmentation"][0, ..., 0].cpu().numpy().astype(np.int64)
    lookup = np.full(int(raw.max()) + 1, -1, dtype=np.int32)
    for sid, k in ids.items():
        if sid < len(lookup):
            lookup[sid] = k
    return Observation(rgb=images["rgb"][0].cpu().numpy(),
                       depth_m=images["depth"][0, ..., 0].cpu().numpy().astype(np.float32),   # metres
                       intrinsic=params["intrinsic_cv"][0].cpu().numpy().astype(np.float64),
                       cam2world=np.linalg.inv(extrinsic), segmentation=lookup[raw])


@dataclass
class Operation:
    target: str
    chosen: str | None           # the percept's label ("(unseen)": the oracle's pick no percept shows)
    truth: str | None            # the simulated object under it (class name)
    optimal: bool
    success: bool
    lifted: str | None
    reason: str
    fallback: str
    blockers_before: int         # the target's blockers in the simulator before the pick
    steps: int                   # control steps the pick took
    truth_id: int | None = None  # the simulated object's index (copies of a class told apart)
    attempt: int = 0             # failed picks at this spot before this one (0: a new decision)
    held_at_close: bool | None = None   # the fingers held it once closed (physical picks that closed)
    target_visible: bool | None = None  # a copy of the target showed in the frame (simulator's segmentation)
    target_found: bool | None = None    # a percept of the target's class lay over a visible copy
    family: str | None = None           # the grasp family executed (grasp_pose.FAMILIES; None: no grasp ran)
    contacts: int | None = None         # scene points the executed grasp's open gripper touched (0: collision-free)
    clears: str | None = None           # the planner's choice this pick makes room for (clearing.py; None: the
                                        # pick is the planner's choice)
    relation_pairs: list[int] | None = None   # the geometric rule's "lies on" pairs on this frame's percepts against
                                              # the simulator's: [perceived, true between objects in view, both]

    def record(self) -> dict:
        return dict(self.__dict__)


@dataclass
class EpisodeResult:
    case: str
    kind: str
    scene: str
    planner: str
    perception: str
    executor: str                # physical | teleport
    budget: int                  # grasp operations a target may take (the case's, else max_grasps_per_target)
    targets: list[str]
    reached: list[bool] = field(default_factory=list)
    steps: list[int] = field(default_factory=list)          # grasp operations per target
    optimal_steps: list[int] = field(default_factory=list)  # the shortest plan per target at its start
    operations: list[Operation] = field(default_factory=list)
    frames: list[np.ndarray] = field(default_factory=list)  # BGR, when asked for

    def record(self) -> dict:
        return {"case": self.case, "kind": self.kind, "scene": self.scene, "planner": self.planner,
                "perception": self.perception, "executor": self.executor, "budget": self.budget,
                "targets": self.targets, "reached": self.reached,
                "steps": self.steps, "optimal_steps": self.optimal_steps,
                "operations": [o.record() for o in self.operations]}


def _frame(observation: Observation, percepts: list[Percept], chosen: int | None, caption: str) -> np.ndarray:
    """A small BGR frame: the camera image, the chosen mask outlined, a caption."""
    image = np.ascontiguousarray(observation.rgb[..., ::-1]).copy()
    if chosen is not None:
        contours, _ = cv2.findContours(percepts[chosen].mask.astype(np.uint8), cv2.RETR_EXTERNAL,
                                       cv2.CHAIN_APPROX_SIMPLE)
        cv2.drawContours(image, contours, -1, (0, 0, 255), 3)
    image = cv2.resize(image, (320, 240), interpolation=cv2.INTER_AREA)
    cv2.rectangle(image, (0, 0), (320, 18), (255, 255, 255), -1)
    cv2.putText(image, caption[:52], (4, 13), cv2.FONT_HERSHEY_SIMPLEX, 0.38, (0, 0, 0), 1, cv2.LINE_AA)
    return image


def _centre(points: np.ndarray, percept: Percept) -> np.ndarray:
    """The median floor-plane position (x, y) of a percept's points."""
    return np.median(points[percept.mask][:, :2], axis=0)


class FailureMemory:
    """Where picks failed in this episode, so a retry on the same spot (the same object,
    by what the robot sees; no simulator truth) takes the next grasp candidate, and a spot
    that failed ``max_attempts_per_object`` times is given up."""

    def __init__(self, radius_m: float = SAME_SPOT_M):
        self.radius = radius_m
        self.spots: list[list] = []            # [xy (2,), failures]

    def _nearest(self, xy: np.ndarray) -> list | None:
        near = [s for s in self.spots if np.linalg.norm(s[0] - xy) <= self.radius]
        return min(near, key=lambda s: np.linalg.norm(s[0] - xy)) if near else None

    def attempts(self, xy: np.ndarray) -> int:
        spot = self._nearest(xy)
        return spot[1] if spot else 0

    def failed(self, xy: np.ndarray) -> None:
        spot = self._nearest(xy)
        if spot:
            spot[1] += 1
        else:
            self.spots.append([np.asarray(xy, float), 1])


class EpisodeRunner:
    """Runs episodes in one env (one per process, so the renderer compiles its shaders once)
    with the detector when the detector perception is used. Every episode rebuilds the
    scene, so its outcome does not depend on the episodes before it."""

    def __init__(self, env, params: GraspParams, detector=None):
        self.env = env
        self.base = env.unwrapped
        self.params = params
        self.detector = detector
        self.executor: Executor | None = None   # per episode: a reset rebuilds the robot
        self.prior: set[str] | None = None      # per episode: the classes the detector may name (product prior)

    def _settle(self, seconds: float) -> None:
        qpos = self.base.agent.robot.get_qpos()[0, :7].cpu().numpy()
        for _ in range(int(round(seconds * self.params.control_hz))):
            self.env.step(np.hstack([qpos, self.executor.solver.gripper_state]))

    def _percepts(self, observation: Observation, perception: str, target: str) -> list[Percept]:
        if perception == "detector":
            return detector_percepts(observation, self.detector, self.params.detector_conf, MIN_PIXELS, target,
                                     self.params.target_conf, self.prior)
        return ground_truth_percepts(observation, self.base.names, MIN_PIXELS)

    def _tidy(self) -> None:
        """Objects no longer in the tray leave the scene."""
        for k in list(self.base.in_scene):
            if not self.base.inside_tray(k):
                self.base.park(k)

    def run(self, case: PlanningCase, annotation: dict, planner: Planner, perception: str,
            executor: str = "physical", frames: bool = False) -> EpisodeResult:
        """One episode of ``case`` in the scene ``annotation`` (see the module docstring);
        ``executor`` teleport removes each chosen object without a grasp."""
        self.prior = family_classes(self.base.config.classes, case.product) if self.params.product_prior else None
        self.start(annotation)
        memory = FailureMemory()
        budget = case.budget or self.params.max_grasps_per_target
        clearing = self.params.clear_above_contacts if case.kind in PLANNING_KINDS and executor == "physical" else None
        result = EpisodeResult(case.id, case.kind, annotation["scene"], planner.name, perception, executor,
                               budget, list(case.targets))
        for n, target in enumerate(case.targets):
            self._tidy()
            copies = self._copies(target)
            result.optimal_steps.append(min((len(blockers(self.base.support(), t)) + 1 for t in copies), default=0))
            steps, reached = 0, False
            while steps < budget and not reached and self._copies(target):
                operation = self._operation(target, planner, perception, executor == "teleport", memory,
                                            result.frames if frames else None, steps + 1, clearing,
                                            set(case.targets[n + 1:]) - {target})
                if operation is None:
                    break                       # the planner sees nothing to pick
                steps += 1
                reached = operation.lifted == target
                result.operations.append(operation)
            result.reached.append(reached)
            result.steps.append(steps)
        if frames:
            result.frames.append(_frame(capture(self.env), [], None, "end: " + ", ".join(
                f"{t} {'held' if r else 'not reached'}" for t, r in zip(case.targets, result.reached, strict=True))))
        return result

    def start(self, annotation: dict) -> None:
        """Rebuild the scene ``annotation``, let it settle ``settle_s`` and park the arm at the
        place pose, out of the camera's view: the state of an episode's first picture."""
        torch.manual_seed(0)
        self.env.reset(seed=0, options={"reconfigure": True, "scene": annotation})
        self.executor = Executor(self.env, self.params.place_xyz_m, self.params.lift_m, self.params.gripper)
        self._settle(self.params.settle_s)
        self.executor.go_to_place()

    def _copies(self, target: str) -> list[int]:
        return [k for k in self.base.in_scene if self.base.names[k] == target]

    def _operation(self, target: str, planner: Planner, perception: str, teleport: bool, memory: FailureMemory,
                   frames: list | None, step: int, clearing: int | None = None,
                   later: Collection[str] = ()) -> Operation | None:
        """Perceive, choose, grasp and execute once (``teleport``: remove the chosen object
        without a grasp; ``clearing``: a neighbour in the way of the chosen object's grasp may
        be picked first when it touches more scene points than this, but never one of the
        ``later`` targets' classes, :meth:`_room_for`); None when the planner has no choice."""
        observation = capture(self.env)
        points = observation.points()
        seen = self._percepts(observation, perception, target)
        percepts = [p for p in seen if memory.attempts(_centre(points, p)) < self.params.max_attempts_per_object]
        relation = set(self.base.support())           # the simulator's truth, for scoring and the oracle
        copies = self._copies(target)
        visible, found = target_seen(observation, seen, target, copies, MIN_PIXELS)
        perceived = perceived_relation([p.mask for p in seen], points[..., 2], self.params.occlusion)
        pairs = pair_agreement({(seen[i].truth, seen[j].truth) for i, j in perceived}, relation,
                               objects_in_view(observation, MIN_PIXELS))
        state = PlanningState(observation, percepts, target, points[..., 2], relation,
                              {k: self.base.height(k) for k in self.base.in_scene},
                              {k: self.base.names[k] for k in self.base.in_scene}, unseen_ok=teleport)
        choice = planner.choose(state)
        if choice.index is None and choice.object is None:
            return None
        index, grasp, reason, clears = choice.index, None, "", None
        if not teleport and index is not None:
            index, grasp, reason, clears = self._room_for(points, observation, percepts, index, memory, clearing,
                                                          later)
        percept = None if index is None else percepts[index]
        truth = choice.object if percept is None else percept.truth
        label = f"{self.base.names[truth]} (unseen)" if percept is None else percept.label
        operation = Operation(target, label, None if truth is None else self.base.names[truth],
                              truth is not None and truth in optimal_next(relation, copies),
                              False, None, "", choice.fallback, min(len(blockers(relation, t)) for t in copies), 0,
                              truth_id=truth, target_visible=visible, target_found=found, clears=clears,
                              relation_pairs=list(pairs))
        where = None if percept is None else _centre(points, percept)
        operation.attempt = 0 if where is None else memory.attempts(where)
        if teleport:
            self._teleport(operation, truth, relation)
        else:
            self._pick(operation, grasp, reason, truth)
        if not operation.success and where is not None:
            memory.failed(where)
        self._tidy()
        if frames is not None:
            mark = "optimal" if operation.optimal else "not optimal"
            frames.append(_frame(observation, percepts, index,
                                 f"{step}: {label} ({mark}) -> {operation.lifted or 'nothing held'}"))
        return operation

    def _room_for(self, points: np.ndarray, observation: Observation, percepts: list[Percept], index: int,
                  memory: FailureMemory, clearing: int | None,
                  later: Collection[str] = ()) -> tuple[int, GraspPose | None, str, str | None]:
        """What to pick for the planner's choice ``percepts[index]``: ``(index, its grasp or
        None, why none, None)``; or, when that grasp's open gripper would touch more than
        ``clearing`` scene points (None: never), the first neighbour in its way
        (:func:`~pipeline.grasping.clearing.obstructing`, at most :data:`CLEARING_TRIES`)
        that nothing lies on (the perceived relation), that is not of a class in ``later``
        (a target the case picks after this one stays in the tray for its turn) and that has
        a collision-free grasp itself: ``(its index, its grasp, "", the chosen label)``."""
        grasp, reason = self._grasp(points, observation, percepts[index],
                                    memory.attempts(_centre(points, percepts[index])))
        if clearing is None or grasp is None or grasp.contacts <= clearing:
            return index, grasp, reason, None
        relation = perceived_relation([p.mask for p in percepts], points[..., 2], self.params.occlusion)
        allowed = {k for k in free(relation, range(len(percepts))) if percepts[k].name not in later}
        for k in obstructing(points, percepts, index, grasp, self.params.gripper, allowed)[:CLEARING_TRIES]:
            other, _ = self._grasp(points, observation, percepts[k], memory.attempts(_centre(points, percepts[k])))
            if other is not None and other.contacts == 0:
                return k, other, "", percepts[index].label
        return index, grasp, reason, None

    def _pick(self, operation: Operation, grasp: GraspPose | None, reason: str, truth: int | None) -> None:
        """Execute ``grasp`` (None: no grasp was found, for ``reason``) on the object
        ``truth`` with the arm; the outcome into ``operation``."""
        operation.reason = reason
        if grasp is None:
            return
        operation.family, operation.contacts = grasp.family, grasp.contacts
        outcome = self.executor.pick(grasp, truth)
        operation.steps, operation.reason = outcome.steps, outcome.reason
        operation.held_at_close = outcome.held_at_close
        if outcome.lifted is None:
            return
        self._settle(0.3)
        if not outcome.carried and self.base.inside_tray(outcome.lifted):
            operation.reason = DROPPED          # it fell back into the tray on the way out
            return
        operation.lifted = self.base.names[outcome.lifted]
        operation.success = outcome.lifted == truth
        self.base.park(outcome.lifted)

    def _teleport(self, operation: Operation, truth: int | None, relation: set[tuple[int, int]]) -> None:
        """The perfect grasp: the chosen object leaves the tray at once, the rest settles. A
        mask over no object removes nothing, and an object something lies on stays (no grasp
        pulls it out from under them), so no planner reaches a buried target sooner than the
        oracle's plan."""
        if truth is None or truth not in self.base.in_scene:
            operation.reason = "nothing under the mask"
            return
        if any(j == truth for _, j in relation):
            operation.reason = "pinned under another object"
            return
        self.base.park(truth)
        self._settle(TELEPORT_SETTLE_S)
        operation.lifted, operation.success = self.base.names[truth], True

    def _grasp(self, points: np.ndarray, observation: Observation, percept: Percept,
               attempt: int) -> tuple[GraspPose | None, str]:
        """The grasp for the ``attempt``-th pick of this object (0: the best reachable one; a
        retry on the same object moves to another grasp family, :func:`by_family`), or
        None and why not."""
        valid = observation.depth_m > 0
        mine = percept.mask & valid
        # the floor itself is not an obstacle (fingertips may touch it), the walls are
        others = ~percept.mask & valid & (points[..., 2] > FLOOR_POINT_M)
        ranked = grasp_candidates(points[mine], points[others][::4], self.params.gripper, enough=REACH_CHECKS)
        if not ranked:
            return None, "no collision-free grasp"
        reachable = [r for r in map(self.executor.reachable, shortlist(ranked, REACH_CHECKS)) if r is not None]
        if not reachable:
            # the shortlist ranks a neighbour's points (a finger pushes it aside) like the walls' (it
            # cannot): beside a wall, try the candidates touching the wall least instead
            walls = points[others][in_walls(points[others], list(self.base.config.tray_mm))][::4]
            reachable = [r for r in map(self.executor.reachable,
                                        shortlist(clear_of(ranked, walls, self.params.gripper), REACH_CHECKS))
                         if r is not None]
        return (by_family(reachable, attempt), "") if reachable else (None, "no reachable grasp")

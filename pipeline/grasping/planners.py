"""The planners: which perceived object to grasp next to reach the current target.

All three implement :class:`Planner` (``choose(state) -> Choice``):

- ``geometric`` (default, offline): the "lies on" relation estimated from masks and depth
  (:func:`pipeline.grasping.occlusion.perceived_relation`); remove what lies on the target,
  topmost first. A target that is not seen at all: take the largest free object (dig).
- ``mllm``: a vision chat model picks a label on the vision-enhanced image
  (:mod:`pipeline.grasping.mllm`); a reply that fails validation falls back to
  ``geometric`` and is counted.
- ``oracle``: the simulator's support relation, i.e. a shortest removal plan by
  definition (the reference OPR is measured against).

:class:`ChosenObjectPlanner` serves the in-clutter grasp benchmark: it always picks one
given scene object.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Protocol

import numpy as np

from pipeline.grasping.occlusion import free, next_removal, perceived_relation, top_heights
from pipeline.grasping.perception import Observation, Percept
from pipeline.params.grasp import OcclusionParams


@dataclass
class PlanningState:
    """What a planner may look at for one decision. ``true_relation`` and ``true_heights``
    (simulator truth, object indices) are for the oracle only."""

    observation: Observation
    percepts: list[Percept]
    target: str
    heights: np.ndarray                     # (H, W) world height of every pixel
    true_relation: set[tuple[int, int]] = field(default_factory=set)
    true_heights: dict[int, float] = field(default_factory=dict)
    scene_names: dict[int, str] = field(default_factory=dict)   # object index -> class name
    unseen_ok: bool = False                 # the executor can remove an object no percept shows (teleport)


@dataclass(frozen=True)
class Choice:
    """The percept to grasp (index into ``state.percepts``; None: nothing to do), how it was
    chosen, and why a planner fell back to ``geometric`` (empty when it did not). ``object``:
    the simulator object to remove when no percept shows it (the oracle under the teleport
    executor; ``index`` is None then)."""

    index: int | None
    planner: str
    fallback: str = ""
    reply: str = ""
    object: int | None = None


class Planner(Protocol):
    name: str

    def choose(self, state: PlanningState) -> Choice: ...


class GeometricPlanner:
    name = "geometric"

    def __init__(self, params: OcclusionParams):
        self.params = params

    def relation(self, state: PlanningState) -> set[tuple[int, int]]:
        return perceived_relation([p.mask for p in state.percepts], state.heights, self.params)

    def choose(self, state: PlanningState) -> Choice:
        if not state.percepts:
            return Choice(None, self.name)
        relation = self.relation(state)
        height = top_heights([p.mask for p in state.percepts], state.heights)
        instances = [k for k, p in enumerate(state.percepts) if p.name == state.target]
        if instances:
            return Choice(next_removal(relation, instances, height), self.name)
        # the target is hidden: dig, taking the free object that hides the most tray
        # (the largest mask: the likeliest to have the target under it)
        candidates = free(relation, range(len(state.percepts))) or list(range(len(state.percepts)))
        return Choice(max(candidates, key=lambda k: (int(state.percepts[k].mask.sum()), height[k])), self.name)


class OraclePlanner:
    """Reads the simulator's support relation; picks by :func:`next_removal` over all
    copies of the target in the scene, seen or not, and grasps the chosen object through
    its ground-truth percept. When it is not in view, the teleport executor removes it
    all the same (``state.unseen_ok``: so every choice is optimal by construction); a
    grasp needs a mask, so the physical one takes the topmost visible free object."""

    name = "oracle"

    def choose(self, state: PlanningState) -> Choice:
        instances = [k for k, name in state.scene_names.items() if name == state.target]
        chosen = next_removal(state.true_relation, instances, state.true_heights)
        by_truth = {p.truth: i for i, p in enumerate(state.percepts)}
        if chosen in by_truth:
            return Choice(by_truth[chosen], self.name)
        if chosen is not None and state.unseen_ok:
            return Choice(None, self.name, object=chosen)
        # the chosen object is not in view (hidden by something not touching it): the
        # topmost visible free object instead
        visible = [p.truth for p in state.percepts if p.truth is not None]
        candidates = free(state.true_relation, visible) or visible
        if not candidates:
            return Choice(None, self.name)
        best = max(candidates, key=lambda k: state.true_heights.get(k, 0.0))
        return Choice(by_truth[best], self.name)


class ChosenObjectPlanner:
    """The in-clutter grasp benchmark's: the percept over one given scene object
    (simulator truth), or nothing when that object is not in view."""

    name = "chosen"

    def __init__(self, index: int):
        self.index = index

    def choose(self, state: PlanningState) -> Choice:
        for k, percept in enumerate(state.percepts):
            if percept.truth == self.index:
                return Choice(k, self.name)
        return Choice(None, self.name)

"""The grasp stage's figures, from episode records (:meth:`EpisodeResult.record`).

Per setting (planner, perception, executor) and per case kind (single-hop, multi-hop), over
every grasp operation and target of its episodes (DESIGN.md):

- ``opr``: optimal grasp operations / all grasp operations (the paper's OPR);
- ``opr_decision``: the same over decisions only, an operation's first pick at its spot
  (``attempt`` 0), so retries of one failed grasp neither inflate nor dilute it;
- ``avg_steps``: grasp operations per target, over the targets reached (the paper's);
- ``avg_steps_all``: over every target, one not reached counted at the budget
  (``max_grasps_per_target``), so a planner that gives up early cannot look better;
- ``grasp_success``: operations whose chosen object was then held / all operations;
- ``clearing``: operations that picked a neighbour in the way of the planner's choice's
  grasp instead of it (:mod:`pipeline.grasping.clearing`) / all operations;
- ``target_success``: targets reached / all targets;
- ``target_recall``: operations whose frame showed a copy of the target (the simulator's
  segmentation) and whose percepts named one / operations whose frame showed one: what the
  perception lets the planner see of what it looks for;
- ``relation_precision``, ``relation_recall``: the geometric planner's "lies on" rule on
  each operation's percepts (:func:`pipeline.grasping.occlusion.perceived_relation`)
  against the simulator's relation between the objects in view, pairs summed over the
  operations: how well the planner sees what lies on what (through the detector's masks,
  or the simulator's). A frame's pairs repeat in the next one, so their interval is narrow;
- ``optimal_steps``: the shortest plan per target at its start (the scene's difficulty);
- ``failure_tally``: every failed operation in one of :data:`FAILURES` (:func:`failure_kind`);
- ``fallbacks``: ``mllm`` decisions that fell back to ``geometric``, by reason.

Every rate and mean has a 95 % interval beside it (``<name>_ci95``, ``[low, high]``):
Wilson's for rates, a bootstrap over episodes for means (:mod:`pipeline.grasping.intervals`).
Operations of one episode are not independent, so the Wilson interval of an operation rate
is a little narrow. Rates are fractions in [0, 1]; None where there is nothing to divide by.
"""

from __future__ import annotations

from collections import Counter

import numpy as np

from pipeline.grasping.intervals import bootstrap_mean, wilson
from pipeline.params.grasp import setting_name

FAILURES = ("missed", "slipped", "blocked", "unreachable", "wrong object")
UNREACHABLE = ("no reachable grasp", "no path to the pre-grasp", "no path down to the grasp")
BLOCKED = ("no collision-free grasp", "pinned under another object")
DROPPED = "dropped on the way to the place pose"   # the episode's reason for a lifted object that fell back


def _rate(numerator: int, denominator: int) -> float | None:
    return round(numerator / denominator, 4) if denominator else None


def failure_kind(operation: dict) -> str:
    """Why a failed operation failed, one of :data:`FAILURES` ("" for a success):

    - ``blocked``: no grasp fits between the neighbours (no collision-free candidate), or
      (the perfect executor) something lies on the object;
    - ``unreachable``: no arm pose or path reaches a grasp;
    - ``wrong object``: another object came up than the one under the mask;
    - ``slipped``: the fingers held the object once closed, and it was gone after the lift,
      or it fell back into the tray on the way to the place pose;
    - ``missed``: the fingers closed on nothing of it, or the mask lay over no object.
    """
    if operation["success"]:
        return ""
    reason = operation["reason"]
    if reason in BLOCKED:
        return "blocked"
    if reason in UNREACHABLE:
        return "unreachable"
    if operation["lifted"] is not None:
        return "wrong object"
    if operation.get("held_at_close") or reason == DROPPED:
        return "slipped"
    return "missed"


def _with_rate(out: dict, name: str, hits: int, n: int) -> None:
    out[name], out[f"{name}_ci95"] = _rate(hits, n), wilson(hits, n)


def _with_mean(out: dict, name: str, groups: list[list[float | None]]) -> None:
    """The mean and its interval; None for both when a value is unknown (None)."""
    values = [v for g in groups for v in g]
    known = values and None not in values
    out[name] = round(float(np.mean(values)), 3) if known else None
    out[f"{name}_ci95"] = bootstrap_mean(groups) if known else None


def summarise_episodes(records: list[dict], budget: int | None = None) -> dict:
    """The figures of one group of episode records; ``budget``: the steps an unreached target
    counts for when a record does not say (records before the field)."""
    operations = [o for r in records for o in r["operations"]]
    decisions = [o for o in operations if o.get("attempt", 0) == 0]
    targets = [(steps, reached, optimal) for r in records
               for steps, reached, optimal in zip(r["steps"], r["reached"], r["optimal_steps"], strict=True)]
    fallbacks = Counter(o["fallback"] for o in operations if o["fallback"])
    tally = Counter(failure_kind(o) for o in operations if not o["success"])
    out = {"episodes": len(records), "targets": len(targets), "grasp_operations": len(operations),
           "decisions": len(decisions)}
    _with_rate(out, "opr", sum(o["optimal"] for o in operations), len(operations))
    _with_rate(out, "opr_decision", sum(o["optimal"] for o in decisions), len(decisions))
    _with_mean(out, "avg_steps", [[s for s, reached in zip(r["steps"], r["reached"], strict=True) if reached]
                                  for r in records])
    _with_mean(out, "avg_steps_all", [[s if reached else r.get("budget", budget) for s, reached
                                       in zip(r["steps"], r["reached"], strict=True)] for r in records])
    _with_rate(out, "grasp_success", sum(o["success"] for o in operations), len(operations))
    _with_rate(out, "clearing", sum(bool(o.get("clears")) for o in operations), len(operations))
    _with_rate(out, "target_success", sum(reached for _, reached, _ in targets), len(targets))
    visible = [o for o in operations if o.get("target_visible")]
    _with_rate(out, "target_recall", sum(bool(o.get("target_found")) for o in visible), len(visible))
    pairs = [o["relation_pairs"] for o in operations if o.get("relation_pairs") is not None]
    perceived, true, both = (sum(p[k] for p in pairs) for k in range(3))
    _with_rate(out, "relation_precision", both, perceived)
    _with_rate(out, "relation_recall", both, true)
    out.update({
        "optimal_steps": round(float(np.mean([o for _, _, o in targets])), 3) if targets else None,
        "failure_tally": {kind: tally.get(kind, 0) for kind in FAILURES},
        "fallbacks": sum(fallbacks.values()),
        "fallback_reasons": dict(sorted(fallbacks.items())),
        "failures": dict(sorted(Counter(o["reason"] or "another object lifted"
                                        for o in operations if not o["success"]).items())),
    })
    return out


def summarise(records: list[dict], budget: int | None = None) -> dict:
    """``{setting_name: {"single": {...}, "multi": {...}, "all": {...}}}``
    (:func:`pipeline.params.grasp.setting_name`: ``geometric/ground_truth``,
    ``oracle/ground_truth@teleport``)."""
    key = lambda r: (r["planner"], r["perception"], r.get("executor", "physical"))  # noqa: E731
    out = {}
    for setting in sorted({key(r) for r in records}, key=lambda s: (s[2] != "physical", s)):
        group = [r for r in records if key(r) == setting]
        out[setting_name(*setting)] = {
            kind: summarise_episodes([r for r in group if kind == "all" or r["kind"] == kind], budget)
            for kind in ("single", "multi", "all")}
    return out


def per_class(records: list[dict]) -> dict:
    """Grasp success per chosen class under the physical executor, every setting together
    (``{name: {"operations", "success", "success_ci95", "failure_tally"}}``)."""
    ops: dict[str, list[dict]] = {}
    for r in records:
        if r.get("executor", "physical") != "physical":
            continue
        for o in r["operations"]:
            ops.setdefault(o["truth"] or "(nothing under the mask)", []).append(o)
    out = {}
    for name, group in sorted(ops.items()):
        ok = sum(o["success"] for o in group)
        tally = Counter(failure_kind(o) for o in group if not o["success"])
        out[name] = {"operations": len(group), "success": _rate(ok, len(group)), "success_ci95": wilson(ok, len(group)),
                     "failure_tally": {k: v for k, v in sorted(tally.items())}}
    return out


def per_family(records: list[dict]) -> dict:
    """Grasp success per grasp family executed (:data:`pipeline.grasping.grasp_pose.FAMILIES`)
    under the physical executor, every setting together, on first picks at a spot and on
    retries apart, and grasps whose open gripper touched scene points (``contacts`` > 0,
    pushing neighbours aside) apart (``{family: {"operations", "success", "success_ci95",
    "retries", "retry_success", "retry_success_ci95", "touching", "touching_success",
    "touching_success_ci95"}}``); operations that ran no grasp are left out."""
    ops: dict[str, list[dict]] = {}
    for r in records:
        if r.get("executor", "physical") == "physical":
            for o in r["operations"]:
                if o.get("family"):
                    ops.setdefault(o["family"], []).append(o)
    out = {}
    for family, group in sorted(ops.items()):
        retries = [o for o in group if o.get("attempt", 0) > 0]
        touching = [o for o in group if o.get("contacts")]
        figures = {"operations": len(group), "retries": len(retries), "touching": len(touching)}
        _with_rate(figures, "success", sum(o["success"] for o in group), len(group))
        _with_rate(figures, "retry_success", sum(o["success"] for o in retries), len(retries))
        _with_rate(figures, "touching_success", sum(o["success"] for o in touching), len(touching))
        out[family] = figures
    return out


def pick_benchmark_figures(records: list[dict]) -> dict:
    """A grasp benchmark's figures: the isolated one (episodes of kind ``isolated``: one
    object alone in the tray at a rest pose, :func:`pipeline.grasping.cases.isolated_cases`)
    or the in-clutter one (kind ``clutter``: one free object of a test scene picked once,
    :func:`pipeline.grasping.cases.clutter_cases`), per class and over all:
    ``first_pick_success`` (its first pick held it) and ``held`` (held within the picks the
    robot gives one object), each with its 95 % interval, the picks and their failure
    tally. An object no pick was tried on (too little of it in view) counts as not held."""
    def figures(group: list[dict]) -> dict:
        operations = [o for r in group for o in r["operations"]]
        tally = Counter(failure_kind(o) for o in operations if not o["success"])
        out = {"poses": len(group), "picks": len(operations)}
        _with_rate(out, "first_pick_success", sum(bool(r["operations"]) and r["operations"][0]["success"]
                                                  for r in group), len(group))
        _with_rate(out, "held", sum(r["reached"][0] for r in group), len(group))
        out["failure_tally"] = {kind: tally.get(kind, 0) for kind in FAILURES}
        return out

    by_class: dict[str, list[dict]] = {}
    for r in records:
        by_class.setdefault(r["targets"][0], []).append(r)
    return {**figures(records), "classes": {name: figures(group) for name, group in sorted(by_class.items())}}

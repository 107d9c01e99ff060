"""Prefect flow of the ``grasp`` stage: planning cases x runs x (planner, perception, executor)
episodes in ManiSkill, in worker processes (:func:`pipeline.distributed.fan_out.fan_out`).

Each worker process keeps one ``AssemMateBinPick-v1`` env (its renderer compiles shaders
once) and, when the detector perception is evaluated, one detector; a failed chunk drops
them (:func:`reset_worker`) before its one retry. Every episode rebuilds its scene, so
results do not depend on which worker ran what before. Episodes are
deterministic up to OMPL's random sampling, which only runs when a straight (screw)
motion is blocked.
"""

from __future__ import annotations

import contextlib
import functools
import json
import os
import time
from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np

from pipeline.distributed.fan_out import describe, fan_out
from pipeline.errors import AssemMateError
from pipeline.grasping.cases import (
    PlanningCase,
    clutter_cases,
    isolated_cases,
    planning_cases,
    read_predictions,
    scenes_for_case,
)
from pipeline.grasping.metrics import per_class, per_family, pick_benchmark_figures, summarise
from pipeline.orchestration import get_run_logger, stage_flow
from pipeline.params.grasp import GraspParams
from pipeline.params.parallel import ParallelParams
from pipeline.params.vision import ScenesParams
from pipeline.progress import Progress
from pipeline.vision.catalogue import ObjectClass, read_catalogue
from pipeline.vision.vulkan import ensure_vulkan

_RUNNER = None        # one EpisodeRunner per worker process
_PLANNERS: dict = {}


class GraspRunError(AssemMateError):
    """An episode failed in a worker, retries included."""


@dataclass(frozen=True)
class EpisodeSpec:
    case: PlanningCase
    scene: str            # annotation file name, e.g. scene_0022.json
    planner: str
    perception: str
    executor: str         # physical | teleport
    run: int
    frames: bool          # draw a frame strip of this episode
    annotation: dict | None = None   # the scene itself (the isolated benchmark's one-object scenes), not a file


def _runner(classes: list[ObjectClass], objects_dir: str, scenes: ScenesParams, params: GraspParams,
            detector_dir: str | None):
    global _RUNNER
    if _RUNNER is None:
        from pipeline.grasping.episode import EpisodeRunner
        from pipeline.grasping.task import BinPickConfig, make_env

        ensure_vulkan()
        env = make_env(BinPickConfig.from_params(classes, objects_dir, scenes, params), params.sim_backend)
        detector = None
        if detector_dir is not None:
            from pipeline.vision.detector import Detector

            detector = Detector(detector_dir, device="cuda" if params.sim_backend == "physx_cuda" else "cpu")
        _RUNNER = EpisodeRunner(env, params, detector)
    return _RUNNER


def _planner(name: str, params: GraspParams, case: PlanningCase):
    if name == "chosen":      # the in-clutter benchmark: the case's own object
        from pipeline.grasping.planners import ChosenObjectPlanner

        return ChosenObjectPlanner(case.object)
    if name not in _PLANNERS:
        from pipeline.grasping.mllm import MllmPlanner
        from pipeline.grasping.planners import GeometricPlanner, OraclePlanner

        geometric = GeometricPlanner(params.occlusion)
        _PLANNERS[name] = {"geometric": lambda: geometric, "oracle": OraclePlanner,
                           "mllm": lambda: MllmPlanner(params.mllm, geometric)}[name]()
    return _PLANNERS[name]


def run_chunk(specs: list[EpisodeSpec], classes: list[ObjectClass], objects_dir: str, scenes_dir: str,
              scenes: ScenesParams, params: GraspParams, detector_dir: str | None, frames_dir: str) -> list[dict]:
    """Run ``specs`` in this process's env; their records (frame strips written)."""
    runner = _runner(classes, objects_dir, scenes, params, detector_dir)
    done = []
    for spec in specs:
        annotation = spec.annotation or json.loads((Path(scenes_dir) / "annotations" / spec.scene).read_text())
        start = time.perf_counter()
        result = runner.run(spec.case, annotation, _planner(spec.planner, params, spec.case), spec.perception,
                            spec.executor, frames=spec.frames)
        record = {**result.record(), "run": spec.run, "question": spec.case.question,
                  "seconds": round(time.perf_counter() - start, 2), "pid": os.getpid()}
        if spec.frames and result.frames:
            name = f"{spec.planner}_{spec.perception}_{spec.executor}_{spec.case.id}_run{spec.run}.png"
            cv2.imwrite(str(Path(frames_dir) / name), _strip(result.frames))
            record["frames"] = name
        done.append(record)
    return done


def reset_worker() -> None:
    """Drop this process's env, detector and planners: the next chunk (a retry) starts fresh."""
    global _RUNNER
    runner, _RUNNER = _RUNNER, None
    _PLANNERS.clear()
    if runner is not None:
        with contextlib.suppress(Exception):   # an env that failed may not close cleanly
            runner.env.close()


def _strip(frames: list[np.ndarray], per_row: int = 6) -> np.ndarray:
    """Frames side by side, ``per_row`` a row."""
    height, width = frames[0].shape[:2]
    rows = []
    for start in range(0, len(frames), per_row):
        row = frames[start:start + per_row]
        row += [np.full((height, width, 3), 255, np.uint8)] * (per_row - len(row))
        rows.append(np.concatenate(row, axis=1))
    return np.concatenate(rows, axis=0)


def plan_episodes(cases: list[PlanningCase], scenes: list[dict], params: GraspParams, seed: int) -> list[EpisodeSpec]:
    """Every (planner, perception, executor) x case x run; a frame strip for the first
    ``frame_strips`` episodes of each setting."""
    specs = []
    for planner, perception, executor in params.settings():
        drawn = 0
        for case in cases:
            for run, annotation in enumerate(scenes_for_case(case, scenes, params.cases, seed)):
                frames = drawn < params.frame_strips and run == 0
                drawn += frames
                specs.append(EpisodeSpec(case, f"{annotation['scene']}.json", planner, perception, executor, run,
                                         frames))
    return specs


@dataclass
class GraspResult:
    metrics: dict           # reports/grasp_metrics.json
    episodes: list[dict]    # reports/grasp/episodes.json


def _flat(summary: dict) -> dict:
    """The headline figures as flat keys (``geometric/ground_truth/single/opr``,
    ``oracle/ground_truth@teleport/multi/opr``)."""
    keep = ("opr", "opr_decision", "avg_steps", "avg_steps_all", "grasp_success", "clearing", "target_success",
            "target_recall", "relation_precision", "relation_recall")
    return {f"{setting}/{kind}/{k}": v[k] for setting, kinds in summary.items()
            for kind, v in kinds.items() if kind != "all" for k in keep}


@stage_flow("grasp")
def grasp_flow(objects_dir: str, scenes_dir: str, predictions_path: str, detector_dir: str,
               scenes: ScenesParams, params: GraspParams, seed: int, frames_dir: str,
               parallel: ParallelParams) -> GraspResult:
    """Plan and run every episode; metrics and per-episode records. The planning cases come
    from the QA answers in ``predictions_path`` (read here: as a flow parameter the list
    can outgrow what the Prefect API accepts, 512 KB). ``scenes`` (the
    scenes stage's params) gives the tray, camera and relation settings the task matches;
    the episode chunks fan out as ``parallel`` says (``params.workers`` local processes
    by default)."""
    logger = get_run_logger()
    start = time.perf_counter()
    classes = read_catalogue(objects_dir)
    annotations = [json.loads(p.read_text()) for p in sorted((Path(scenes_dir) / "annotations").glob("*.json"))]
    cases = planning_cases(read_predictions(predictions_path), annotations, params.cases, seed)
    if not cases:
        raise GraspRunError("no planning case: no held-out question's answer names objects of a test scene "
                            "(check scenes.products against split.test_products)")
    specs = plan_episodes(cases, annotations, params, seed)
    # the grasp benchmarks pick from the test scenes the robot works in (those of the cases' products)
    worked = {spec.scene for spec in specs}
    benched = [a for a in annotations if f"{a['scene']}.json" in worked]
    alone = isolated_cases(benched, params.isolated_poses, seed)
    specs += [EpisodeSpec(case, annotation["scene"], "geometric", "ground_truth", "physical", 0, False, annotation)
              for case, annotation in alone]
    cluttered = [] if params.clutter_picks == 0 else clutter_cases(benched, params.clutter_picks, seed)
    specs += [EpisodeSpec(case, f"{annotation['scene']}.json", "chosen", "ground_truth", "physical", 0, False)
              for case, annotation in cluttered]
    use_detector = "detector" in params.perception
    if use_detector:
        from pipeline.vision.detector import check_detector_classes

        check_detector_classes(detector_dir, {c.name for c in classes},
                               {o["name"] for a in annotations if a["split"] == "test" for o in a["objects"]})
    chunks = [specs[i::params.workers * 3] for i in range(min(len(specs), params.workers * 3))]
    logger.info("%d cases (%d single-hop, %d multi-hop), %d isolated and %d in-clutter grasps -> %d episodes in %d "
                "tasks on %s", len(cases), sum(c.kind == "single" for c in cases),
                sum(c.kind == "multi" for c in cases), len(alone), len(cluttered), len(specs), len(chunks),
                describe(parallel, params.workers))
    run = functools.partial(run_chunk, classes=classes, objects_dir=objects_dir, scenes_dir=scenes_dir,
                            scenes=scenes, params=params, detector_dir=detector_dir if use_detector else None,
                            frames_dir=frames_dir)
    try:
        done = fan_out(run, chunks, parallel, params.workers, retries=1, reset=reset_worker,
                       progress=Progress(len(chunks), "grasp", logger.info, unit="task").reached)
    except AssemMateError:
        raise
    except Exception as e:   # a simulator error or a crashed worker, after its retry
        raise GraspRunError(f"grasp episodes failed: {type(e).__name__}: {e}") from None
    records = [r for chunk in done for r in chunk]
    benchmarks = ("isolated", "clutter")
    records.sort(key=lambda r: (r["kind"] in benchmarks, r["kind"], r["executor"], r["planner"], r["perception"],
                                r["case"], r["run"]))
    episodes = [r for r in records if r["kind"] not in benchmarks]
    summary = summarise(episodes, params.max_grasps_per_target)
    for name, kinds in summary.items():     # by construction (planners.OraclePlanner): a miss is a bug
        if name.startswith("oracle/") and name.endswith("@teleport") and kinds["all"]["opr"] not in (None, 1.0):
            logger.warning("%s: OPR %.3f, not 1: the oracle's choice was not optimal under the perfect executor",
                           name, kinds["all"]["opr"])
    isolated = pick_benchmark_figures([r for r in records if r["kind"] == "isolated"])
    clutter = pick_benchmark_figures([r for r in records if r["kind"] == "clutter"])
    metrics = {**_flat(summary), **{f"isolated/{k}": isolated[k] for k in ("first_pick_success", "held")},
               "clutter/first_pick_success": clutter["first_pick_success"], "clutter": clutter,
               "settings": summary, "per_class": per_class(episodes),
               "per_family": per_family(episodes), "isolated": isolated,
               "cases": [{"id": c.id, "kind": c.kind, "question": c.question, "targets": list(c.targets),
                          "gold": c.gold} for c in cases],
               "runs_per_case": params.cases.runs, "max_grasps_per_target": params.max_grasps_per_target,
               "robot": params.robot, "sim_backend": params.sim_backend,
               "episode_seconds_mean": round(float(np.mean([r["seconds"] for r in episodes])), 2),
               "seconds": round(time.perf_counter() - start, 2)}
    return GraspResult(metrics, records)


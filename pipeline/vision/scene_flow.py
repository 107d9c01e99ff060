"""Prefect flow of the ``scenes`` stage: plan, render and label the stacked scenes.

Scenes render in worker processes (SAPIEN's renderer is native state, not thread-safe;
:func:`pipeline.distributed.fan_out.fan_out`): chunks of ``scenes_per_task`` scenes each,
retried ``retries`` times. Each worker process keeps one :class:`Studio` for all the scenes
it renders, so it compiles its shaders once; a failed chunk drops it (:func:`reset_studio`).
"""

from __future__ import annotations

import functools
import os
import time
from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np

from pipeline.distributed.fan_out import describe, fan_out
from pipeline.errors import AssemMateError, ConfigError
from pipeline.orchestration import get_run_logger, stage_flow
from pipeline.params.parallel import ParallelParams
from pipeline.params.vision import ScenesParams
from pipeline.progress import Progress
from pipeline.vision.catalogue import ObjectClass, read_catalogue
from pipeline.vision.dataset import data_yaml, head_classes, make_layout, plan_scenes, render_scene
from pipeline.vision.enhance import enhance
from pipeline.vision.layout import CLASSIFIER, SPLITS, UNSEEN
from pipeline.vision.scene import ScenePlan, Studio
from pipeline.vision.vulkan import ensure_vulkan

_STUDIO: Studio | None = None   # one per worker process


class SceneRenderError(AssemMateError):
    """Rendering a scene failed in a worker, retries included."""


def render_chunk(plans: list[ScenePlan], classes: list[ObjectClass], objects_dir: str, params: ScenesParams,
                 out: str, label_ids: dict[int, int]) -> list[dict]:
    """Render ``plans`` in this process's studio; per scene timings, end time and pid."""
    global _STUDIO
    if _STUDIO is None:
        _STUDIO = Studio(params)
    done = []
    for plan in plans:
        timing = render_scene(_STUDIO, plan, classes, Path(objects_dir), params, Path(out), label_ids)
        done.append({**timing, "end": time.time(), "pid": os.getpid()})
    return done


def reset_studio() -> None:
    """Drop this process's studio: the next chunk (a retry) starts from a fresh one."""
    global _STUDIO
    _STUDIO = None


@dataclass
class ScenesResult:
    summary: dict             # reports/scenes.json
    plans: list[ScenePlan]


def _products(classes: list[ObjectClass], wanted: list[str] | None, unseen: list[str]) -> list[str]:
    """The products the scenes cycle over (``wanted``, None: every product with graspable
    objects), each of ``wanted`` and ``unseen`` checked against the catalogue."""
    known = sorted({p for c in classes for p in c.products})
    for key, names in (("products", wanted), ("unseen_products", unseen)):
        unknown = [p for p in names or () if p not in known]
        if unknown or names == [] and key == "products":
            raise ConfigError(f"params: scenes.{key}: {unknown or 'empty list'} not products with graspable "
                              f"objects; known: {', '.join(known)}")
    if wanted is None and set(unseen) >= set(known):
        raise ConfigError("params: scenes.unseen_products: every product is unseen, no scene would train the detector")
    return known if wanted is None else wanted


def _throughput(timings: list[dict]) -> dict:
    """Images a second, all workers together, over the scenes started once every worker had
    finished its first scene (the shader warm-up); each timing counts its ``views``."""
    first_end: dict[int, float] = {}
    for t in sorted(timings, key=lambda t: t["end"]):
        first_end.setdefault(t["pid"], t["end"])
    warm = max(first_end.values())
    after = [t for t in timings if t["end"] - t["build_s"] - t["settle_s"] - t["render_s"] >= warm - 1e-6]
    span = max((t["end"] for t in after), default=warm) - warm
    return {"workers_seen": len(first_end),
            "images_per_second": round(sum(t["views"] for t in after) / span, 3) if span > 0 else None,
            "settle_s_mean": round(float(np.mean([t["settle_s"] for t in timings])), 3),
            "render_s_per_image": round(float(np.mean([t["render_s"] / t["views"] for t in after or timings])), 3)}


@stage_flow("scenes")
def scenes_flow(objects_dir: str, params: ScenesParams, seed: int, out: str, parallel: ParallelParams) -> ScenesResult:
    """Plan, render and label every scene into ``out`` (an empty directory); the render
    chunks fan out as ``parallel`` says (``params.workers`` local processes by default)."""
    logger = get_run_logger()
    start = time.perf_counter()
    icd = ensure_vulkan()
    classes = read_catalogue(objects_dir)
    plans = plan_scenes(classes, _products(classes, params.products, params.unseen_products), params, seed,
                        tuple(params.unseen_products))
    make_layout(Path(out))
    head = head_classes(plans, classes)
    (Path(out) / "yolo" / "data.yaml").write_text(data_yaml(head), encoding="utf-8")
    chunks = [plans[i:i + params.scenes_per_task] for i in range(0, len(plans), params.scenes_per_task)]
    classifier = sum(p.split == CLASSIFIER for p in plans)
    logger.info("%d scenes x %d views and %d classifier scenes x 1 view in %d tasks on %s (Vulkan driver %s)",
                len(plans) - classifier, params.views_per_scene, classifier, len(chunks),
                describe(parallel, params.workers), icd)
    render = functools.partial(render_chunk, classes=classes, objects_dir=objects_dir, params=params, out=out,
                               label_ids={c.id: k for k, c in enumerate(head)})
    try:
        done = fan_out(render, chunks, parallel, params.workers, retries=params.retries, reset=reset_studio,
                       progress=Progress(len(chunks), "scenes", logger.info, unit="task").reached)
    except AssemMateError:
        raise
    except Exception as e:   # a SAPIEN error or a crashed worker, after its retries
        raise SceneRenderError(f"scene rendering failed after {params.retries} retries: "
                               f"{type(e).__name__}: {e}") from None
    timings = [t for chunk in done for t in chunk]
    summary = summarise(Path(out), plans, classes, params, timings)
    summary["seconds"] = round(time.perf_counter() - start, 2)
    return ScenesResult(summary, plans)


def summarise(out: Path, plans: list[ScenePlan], classes: list[ObjectClass], params: ScenesParams,
              timings: list[dict]) -> dict:
    """The stage's metrics from the written annotations."""
    import json

    annotations = [json.loads((out / "annotations" / f"{p.name}.json").read_text()) for p in plans]
    labels = sum(v["labels"] for a in annotations for v in a["views"])
    images = sum(len(a["views"]) for a in annotations)
    on_pairs = [len(a["on"]) for a in annotations]
    lying_on = [len({i for i, _ in a["on"]}) / len(a["objects"]) for a in annotations]
    visible = [o["visible_fraction"] for a in annotations for v in a["views"] for o in v["objects"]]
    present = {a["objects"][k]["class_id"] for a in annotations for k in range(len(a["objects"]))}
    return {
        "scenes": sum(p.split != CLASSIFIER for p in plans),
        "classifier_scenes": sum(p.split == CLASSIFIER for p in plans), "images": images,
        "images_by_split": {s: sum(len(a["views"]) for a in annotations if a["split"] == s)
                            for s in (*SPLITS, UNSEEN, CLASSIFIER)},
        "products": len({a["product"] for a in annotations}),
        "unseen_products": sorted({a["product"] for a in annotations if a["split"] == UNSEEN}),
        "classes_in_catalogue": len(classes), "classes_in_scenes": len(present),
        "classes_seen_in_training": len({o["class_id"] for a in annotations if a["split"] == "train"
                                         for o in a["objects"]}),
        "labelled_objects": labels, "labels_per_image": round(labels / images, 2),
        "support_pairs_per_scene": round(float(np.mean(on_pairs)), 2),
        "share_lying_on_another": round(float(np.mean(lying_on)), 3),
        "mean_visible_fraction": round(float(np.mean(visible)), 3),
        "objects_removed": sum(len(a["settle"]["removed"]) for a in annotations),
        "scenes_not_rested": sum(not a["settle"]["rested"] for a in annotations),
        **_throughput(timings),
    }


def _colour_instances(instances: np.ndarray) -> np.ndarray:
    palette = (np.random.default_rng(7).uniform(40, 255, size=(256, 3))).astype(np.uint8)
    palette[0] = 0
    return palette[instances]


def write_examples(out: Path, plans: list[ScenePlan], classes: list[ObjectClass], count: int,
                   reports: Path) -> list[str]:
    """For ``count`` test scenes (view 0): ``example_K.png`` (RGB | segmentation / depth |
    enhanced, from ground-truth masks) and ``enhanced_K.png`` into ``reports``."""
    import json

    reports.mkdir(parents=True, exist_ok=True)
    chosen = [p for p in plans if p.split == "test"][:count] or plans[:count]
    written = []
    for k, plan in enumerate(chosen):
        annotation = json.loads((out / "annotations" / f"{plan.name}.json").read_text())
        view = annotation["views"][0]
        rgb = cv2.imread(str(out / view["image"]))
        instances = cv2.imread(str(out / view["instances"]), cv2.IMREAD_UNCHANGED)
        depth = cv2.imread(str(out / view["depth"]), cv2.IMREAD_UNCHANGED).astype(np.float32)
        near, far = np.percentile(depth, [1, 99])
        depth_img = cv2.applyColorMap(np.clip((depth - near) / max(far - near, 1) * 255, 0, 255).astype(np.uint8),
                                      cv2.COLORMAP_VIRIDIS)
        seen = [o for o in view["objects"] if o["visible_px"] > 0]
        masks = [instances == o["object"] + 1 for o in seen]
        names = [annotation["objects"][o["object"]]["name"] for o in seen]
        enhanced, _, _ = enhance(rgb, masks, names)
        panel = np.concatenate([np.concatenate([rgb, _colour_instances(instances)], axis=1),
                                np.concatenate([depth_img, enhanced], axis=1)], axis=0)
        cv2.imwrite(str(reports / f"example_{k}.png"), panel)
        cv2.imwrite(str(reports / f"enhanced_{k}.png"), enhanced)
        written += [f"example_{k}.png", f"enhanced_{k}.png"]
    return written


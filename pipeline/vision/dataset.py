"""The stacked-scene dataset: which scenes to render, and one scene's files on disk.

Layout of the ``scenes`` stage's output directory (``data/scenes/``)::

    yolo/data.yaml                       ultralytics dataset file (class names = entity names)
    yolo/images/{train,val,test}/V.png   RGB views, 8-bit
    yolo/labels/{train,val,test}/V.txt   YOLO-seg polygons of the visible objects
    yolo/{images,labels}/unseen/         the same for the unseen products' scenes (never trained on;
                                         their label ids index the catalogue, not data.yaml)
    yolo/{images,labels}/classifier/     the classifier scenes' views: labels as data.yaml's, but
                                         outside its splits (YOLO never trains on them; the two-stage
                                         detector's part classifier does)
    depth/V.png                          16-bit depth in mm along the optical axis
    instances/V.png                      8-bit: 0 = tray/floor, k + 1 = object k of the scene
    annotations/scene_NNNN.json          objects, poses, support relation, per-view visibility
                                         and occlusion (see :func:`render_scene`)

``V`` is ``scene_NNNN_vK``. Splits are by scene: every view of a scene is in one split.
"""

from __future__ import annotations

import json
import time
from pathlib import Path

import cv2
import numpy as np

from pipeline.params.vision import ScenesParams
from pipeline.vision.catalogue import ObjectClass, product_family
from pipeline.vision.labels import mask_polygon, yolo_line
from pipeline.vision.layout import CLASSIFIER, SPLITS, UNSEEN
from pipeline.vision.scene import ScenePlan, StackedScene, Studio, View


def plan_scenes(classes: list[ObjectClass], products: list[str], params: ScenesParams, seed: int,
                unseen: tuple[str, ...] = ()) -> list[ScenePlan]:
    """``params.scenes`` plans, cycling over ``products``, then ``params.classifier_scenes``
    plans of split :data:`CLASSIFIER` (one view each), cycling over those of ``products``
    not in ``unseen``. A scene holds all of its product's objects (a random subset if more
    than ``objects_per_scene``), filled up with other objects of the product's family, then
    with repeats of its own.

    Splits are drawn within each product (seeded), so every product with enough scenes has
    test and val scenes: ``round(n * test_fraction)`` of its ``n`` scenes go to test, as
    many by ``val_fraction`` to val, the rest to train. The scenes of the ``unseen``
    products all go to split :data:`UNSEEN`, and no other scene is filled up with an object
    only they use: a detector trained on the other splits has never seen their own parts.
    The classifier scenes come after the others and draw after them, so changing their
    number leaves the first ``params.scenes`` plans as they were."""
    rng = np.random.default_rng([seed, 6])
    by_product: dict[str, list[int]] = {}
    for index in range(params.scenes):
        by_product.setdefault(products[index % len(products)], []).append(index)
    split_of = {}
    for product, indices in by_product.items():
        n_test = int(round(len(indices) * params.test_fraction))
        n_val = int(round(len(indices) * params.val_fraction))
        for k, index in enumerate(rng.permutation(indices)):
            split_of[int(index)] = (UNSEEN if product in unseen else "test" if k < n_test
                                    else "val" if k < n_test + n_val else "train")
    theirs_only = {c.id for c in classes if c.products and set(c.products) <= set(unseen)}
    plans = [_plan(index, products[index % len(products)], split_of[index], None, classes, theirs_only, params,
                   seed, rng) for index in range(params.scenes)]
    seen = [p for p in products if p not in unseen]
    plans += [_plan(params.scenes + k, seen[k % len(seen)], CLASSIFIER, 1, classes, theirs_only, params, seed, rng)
              for k in range(params.classifier_scenes if seen else 0)]
    return plans


def _plan(index: int, product: str, split: str, views: int | None, classes: list[ObjectClass], theirs_only: set[int],
          params: ScenesParams, seed: int, rng: np.random.Generator) -> ScenePlan:
    """Scene ``index`` of ``product`` (see :func:`plan_scenes`), its objects drawn from ``rng``."""
    family = product_family(product)
    own = [c.id for c in classes if product in c.products]
    kin = [c.id for c in classes if c.id not in own and c.id not in theirs_only
           and any(product_family(p) == family for p in c.products)]
    picks = list(rng.permutation(own)[: params.objects_per_scene])
    room = params.objects_per_scene - len(picks)
    picks += list(rng.permutation(kin)[:room]) if kin else []
    while len(picks) < params.objects_per_scene:
        picks.append(int(rng.choice(own)))
    return ScenePlan(index, family, tuple(int(c) for c in picks),
                     int(np.random.SeedSequence([seed, index]).generate_state(1)[0]), split, product, views)


def head_classes(plans: list[ScenePlan], classes: list[ObjectClass]) -> list[ObjectClass]:
    """The detector's classes: those the ``plans`` hold outside split :data:`UNSEEN`, in
    catalogue order. A head with every catalogue class (165) would spend its classification
    loss on classes no image shows; label ``k`` of the dataset is ``head_classes(...)[k]``
    (the unseen split's labels index the catalogue instead: :func:`render_scene`)."""
    present = {c for plan in plans if plan.split != UNSEEN for c in plan.class_ids}
    return [c for c in classes if c.id in present]


def data_yaml(head: list[ObjectClass]) -> str:
    """ultralytics' dataset file for the :func:`head_classes` ``head``; no ``path`` key, so
    paths are relative to the file."""
    lines = ["# YOLO segmentation dataset of the scenes stage (class names = graph entity names,",
             "# the classes the scenes hold)",
             "train: images/train", "val: images/val", "test: images/test", "names:"]
    lines += [f"  {k}: {json.dumps(c.name)}" for k, c in enumerate(head)]
    return "\n".join(lines) + "\n"


def _view_record(view: View, k: int, plan: ScenePlan, label_ids: dict[int, int], params: ScenesParams,
                 out: Path) -> tuple[dict, list[str]]:
    """Write one view's image, depth and instance map; its annotation and label lines
    (``label_ids``: catalogue class id -> the dataset's label)."""
    name = f"{plan.name}_v{k}"
    height, width = view.instances.shape
    cv2.imwrite(str(out / "yolo" / "images" / plan.split / f"{name}.png"), view.rgb[..., ::-1])
    depth_mm = np.clip(np.round(view.depth_m * 1000), 0, 65535).astype(np.uint16)
    cv2.imwrite(str(out / "depth" / f"{name}.png"), depth_mm)
    cv2.imwrite(str(out / "instances" / f"{name}.png"), (view.instances + 1).astype(np.uint8))
    objects, labels = [], []
    n = len(view.amodal)
    seen = np.bincount(view.instances[view.instances >= 0].ravel(), minlength=n)
    covers = []
    for j in range(n):
        amodal_px = int(view.amodal[j].sum())
        visible_px = int(seen[j])
        fraction = min(1.0, visible_px / amodal_px) if amodal_px else 0.0
        record = {"object": j, "visible_px": visible_px, "amodal_px": amodal_px,
                  "visible_fraction": round(fraction, 4)}
        if visible_px:
            ys, xs = np.nonzero(view.instances == j)
            record["bbox_xyxy"] = [int(xs.min()), int(ys.min()), int(xs.max()) + 1, int(ys.max()) + 1]
        objects.append(record)
        if amodal_px:
            hidden_by = np.bincount(view.instances[view.amodal[j]].ravel() + 1, minlength=n + 1)[1:]
            for i in np.nonzero(hidden_by / amodal_px >= params.cover_fraction)[0]:
                if i != j:
                    covers.append([int(i), j, round(float(hidden_by[i] / amodal_px), 4)])
        if visible_px >= params.min_pixels and fraction >= params.min_visible_fraction:
            polygon = mask_polygon(view.instances == j)
            if polygon is not None:
                labels.append(yolo_line(label_ids[plan.class_ids[j]], polygon, width, height))
    (out / "yolo" / "labels" / plan.split / f"{name}.txt").write_text(
        "".join(line + "\n" for line in labels), encoding="utf-8")
    return {"image": f"yolo/images/{plan.split}/{name}.png", "depth": f"depth/{name}.png",
            "instances": f"instances/{name}.png", "intrinsic": view.intrinsic.round(6).tolist(),
            "extrinsic": view.extrinsic.round(6).tolist(), "light": view.light,
            "objects": objects, "covers": covers, "labels": len(labels)}, labels


def render_scene(studio: Studio, plan: ScenePlan, classes: list[ObjectClass], objects_dir: Path,
                 params: ScenesParams, out: Path, label_ids: dict[int, int] | None = None) -> dict:
    """Build, settle and render one scene in ``studio`` into ``out`` (the stage's layout);
    ``label_ids`` maps a catalogue class id to its YOLO label (default, and always in split
    :data:`UNSEEN`: the class id).

    Writes ``annotations/<scene>.json``::

        {"scene", "family", "product", "split", "seed", "settle": {"seconds", "rested", "removed"},
         "objects": [{"object", "class_id", "name", "pose": [x, y, z, qw, qx, qy, qz] | null}],
         "on": [[i, j], ...],                  # object i lies on object j (contacts)
         "views": [{"image", "depth", "instances", "intrinsic", "extrinsic", "light",
                    "objects": [{"object", "visible_px", "amodal_px", "visible_fraction",
                                 "bbox_xyxy"}],
                    "covers": [[i, j, share], ...],   # i hides this share of j's silhouette
                    "labels"}]}

    and returns timings: ``{"scene", "build_s", "settle_s", "render_s", "views"}``.
    """
    t0 = time.perf_counter()
    scene = StackedScene(studio, plan, classes, objects_dir, params)
    t1 = time.perf_counter()
    settle = scene.settle()
    on = scene.support()
    t2 = time.perf_counter()
    view_rng = np.random.default_rng([plan.seed, 1])
    if label_ids is None or plan.split == UNSEEN:
        label_ids = {c.id: c.id for c in classes}
    views = [_view_record(scene.render(view_rng), k, plan, label_ids, params, out)[0]
             for k in range(plan.views or params.views_per_scene)]
    t3 = time.perf_counter()
    poses = scene.poses()
    scene.clear()
    annotation = {
        "scene": plan.name, "family": plan.family, "product": plan.product, "split": plan.split, "seed": plan.seed,
        "settle": settle,
        "objects": [{"object": k, "class_id": c, "name": classes[c].name, "pose": pose}
                    for k, (c, pose) in enumerate(zip(plan.class_ids, poses, strict=True))],
        "on": [list(pair) for pair in on],
        "views": views,
    }
    (out / "annotations" / f"{plan.name}.json").write_text(json.dumps(annotation, indent=1) + "\n", encoding="utf-8")
    return {"scene": plan.name, "build_s": t1 - t0, "settle_s": t2 - t1, "render_s": t3 - t2, "views": len(views)}


def make_layout(out: Path) -> None:
    for split in (*SPLITS, UNSEEN, CLASSIFIER):
        (out / "yolo" / "images" / split).mkdir(parents=True, exist_ok=True)
        (out / "yolo" / "labels" / split).mkdir(parents=True, exist_ok=True)
    for sub in ("depth", "instances", "annotations"):
        (out / sub).mkdir(parents=True, exist_ok=True)

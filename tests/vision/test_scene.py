"""SAPIEN stacked scenes: physics settles, relations and masks say what the scene shows."""

from __future__ import annotations

import numpy as np
import pytest

from pipeline.params import load_params
from pipeline.vision.catalogue import read_catalogue
from pipeline.vision.dataset import make_layout, plan_scenes, render_scene
from pipeline.vision.labels import filled, polygon_mask
from pipeline.vision.scene import ScenePlan, StackedScene, Studio
from pipeline.vision.vulkan import ensure_vulkan

pytestmark = pytest.mark.sim   # SAPIEN rendering and physics


@pytest.fixture(scope="module")
def params():
    p = load_params().scenes
    still = p.camera.model_copy(update={"tilt_deg": 0.0, "roll_deg": 0.0, "target_jitter_mm": 0.0})
    return p.model_copy(update={"camera": still, "views_per_scene": 2, "classifier_scenes": 0})


@pytest.fixture(scope="module")
def studio(params):
    ensure_vulkan()
    return Studio(params)


def _class_id(classes, name):
    return next(c.id for c in classes if c.name == name)


def test_a_nut_dropped_on_a_body_settles_on_it_and_the_relations_say_so(studio, params, objects_dir):
    classes = read_catalogue(objects_dir)
    body, nut = _class_id(classes, "Valve_Body"), _class_id(classes, "Locknut_M12x1")
    plan = ScenePlan(0, "TEST", (body, nut), seed=1, split="train")
    scene = StackedScene(studio, plan, classes, objects_dir, params)
    scene.place(0, [0.0, 0.0, 0.001, 1, 0, 0, 0])          # the block stands on the floor
    scene.place(1, [0.0, 0.012, 0.08, 1, 0, 0, 0])         # the nut falls on its top face
    settle = scene.settle()
    assert settle["removed"] == [] and settle["rested"]
    assert scene.actors[1].pose.p[2] > 0.035                           # it rests on the 40 mm block
    assert scene.support() == [(1, 0)]                                  # the nut lies on the body
    view = scene.render(np.random.default_rng(0))
    scene.clear()
    seen_body, seen_nut = (view.instances == k for k in (0, 1))
    assert seen_nut.sum() > 50 and seen_body.sum() > 50
    # what is seen of an object lies inside its whole silhouette
    for seen, amodal in ((seen_body, view.amodal[0]), (seen_nut, view.amodal[1])):
        assert (seen & amodal).sum() >= 0.97 * seen.sum()
    # from above, the nut hides part of the body's silhouette, and is itself in full view
    hidden = (view.amodal[0] & seen_nut).sum() / view.amodal[0].sum()
    assert hidden > 0.02
    assert seen_nut.sum() >= 0.95 * view.amodal[1].sum()


def test_a_rendered_scene_writes_consistent_labels_and_annotations(studio, params, objects_dir, tmp_path):
    import json

    import cv2

    classes = read_catalogue(objects_dir)
    p = params.model_copy(update={"scenes": 1, "test_fraction": 0.0, "val_fraction": 0.0, "objects_per_scene": 8})
    (plan,) = plan_scenes(classes, ["HTRV16M_B0A"], p, seed=3)
    assert len(plan.class_ids) == 8 and all("HTRV16M_B0A" in classes[c].products for c in plan.class_ids)
    make_layout(tmp_path)
    timing = render_scene(studio, plan, classes, objects_dir, p, tmp_path)
    assert timing["views"] == 2
    annotation = json.loads((tmp_path / "annotations" / f"{plan.name}.json").read_text())
    assert [o["class_id"] for o in annotation["objects"]] == list(plan.class_ids)
    view = annotation["views"][0]
    instances = cv2.imread(str(tmp_path / view["instances"]), cv2.IMREAD_UNCHANGED).astype(int) - 1
    height, width = instances.shape
    lines = (tmp_path / "yolo" / "labels" / "train" / f"{plan.name}_v0.txt").read_text().splitlines()
    assert len(lines) == view["labels"] > 0
    labelled = [o for o in view["objects"] if o["visible_px"] >= p.min_pixels
                and o["visible_fraction"] >= p.min_visible_fraction]
    assert len(labelled) == len(lines)
    for line, record in zip(lines, labelled, strict=True):
        class_id, mask = polygon_mask(line, width, height)
        truth = filled(instances == record["object"])
        assert class_id == annotation["objects"][record["object"]]["class_id"]
        iou = (mask & truth).sum() / (mask | truth).sum()
        assert iou > 0.75, (classes[class_id].name, iou)


def test_a_scene_settles_the_same_in_a_fresh_and_in_a_used_studio(params, objects_dir):
    """The process-pool worker a scene lands in does not change it (determinism by seed)."""
    classes = read_catalogue(objects_dir)
    p = params.model_copy(update={"objects_per_scene": 6})
    first, second = plan_scenes(classes, ["HTRV16M_B0A"], p.model_copy(update={"scenes": 2}), seed=5)

    def settled(studio, plans):
        for plan in plans:
            scene = StackedScene(studio, plan, classes, objects_dir, p)
            scene.settle()
            poses = scene.poses()
            scene.clear()
        return poses

    used = settled(Studio(p), [first, second])     # `second` after another scene
    fresh = settled(Studio(p), [second])            # `second` alone
    assert used == fresh

"""Scene plans, splits, the throughput figure and the Vulkan driver search."""

from __future__ import annotations

import pytest
import yaml

from pipeline.errors import ConfigError
from pipeline.params import ScenesParams, load_params
from pipeline.vision import vulkan
from pipeline.vision.catalogue import family_classes, product_family, read_catalogue
from pipeline.vision.dataset import data_yaml, head_classes, plan_scenes
from pipeline.vision.layout import CLASSIFIER, UNSEEN
from pipeline.vision.scene_flow import _products, _throughput


@pytest.fixture(scope="module")
def params():
    return load_params().scenes.model_copy(update={"classifier_scenes": 0})


def test_plans_split_by_scene_and_hold_one_family(params, objects_dir):
    classes = read_catalogue(objects_dir)
    p = params.model_copy(update={"scenes": 20, "val_fraction": 0.15, "test_fraction": 0.15, "objects_per_scene": 22})
    plans = plan_scenes(classes, ["CV01S", "HTRV16M_B0A"], p, seed=0)
    for product in ("CV01S", "HTRV16M_B0A"):                          # 10 scenes each: 2 test, 2 val, 6 train
        splits = [pl.split for pl in plans if pl.product == product]
        assert (splits.count("test"), splits.count("val"), splits.count("train")) == (2, 2, 6)
    assert [(pl.product, pl.family) for pl in plans[:2]] == [("CV01S", "CV"), ("HTRV16M_B0A", "HTRV")]   # in turn
    for plan in plans:
        assert len(plan.class_ids) == 22
        assert all(any(product_family(x) == plan.family for x in classes[c].products) for c in plan.class_ids)
    for plan in plans:                                                 # the product prior's classes hold them
        assert {classes[c].name for c in plan.class_ids} <= family_classes(classes, plan.product)
    assert "Valve_Body" in family_classes(classes, "HTRV16M_B0A") and not family_classes(classes, "XX01")
    cv01s = {c.id for c in classes if "CV01S" in c.products}
    assert cv01s <= set(plans[0].class_ids)                          # all of its own objects, then its family's
    assert plan_scenes(classes, ["CV01S", "HTRV16M_B0A"], p, seed=0) == plans                  # seeded
    assert plan_scenes(classes, ["CV01S", "HTRV16M_B0A"], p, seed=1) != plans


def test_the_detectors_head_has_the_classes_the_scenes_hold(params, objects_dir):
    classes = read_catalogue(objects_dir)
    plans = plan_scenes(classes, ["CV01S"], params.model_copy(update={"scenes": 4}), seed=0)
    head = head_classes(plans, classes)
    assert {c.id for c in head} == {c for plan in plans for c in plan.class_ids}
    assert [c.id for c in head] == sorted(c.id for c in head) and len(head) < len(classes)
    names = yaml.safe_load(data_yaml(head))["names"]
    assert names == {k: c.name for k, c in enumerate(head)}


def test_the_unseen_products_scenes_are_a_split_of_their_own_and_their_parts_nowhere_else(params, objects_dir):
    classes = read_catalogue(objects_dir)
    p = params.model_copy(update={"scenes": 12, "objects_per_scene": 22})
    plans = plan_scenes(classes, ["CR06A", "CR08A", "CR10B"], p, seed=0, unseen=("CR06A",))
    assert {pl.split for pl in plans if pl.product == "CR06A"} == {UNSEEN}
    assert UNSEEN not in {pl.split for pl in plans if pl.product != "CR06A"}
    only_theirs = {c.id for c in classes if c.products == ("CR06A",)}
    assert only_theirs and only_theirs <= {c for pl in plans if pl.split == UNSEEN for c in pl.class_ids}
    assert not only_theirs & {c for pl in plans if pl.split != UNSEEN for c in pl.class_ids}
    head = {c.id for c in head_classes(plans, classes)}             # the detector learns none of them
    assert head == {c for pl in plans if pl.split != UNSEEN for c in pl.class_ids} and not only_theirs & head


def test_classifier_scenes_come_after_the_others_one_view_each_of_the_seen_products(params, objects_dir):
    classes = read_catalogue(objects_dir)
    p = params.model_copy(update={"scenes": 12, "objects_per_scene": 22, "classifier_scenes": 0})
    products = ["CR06A", "CR08A", "CR10B"]
    plain = plan_scenes(classes, products, p, seed=0, unseen=("CR06A",))
    plans = plan_scenes(classes, products, p.model_copy(update={"classifier_scenes": 5}), seed=0, unseen=("CR06A",))
    assert plans[:12] == plain                                      # the other scenes as they were
    extra = plans[12:]
    assert [pl.index for pl in extra] == list(range(12, 17)) and {pl.split for pl in extra} == {CLASSIFIER}
    assert [pl.product for pl in extra] == ["CR08A", "CR10B", "CR08A", "CR10B", "CR08A"]   # never the unseen one
    assert all(pl.views == 1 for pl in extra) and all(pl.views is None for pl in plain)
    only_theirs = {c.id for c in classes if c.products == ("CR06A",)}
    assert not only_theirs & {c for pl in extra for c in pl.class_ids}
    assert len({pl.class_ids for pl in extra}) == 5 and len({pl.seed for pl in plans}) == 17   # each its own draw


def test_unknown_or_all_unseen_products_are_refused(objects_dir):
    classes = read_catalogue(objects_dir)
    with pytest.raises(ConfigError, match=r"scenes.unseen_products: \['XX01'\] not products"):
        _products(classes, None, ["XX01"])
    with pytest.raises(ConfigError, match="every product is unseen"):
        _products(classes, None, sorted({p for c in classes for p in c.products}))
    assert _products(classes, ["CR06A", "CR08A"], ["CR06A"]) == ["CR06A", "CR08A"]


def test_split_fractions_that_leave_no_training_scene_are_refused(params):
    raw = params.model_dump()
    with pytest.raises(ConfigError, match=r"scenes.test_fraction: .*val_fraction \+ test_fraction must be < 1"):
        ScenesParams.checked({**raw, "val_fraction": 0.5, "test_fraction": 0.5}, prefix="scenes")
    with pytest.raises(ConfigError, match=r"scenes.objects_per_scene: must be in \[1, 254\], got 300"):
        ScenesParams.checked({**raw, "objects_per_scene": 300}, prefix="scenes")


def test_throughput_counts_only_scenes_started_after_the_warm_up():
    # two workers; each first scene ends at 10 and 12 (warm-up); later scenes take 1 s each
    def scene(pid, start, end):
        return {"pid": pid, "end": end, "build_s": 0.0, "settle_s": 0.0, "render_s": end - start, "views": 4}

    timings = [scene(1, 0, 10), scene(2, 0, 12), scene(1, 10, 12.5),     # started before the warm-up ended
               scene(1, 12.5, 13.5), scene(2, 12, 13), scene(2, 13, 14)]
    figures = _throughput(timings)
    assert figures["workers_seen"] == 2
    assert figures["images_per_second"] == pytest.approx(3 * 4 / (14 - 12))


def test_no_working_vulkan_driver_is_one_clear_error(monkeypatch):
    monkeypatch.delenv("VK_ICD_FILENAMES", raising=False)
    monkeypatch.setattr(vulkan, "_icd_files", lambda: [])
    with pytest.raises(vulkan.RenderDeviceError, match="mesa-vulkan-drivers"):
        vulkan.ensure_vulkan()
    monkeypatch.setenv("VK_ICD_FILENAMES", "/nowhere/broken_icd.json")
    with pytest.raises(vulkan.RenderDeviceError, match="unset it"):
        vulkan.ensure_vulkan()

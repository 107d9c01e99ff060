"""The run report: Markdown from the stages' report files, the self-contained HTML page,
the lock's stage hashes and `dvc plots show` rendered offline."""

from __future__ import annotations

import json
import re
import subprocess
import sys
from datetime import datetime, timedelta, timezone
from pathlib import Path

import pytest

from pipeline.errors import ConfigError
from pipeline.orchestration import INVOCATION_TAG, STAGE_TAG, stage_flow, stage_name, tags
from pipeline.reporting.dvc_plots import render_dvc_plots
from pipeline.reporting.html_page import render_html
from pipeline.reporting.run_record import (
    FlowTiming,
    LockedStage,
    changed_params,
    flow_timings,
    locked_stages,
    stage_timings,
)
from pipeline.reporting.run_report import NO_FLOW_RUN, ReportInputs, example_images, read_inputs, render_markdown

PNG = bytes.fromhex("89504e470d0a1a0a0000000d4948445200000001000000010806000000"
                    "1f15c4890000000d49444154789c6360f8ffff3f0005fe02fea7d6a4f50000000049454e44ae426082")


def _metrics(**extra) -> dict:
    return {"questions": 4, "single_hop": 3, "multi_hop": 1, "accuracy": 0.75, "nlcs": 0.5, "wjaccard": 0.6,
            "multi_hop_exact": 0.0, "context_tokens": 120.0, "seconds_per_question": 0.04,
            "accuracy_by_category": {"tool": 1.0, "next_step": 0.5}, **extra}


def write_reports(root: Path) -> Path:
    """A reports/ directory as the stages leave it, tiny."""
    r = root / "reports"
    files = {
        "qa_metrics.json": {"test": _metrics(),
                            "random": _metrics(by_level={"step": _metrics(), "operation": _metrics()})},
        "predictions/test.json": [
            {"input": "What tool is used in step 1 of the CV01S?", "output": "Torque Wrench",
             "prediction": "Torque Wrench", "kind": "single", "category": "tool", "correct": 1.0},
            {"input": "List the parts | tools of step 3", "output": "Valve Body, Spring Seat",
             "prediction": "Valve Body", "kind": "multi", "category": "step_objects", "correct": 0.0}],
        "predictions/handwritten.json": [
            {"input": "what do I grab for op 1.2?", "output": "Torque Wrench", "prediction": "Hex Key",
             "kind": "single", "category": "tool", "correct": 0.0}],
        "align.json": {"mode": "anchored", "decoder": "pointer", "backbone": "package:x", "train_pairs": 64,
                       "trainable_parameters": 1000, "processes": 2, "final_loss": 0.5},
        "scenes.json": {"scenes": 3, "images": 6, "images_by_split": {"train": 2, "val": 2, "test": 2},
                        "labelled_objects": 30, "images_per_second": 1.5, "workers_seen": 2},
        "detector.json": {"design": "two_stage", "model": "yolo11n-seg.yaml", "epochs": 1, "imgsz": 64,
                          "device": "cpu", "train_seconds": 9.0, "scored_split": "test",
                          "splits": {"test": {"mask_map50": 0.1, "mask_map50_95": 0.04, "small_mask_map50": 0.02,
                                              "small_classes": ["Steel_Ball"], "classes_scored": 2,
                                              "classifier_accuracy": 0.9,
                                              "yolo": {"box_map50": 0.3, "mask_map50": 0.2},
                                              "per_class": {
                                                  "Steel_Ball": {"mask_map50": 0.02, "mask_map50_95": 0.01,
                                                                 "instances": 5},
                                                  "Valve_Body": {"mask_map50": 0.8, "mask_map50_95": 0.6,
                                                                 "instances": 7}},
                                              "per_product": {"HTRV16M_B0A": {
                                                  "mask_map50": 0.1, "small_mask_map50": 0.02, "views": 2,
                                                  "instances": 12, "agnostic_mask_map50": 0.3}}}},
                          "product_prior_mask_map50": 0.2, "product_prior_small_mask_map50": 0.1,
                          "unseen": {"products": ["CR06A"], "mask_map50": 0.05, "small_mask_map50": None,
                                     "classes_scored": 3, "known_share": 0.75,
                                     "per_product": {"CR06A": {"mask_map50": 0.05, "small_mask_map50": None,
                                                               "views": 1, "instances": 4,
                                                               "agnostic_mask_map50": 0.2}}},
                          "small_part_mm": 20},
        "grasp_metrics.json": {"robot": "panda", "sim_backend": "physx_cpu", "runs_per_case": 1, "seconds": 30.0,
                               "cases": [{"id": "c1"}],
                               "max_grasps_per_target": 8,
                               "settings": {"geometric/ground_truth": {
                                   k: {"episodes": 1, "grasp_operations": 2, "opr": 0.5, "opr_ci95": [0.09, 0.91],
                                       "opr_decision": 0.5, "avg_steps": 2.0, "avg_steps_all": 2.0,
                                       "optimal_steps": 1.0, "grasp_success": 0.5, "target_success": 1.0,
                                       "failure_tally": {"missed": 1, "slipped": 0, "blocked": 0, "unreachable": 0,
                                                         "wrong object": 0}} for k in ("single", "all")},
                                   "oracle/ground_truth@teleport": {
                                   k: {"episodes": 1, "opr": 1.0, "avg_steps": 1.0, "optimal_steps": 1.0,
                                       "grasp_success": 1.0, "target_success": 1.0} for k in ("single", "all")}},
                               "per_class": {"Valve_Body": {"operations": 2, "success": 0.5,
                                                            "success_ci95": [0.09, 0.91]}},
                               "clutter": {"poses": 3, "picks": 2, "first_pick_success": 0.3333,
                                           "first_pick_success_ci95": [0.06, 0.79], "classes": {"Beaker": {
                                               "poses": 3, "picks": 2, "first_pick_success": 0.3333,
                                               "failure_tally": {"missed": 1, "slipped": 0}}}},
                               "per_family": {"tilted": {"operations": 2, "success": 0.5, "success_ci95": [0.09, 0.91],
                                                         "retries": 1, "retry_success": 1.0,
                                                         "retry_success_ci95": [0.21, 1.0], "touching": 1,
                                                         "touching_success": 0.0}},
                               "isolated": {"poses": 2, "picks": 3, "first_pick_success": 0.5, "held": 1.0,
                                            "held_ci95": [0.34, 1.0], "classes": {"Steel_Ball": {
                                                "poses": 2, "picks": 3, "first_pick_success": 0.5, "held": 1.0,
                                                "failure_tally": {"missed": 1, "slipped": 0}}}}},
    }
    for name, data in files.items():
        (r / name).parent.mkdir(parents=True, exist_ok=True)
        (r / name).write_text(json.dumps(data))
    (r / "comparison.md").write_text("# Comparison\n\n## Ablations\n\n| a | b |\n|---|---|\n| 1 | 2 |\n\n"
                                     "![scores](comparison/plots/scores.png)\n")
    for image in ("comparison/plots/scores.png", "scenes/enhanced_0.png", "scenes/example_0.png",
                  "detector/detected_0.png", "detector/confusion_matrix.png",
                  "grasp/geometric_ground_truth_single_0_run0.png", "plots/align_curve.png"):
        (r / image).parent.mkdir(parents=True, exist_ok=True)
        (r / image).write_bytes(PNG)
    return r


def report_inputs(r: Path, **changes) -> ReportInputs:
    values = dict(reports=r, files=read_inputs(r), plots=[r / "plots" / "align_curve.png"], locked=[],
                  timings=[FlowTiming("align", 1500.0, "2026-12-16T05:00:00+00:00")],
                  params_changed={"qa.train_pairs": {"old": 6000, "new": 400}}, revision="abc1234",
                  machine="2 CPU cores", images=example_images(r))
    return ReportInputs(**{**values, **changes})


def test_markdown_has_every_section_and_only_local_images(tmp_path):
    r = write_reports(tmp_path)
    text = render_markdown(report_inputs(r))
    for heading in ("## What produced this report", "## Question answering", "### Random graphs by level",
                    "## Example predictions", "### Right", "### Wrong", "## Comparison", "### Ablations",
                    "## Scenes and detector", "## Grasping", "## Plots"):
        assert re.search(f"^{re.escape(heading)}\\b", text, re.M), heading
    assert "`qa.train_pairs` | 6000 | 400" in text and "`abc1234`" in text
    assert "List the parts \\| tools of step 3" in text        # a | in a cell is escaped
    assert "## Example predictions (held-out products, hand-written questions)" in text
    assert "what do I grab for op 1.2?" in text
    for image in re.findall(r"!\[[^\]]*\]\(([^)]+)\)", text):
        assert (r / image).is_file(), image
    assert "scenes/enhanced_0.png" in text and "grasp/geometric_ground_truth_single_0_run0.png" in text
    assert "| geometric/ground_truth | all | 1 | 50.0 (9.0-91.0) | 50.0 |" in text      # a figure and its interval
    assert "| oracle/ground_truth@teleport | all | 1 | 100.0 | – |" in text             # fields an old file lacks
    assert "| geometric/ground_truth | 2 | 1 | 1 | 0 | 0 | 0 | 0 |" in text              # the failure tally
    assert "| Valve_Body | 2 | 50.0 (9.0-91.0) |" in text
    assert "held 33.3 (6.0-79.0) %" in text and "| Beaker | 3 | 33.3 | missed 1 |" in text   # in clutter
    assert "| tilted | 2 | 50.0 (9.0-91.0) | 1 | 100.0 (21.0-100.0) | 1 | 0.0 |" in text   # success by family
    assert "| Steel_Ball | 2 | 3 | 50.0 | 100.0 | missed 1 |" in text                 # the isolated benchmark
    assert "held within the robot's attempts 100.0 (34.0-100.0) %" in text
    assert "| test | 0.1 | 0.04 | 0.02 | 2 | 0.3 | 0.2 | 0.9 |" in text            # the small-part figure
    assert "Detector two-stage: class-agnostic YOLO11-seg masks" in text
    assert text.index("| Valve_Body |  | 7 | 0.8 | 0.6 |") < text.index("| Steel_Ball | yes | 5 | 0.02 | 0.01 |")
    assert "detector/confusion_matrix.png" in text
    assert "| HTRV16M_B0A | 2 | 12 | 0.1 | 0.02 | 0.3 | test |" in text                 # per product
    assert "| CR06A | 1 | 4 | 0.05 | – | 0.2 | unseen |" in text and "(75 % of them)" in text
    assert "| unseen products | 0.05 | – | – | 3 | – | – | – |" in text
    assert "With the product prior" in text and "mask mAP50 0.2, small parts 0.1." in text


def test_default_profile_says_so(tmp_path):
    text = render_markdown(report_inputs(write_reports(tmp_path), params_changed={}))
    assert "none: the default profile as committed." in text


def test_html_page_is_self_contained(tmp_path):
    r = write_reports(tmp_path)
    page = render_html(render_markdown(report_inputs(r)), r)
    assert page.startswith("<!DOCTYPE html>") and "<table>" in page
    sources = re.findall(r'<img[^>]*\bsrc="([^"]+)"', page)
    assert len(sources) == 7 and all(s.startswith("data:image/png;base64,") for s in sources)
    assert not re.search(r'(src|href)="(https?:)?//', page)   # nothing to fetch: opens offline


def test_a_missing_image_or_report_file_is_a_clear_error(tmp_path):
    r = write_reports(tmp_path)
    with pytest.raises(ConfigError, match="not a file under"):
        render_html("![x](plots/missing.png)", r)
    (r / "grasp_metrics.json").unlink()
    with pytest.raises(ConfigError, match=r"grasp_metrics.json: cannot read .*dvc repro grasp"):
        read_inputs(r)


def test_locked_stages_hash_each_entry(tmp_path):
    lock = tmp_path / "dvc.lock"
    lock.write_text("schema: '2.0'\nstages:\n  ingest:\n    cmd: python stages/ingest.py\n    outs:\n"
                    "    - path: data/graphs\n      md5: abc.dir\n  split:\n    cmd: python stages/split.py\n")
    stages = locked_stages(lock)
    assert [s.name for s in stages] == ["ingest", "split"] and stages[0].outs == {"data/graphs": "abc.dir"}
    before = stages[0].entry_md5
    lock.write_text(lock.read_text().replace("abc.dir", "abd.dir"))
    assert locked_stages(lock)[0].entry_md5 != before
    assert locked_stages(tmp_path / "none.lock") == []


def _git_dvc_repo(root: Path) -> None:
    for cmd in (["git", "init", "-q"], [sys.executable, "-m", "dvc", "init", "-q"]):
        subprocess.run(cmd, cwd=root, check=True, capture_output=True)


def test_changed_params_is_dvc_params_diff_against_the_commit(tmp_path, monkeypatch):
    _git_dvc_repo(tmp_path)
    (tmp_path / "params.yaml").write_text("qa:\n  train_pairs: 6000\n  seed: 1\n")
    (tmp_path / "dvc.yaml").write_text("stages:\n  qa:\n    cmd: echo\n    params: [qa]\n")
    subprocess.run(["git", "add", "-A"], cwd=tmp_path, check=True)
    subprocess.run(["git", "-c", "user.name=t", "-c", "user.email=t@t", "commit", "-qm", "c"], cwd=tmp_path, check=True)
    monkeypatch.chdir(tmp_path)
    assert changed_params() == {}
    (tmp_path / "params.yaml").write_text("qa:\n  train_pairs: 400\n  seed: 1\n")
    assert changed_params() == {"qa.train_pairs": {"old": 6000, "new": 400}}


def test_dvc_plots_render_to_png_offline(tmp_path, monkeypatch):
    _git_dvc_repo(tmp_path)
    (tmp_path / "curve.csv").write_text("epoch,loss\n1,2.0\n2,1.0\n3,0.5\n")
    (tmp_path / "dvc.yaml").write_text("plots:\n  - curve.csv:\n      x: epoch\n      y: loss\n")
    monkeypatch.chdir(tmp_path)
    rendered = render_dvc_plots(tmp_path / "out")
    assert [p.source for p in rendered] == ["curve.csv"]
    assert rendered[0].image.read_bytes()[:4] == b"\x89PNG" and rendered[0].image.stat().st_size > 1000


@stage_flow("timed")
def _timed() -> None:
    return None


@stage_flow("timings")
def _timings() -> list[FlowTiming]:
    return flow_timings()


@pytest.mark.sim   # Prefect flows on a temporary server (~18 s)
def test_flow_timings_time_each_stage_by_its_tags():
    with tags(f"{STAGE_TAG}efficiency@half", f"{INVOCATION_TAG}one"):
        _timed()
        _timed()
    _timed()      # untagged: no stage's
    timings = {t.stage: t for t in _timings()}
    assert list(timings) == ["efficiency@half"] and timings["efficiency@half"].seconds >= 0


def test_stage_names_are_dvc_yaml_commands():
    assert stage_name(["stages/align.py"]) == "align"
    assert stage_name(["/repo/stages/efficiency.py", "quarter"]) == "efficiency@quarter"


def test_stage_timings_span_the_last_run_of_each_stage():
    t0 = datetime(2026, 12, 25, 9, 0, tzinfo=timezone.utc)
    at = lambda minutes: t0 + timedelta(minutes=minutes)   # noqa: E731
    stage, run = (lambda name: f"{STAGE_TAG}{name}"), (lambda k: f"{INVOCATION_TAG}{k}")
    timings = stage_timings([
        ([stage("efficiency@half"), run("a")], at(0), at(2)),       # an earlier run of the stage
        ([stage("efficiency@half"), run("b")], at(10), at(13)),     # its last run: two flows (ours, the baseline)
        ([run("b"), stage("efficiency@half")], at(13), at(16)),
        ([stage("zero_shot"), run("c")], at(3), at(4)),             # runs baseline_flow, named by its stage
        (["untagged"], at(20), at(30)),
    ])
    assert [(t.stage, t.seconds) for t in timings] == [("zero_shot", 60.0), ("efficiency@half", 360.0)]
    assert timings[1].finished == at(16).isoformat(timespec="seconds")


def test_provenance_says_which_stages_ran_elsewhere(tmp_path):
    r = write_reports(tmp_path)
    locked = [LockedStage("align", "a" * 32, {"models/qa": "b" * 32}), LockedStage("grasp", "c" * 32, {})]
    text = render_markdown(report_inputs(r, locked=locked))
    assert "| align | `aaaaaaaaaaaa` | `models/qa` bbbbbbbb | 25.0 min |" in text
    assert f"| grasp | `cccccccccccc` | – | {NO_FLOW_RUN} | – |" in text
    assert "25.0 min (1 of 2 stages)" in text

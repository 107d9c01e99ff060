"""End to end (slow): `dvc repro` in a fresh git repository holding the tracked files of this
checkout (as in the working tree, so uncommitted edits are tested too).

Checks that the stages run from a clean checkout, reproduce the committed dvc.lock byte for
byte (same seed -> same graphs and QA files), that a second `dvc repro` does nothing, and
that a bad document fails the pipeline with a located message and no partial output
(`dvc checkout` then restores the last good outputs). From the align test on, the clone runs
past one process: two data-parallel align processes (torchrun, gloo) and a local Dask cluster
for evaluate, scenes and grasp. Then the report stage, an experiment sweep with its diffs,
a DVC remote that restores the run into a fresh clone, and adding a product
(docs/add-a-product.md).
"""

from __future__ import annotations

import contextlib
import json
import os
import re
import shutil
import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path

import pytest
import yaml

from tests.conftest import REPO

pytestmark = pytest.mark.e2e
DATA_STAGES = ("ingest", "split", "qa")


def run(cmd: list[str], cwd: Path, check: bool = True) -> subprocess.CompletedProcess:
    bindir = str(Path(sys.executable).parent)
    env = {**os.environ, "PATH": bindir + os.pathsep + os.environ["PATH"], "DVC_NO_ANALYTICS": "1",
           "PREFECT_HOME": str(cwd / ".prefect")}
    proc = subprocess.run(cmd, cwd=cwd, env=env, capture_output=True, text=True)
    if check and proc.returncode != 0:
        raise AssertionError(f"{cmd} failed ({proc.returncode}):\n{proc.stdout}\n{proc.stderr}")
    return proc


@pytest.fixture(scope="module")
def clone(tmp_path_factory) -> Path:
    """A new git repository with the working-tree copies of every tracked file."""
    dest = tmp_path_factory.mktemp("clone") / "repo"
    files = subprocess.run(["git", "ls-files", "-z"], cwd=REPO, capture_output=True, check=True).stdout.split(b"\0")
    for name in filter(None, files):
        src = REPO / name.decode()
        if src.is_file():
            (dest / name.decode()).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(src, dest / name.decode())
    run(["git", "init", "-q"], dest)
    run(["git", "add", "-A"], dest)
    run(["git", "-c", "user.name=t", "-c", "user.email=t@t", "commit", "-qm", "clone"], dest)
    return dest


@contextlib.contextmanager
def restored(root: Path, names: tuple[str, ...] = ("params.yaml", "dvc.lock", "reports")) -> Iterator[None]:
    """Put these files and directories back as they were (then `dvc checkout` the cached
    outputs): for tests that run experiments on the clone's state."""
    saved = {p: p.read_bytes() for name in names
             for p in ([root / name] if (root / name).is_file() else (root / name).rglob("*")) if p.is_file()}
    try:
        yield
    finally:
        for name in names:
            if (root / name).is_dir():
                shutil.rmtree(root / name)
        for path, data in saved.items():
            path.parent.mkdir(parents=True, exist_ok=True)
            path.write_bytes(data)
        run(["dvc", "checkout", "--force"], root)


def lock_entries(path: Path) -> dict:
    stages = yaml.safe_load(path.read_text())["stages"]
    return {s: stages[s] for s in DATA_STAGES if s in stages}


def test_repro_from_clean_clone_reproduces_lock_and_is_idempotent(clone):
    committed = lock_entries(clone / "dvc.lock")
    run(["dvc", "repro", "qa", "graph_encoder"], clone)
    assert (clone / "data" / "graphs" / "CV01S.json").is_file()
    assert (clone / "data" / "qa" / "train.json").is_file()
    # same code + params + inputs -> byte-identical data outputs (the lock holds their md5s)
    assert lock_entries(clone / "dvc.lock") == committed
    # structural embeddings for every graph, random graphs included
    graph_ids = {p.stem for d in ("graphs", "subgraphs", "random_graphs") for p in (clone / "data" / d).glob("*.json")}
    embedded = {p.stem for p in (clone / "data" / "embeddings" / "structural").glob("*.safetensors")}
    assert graph_ids == embedded
    assert (clone / "models" / "graph_encoder" / "model.safetensors").is_file()
    again = run(["dvc", "repro", "qa", "graph_encoder"], clone)
    assert "Running stage" not in again.stdout
    metrics = run(["dvc", "metrics", "show", "--json"], clone).stdout
    assert "pairs" in metrics and "graspable_per_family" in metrics and "link_prediction" in metrics


def test_align_and_evaluate_then_ask(clone):
    """A short alignment run (few pairs, one epoch) in two data-parallel processes, evaluate
    on a local Dask cluster, then `assemmate ask` with the trained model on a graph written
    by hand."""
    params = yaml.safe_load((clone / "params.yaml").read_text())
    params["align"].update(train_pairs=64, epochs=1)
    # from here on: torchrun for align; evaluate, scenes and grasp on a local Dask cluster
    params["parallel"].update(align_processes=2, task_runner="dask", dask_workers=2)
    (clone / "params.yaml").write_text(yaml.safe_dump(params, sort_keys=False))
    run(["dvc", "repro", "evaluate"], clone)
    align = json.loads((clone / "reports" / "align.json").read_text())
    assert align["processes"] == 2 and align["train_pairs"] > 0
    assert (clone / "models" / "qa").is_dir()
    metrics = yaml.safe_load((clone / "reports" / "qa_metrics.json").read_text())
    for name in ("test", "random"):
        m = metrics[name]
        assert {"accuracy", "nlcs", "wjaccard", "context_tokens", "seconds_per_question",
                "accuracy_by_category"} <= set(m)
        assert m["context_tokens"] <= 125 and m["questions"] > 0
    predictions = yaml.safe_load((clone / "reports" / "predictions" / "test.json").read_text())
    assert {"input", "prediction", "output", "seconds"} <= set(predictions[0])
    graph = clone / "docs" / "examples" / "HW01S.json"      # written by hand, new part names
    proc = run([str(Path(sys.executable).parent / "assemmate"), "ask", "--graph", str(graph),
                "What does HW01S_Operation2_1 act on?"], clone)
    answer = proc.stdout.strip()     # a one-epoch model need not be right, but names only graph entities
    entities = {e for t in yaml.safe_load(graph.read_text())["triples"] for e in (t[0], t[2])}
    assert not answer or set(answer.split(", ")) <= entities


def test_comparison_stages_write_the_report(clone):
    """Baselines, ablations and the report on a tiny budget: every method gets figures,
    `dvc metrics show` lists them, and the markdown's plots exist."""
    params = yaml.safe_load((clone / "params.yaml").read_text())
    params["align"].update(train_pairs=64, epochs=1)
    params["comparison"].update(train_pairs=24, test_questions=16, random_questions=16)
    (clone / "params.yaml").write_text(yaml.safe_dump(params, sort_keys=False))
    run(["dvc", "repro", "compare"], clone)
    report = json.loads((clone / "reports" / "comparison.json").read_text())
    assert set(report["methods"]) == {"ours", "ours_budget", "text_triple", "text_triple_lora", "document",
                                      "document_lora"}
    assert set(report["ablations"]) == set(params["comparison"]["ablations"])
    for name, m in report["methods"].items():
        assert m["test"]["questions"] == 16 and m["test"]["context_tokens"] > 0, name
    assert report["methods"]["text_triple"]["test"]["context_tokens"] > report["methods"]["ours"]["test"][
        "context_tokens"]
    assert report["methods"]["document"]["random"] is None             # no document for a random graph
    assert set(report["random_by_level"]["ours"]) == {"step", "operation"}
    assert report["ablations"]["no_relation"]["test"]["context_tokens"] < report["ablations"]["full"]["test"][
        "context_tokens"]
    markdown = (clone / "reports" / "comparison.md").read_text()
    for png in re.findall(r"\]\(([^)]+\.png)\)", markdown):
        assert (clone / "reports" / png).read_bytes()[:4] == b"\x89PNG"
    shown = json.loads(run(["dvc", "metrics", "show", "--json"], clone).stdout)
    files = {f for rev in shown.values() for f in rev.get("data", {})}
    assert {"reports/comparison.json", "reports/comparison/baselines/document_lora.json",
            "reports/comparison/ablations/no_entity.json"} <= files


def test_vision_stages_render_scenes_and_train_the_detector_offline(clone):
    """objects -> scenes (two Dask workers) -> detector (one tiny epoch) from the clone."""
    params = yaml.safe_load((clone / "params.yaml").read_text())
    params["scenes"].update(scenes=3, views_per_scene=2, objects_per_scene=8, val_fraction=0.34,
                            test_fraction=0.34, workers=2, scenes_per_task=1, enhanced_examples=1)
    params["detector"].update(epochs=1, imgsz=64, batch=4, workers=0)
    (clone / "params.yaml").write_text(yaml.safe_dump(params, sort_keys=False))
    run(["dvc", "repro", "detector"], clone)
    scenes = json.loads((clone / "reports" / "scenes.json").read_text())
    assert scenes["images"] == 6 and scenes["images_by_split"] == {"train": 2, "val": 2, "test": 2}
    assert scenes["workers_seen"] == 2 and scenes["labelled_objects"] > 0
    data = clone / "data" / "scenes"
    assert len(list((data / "yolo" / "labels" / "train").glob("*.txt"))) == 2
    assert len(list((data / "annotations").glob("*.json"))) == 3
    assert (clone / "reports" / "scenes" / "example_0.png").read_bytes()[:4] == b"\x89PNG"
    detector = json.loads((clone / "reports" / "detector.json").read_text())
    assert 0.0 <= detector["mask_map50"] <= 1.0 and detector["scored_split"] == "test"
    assert (clone / "models" / "detector" / "weights.safetensors").is_file()
    assert (clone / "reports" / "detector_curve.csv").read_text().startswith("epoch,")
    shown = json.loads(run(["dvc", "metrics", "show", "--json"], clone).stdout)
    files = {f for rev in shown.values() for f in rev.get("data", {})}
    assert {"reports/scenes.json", "reports/detector.json", "reports/objects.json"} <= files
    # training wrote nothing into its input (data/scenes): every stage is still up to date
    assert "changed" not in run(["dvc", "status", "detector"], clone).stdout


def test_grasp_stage_runs_episodes_from_the_qa_answers(clone):
    """grasp after the vision and evaluate stages above: a single- and a multi-hop case,
    one run each, every (planner, perception) setting, on two Dask workers."""
    params = yaml.safe_load((clone / "params.yaml").read_text())
    params["grasp"].update(max_grasps_per_target=2, workers=2, frame_strips=1)
    # the clone's tiny QA model rarely names an object of its one test scene: gold answers
    params["grasp"]["cases"].update(single=1, multi=1, runs=1, answers="gold")
    (clone / "params.yaml").write_text(yaml.safe_dump(params, sort_keys=False))
    run(["dvc", "repro", "grasp"], clone)
    metrics = json.loads((clone / "reports" / "grasp_metrics.json").read_text())
    assert set(metrics["settings"]) == {"geometric/ground_truth", "geometric/detector", "oracle/ground_truth"}
    for name, setting in metrics["settings"].items():
        assert setting["all"]["episodes"] >= 1
        if name.endswith("ground_truth"):    # the clone's one-epoch detector may see nothing at all
            assert setting["all"]["grasp_operations"] >= 1 and 0.0 <= setting["all"]["grasp_success"] <= 1.0
    assert 0.0 <= metrics["oracle/ground_truth/single/opr"] <= 1.0
    episodes = json.loads((clone / "reports" / "grasp" / "episodes.json").read_text())
    assert len(episodes) == sum(s["all"]["episodes"] for s in metrics["settings"].values())
    strips = list((clone / "reports" / "grasp").glob("*.png"))
    assert strips and strips[0].read_bytes()[:4] == b"\x89PNG"
    shown = json.loads(run(["dvc", "metrics", "show", "--json"], clone).stdout)
    assert "reports/grasp_metrics.json" in {f for rev in shown.values() for f in rev.get("data", {})}


def test_report_stage_writes_a_self_contained_page(clone):
    """The report after every stage above: an offline page, its Markdown, the plots as PNG."""
    run(["dvc", "repro", "report"], clone)
    reports = clone / "reports"
    page = (reports / "index.html").read_text(encoding="utf-8")
    sources = re.findall(r'<img[^>]*\bsrc="([^"]+)"', page)
    assert len(sources) >= 8 and all(s.startswith("data:image/png;base64,") for s in sources)
    assert not re.search(r'(src|href)="(https?:)?//', page)          # opens offline
    readme = (reports / "README.md").read_text(encoding="utf-8")
    for image in re.findall(r"!\[[^\]]*\]\(([^)]+)\)", readme):
        assert (reports / image).read_bytes()[:4] == b"\x89PNG", image
    plots = {p.name for p in (reports / "plots").glob("*.png")}
    assert {"align_curve.png", "graph_encoder_loss.png", "detector_curve.png",
            "comparison_plots_scores.png"} <= plots
    for section in ("## What produced this report", "## Question answering", "### Right", "### Wrong",
                    "## Comparison", "## Scenes and detector", "## Grasping", "## Plots"):
        assert section in readme
    assert "| align | `" in readme and "| grasp | `" in readme          # lock hashes, stage by stage
    assert "`align.train_pairs` | null | 64" in readme                  # params off the committed ones
    assert "enhanced_0.png" in readme


def test_experiment_sweep_then_show_and_diff(clone):
    """`dvc exp run -S` twice (a sweep of qa.train_pairs), `dvc exp show`, then the metrics
    and params of the two experiments side by side; the workspace is restored after."""
    with restored(clone):
        for pairs in (300, 400):
            run(["dvc", "exp", "run", "-n", f"pairs-{pairs}", "-S", f"qa.train_pairs={pairs}", "qa"], clone)
        shown = run(["dvc", "exp", "show", "--json"], clone).stdout
        assert "pairs-300" in shown and "pairs-400" in shown
        metrics = json.loads(run(["dvc", "metrics", "diff", "pairs-300", "pairs-400", "--json"], clone).stdout)
        assert metrics["reports/qa.json"]["pairs.train"] == {"old": 300, "new": 400, "diff": 100}
        params = json.loads(run(["dvc", "params", "diff", "pairs-300", "pairs-400", "--json"], clone).stdout)
        assert params["params.yaml"]["qa.train_pairs"]["new"] == 400
        assert set(params["params.yaml"]) == {"qa.train_pairs"}
    assert "changed" not in run(["dvc", "status", "qa"], clone).stdout


def test_remote_push_then_pull_restores_the_run_in_a_fresh_clone(clone, tmp_path):
    """`dvc push` to a local remote, commit the lock, `git clone` + `dvc pull` elsewhere:
    models, predictions and reports come back byte for byte and nothing needs a rerun."""
    remote = tmp_path / "remote"
    run(["dvc", "remote", "add", "--local", "--default", "storage", str(remote)], clone)
    run(["dvc", "push"], clone)
    run(["git", "add", "-A"], clone)
    run(["git", "-c", "user.name=t", "-c", "user.email=t@t", "commit", "-qm", "the run"], clone)
    fresh = tmp_path / "fresh"
    run(["git", "clone", "-q", str(clone), str(fresh)], tmp_path)
    run(["dvc", "remote", "add", "--local", "--default", "storage", str(remote)], fresh)
    run(["dvc", "pull"], fresh)
    for rel in ("models/qa", "models/detector", "models/graph_encoder", "reports/predictions", "reports/grasp"):
        files = sorted(p.relative_to(clone) for p in (clone / rel).rglob("*") if p.is_file())
        assert files, rel
        for f in files:
            assert (fresh / f).read_bytes() == (clone / f).read_bytes(), f
    for rel in ("reports/index.html", "reports/qa_metrics.json", "reports/grasp_metrics.json"):
        assert (fresh / rel).read_bytes() == (clone / rel).read_bytes(), rel
    assert "up to date" in run(["dvc", "status"], fresh).stdout


def test_add_a_product_then_retrain_and_ask(clone):
    """docs/add-a-product.md on the clone: the new sheet validates, becomes a training graph
    with subgraphs and QA pairs, DVC marks the models for retraining, and the trained model
    already answers about the new graph with its entities."""
    doc = clone / "data" / "documents" / "CVK08S.md"
    assemmate = str(Path(sys.executable).parent / "assemmate")
    with restored(clone, ("params.yaml", "dvc.lock", "reports", "data/documents")):
        shutil.copyfile(clone / "docs" / "examples" / "CVK08S.md", doc)
        assert "ok (CVK08S:" in run([assemmate, "validate", str(doc)], clone).stdout
        run(["dvc", "repro", "qa"], clone)
        ingest = json.loads((clone / "reports" / "ingest.json").read_text())
        assert "CVK08S" in ingest["per_product"]
        train = json.loads((clone / "data" / "qa" / "train.json").read_text())
        assert any(r["graph_id"].startswith("CVK08S") for r in train)
        splits = json.loads((clone / "data" / "splits.json").read_text())
        assert "CVK08S" in json.dumps(splits)
        status = run(["dvc", "status", "align"], clone).stdout
        assert "modified:" in status and "data/qa/train.json" in status      # retrain: `dvc repro`
        graph = clone / "data" / "graphs" / "CVK08S.json"
        answer = run([assemmate, "ask", "--graph", str(graph), "What tool is used in step 3 of the CVK08S?"],
                     clone).stdout.strip()
        entities = {e for t in json.loads(graph.read_text())["triples"] for e in (t[0], t[2])}
        assert not answer or set(answer.split(", ")) <= entities
    assert not doc.exists()


def test_bad_document_fails_without_partial_output(clone):
    before = (clone / "data" / "graphs" / "CV01S.json").read_bytes()
    bad = clone / "data" / "documents" / "ZZ01S.md"
    text = (clone / "data" / "documents" / "CV01S.md").read_text(encoding="utf-8")
    bad.write_text(text.replace("Product: CV01S", "Product: ZZ01S").replace("| 1.2 | place |", "| 1.2 | smash |"),
                   encoding="utf-8")
    try:
        proc = run(["dvc", "repro", "ingest"], clone, check=False)
        assert proc.returncode != 0
        output = proc.stdout + proc.stderr
        assert "ZZ01S.md:" in output and "unknown action 'smash'" in output
        assert "Traceback" not in output
        # DVC removes a stage's outputs before running it; the failed stage adds nothing
        assert not (clone / "data" / "graphs").exists()
        assert not list((clone / "data").glob(".*.tmp"))  # no temporary leftovers
    finally:
        bad.unlink()
    run(["dvc", "checkout", "ingest"], clone)  # the last good outputs come back from the cache
    assert (clone / "data" / "graphs" / "CV01S.json").read_bytes() == before

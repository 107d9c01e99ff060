"""End to end (slow): whole DVC stages in fresh git clones of this checkout.

Every test is a scenario of its own on a fresh clone (``git clone`` of a snapshot of the
working tree, uncommitted edits included), so any one passes run alone
(``pytest -m e2e -k NAME``). Apart from the first two (the default profile's data stages),
the scenarios run at the committed tiny profile (``profiles/tiny.yaml``), applied the way a
user applies a profile: ``dvc exp run $(assemmate profile tiny)``. The clones of a session
share one DVC cache directory, so DVC's run-cache restores a stage that an earlier scenario
already ran with the same command, dependencies and parameters instead of running it again
(it does not restore stages with `cache: false` outputs: compare, scenes, detector, grasp,
report): the tiny pipeline runs once a session, and later scenarios restore what they need.
The stages of a session report to one Prefect server (as `make repro`'s does) instead of
starting one each.

The scenarios: the data stages reproduce the committed dvc.lock and a second `dvc repro` does
nothing; a bad document fails with a located message and no partial output; an experiment
sweep queued and run by DVC's queue, with its table, diffs and plots; the whole tiny pipeline
(QA, `assemmate ask`, the comparison, vision, grasping, the report page, then a DVC remote with
the run-cache that restores the run into a fresh clone without recomputing); adding a product
and fine-tuning the promoted base on it (docs/add-a-product.md). Data-parallel align
(torchrun) and the Dask task runner are the sim tier's (tests/distributed/,
tests/alignment/test_training_data_parallel.py).
"""

from __future__ import annotations

import json
import os
import re
import shutil
import socket
import subprocess
import sys
import time
import urllib.request
from collections.abc import Iterator
from pathlib import Path

import pytest
import yaml

from pipeline.io import directory_md5
from tests.conftest import REPO

pytestmark = pytest.mark.e2e
BIN = Path(sys.executable).parent
ASSEMMATE = str(BIN / "assemmate")
DATA_STAGES = ("ingest", "split", "qa")
_PREFECT_API: dict[str, str] = {}    # the session's Prefect server (set by the prefect_server fixture)


def run(cmd: list[str], cwd: Path, check: bool = True) -> subprocess.CompletedProcess:
    """``cmd`` in ``cwd`` as a user's shell would run it there: the venv's tools on the PATH and
    the clone's own ``pipeline`` package first on the import path (not this checkout's)."""
    env = {**os.environ, "PATH": str(BIN) + os.pathsep + os.environ["PATH"], "DVC_NO_ANALYTICS": "1",
           "PREFECT_HOME": str(cwd / ".prefect"), "PYTHONPATH": str(cwd),
           # one torch thread a process: two threads on two busy cores spin (see the Makefile)
           "OMP_NUM_THREADS": "1", **_PREFECT_API}
    proc = subprocess.run(cmd, cwd=cwd, env=env, capture_output=True, text=True)
    if check and proc.returncode != 0:
        raise AssertionError(f"{cmd} failed ({proc.returncode}):\n{proc.stdout[-20000:]}\n{proc.stderr[-20000:]}")
    return proc


def profile(name: str, cwd: Path) -> list[str]:
    """``$(assemmate profile NAME)``: the profile's ``-S key=value`` flags, word-split."""
    return run([ASSEMMATE, "profile", name], cwd).stdout.split()


def exp_run_tiny(cwd: Path, *targets: str) -> subprocess.CompletedProcess:
    """``dvc exp run $(assemmate profile tiny) [TARGET...]`` in the workspace."""
    return run(["dvc", "exp", "run", *profile("tiny", cwd), *targets], cwd)


def repro_tiny(cwd: Path, *targets: str) -> subprocess.CompletedProcess:
    """The tiny profile applied with a one-stage experiment (``dvc exp run $(assemmate profile
    tiny) ingest``), then ``dvc repro [TARGET...]``: for scenarios whose stages the run-cache
    restores (through align). (DVC 3.67's `dvc exp run` fails restoring a stage whose dependency is a file
    inside a directory output, data/qa/train.json, when the committed dvc.lock's directory
    object is not in the cache; `dvc repro` restores it.)"""
    exp_run_tiny(cwd, "ingest")
    return run(["dvc", "repro", *targets], cwd)


@pytest.fixture(scope="session", autouse=True)
def prefect_server(tmp_path_factory) -> Iterator[None]:
    """One Prefect API server on loopback for every stage of the session (as
    scripts/with_prefect_server.sh starts one for `make repro`): without it every stage
    starts and stops a temporary server of its own, ~10 s a stage."""
    home = tmp_path_factory.mktemp("prefect")
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    env = {**os.environ, "PREFECT_HOME": str(home), "PREFECT_SERVER_ANALYTICS_ENABLED": "false",
           "PREFECT_UI_ENABLED": "false", "DO_NOT_TRACK": "1", "PREFECT_SERVER_LOGGING_LEVEL": "WARNING"}
    env.pop("PREFECT_API_URL", None)
    with open(home / "server.log", "wb") as log:
        server = subprocess.Popen([str(BIN / "prefect"), "server", "start", "--host", "127.0.0.1", "--port",
                                   str(port), "--no-services"], env=env, stdout=log, stderr=subprocess.STDOUT)
    try:
        deadline = time.monotonic() + 120
        while True:
            try:
                with urllib.request.urlopen(f"http://127.0.0.1:{port}/api/health", timeout=2) as r:
                    if r.status == 200:
                        break
            except OSError:
                pass
            if server.poll() is not None or time.monotonic() > deadline:
                raise RuntimeError(f"the Prefect server did not start: {(home / 'server.log').read_text()[-2000:]}")
            time.sleep(0.5)
        _PREFECT_API["PREFECT_API_URL"] = f"http://127.0.0.1:{port}/api"
        yield
    finally:
        _PREFECT_API.clear()
        server.terminate()
        try:
            server.wait(timeout=20)
        except subprocess.TimeoutExpired:
            server.kill()


@pytest.fixture(scope="session")
def snapshot(tmp_path_factory) -> Path:
    """A git repository holding the working tree of this checkout as one commit: its tracked
    files and the untracked ones git does not ignore, as they are now."""
    dest = tmp_path_factory.mktemp("snapshot") / "repo"
    listed = subprocess.run(["git", "ls-files", "-z", "--cached", "--others", "--exclude-standard"], cwd=REPO,
                            capture_output=True, check=True).stdout.split(b"\0")
    for name in filter(None, (n.decode() for n in listed)):
        if (REPO / name).is_file():
            (dest / name).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(REPO / name, dest / name)
    run(["git", "init", "-q"], dest)
    run(["git", "add", "-A"], dest)
    run(["git", "-c", "user.name=t", "-c", "user.email=t@t", "commit", "-qm", "snapshot"], dest)
    return dest


@pytest.fixture(scope="session")
def dvc_cache(tmp_path_factory) -> Path:
    """The session's one DVC cache (objects and run-cache), shared by every clone."""
    return tmp_path_factory.mktemp("dvc-cache")


@pytest.fixture
def clone(snapshot, dvc_cache, tmp_path) -> Path:
    """A fresh ``git clone`` of the snapshot, its DVC cache the session's."""
    dest = tmp_path / "repo"
    run(["git", "clone", "-q", str(snapshot), str(dest)], tmp_path)
    run(["git", "config", "user.name", "t"], dest)
    run(["git", "config", "user.email", "t@t"], dest)
    run(["dvc", "cache", "dir", "--local", str(dvc_cache)], dest)
    return dest


def metrics_files(root: Path) -> set[str]:
    shown = json.loads(run(["dvc", "metrics", "show", "--json"], root).stdout)
    return {f for rev in shown.values() for f in rev.get("data", {})}


def png(path: Path) -> bool:
    return path.read_bytes()[:4] == b"\x89PNG"


# -- the default profile's data stages ----------------------------------------------------


def test_data_stages_reproduce_the_committed_lock_and_a_second_repro_does_nothing(clone):
    """ingest, split and qa at the default profile from a clean clone: the same code, params
    and documents give byte-identical outputs (the committed dvc.lock's md5s)."""
    def entries(lock: Path, key: str) -> dict:
        stages = yaml.safe_load(lock.read_text())["stages"]
        if key == "outs":
            return {s: sorted((o["path"], o["md5"]) for o in stages[s]["outs"]) for s in DATA_STAGES}
        return {s: stages[s].get(key) for s in DATA_STAGES}

    committed_params, committed_outs = entries(clone / "dvc.lock", "params"), entries(clone / "dvc.lock", "outs")
    # really run, not restored: --no-run-cache alone still checks a stage's outputs out of the
    # session's cache when its lock entry matches (the tiny-profile scenario, run first in one
    # process by `make test-e2e`, leaves ingest's outputs there)
    first = run(["dvc", "repro", "--force", "--no-run-cache", "qa"], clone)
    assert all(f"Running stage '{s}'" in first.stdout for s in DATA_STAGES)
    assert (clone / "data" / "graphs" / "CV01S.json").is_file()
    assert (clone / "data" / "qa" / "train.json").is_file()
    assert entries(clone / "dvc.lock", "params") == committed_params, \
        "the committed dvc.lock predates params.yaml: run `dvc repro qa` and commit dvc.lock"
    assert entries(clone / "dvc.lock", "outs") == committed_outs
    again = run(["dvc", "repro", "qa"], clone)
    assert "Running stage" not in again.stdout and "is cached" not in again.stdout
    metrics = run(["dvc", "metrics", "show", "--json"], clone).stdout
    assert "pairs" in metrics and "graspable_per_family" in metrics


def test_bad_document_fails_without_partial_output(clone):
    run(["dvc", "repro", "ingest"], clone)
    before = (clone / "data" / "graphs" / "CV01S.json").read_bytes()
    bad = clone / "data" / "documents" / "ZZ01S.md"
    text = (clone / "data" / "documents" / "CV01S.md").read_text(encoding="utf-8")
    bad.write_text(text.replace("Product: CV01S", "Product: ZZ01S").replace("| 1.2 | place |", "| 1.2 | smash |"),
                   encoding="utf-8")
    proc = run(["dvc", "repro", "ingest"], clone, check=False)
    assert proc.returncode != 0
    output = proc.stdout + proc.stderr
    assert "ZZ01S.md:" in output and "unknown action 'smash'" in output
    assert "Traceback" not in output
    # DVC removes a stage's outputs before running it; the failed stage adds nothing
    assert not (clone / "data" / "graphs").exists()
    assert not list((clone / "data").glob(".*.tmp"))  # no temporary leftovers
    bad.unlink()
    run(["dvc", "checkout", "ingest"], clone)  # the last good outputs come back from the cache
    assert (clone / "data" / "graphs" / "CV01S.json").read_bytes() == before


def test_queued_experiment_sweep_then_show_and_diff(clone, tmp_path):
    """A sweep of qa.train_pairs as a team runs one: two experiments queued (`dvc exp run
    --queue`), run by DVC's queue workers in temporary copies (`--run-all -j 1`), then `dvc exp
    show --md`, the metrics and params of the two side by side, and `assemmate plots` rendering
    `dvc plots diff` of them to PNG offline."""
    for pairs in (300, 400):
        run(["dvc", "exp", "run", "--queue", "-n", f"pairs-{pairs}", "-S", f"qa.train_pairs={pairs}", "qa"], clone)
    assert run(["dvc", "queue", "status"], clone).stdout.count("Queued") == 2
    run(["dvc", "exp", "run", "--run-all", "-j", "1"], clone)
    status = run(["dvc", "queue", "status"], clone).stdout
    assert status.count("Success") == 2 and "Failed" not in status, status
    shown = run(["dvc", "exp", "show", "--md", "--only-changed"], clone).stdout
    rows = [line for line in shown.splitlines() if line.startswith("|")]
    assert any("pairs-300" in r for r in rows) and any("pairs-400" in r for r in rows), shown
    assert "qa.train_pairs" in rows[0]                     # the swept param is a column of the table
    metrics = json.loads(run(["dvc", "metrics", "diff", "pairs-300", "pairs-400", "--json"], clone).stdout)
    assert metrics["reports/qa.json"]["pairs.train"] == {"old": 300, "new": 400, "diff": 100}
    params = json.loads(run(["dvc", "params", "diff", "pairs-300", "pairs-400", "--json"], clone).stdout)
    changed = params["params.yaml"]["qa.train_pairs"]
    assert (changed["old"], changed["new"]) == (300, 400)
    assert set(params["params.yaml"]) == {"qa.train_pairs"}
    plots = tmp_path / "plots"
    printed = run([ASSEMMATE, "plots", "pairs-300", "pairs-400", "-o", str(plots)], clone).stdout
    assert "reports/align_curve.csv -> " in printed and png(plots / "align_curve.png")
    # the queued runs leave the workspace as it was; one is kept as a branch (`dvc exp branch`)
    committed = yaml.safe_load((clone / "params.yaml").read_text())["qa"]["train_pairs"]
    assert committed not in (300, 400) and not (clone / "data" / "qa").exists()
    run(["dvc", "exp", "branch", "pairs-400", "more-pairs"], clone)
    kept = yaml.safe_load(run(["git", "show", "more-pairs:params.yaml"], clone).stdout)
    assert kept["qa"]["train_pairs"] == 400
    lock = yaml.safe_load(run(["git", "show", "more-pairs:dvc.lock"], clone).stdout)
    assert lock["stages"]["qa"]["params"]["params.yaml"]["qa"]["train_pairs"] == 400    # the run's lock with it


# -- the whole pipeline at the tiny profile -------------------------------------------------


def check_encoders_and_qa(root: Path) -> None:
    # structural embeddings for every graph, random graphs included
    graph_ids = {p.stem for d in ("graphs", "subgraphs", "random_graphs") for p in (root / "data" / d).glob("*.json")}
    embedded = {p.stem for p in (root / "data" / "embeddings" / "structural").glob("*.safetensors")}
    assert graph_ids == embedded
    assert (root / "models" / "graph_encoder" / "model.safetensors").is_file()
    align = json.loads((root / "reports" / "align.json").read_text())
    assert align["processes"] == 1 and align["train_pairs"] == 32
    assert (root / "models" / "qa").is_dir()
    metrics = json.loads((root / "reports" / "qa_metrics.json").read_text())
    for name in ("test", "random", "handwritten"):
        m = metrics[name]
        assert {"accuracy", "nlcs", "wjaccard", "context_tokens", "seconds_per_question",
                "accuracy_by_category"} <= set(m)
        assert m["context_tokens"] <= 125 and m["questions"] > 0
    for name in ("test", "handwritten"):
        predictions = json.loads((root / "reports" / "predictions" / f"{name}.json").read_text())
        assert {"input", "prediction", "output", "seconds"} <= set(predictions[0])
    graph = root / "docs" / "examples" / "HW01S.json"      # written by hand, new part names
    answer = run([ASSEMMATE, "ask", "--graph", str(graph), "What does HW01S_Operation2_1 act on?"], root).stdout.strip()
    # a one-epoch model need not be right, but names only graph entities
    entities = {e for t in json.loads(graph.read_text())["triples"] for e in (t[0], t[2])}
    assert not answer or set(answer.split(", ")) <= entities


def check_comparison(root: Path, params: dict) -> None:
    """Baselines, ablations and the report: every method gets figures, the markdown's plots exist."""
    report = json.loads((root / "reports" / "comparison.json").read_text())
    assert set(report["methods"]) == {"ours", "ours_budget", "text_triple", "text_triple_lora", "document",
                                      "document_lora", "keyword_rule", "text_triple_zero_shot"}
    assert set(report["ablations"]) == set(params["comparison"]["ablations"])
    for name, m in report["methods"].items():
        sample = params["comparison"]["zero_shot" if name == "text_triple_zero_shot" else "test_questions"]
        assert m["test"]["questions"] == (sample["test_questions"] if isinstance(sample, dict) else sample), name
        assert (m["test"]["context_tokens"] > 0) == (name != "keyword_rule"), name    # the rule reads no context
    assert set(report["against_rule"]) == {"test", "random", "handwritten"}
    methods = report["methods"]
    assert methods["text_triple"]["test"]["context_tokens"] > methods["ours"]["test"]["context_tokens"]
    assert methods["document"]["random"] is None             # no document for a random graph
    assert set(report["random_by_level"]["ours"]) == {"step", "operation", "combination"}
    ablations = report["ablations"]
    assert ablations["no_relation"]["test"]["context_tokens"] < ablations["full"]["test"]["context_tokens"]
    c = params["comparison"]
    curve = report["efficiency"]     # the sample-efficiency curve: shares of train_pairs (24: 6, 12), and it
    assert curve["baseline"] == c["efficiency"]["baseline"]
    budgets = [round(share * c["train_pairs"]) for share in c["efficiency"]["shares"].values()]
    assert [p["pairs"] for p in curve["points"]] == sorted([*budgets, c["train_pairs"]])
    assert all(p[k]["questions"] == c["test_questions"] for p in curve["points"] for k in ("ours", "baseline"))
    markdown = (root / "reports" / "comparison.md").read_text()
    images = re.findall(r"\]\(([^)]+\.png)\)", markdown)
    assert images and all(png(root / "reports" / image) for image in images)


def check_vision(root: Path) -> None:
    """objects -> scenes (two render processes) -> detector (one tiny epoch), offline."""
    scenes = json.loads((root / "reports" / "scenes.json").read_text())
    assert scenes["images"] == 9 and scenes["images_by_split"] == {"train": 2, "val": 1, "test": 1, "unseen": 3,
                                                                   "classifier": 2}
    assert scenes["scenes"] == 7 and scenes["classifier_scenes"] == 2
    assert scenes["products"] == 2 and scenes["unseen_products"] == ["CR06A"]
    assert scenes["workers_seen"] == 2 and scenes["labelled_objects"] > 0
    data = root / "data" / "scenes"
    assert len(list((data / "yolo" / "labels" / "train").glob("*.txt"))) == 2
    assert len(list((data / "annotations").glob("*.json"))) == 9
    assert len(list((data / "yolo" / "labels" / "classifier").glob("*.txt"))) == 2
    assert len(list((data / "yolo" / "labels" / "unseen").glob("*.txt"))) == 3
    assert png(root / "reports" / "scenes" / "example_0.png")
    detector = json.loads((root / "reports" / "detector.json").read_text())
    assert 0.0 <= detector["mask_map50"] <= 1.0 and detector["scored_split"] == "test"
    assert (root / "models" / "detector" / "weights.safetensors").is_file()
    assert (root / "reports" / "detector_curve.csv").read_text().startswith("epoch,")
    assert "small_mask_map50" in detector and detector["splits"]["test"]["per_class"]
    assert detector["design"] == "two_stage" and detector["classifier"]["train_crops"] > 0   # masks, then names
    assert (root / "models" / "detector" / "classifier.safetensors").is_file()
    names = yaml.safe_load((data / "yolo" / "data.yaml").read_text())["names"]
    assert len(names) < scenes["classes_in_scenes"] < scenes["classes_in_catalogue"]    # the head: none only CR06A's
    assert list(detector["per_product"]) == ["HTRV16M_B0A"] and detector["unseen"]["products"] == ["CR06A"]
    assert 0.0 <= detector["unseen"]["known_share"] < 1.0 and "agnostic_mask_map50" in detector["unseen"]
    assert "product_prior_mask_map50" in detector and "product_prior" in detector["unseen"]
    assert png(root / "reports" / "detector" / "confusion_matrix.png")
    assert (root / "reports" / "detector" / "test_predictions.jpg").read_bytes()[:2] == b"\xff\xd8"   # a JPEG


def check_grasp(root: Path) -> None:
    """Grasp episodes from the QA answers: a single- and a multi-hop case, one run each, every
    (planner, perception, executor) setting; the oracle at 100 % under the perfect executor."""
    metrics = json.loads((root / "reports" / "grasp_metrics.json").read_text())
    settings = {"geometric/ground_truth", "geometric/detector", "oracle/ground_truth"}
    assert set(metrics["settings"]) == settings | {f"{s}@teleport" for s in settings}
    for name, setting in metrics["settings"].items():
        assert setting["all"]["episodes"] == 2, name           # one case a kind, one run each
        if "ground_truth" in name:    # the one-epoch detector may see nothing at all
            assert setting["all"]["grasp_operations"] >= 1 and 0.0 <= setting["all"]["grasp_success"] <= 1.0
            failed = setting["all"]["grasp_operations"] - round(setting["all"]["grasp_success"]
                                                                 * setting["all"]["grasp_operations"])
            assert sum(setting["all"]["failure_tally"].values()) == failed, name
    assert 0.0 <= metrics["oracle/ground_truth/single/opr"] <= 1.0
    assert metrics["oracle/ground_truth@teleport/single/opr"] == 1.0
    assert metrics["oracle/ground_truth@teleport/multi/opr"] == 1.0
    assert metrics["geometric/ground_truth/single/target_recall"] in (None, 1.0)   # the simulator sees all it shows
    alone = metrics["isolated"]                               # every class of the test scene alone, one pose each
    assert alone["poses"] == len(alone["classes"]) >= 1 and 0.0 <= alone["held"] <= 1.0
    crowd = metrics["clutter"]                                # one free object a class of the test scene, in it
    assert crowd["poses"] == len(crowd["classes"]) >= 1 and crowd["picks"] <= crowd["poses"]
    assert metrics["clutter/first_pick_success"] == crowd["first_pick_success"]
    assert set(metrics["per_family"]) <= {"top", "floor", "tilted"}
    episodes = json.loads((root / "reports" / "grasp" / "episodes.json").read_text())
    assert len(episodes) == (sum(s["all"]["episodes"] for s in metrics["settings"].values()) + alone["poses"]
                             + crowd["poses"])
    strips = list((root / "reports" / "grasp").glob("*.png"))
    assert strips and png(strips[0])


def check_report(root: Path) -> None:
    """The report after every stage: an offline page, its Markdown, the plots as PNG."""
    reports = root / "reports"
    page = (reports / "index.html").read_text(encoding="utf-8")
    sources = re.findall(r'<img[^>]*\bsrc="([^"]+)"', page)
    assert len(sources) >= 8 and all(s.startswith(("data:image/png;base64,", "data:image/jpeg;base64,"))
                                     for s in sources)
    assert not re.search(r'(src|href)="(https?:)?//', page)          # opens offline
    readme = (reports / "README.md").read_text(encoding="utf-8")
    for image in re.findall(r"!\[[^\]]*\]\(([^)]+)\)", readme):
        assert png(reports / image) or image == "detector/test_predictions.jpg", image
    plots = {p.name for p in (reports / "plots").glob("*.png")}
    assert {"align_curve.png", "graph_encoder_loss.png", "detector_curve.png",
            "comparison_plots_scores.png"} <= plots
    for section in ("## What produced this report", "## Question answering", "### Right", "### Wrong",
                    "## Comparison", "## Scenes and detector", "## Grasping", "## Plots"):
        assert section in readme
    assert "| align | `" in readme and "| grasp | `" in readme          # lock hashes, stage by stage
    assert "`align.train_pairs` | null | 32" in readme                  # params off the committed ones
    assert "enhanced_0.png" in readme


def check_remote_round_trip(clone: Path, tmp_path: Path) -> None:
    """`dvc push --run-cache` to a local remote and commit the lock; then in a clean clone
    (a cache of its own) an unreachable remote fails with DVC's own error, and with the
    team's remote `dvc repro --pull` recomputes no stage: models, predictions and reports come
    back byte for byte with nothing to rerun."""
    remote = tmp_path / "remote"
    run(["dvc", "remote", "add", "--local", "--default", "storage", str(remote)], clone)
    run(["dvc", "push", "--run-cache"], clone)
    assert list((remote / "runs").rglob("*")), "the run-cache went to the remote"
    run(["git", "add", "-A"], clone)
    run(["git", "commit", "-qm", "the run"], clone)
    fresh = tmp_path / "fresh"
    run(["git", "clone", "-q", str(clone), str(fresh)], tmp_path)
    run(["dvc", "remote", "add", "--local", "--default", "storage", str(tmp_path / "nowhere")], fresh)
    unreachable = run(["dvc", "pull"], fresh, check=False)       # DVC's own error, nothing fetched
    assert unreachable.returncode != 0 and "failed to pull data" in unreachable.stderr, unreachable.stderr
    assert "Traceback" not in unreachable.stderr and not (fresh / "models" / "qa").exists()
    run(["dvc", "remote", "modify", "--local", "storage", "url", str(remote)], fresh)
    # each stage's missing data pulled (from the run-cache and the outputs' cache), none recomputed
    again = run(["dvc", "repro", "--pull"], fresh)
    assert "Running stage" not in again.stdout, again.stdout
    run(["dvc", "pull"], fresh)      # anything no stage needed to check (nothing, when repro --pull went first)
    for rel in ("models/qa", "models/detector", "models/graph_encoder", "reports/predictions", "reports/grasp",
                "data/scenes"):
        files = sorted(p.relative_to(clone) for p in (clone / rel).rglob("*") if p.is_file())
        assert files, rel
        for f in files:
            assert (fresh / f).read_bytes() == (clone / f).read_bytes(), f
    for rel in ("reports/index.html", "reports/qa_metrics.json", "reports/grasp_metrics.json"):
        assert (fresh / rel).read_bytes() == (clone / rel).read_bytes(), rel
    assert "up to date" in run(["dvc", "status"], fresh).stdout


@pytest.mark.xdist_group("tiny_profile")   # `make test` (-n 2 --dist loadgroup): the longest test, a worker to itself
def test_tiny_profile_runs_every_stage_then_a_remote_restores_it(clone, tmp_path):
    """`dvc exp run $(assemmate profile tiny)`: every stage of dvc.yaml runs, through the
    report; a second `dvc repro` does nothing. Then the outputs stage by stage: encoders and
    QA (and `assemmate ask` on a graph written by hand), the comparison, vision, grasping and
    the report page; last the run through a DVC remote into a fresh clone."""
    exp_run_tiny(clone)
    params = yaml.safe_load((clone / "params.yaml").read_text())
    assert params["align"]["train_pairs"] == 32 and params["scenes"]["scenes"] == 7     # the profile applied
    stages = set(run(["dvc", "stage", "list", "--name-only"], clone).stdout.split())
    assert {"ingest", "align", "baseline@document_lora", "ablate@softmax", "efficiency@quarter", "compare", "grasp",
            "report"} <= stages
    assert set(yaml.safe_load((clone / "dvc.lock").read_text())["stages"]) == stages
    again = run(["dvc", "repro"], clone)
    assert "Running stage" not in again.stdout and "is cached" not in again.stdout
    assert "up to date" in run(["dvc", "status"], clone).stdout
    check_encoders_and_qa(clone)
    check_comparison(clone, params)
    check_vision(clone)
    check_grasp(clone)
    check_report(clone)
    files = metrics_files(clone)
    assert {"reports/ingest.json", "reports/graph_encoder.json", "reports/qa_metrics.json", "reports/comparison.json",
            "reports/comparison/baselines/document_lora.json", "reports/comparison/ablations/no_entity.json",
            "reports/objects.json", "reports/scenes.json", "reports/detector.json",
            "reports/grasp_metrics.json"} <= files
    assert "link_prediction" in run(["dvc", "metrics", "show", "--json"], clone).stdout
    # here, not a scenario of its own: DVC's run-cache does not restore the stages with
    # `cache: false` outputs (compare, scenes, detector, grasp, report), so another clone reruns them
    check_remote_round_trip(clone, tmp_path)


def test_add_a_product_then_fine_tune_the_promoted_base_and_ask(clone):
    """docs/add-a-product.md on a tiny run: the trained model is promoted as the base (`dvc
    add`ed); the new sheet validates and becomes a training graph with subgraphs and QA pairs,
    DVC marks the models for retraining, the base already answers about the new graph with its
    entities, and `align.init: base` fine-tunes it on the new product's pairs plus replay. A
    base built with other params is refused in one line."""
    repro_tiny(clone, "align")
    # the base trains on every pair of the tiny profile (align.train_pairs: the first N pairs of
    # train.json, grouped by product, would leave products unseen and so "changed" later)
    params = yaml.safe_load((clone / "params.yaml").read_text())
    params["align"]["train_pairs"] = None
    (clone / "params.yaml").write_text(yaml.safe_dump(params, sort_keys=False))
    run(["dvc", "repro", "align"], clone)
    promoted = run([ASSEMMATE, "promote"], clone).stdout
    md5 = re.search(r"align\.base\.md5: ([0-9a-f]{32})", promoted).group(1)
    assert (clone / "models" / "base" / "qa.dvc").is_file()
    assert directory_md5(clone / "models" / "base" / "qa") == md5
    assert "models/base/qa.dvc" in run(["git", "status", "--porcelain", "--untracked-files=all"], clone).stdout
    doc = clone / "data" / "documents" / "CVK08S.md"
    shutil.copyfile(clone / "docs" / "examples" / "CVK08S.md", doc)
    assert "ok (CVK08S:" in run([ASSEMMATE, "validate", str(doc)], clone).stdout
    run(["dvc", "repro", "qa"], clone)                 # params.yaml keeps the tiny profile
    ingest = json.loads((clone / "reports" / "ingest.json").read_text())
    assert "CVK08S" in ingest["per_product"]
    train = json.loads((clone / "data" / "qa" / "train.json").read_text())
    assert any(r["graph_id"].startswith("CVK08S") for r in train)
    splits = json.loads((clone / "data" / "splits.json").read_text())
    assert "CVK08S" in json.dumps(splits)
    status = run(["dvc", "status", "align"], clone).stdout
    assert "modified:" in status and "data/qa/train.json" in status      # retrain: `dvc repro`
    graph = clone / "data" / "graphs" / "CVK08S.json"
    entities = {e for t in json.loads(graph.read_text())["triples"] for e in (t[0], t[2])}
    answer = run([ASSEMMATE, "ask", "--graph", str(graph), "What tool is used in step 3 of the CVK08S?"],
                 clone).stdout.strip()
    assert not answer or set(answer.split(", ")) <= entities
    # a base built otherwise: one line naming what differs, no model left behind
    params = yaml.safe_load((clone / "params.yaml").read_text())
    params["align"]["init"], params["align"]["base"]["md5"] = "base", md5
    other = {**params, "align": {**params["align"], "gcn": {**params["align"]["gcn"], "embed_dim": 8}}}
    (clone / "params.yaml").write_text(yaml.safe_dump(other, sort_keys=False))
    wrong = run(["dvc", "repro", "align"], clone, check=False)
    assert wrong.returncode != 0
    output = wrong.stdout + wrong.stderr
    assert re.search(r"models/base/qa: the base was built with model\.\w+ .*align\.init: scratch", output), output
    assert "Traceback" not in output and not (clone / "models" / "qa").exists()
    (clone / "params.yaml").write_text(yaml.safe_dump(params, sort_keys=False))
    run(["dvc", "repro", "align"], clone)
    align = json.loads((clone / "reports" / "align.json").read_text())
    init = align["init"]
    assert init["from"] == "base" and init["base_md5"] == md5 and init["changed_products"] == ["CVK08S"]
    assert init["new_pairs"] == sum(r["product"] == "CVK08S" for r in train) > 0
    assert init["replayed_pairs"] == min(init["new_pairs"], len(train) - init["new_pairs"])
    config = json.loads((clone / "models" / "qa" / "config.json").read_text())
    assert "CVK08S" in config["trained_products"] and config["init"] == init
    answer = run([ASSEMMATE, "ask", "--graph", str(graph), "What tool is used in step 3 of the CVK08S?"],
                 clone).stdout.strip()
    assert not answer or set(answer.split(", ")) <= entities

"""pipeline.params: params.yaml and every profile validate whole; unknown sections, keys
and bad values anywhere are one line naming the dotted key; a stage fails on them first."""

from __future__ import annotations

import os
import subprocess
import sys
import time

import pytest
import yaml

from pipeline.cli import main as cli
from pipeline.cli import profile_overrides
from pipeline.errors import ConfigError
from pipeline.params import PARAMS_FILE, Params, apply_overrides, load_params, validate_params
from tests.conftest import REPO
from tests.params.conftest import error_of

SECTIONS = ["seed", "paths", "ingest", "split", "qa", "text_encoder", "graph_encoder", "align", "comparison", "scoring",
            "scenes", "detector", "grasp", "parallel"]


def test_params_yaml_loads_and_names_every_section(raw):
    params = load_params(REPO / PARAMS_FILE)
    assert list(Params.model_fields) == SECTIONS == list(raw)
    assert params.model_dump() == raw and isinstance(params.qa.paraphrase.timeout_s, float)   # 20 -> 20.0
    assert not hasattr(params, "extra")
    with pytest.raises(Exception):
        params.seed = 1                                    # frozen


@pytest.mark.parametrize("profile", sorted(p.stem for p in (REPO / "profiles").glob("*.yaml")))
def test_every_profile_applied_to_params_yaml_validates(raw, profile):
    data = apply_overrides(raw, profile_overrides(profile, REPO / "profiles"))
    params = validate_params(data, f"profiles/{profile}.yaml", check_devices=False)   # cuda: another machine
    assert params.model_dump() != load_params(REPO / PARAMS_FILE).model_dump()


def test_a_profile_that_breaks_a_rule_is_one_line_naming_the_key(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "params.yaml").write_text((REPO / "params.yaml").read_text())
    (tmp_path / "profiles").mkdir()
    (tmp_path / "profiles" / "tiny.yaml").write_text("align.context_tokens: 3\n")
    (tmp_path / "profiles" / "typo.yaml").write_text("grasp.gripper.angels: 3\n")
    assert cli(["profile", "tiny"]) == 1
    err = capsys.readouterr().err
    assert err == "error: params.yaml with profiles/tiny.yaml: align.context_tokens: must be >= 8, got 3\n"
    assert cli(["profile", "typo"]) == 1
    assert "no key 'angels'" in capsys.readouterr().err
    (tmp_path / "profiles" / "fine.yaml").write_text("align.device: cuda\nqa.train_pairs: 10\n")
    assert cli(["profile", "fine"]) == 0                 # a cuda device is for the machine the profile runs on
    assert capsys.readouterr().out == '-S align.device="cuda" -S qa.train_pairs=10\n'


def test_an_unknown_section_is_named_with_the_allowed_ones():
    message = error_of(lambda d: d.update(bogus_section={"x": 1}))
    assert message == f"params.yaml: bogus_section: unknown section (allowed: {', '.join(SECTIONS)})"


def test_a_missing_section_or_key_is_named():
    assert error_of(lambda d: d.pop("parallel")) == "params.yaml: parallel: missing"
    assert error_of(lambda d: d["grasp"]["cases"].pop("runs")) == "params.yaml: grasp.cases.runs: missing"


@pytest.mark.parametrize("mutate, key", [
    (lambda d: d["grasp"].update(gripperr={}), "grasp.gripperr"),
    (lambda d: d["grasp"]["gripper"].update(angels=16), "grasp.gripper.angels"),
    (lambda d: d["align"]["backbone"].update(kindd="causal"), "align.backbone.kindd"),
    (lambda d: d["scenes"]["camera"].update(fov=50), "scenes.camera.fov"),
    (lambda d: d["qa"]["paraphrase"].update(url="x"), "qa.paraphrase.url"),
])
def test_an_unknown_nested_key_is_named_by_its_dotted_path(mutate, key):
    assert error_of(mutate).startswith(f"params.yaml: {key}: unknown key (allowed: ")


def test_a_typo_names_both_what_is_missing_and_what_is_unknown():
    message = error_of(lambda d: d["grasp"].update(gripperr=d["grasp"].pop("gripper")))
    assert message.startswith("params.yaml: grasp.gripper: missing; grasp.gripperr: unknown key (allowed: robot, ")


def test_a_file_that_is_not_a_mapping_or_not_yaml(tmp_path):
    path = tmp_path / "params.yaml"
    path.write_text("- 1\n- 2\n")
    with pytest.raises(ConfigError, match=r"^.*params.yaml: must be a mapping, got \[1, 2\]$"):
        load_params(path)
    path.write_text("seed: [1\n")
    with pytest.raises(ConfigError, match=r"params.yaml: not valid YAML: ") as info:
        load_params(path)
    assert "\n" not in str(info.value)
    with pytest.raises(ConfigError, match="not found"):
        load_params(tmp_path / "nothing.yaml")


def test_loading_params_imports_neither_torch_nor_numpy():
    code = ("import sys; from pipeline.params import load_params; load_params(); "
            "print(sorted(m for m in ('torch', 'numpy', 'sapien', 'prefect') if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], cwd=REPO, capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"


@pytest.mark.parametrize("stage", ["ingest", pytest.param("grasp", marks=pytest.mark.sim)])   # grasp: heavy imports
def test_a_stage_with_a_typo_anywhere_exits_1_with_one_line_and_writes_nothing(tmp_path, stage):
    data = yaml.safe_load((REPO / "params.yaml").read_text())
    data["grasp"]["gripper"]["angels"] = data["grasp"]["gripper"].pop("angles")
    work = tmp_path / "work"
    work.mkdir()
    (work / "params.yaml").write_text(yaml.safe_dump(data, sort_keys=False))
    env = {**os.environ, "PREFECT_HOME": str(tmp_path / "prefect-home")}
    start = time.monotonic()
    proc = subprocess.run([sys.executable, str(REPO / "stages" / f"{stage}.py")], cwd=work, env=env,
                          capture_output=True, text=True, timeout=120)
    seconds = time.monotonic() - start
    assert proc.returncode == 1, proc.stderr
    assert proc.stderr.startswith("error: params.yaml: grasp.gripper.angles: missing; "
                                  "grasp.gripper.angels: unknown key (allowed: max_width_mm, ")
    assert proc.stderr.count("\n") == 1 and "Traceback" not in proc.stderr and proc.stdout == ""
    assert sorted(p.name for p in work.iterdir()) == ["params.yaml"], "the stage wrote something"
    assert seconds < 60

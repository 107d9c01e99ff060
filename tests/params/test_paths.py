"""params.yaml's ``paths`` section: validated like every section, and the one source of the
pipeline's data paths: dvc.yaml names them only as ``${paths.KEY}``, no stage script spells
one out, the README's stage table names only them."""

from __future__ import annotations

import ast
import re

import pytest
import yaml

from pipeline.params import PathsParams, load_params
from tests.conftest import REPO
from tests.params.conftest import RAW, error_of

CODE = ("stages/", "pipeline/")
DOCUMENTS = "${ingest.documents_dir}"      # the ingest stage's input, a knob of its own
REF = re.compile(r"^\$\{paths\.(\w+)\}(.*)$")
DATA = re.compile(r"(?:^|[\s\"'`(=,])(?:data|models|reports)/")


def test_the_paths_section_validates_and_keeps_every_value():
    paths = load_params(REPO / "params.yaml").paths
    assert isinstance(paths, PathsParams)
    assert paths.model_dump() == RAW["paths"]
    assert paths.graph_dirs == [RAW["paths"]["graphs"], RAW["paths"]["subgraphs"], RAW["paths"]["random_graphs"]]
    assert paths.qa_files() == {"test": f"{paths.qa}/test.json", "random": f"{paths.qa}/random.json"}


def test_an_unknown_paths_key_is_named_by_its_dotted_path():
    message = error_of(lambda d: d["paths"].update(grpahs="data/graphs2"))
    assert message.startswith("params.yaml: paths.grpahs: unknown key (allowed: graphs, triples, ")


def test_a_missing_paths_key_is_named():
    assert error_of(lambda d: d["paths"].pop("qa_model")) == "params.yaml: paths.qa_model: missing"


@pytest.mark.parametrize("value", ["/abs/graphs", "data/graphs/", "../graphs", "data/../graphs", "", ".",
                                   "data\\graphs", "./data/graphs", "data//graphs"])
def test_a_path_outside_the_repository_or_not_normalised_is_rejected(value):
    message = error_of(lambda d: d["paths"].update(graphs=value))
    assert message.startswith("params.yaml: paths.graphs: must be a relative path inside the repository")


def test_two_keys_naming_one_path_are_rejected():
    message = error_of(lambda d: d["paths"].update(subgraphs=d["paths"]["graphs"]))
    assert message == "params.yaml: paths.subgraphs: must differ from paths.graphs, got 'data/graphs' for both"


# --------------------------------------------------------------------------- dvc.yaml


def dvc_entries() -> list[tuple[str, str, str]]:
    """(stage, field, path) of every dep, out, metric and plot in dvc.yaml as written."""
    stages = yaml.safe_load((REPO / "dvc.yaml").read_text(encoding="utf-8"))["stages"]
    out = []
    for name, stage in stages.items():
        stage = stage.get("do", stage)
        for kind in ("deps", "outs", "metrics", "plots"):
            for entry in stage.get(kind, []):
                for path in ([entry] if isinstance(entry, str) else list(entry)):
                    out.append((name, kind, path))
    return out


def test_dvc_yaml_names_data_only_through_the_paths_section():
    problems = []
    used = set()
    for stage, kind, path in dvc_entries():
        if path.startswith(CODE) or path == DOCUMENTS:
            continue
        match = REF.match(path)
        if not match or match.group(1) not in RAW["paths"]:
            problems.append(f"{stage}.{kind}: {path!r} is not ${{paths.KEY}}[/name] of params.yaml's paths")
            continue
        used.add(match.group(1))
        rest = match.group(2)
        if rest and not re.fullmatch(r"(/[\w.${}-]+)+", rest) or DATA.search(rest):
            problems.append(f"{stage}.{kind}: {path!r}: only file names may follow ${{paths.KEY}}")
    assert not problems, "\n".join(problems)
    assert sorted(set(RAW["paths"]) - used) == [], "paths keys no stage of dvc.yaml uses"


def test_no_stage_cmd_or_params_names_a_path():
    stages = yaml.safe_load((REPO / "dvc.yaml").read_text(encoding="utf-8"))["stages"]
    for name, stage in stages.items():
        stage = stage.get("do", stage)
        assert not DATA.search(stage["cmd"]), f"{name}: cmd {stage['cmd']!r} names a data path"
        assert not any(str(p).split(".")[0] == "paths" for p in stage.get("params", [])), (
            f"{name}: lists paths in params: (a path change already changes the interpolated stage)")


# --------------------------------------------------------------------------- stage scripts


def docstrings(tree: ast.AST) -> set[int]:
    ids = set()
    for node in ast.walk(tree):
        if isinstance(node, (ast.Module, ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)) and node.body:
            first = node.body[0]
            if isinstance(first, ast.Expr) and isinstance(first.value, ast.Constant):
                ids.add(id(first.value))
    return ids


@pytest.mark.parametrize("script", sorted(p.relative_to(REPO).as_posix() for p in (REPO / "stages").glob("*.py")))
def test_no_stage_script_hard_codes_a_data_path(script):
    tree = ast.parse((REPO / script).read_text(encoding="utf-8"))
    skip = docstrings(tree)
    found = [f"line {node.lineno}: {node.value!r}" for node in ast.walk(tree)
             if isinstance(node, ast.Constant) and isinstance(node.value, str) and id(node) not in skip
             and DATA.search(node.value)]
    assert not found, f"{script} spells out data paths (read them from load_params().paths): {found}"


# --------------------------------------------------------------------------- README


def readme_table_paths() -> list[tuple[str, str]]:
    """(stage, path) of every data path in the README's pipeline table (reads and writes)."""
    text = (REPO / "README.md").read_text(encoding="utf-8")
    table = text.split("## The pipeline", 1)[1].split("\n\n", 2)[1]
    out = []
    for row in table.splitlines()[2:]:
        cells = [c.strip() for c in row.strip("|").split("|")]
        for cell in cells[2:4]:
            for token in re.findall(r"`([^`]+)`", cell):
                if re.match(r"(data|models|reports)/", token):
                    out.append((cells[0], token))
    return out


def test_the_readme_stage_table_names_only_paths_of_the_paths_section():
    values = set(RAW["paths"].values()) | {RAW["ingest"]["documents_dir"]}
    found = readme_table_paths()
    assert len(found) > 30
    bad = []
    for stage, token in found:
        path = token.rstrip("/")
        if path in values:
            continue
        parents = [v for v in values if path.startswith(v + "/")]   # a file name inside a paths directory
        if not parents or "/" in path[len(max(parents, key=len)) + 1:]:
            bad.append(f"{stage}: {token}")
    assert not bad, f"README stage table paths not in params.yaml's paths: {bad}"

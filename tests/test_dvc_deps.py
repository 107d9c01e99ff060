"""dvc.yaml's code deps match the code, and the layering of pipeline/ holds.

Both checks are static (ast, no imports) and read only the files on disk:

- every stage's declared deps under ``pipeline/`` (a directory meaning every ``.py`` file in
  it) are exactly the import closure inside ``pipeline/`` of its stage script: an import the
  deps miss would let ``dvc repro`` skip a stage whose code changed, a dep the code no longer
  imports reruns the stage for nothing;
- the library subpackages (graphs, qa, encoders, alignment, vision, grasping) do not import
  Prefect or ``pipeline.orchestration``, directly or through other pipeline modules, outside
  their flow modules (``flows.py``, ``*_flow.py``).
"""

from __future__ import annotations

import ast
import re
from functools import cache
from pathlib import Path

import pytest
import yaml

REPO = Path(__file__).resolve().parents[1]
PACKAGE = "pipeline"


# --------------------------------------------------------------------------- import graph


def module_file(name: str) -> Path | None:
    """Dotted module name -> its file under the repository (package -> __init__.py), or None."""
    base = REPO.joinpath(*name.split("."))
    if base.with_suffix(".py").is_file():
        return base.with_suffix(".py")
    if (base / "__init__.py").is_file():
        return base / "__init__.py"
    return None


def module_name(path: Path) -> str:
    parts = list(path.relative_to(REPO).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def with_parents(name: str) -> list[str]:
    """``a.b.c`` -> ``[a, a.b, a.b.c]``: importing a module runs every parent's __init__.py."""
    parts = name.split(".")
    return [".".join(parts[:i]) for i in range(1, len(parts) + 1)]


@cache
def imported_names(path: Path) -> tuple[frozenset[str], frozenset[str]]:
    """A module's imports, anywhere in it (function bodies, try blocks, TYPE_CHECKING
    included): (the ``pipeline`` modules it imports, parents included; the top-level names
    of every other module it imports)."""
    tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
    is_package = path.name == "__init__.py"
    own = module_name(path).split(".")
    internal: set[str] = set()
    external: set[str] = set()

    def add(name: str) -> None:
        if name.split(".")[0] == PACKAGE:
            internal.update(n for n in with_parents(name) if module_file(n) is not None)
        else:
            external.add(name.split(".")[0])

    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for alias in node.names:
                add(alias.name)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = own if is_package else own[:-1]
                base = base[:len(base) - (node.level - 1)]
                target = ".".join(base + ([node.module] if node.module else []))
            else:
                target = node.module or ""
            add(target)
            for alias in node.names:   # `from pipeline.x import y` where y is a submodule
                if alias.name != "*" and module_file(f"{target}.{alias.name}") is not None:
                    add(f"{target}.{alias.name}")
    return frozenset(internal), frozenset(external)


def closure(script: Path) -> set[Path]:
    """Every file under pipeline/ that running ``script`` may import (statically)."""
    seen: set[str] = set()
    todo = list(imported_names(script)[0])
    while todo:
        name = todo.pop()
        if name in seen:
            continue
        seen.add(name)
        todo.extend(imported_names(module_file(name))[0])
    return {module_file(name).relative_to(REPO) for name in seen}


# --------------------------------------------------------------------------- dvc.yaml


VAR = re.compile(r"\$\{\s*([\w.]+)\s*\}")


def interpolated(value, params: dict):
    """``value`` (dvc.yaml, parsed) with every ``${a.b}`` of params.yaml substituted as DVC does;
    a foreach stage's ``${item}`` / ``${key}`` stay as they are."""
    if isinstance(value, dict):
        return {interpolated(k, params): interpolated(v, params) for k, v in value.items()}
    if isinstance(value, list):
        return [interpolated(v, params) for v in value]
    if not isinstance(value, str):
        return value

    def lookup(match: re.Match) -> str:
        node = params
        for part in match.group(1).split("."):
            if not isinstance(node, dict) or part not in node:
                return match.group(0)
            node = node[part]
        return str(node)
    return VAR.sub(lookup, value)


def stages() -> dict[str, dict]:
    """dvc.yaml's stages, its ``${...}`` of params.yaml resolved, a foreach stage once as
    ``NAME@*`` (its ``do`` template)."""
    spec = yaml.safe_load((REPO / "dvc.yaml").read_text(encoding="utf-8"))["stages"]
    params = yaml.safe_load((REPO / "params.yaml").read_text(encoding="utf-8"))
    return {(f"{name}@*" if "foreach" in stage else name): interpolated(stage.get("do", stage), params)
            for name, stage in spec.items()}


def stage_script(stage: dict) -> Path:
    match = re.match(r"python3?\s+(stages/\S+\.py)\b", stage["cmd"].strip())
    assert match, f"cmd {stage['cmd']!r} is not `python stages/X.py ...`"
    return Path(match.group(1))


def dep_paths(stage: dict) -> list[str]:
    out = []
    for dep in stage.get("deps", []):
        out.extend([dep] if isinstance(dep, str) else dep)   # `- path:` with options is a one-key mapping
    return [d.rstrip("/") for d in out]


def declared_code(stage: dict) -> set[Path]:
    """The stage's deps under pipeline/ as .py files; a dep that does not exist stays as given."""
    files: set[Path] = set()
    for dep in dep_paths(stage):
        if dep.split("/")[0] != PACKAGE:
            continue
        path = REPO / dep
        if path.is_dir():
            files.update(p.relative_to(REPO) for p in path.rglob("*.py") if "__pycache__" not in p.parts)
        else:
            files.add(Path(dep))
    return files


STAGES = stages()


@pytest.mark.parametrize("name", sorted(STAGES))
def test_stage_script_is_a_dep(name):
    stage = STAGES[name]
    script = stage_script(stage)
    assert (REPO / script).is_file(), f"{name}: {script} does not exist"
    assert str(script) in dep_paths(stage), f"{name}: its script {script} is not in its deps"


def test_dvc_yaml_interpolation_is_resolved():
    """The data deps are ``${paths.KEY}``: resolved here as DVC resolves them."""
    deps = dep_paths(STAGES["align"])
    assert "data/graphs" in deps and not any("${paths." in d for d in deps)
    assert dep_paths(STAGES["baseline@*"])[-1] == "data/random_graphs"


def test_code_deps_are_the_import_closure():
    problems = []
    for name, stage in sorted(STAGES.items()):
        want = closure(REPO / stage_script(stage))
        have = declared_code(stage)
        missing, extra = sorted(map(str, want - have)), sorted(map(str, have - want))
        if missing or extra:
            problems.append(f"{name}:\n  missing (imported, not a dep): {missing}\n"
                            f"  extra (a dep, not imported): {extra}")
    assert not problems, "dvc.yaml code deps differ from the stage scripts' imports:\n" + "\n".join(problems)


# --------------------------------------------------------------------------- layering

LIBRARY = ["graphs", "qa", "encoders", "alignment", "vision", "grasping"]
FORBIDDEN_EXTERNAL = {"prefect", "prefect_dask"}
FORBIDDEN_INTERNAL = {"pipeline.orchestration"}
# library modules that may import Prefect / pipeline.orchestration, with the reason
ALLOWED: dict[str, str] = {}


def is_flow_module(path: Path) -> bool:
    return path.name == "flows.py" or path.stem.endswith("_flow")


def library_modules() -> list[Path]:
    files = []
    for sub in LIBRARY:
        files.extend(p for p in sorted((REPO / PACKAGE / sub).rglob("*.py")) if "__pycache__" not in p.parts)
    return files


@pytest.mark.parametrize("path", [p.relative_to(REPO).as_posix() for p in library_modules()
                                  if not is_flow_module(p)])
def test_library_modules_do_not_import_prefect(path):
    """Not directly, nor through another pipeline module (a flow module, the task runners)."""
    if path in ALLOWED:
        pytest.skip(ALLOWED[path])
    problems = []
    for module in sorted({Path(path)} | closure(REPO / path)):
        internal, external = imported_names(REPO / module)
        bad = sorted((external & FORBIDDEN_EXTERNAL) | (internal & FORBIDDEN_INTERNAL))
        if bad:
            problems.append(f"{module} imports {bad}")
    assert not problems, f"{path} (or what it imports) pulls in Prefect: " + "; ".join(problems)

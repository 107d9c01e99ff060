"""Shared fixtures: a small, complete process sheet and the repository's real corpus."""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

import pytest

# flows under test keep their Prefect state out of the repository's .prefect/ (which a
# running `dvc repro` uses, and whose flow runs the report stage lists)
os.environ.setdefault("PREFECT_HOME", tempfile.mkdtemp(prefix="assemmate-test-prefect-"))

from pipeline.graphs.document import parse_bytes, parse_document  # noqa: E402

REPO = Path(__file__).resolve().parents[1]

TINY_DOC = """\
# TX01S — Test valve

Product: TX01S
Family: test valve

## Parts

| Part | Qty | Type |
|---|---|---|
| Valve Body | 1 | graspable |
| Spring Seat | 1 | graspable |
| Grease | 1 | consumable |

## Tools

| Tool | Type |
|---|---|
| Hex Key Wrench | graspable |

## Workspaces

| Workspace |
|---|
| Workbench |

## Step 1 — Prepare the body

| Op | Action | Object | To | Tool | Aux. part | At | Instruction |
|---|---|---|---|---|---|---|---|
| 1.1 | place | Valve Body | Workbench | — | — | Workbench | Ports up. |
| 1.2 | apply | Grease | Spring Seat | — | — | Workbench | Thin film (see step 2). |

## Step 2 — Fit the seat

| Op | Action | Object | To | Tool | Aux. part | At | Instruction |
|---|---|---|---|---|---|---|---|
| 2.1 | insert | Spring Seat | Valve Body | Hex Key Wrench | Grease | Workbench | Chamfer down. |
"""


@pytest.fixture
def tiny_doc_text() -> str:
    return TINY_DOC


@pytest.fixture
def tiny_graph():
    return parse_bytes(TINY_DOC.encode(), "TX01S.md").to_graph()


@pytest.fixture(scope="session")
def corpus_graphs():
    return [parse_document(p).to_graph() for p in sorted((REPO / "data" / "documents").glob("*.md"))]


@pytest.fixture(scope="session")
def objects_dir(corpus_graphs, tmp_path_factory):
    """The object catalogue and meshes of the real corpus (the objects stage), built once."""
    from pipeline.vision.objects import build_objects

    directory = tmp_path_factory.mktemp("objects")
    build_objects(corpus_graphs, directory)
    return directory


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    """The tiny-profile e2e scenario first: under `make test` (two xdist workers, --dist
    loadgroup) the longest test then starts at once on one worker while the other runs the
    rest, instead of starting last."""
    first = [item for item in items if item.get_closest_marker("xdist_group")]
    items[:] = first + [item for item in items if item not in first]

"""Graph directories on disk: one interchange JSON file a graph, named ``<graph_id>.json``."""

from __future__ import annotations

from pathlib import Path

from pipeline.errors import GraphError
from pipeline.graphs.graph import KnowledgeGraph
from pipeline.io import atomic_directory, dumps_json


def write_graphs(graphs: list[KnowledgeGraph], directory: str | Path) -> None:
    """Replace ``directory`` with one file per graph (all or nothing)."""
    ids = [g.graph_id for g in graphs]
    if len(set(ids)) != len(ids):
        raise GraphError(f"duplicate graph ids: {sorted({i for i in ids if ids.count(i) > 1})}")
    with atomic_directory(directory) as tmp:
        for g in graphs:
            (tmp / f"{g.graph_id}.json").write_text(dumps_json(g.to_dict()), encoding="utf-8")


def read_graphs(directory: str | Path) -> list[KnowledgeGraph]:
    """Every ``*.json`` graph of ``directory``, sorted by graph id."""
    directory = Path(directory)
    if not directory.is_dir():
        raise GraphError(f"{directory}: no such graph directory (run the stage that writes it)")
    graphs = [KnowledgeGraph.load(p) for p in sorted(directory.glob("*.json"))]
    return sorted(graphs, key=lambda g: g.graph_id)

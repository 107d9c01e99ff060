"""Tabular exports of graphs (Parquet) and per-product summaries (stage metrics)."""

from __future__ import annotations

import io
from pathlib import Path

import pyarrow as pa
import pyarrow.parquet as pq

from pipeline.graphs.document import AssemblyDocument
from pipeline.graphs.graph import KnowledgeGraph
from pipeline.io import atomic_write_bytes

TRIPLES_SCHEMA = pa.schema([
    ("graph_id", pa.string()), ("product", pa.string()),
    ("head", pa.string()), ("relation", pa.string()), ("tail", pa.string()),
    ("head_type", pa.string()), ("tail_type", pa.string()),
])


def write_triples_parquet(graphs: list[KnowledgeGraph], path: str | Path) -> None:
    """One row per triple of every graph, columns of :data:`TRIPLES_SCHEMA` (atomic write)."""
    rows = [(g.graph_id, g.product, h, r, t, g.entity_types[h], g.entity_types[t])
            for g in graphs for h, r, t in g.triples]
    columns = list(zip(*rows)) if rows else [[] for _ in TRIPLES_SCHEMA]
    table = pa.Table.from_arrays([pa.array(c, pa.string()) for c in columns], schema=TRIPLES_SCHEMA)
    buf = io.BytesIO()
    pq.write_table(table, buf, compression="zstd")
    atomic_write_bytes(path, buf.getvalue())


def corpus_summary(documents: list[AssemblyDocument], graphs: list[KnowledgeGraph]) -> dict[str, object]:
    """Corpus-level counts for the ingest metrics (distinct objects, graspable per family)."""
    families: dict[str, set[str]] = {}
    objects: set[str] = set()
    for doc in documents:
        declared = {**doc.parts, **doc.tools}
        objects |= set(declared)
        families.setdefault(doc.family, set()).update(n for n, t in declared.items() if t == "graspable")
    return {
        "products": len(graphs),
        "triples": sum(len(g.triples) for g in graphs),
        "distinct_parts_and_tools": len(objects),
        "graspable_per_family": {f: len(s) for f, s in sorted(families.items())},
    }


def product_summary(doc: AssemblyDocument, graph: KnowledgeGraph) -> dict[str, object]:
    objects = {**doc.parts, **doc.tools}
    return {
        "family": doc.family,
        "steps": len(graph.steps()),
        "operations": len(graph.all_operations()),
        "triples": len(graph.triples),
        "entities": len(graph.entities),
        "parts": len(doc.parts),
        "tools": len(doc.tools),
        "graspable": sum(t == "graspable" for t in objects.values()),
    }

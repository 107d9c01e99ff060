"""The knowledge a text baseline may read, as chunks that know which graph entities they
mention, and where.

  triples    one chunk a triple, ``(h, r, t)``, with the entity ids written as they are
  document   one chunk a non-empty line of the product's process sheet; table rows are
             prefixed with their section heading ("## Step 2 — Fit the seat | 2.1 | insert
             | ..."), so each row knows its step

A mention is a character span ``(start, end, entity)``. In a document an entity is
mentioned by its id or its name (``Spring_Seat`` / "Spring Seat", case-insensitive, whole
words, longest match first), a step by "Step N" and an operation by the "i.j" that opens
its table row. The text baselines' pointer decoder chooses among the mentioned entities,
so a mention is what makes an entity answerable.

A subgraph's document is its product's sheet without the sections of steps the subgraph
lacks; random graphs have no document.
"""

from __future__ import annotations

import re
from dataclasses import dataclass

from pipeline.graphs import schema
from pipeline.graphs.graph import KnowledgeGraph, Triple

Mention = tuple[int, int, str]          # (start, end, entity): text[start:end] names entity


@dataclass(frozen=True)
class Chunk:
    text: str
    mentions: tuple[Mention, ...]       # in text order

    @property
    def entities(self) -> set[str]:
        return {m[2] for m in self.mentions}


def triple_chunk(triple: Triple) -> Chunk:
    h, r, t = triple
    text = f"({h}, {r}, {t})"
    tail = len(text) - 1 - len(t)
    return Chunk(text, ((1, 1 + len(h), h), (tail, tail + len(t), t)))


def triple_chunks(graph: KnowledgeGraph) -> list[Chunk]:
    return [triple_chunk(t) for t in graph.triples]


class _NameFinder:
    """Whole-word, case-insensitive mentions of a graph's entities by id or name."""

    def __init__(self, graph: KnowledgeGraph):
        forms: dict[str, str] = {}
        for e in graph.entities:
            for form in (e.lower(), schema.id_to_name(e).lower()):
                forms.setdefault(form, e)
        self.forms = forms
        alternatives = "|".join(re.escape(f) for f in sorted(forms, key=len, reverse=True))
        self.pattern = re.compile(rf"(?<![\w])(?:{alternatives})(?![\w])", re.IGNORECASE)

    def __call__(self, text: str, offset: int = 0) -> list[Mention]:
        return [(offset + m.start(), offset + m.end(), self.forms[m.group(0).lower()])
                for m in self.pattern.finditer(text)]


_STEP = re.compile(r"\bStep\s+(\d+)", re.IGNORECASE)
_ROW = re.compile(r"\|\s*(\d+)\.(\d+)\s*\|")


def document_chunks(text: str, graph: KnowledgeGraph) -> list[Chunk]:
    """``graph``'s part of a process sheet as chunks with their mentions (see module doc)."""
    find = _NameFinder(graph)
    entities = set(graph.entities)
    chunks: list[Chunk] = []
    heading, step_included = "", True
    for line in text.splitlines():
        line = line.strip()
        if not line or set(line) <= set("|-: "):
            continue
        if line.startswith("#"):
            heading = line
            match = re.match(r"#+\s*Step\s+(\d+)", line)
            step_included = match is None or schema.step_id(graph.product, int(match.group(1))) in entities
        if not step_included:
            continue
        prefix = f"{heading} " if line.startswith("|") and heading else ""
        chunk = prefix + line
        mentions = find(chunk)
        for m in _STEP.finditer(chunk):
            mentions.append((m.start(), m.end(), schema.step_id(graph.product, int(m.group(1)))))
        row = _ROW.match(line)
        if row:
            mentions.append((len(prefix) + row.start(1), len(prefix) + row.end(2),
                             schema.operation_id(graph.product, int(row.group(1)), int(row.group(2)))))
        chunks.append(Chunk(chunk, tuple(sorted(m for m in mentions if m[2] in entities))))
    return chunks

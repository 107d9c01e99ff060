"""Choosing the knowledge a text baseline may show under a token budget.

A whole product's triples run to thousands of tokens, past a small backbone's window, so
the text baselines retrieve, as a practitioner would. Each candidate (a triple, or a
chunk of the document) is ranked by

  1. graph distance: the fewest hops from the question's linked entities
     (:class:`~pipeline.alignment.linking.EntityLinker`) to any entity the candidate names
     (candidates naming no linked entity's neighbourhood come last);
  2. lexical overlap: how many of the question's words (lower-cased, ids split at ``_``)
     the candidate contains;
  3. the candidate's position in its source (stable order).

Candidates are taken in rank order while their tokens fit ``budget``, and shown in source
order. :class:`Retrieved` records whether anything was left out (the truncation rate is
the share of questions with ``truncated``).
"""

from __future__ import annotations

import re
from collections.abc import Callable
from dataclasses import dataclass

from pipeline.alignment.context import hop_distances
from pipeline.baselines.prompts import triple_text
from pipeline.graphs import schema
from pipeline.graphs.graph import KnowledgeGraph

_FAR = 1_000


def words(text: str) -> set[str]:
    return set(re.findall(r"[a-z0-9]+", text.lower().replace("_", " ")))


@dataclass(frozen=True)
class Retrieved:
    indices: list[int]          # chosen candidates, source order
    truncated: bool             # some candidate did not fit
    tokens: int                 # tokens of the chosen candidates


def retrieve(candidates: list[str], names: list[set[str]], graph: KnowledgeGraph, anchors: list[str],
             question: str, budget: int, count_tokens: Callable[[str], int]) -> Retrieved:
    """Pick candidates (texts; ``names[i]``: the graph entities candidate i mentions)."""
    dist = hop_distances(graph, anchors) if anchors else {}
    asked = words(question)

    def rank(i: int) -> tuple[int, int, int]:
        hops = min((dist.get(n, _FAR) for n in names[i]), default=_FAR)
        return hops, -len(asked & words(candidates[i])), i

    chosen, used = [], 0
    for i in sorted(range(len(candidates)), key=rank):
        cost = count_tokens(candidates[i])
        if used + cost <= budget:
            chosen.append(i)
            used += cost
    return Retrieved(sorted(chosen), len(chosen) < len(candidates), used)


def triple_candidates(graph: KnowledgeGraph) -> tuple[list[str], list[set[str]]]:
    """The graph's triples as retrieval candidates (text, named entities)."""
    return [triple_text(t) for t in graph.triples], [{t[0], t[2]} for t in graph.triples]


def document_chunks(text: str, graph: KnowledgeGraph) -> tuple[list[str], list[set[str]]]:
    """A process sheet cut into retrieval chunks: one a non-empty line, table rows prefixed
    with their section heading ("## Step 2 — Fit the seat | 2.1 | insert | ..."), with the
    graph entities each chunk names: by name or id (case-insensitive), plus the step of a
    "Step N" section and the operation of an "| i.j |" row."""
    forms = {e: {e.lower(), schema.id_to_name(e).lower()} for e in graph.entities}
    chunks, names, heading, step = [], [], "", None
    for line in text.splitlines():
        line = line.strip()
        if not line or set(line) <= set("|-: "):
            continue
        named: set[str] = set()
        if line.startswith("#"):
            heading = line
            match = re.search(r"\bStep\s+(\d+)", line)
            step = int(match.group(1)) if match else None
            chunk = line
        else:
            chunk = f"{heading} {line}" if line.startswith("|") and heading else line
            row = re.match(r"\|\s*(\d+)\.(\d+)\s*\|", line)
            if row:
                named.add(schema.operation_id(graph.product, int(row.group(1)), int(row.group(2))))
        if step is not None:
            named.add(schema.step_id(graph.product, step))
        low = chunk.lower()
        chunks.append(chunk)
        names.append({e for e, fs in forms.items() if any(f in low for f in fs)} | (named & set(graph.entities)))
    return chunks, names

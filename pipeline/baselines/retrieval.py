"""Choosing the knowledge a text baseline may show under a token budget.

A whole product's triples run to thousands of tokens, past a small backbone's window, so
the text baselines retrieve, as a practitioner would. Each chunk
(:mod:`pipeline.baselines.knowledge`: a triple, or a line of the document) is ranked by

  1. graph distance: the fewest hops from the question's linked entities
     (:class:`~pipeline.alignment.linking.EntityLinker`) to any entity the chunk mentions
     (chunks mentioning nothing reachable from them come last);
  2. lexical overlap: how many of the question's words (lower-cased, ids split at ``_``)
     the chunk contains;
  3. the chunk's position in its source (stable order).

Chunks are taken in rank order while their tokens fit ``budget``, and shown in source
order. :class:`Retrieved` records whether anything was left out (the truncation rate is
the share of questions with ``truncated``).
"""

from __future__ import annotations

import re
from collections.abc import Callable
from dataclasses import dataclass

from pipeline.alignment.context import hop_distances
from pipeline.baselines.knowledge import Chunk
from pipeline.graphs.graph import KnowledgeGraph

_FAR = 1_000


def words(text: str) -> set[str]:
    return set(re.findall(r"[a-z0-9]+", text.lower().replace("_", " ")))


@dataclass(frozen=True)
class Retrieved:
    indices: list[int]          # chosen chunks, source order
    truncated: bool             # some chunk did not fit
    tokens: int                 # tokens of the chosen chunks


def retrieve(chunks: list[Chunk], graph: KnowledgeGraph, anchors: list[str], question: str, budget: int,
             count_tokens: Callable[[str], int]) -> Retrieved:
    """Pick chunks by the ranking above while their ``count_tokens`` fit ``budget``."""
    dist = hop_distances(graph, anchors) if anchors else {}
    asked = words(question)

    def rank(i: int) -> tuple[int, int, int]:
        hops = min((dist.get(n, _FAR) for n in chunks[i].entities), default=_FAR)
        return hops, -len(asked & words(chunks[i].text)), i

    chosen, used = [], 0
    for i in sorted(range(len(chunks)), key=rank):
        cost = count_tokens(chunks[i].text)
        if used + cost <= budget:
            chosen.append(i)
            used += cost
    return Retrieved(sorted(chosen), len(chosen) < len(chunks), used)

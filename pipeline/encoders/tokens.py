"""Graph tokens: a graph's E_structural and E_semantic matrices (DESIGN.md, "Graph tokens").

For a graph with m entities and relations, both matrices are m x d, row i describing the
i-th name of the graph in dictionary order (:meth:`Dictionary.graph_tokens`). This is the
one place that lays tokens out; training and inference both call it.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import torch

from pipeline.encoders.vocabulary import Dictionary
from pipeline.errors import GraphError
from pipeline.graphs.graph import KnowledgeGraph


@dataclass(frozen=True)
class GraphTokens:
    names: list[str]           # m token names, dictionary order
    structural: torch.Tensor   # [m, d_structural]
    semantic: torch.Tensor     # [m, d_semantic]


class VectorLookup:
    """Name -> vector over a (names, [n, d]) pair, without copying rows."""

    def __init__(self, names: list[str], vectors: torch.Tensor):
        self.index = {n: i for i, n in enumerate(names)}
        self.vectors = vectors

    def rows(self, names: list[str], extra: Mapping[str, torch.Tensor] | None = None,
             what: str = "vectors") -> torch.Tensor:
        missing = [n for n in names if n not in self.index and not (extra and n in extra)]
        if missing:
            raise GraphError(f"no {what} for {len(missing)} name(s), e.g. {missing[:3]}")
        return torch.stack([self.vectors[self.index[n]] if n in self.index else extra[n] for n in names])


def graph_tokens(graph: KnowledgeGraph, dictionary: Dictionary, structural: VectorLookup,
                 semantic: VectorLookup, extra_semantic: Mapping[str, torch.Tensor] | None = None) -> GraphTokens:
    """E_structural and E_semantic of ``graph`` in dictionary order.

    ``structural`` covers the graph's entities and relations (its structural-embedding file
    or :func:`~pipeline.encoders.link_prediction.embed_graph`); ``semantic`` the dictionary,
    with ``extra_semantic`` for names the dictionary has not seen (a new graph).
    """
    names = dictionary.graph_tokens(graph)
    return GraphTokens(names, structural.rows(names, what="structural embedding"),
                       semantic.rows(names, extra_semantic, what="semantic embedding"))

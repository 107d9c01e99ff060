"""Training subgraphs: contiguous runs of one product's steps (the paper's 12 -> 148 graphs).

A subgraph keeps the product node, the chosen steps with all their operations, every
entity those operations touch and the types of its parts and tools, so every question
asked about it is answerable from it alone. Entity ids are the product's own.
"""

from __future__ import annotations

import random

from pipeline.errors import ConfigError
from pipeline.graphs.graph import KnowledgeGraph


def subgraph_id(product: str, first: int, last: int) -> str:
    return f"{product}__steps{first}-{last}"


def step_run(graph: KnowledgeGraph, first: int, last: int) -> KnowledgeGraph:
    """The subgraph of steps ``first..last`` (1-based positions in process order)."""
    steps = graph.steps()[first - 1:last]
    if not steps or first < 1 or last > len(graph.steps()) or first > last:
        raise ConfigError(f"{graph.graph_id}: no steps {first}..{last} (it has {len(graph.steps())})")
    keep_heads = set(steps) | {op for s in steps for op in graph.operations(s)}
    triples = []
    for h, r, t in graph.triples:
        if h == graph.product and r == "has_step":
            keep = t in keep_heads
        elif r == "next":
            keep = h in keep_heads and t in keep_heads
        else:
            keep = h in keep_heads
        if keep:
            triples.append((h, r, t))
    touched = {t for _, _, t in triples}
    triples += [(h, r, t) for h, r, t in graph.triples if r == "hastype" and h in touched]
    types = {e: graph.entity_types[e] for tr in triples for e in (tr[0], tr[2])}
    return KnowledgeGraph.build(graph.product, triples, types,
                                graph_id=subgraph_id(graph.product, first, last))


def sample_subgraphs(graphs: list[KnowledgeGraph], count: int, min_steps: int, max_steps: int,
                     seed: int) -> list[KnowledgeGraph]:
    """``count`` distinct step runs across ``graphs`` (never a whole graph), seeded.

    Runs are drawn uniformly without replacement from every run of ``min_steps`` to
    ``max_steps`` steps of every graph. Raises :class:`ConfigError` if fewer than ``count``
    distinct runs exist.
    """
    if min_steps < 1 or max_steps < min_steps:
        raise ConfigError(f"split: need 1 <= min_steps <= max_steps, got {min_steps}..{max_steps}")
    candidates = sorted({
        (g.graph_id, first, first + length - 1)
        for g in graphs
        for length in range(min_steps, min(max_steps, len(g.steps()) - 1) + 1)
        for first in range(1, len(g.steps()) - length + 2)
    })
    if count > len(candidates):
        raise ConfigError(f"split: asked for {count} subgraphs, but only {len(candidates)} distinct "
                          f"runs of {min_steps}..{max_steps} steps exist")
    by_id = {g.graph_id: g for g in graphs}
    chosen = random.Random(seed).sample(candidates, count)
    return [step_run(by_id[gid], a, b) for gid, a, b in chosen]

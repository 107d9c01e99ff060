"""The name dictionary and the graph-token layout (DESIGN.md, "Graph tokens").

All entity and relation names of all graphs, in one fixed order drawn at random with the
pipeline seed, saved as ``data/embeddings/semantic/dictionary.json`` so that training and inference
lay out tokens identically. A graph's tokens are its own entities and relations in
dictionary order (an unordered representation of the whole graph). Names the dictionary
has never seen (a new product at inference) follow the known ones, ordered by a seeded
hash, so their order is fixed too.
"""

from __future__ import annotations

import hashlib
import json
import random
from collections.abc import Iterable
from pathlib import Path

from pipeline.errors import GraphError
from pipeline.graphs import schema
from pipeline.graphs.graph import KnowledgeGraph
from pipeline.io import atomic_write_json

RELATION_NAMES = tuple(schema.RELATIONS)   # fixed relation vocabulary (index = relation id)


class Dictionary:
    """Ordered name dictionary. ``index[name]`` is a name's position."""

    def __init__(self, names: list[str], seed: int):
        self.names = list(names)
        self.seed = seed
        self.index = {n: i for i, n in enumerate(self.names)}

    @classmethod
    def build(cls, graphs: Iterable[KnowledgeGraph], seed: int) -> "Dictionary":
        names = sorted({n for g in graphs for n in (*g.entities, *g.relations)} | set(RELATION_NAMES))
        random.Random(f"{seed}/dictionary").shuffle(names)
        return cls(names, seed)

    def order(self, names: Iterable[str]) -> list[str]:
        """``names`` in token order: known names by index, then unknown ones by seeded hash."""
        names = list(dict.fromkeys(names))
        known = sorted((n for n in names if n in self.index), key=self.index.__getitem__)
        unknown = sorted((n for n in names if n not in self.index),
                         key=lambda n: hashlib.sha256(f"{self.seed}/{n}".encode()).hexdigest())
        return known + unknown

    def graph_tokens(self, graph: KnowledgeGraph) -> list[str]:
        """The token names of ``graph``: its entities and relations in token order."""
        return self.order([*graph.entities, *graph.relations])

    def save(self, path: str | Path) -> None:
        atomic_write_json(path, {"seed": self.seed, "names": self.names})

    @classmethod
    def load(cls, path: str | Path) -> "Dictionary":
        try:
            data = json.loads(Path(path).read_text(encoding="utf-8"))
            return cls(data["names"], int(data["seed"]))
        except (OSError, ValueError, KeyError, TypeError) as e:
            raise GraphError(f"{path}: not a name dictionary ({e}); run the text_encoder stage") from None

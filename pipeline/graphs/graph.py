"""An assembly knowledge graph: typed entities plus (head, relation, tail) triples.

The interchange file of DESIGN.md::

    {"product": "CV01S", "graph_id": "CV01S",             # graph_id optional (= product)
     "entities": [{"id": "CV01S", "type": "product"}, ...],   # optional, else inferred
     "triples": [["CV01S_Operation1_1", "acts_on", "Spring_Seat"], ...]}

Graphs are immutable after construction; the query helpers return entities in the order
the process defines (steps and operations by number, objects by triple order).
"""

from __future__ import annotations

import json
from collections import defaultdict
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path
from typing import Any

from pipeline.errors import GraphError
from pipeline.graphs import schema

Triple = tuple[str, str, str]


@dataclass(frozen=True)
class KnowledgeGraph:
    """One product's graph (or a subgraph / random graph of one).

    Attributes:
        graph_id: unique id of this graph (a product id, or e.g. ``CV01S__steps2-4``).
        product: the product entity id this graph describes.
        triples: (head, relation, tail) in a stable order.
        entity_types: entity id -> one of :data:`schema.ENTITY_TYPES`.
    """

    graph_id: str
    product: str
    triples: tuple[Triple, ...]
    entity_types: dict[str, str] = field(hash=False)

    # ---- construction -------------------------------------------------------------
    @classmethod
    def build(cls, product: str, triples: list[Triple], entity_types: dict[str, str] | None = None,
              graph_id: str | None = None) -> "KnowledgeGraph":
        """Make a graph, inferring missing entity types, and validate it against the schema."""
        triples = [tuple(t) for t in triples]
        types = dict(infer_entity_types(product, triples))
        if entity_types:
            types.update(entity_types)
        g = cls(graph_id or product, product, tuple(dict.fromkeys(triples)), types)
        g.validate()
        return g

    def validate(self) -> None:
        """Raise :class:`GraphError` on any violation of the schema of DESIGN.md."""
        if self.entity_types.get(self.product) != "product":
            raise GraphError(f"graph {self.graph_id}: product {self.product!r} is not a product entity")
        for h, r, t in self.triples:
            if r not in schema.RELATIONS:
                raise GraphError(f"graph {self.graph_id}: unknown relation {r!r} in {(h, r, t)}")
            heads, tails = schema.RELATIONS[r]
            ht, tt = self.entity_types.get(h), self.entity_types.get(t)
            if ht not in heads or tt not in tails:
                raise GraphError(
                    f"graph {self.graph_id}: {(h, r, t)} joins a {ht} to a {tt}; "
                    f"{r} must join {'/'.join(sorted(heads))} -> {'/'.join(sorted(tails))}")
            if r == "next" and ht != tt:
                raise GraphError(f"graph {self.graph_id}: next must join two {ht}s: {(h, r, t)}")
        for entity, etype in self.entity_types.items():
            if etype not in schema.ENTITY_TYPES:
                raise GraphError(f"graph {self.graph_id}: entity {entity!r} has unknown type {etype!r}")
        for op in self.entities_of_type("operation"):
            if not self.tails(op, "hasaction"):
                raise GraphError(f"graph {self.graph_id}: operation {op} has no action")
            if not self.tails(op, "acts_on"):
                raise GraphError(f"graph {self.graph_id}: operation {op} acts on nothing")

    # ---- indexes ------------------------------------------------------------------
    @cached_property
    def _out(self) -> dict[tuple[str, str], list[str]]:
        index: dict[tuple[str, str], list[str]] = defaultdict(list)
        for h, r, t in self.triples:
            index[(h, r)].append(t)
        return index

    @cached_property
    def _in(self) -> dict[tuple[str, str], list[str]]:
        index: dict[tuple[str, str], list[str]] = defaultdict(list)
        for h, r, t in self.triples:
            index[(t, r)].append(h)
        return index

    @cached_property
    def entities(self) -> tuple[str, ...]:
        """All entities in first-appearance order (product first)."""
        seen = dict.fromkeys([self.product])
        for h, _, t in self.triples:
            seen.setdefault(h)
            seen.setdefault(t)
        return tuple(seen)

    @cached_property
    def relations(self) -> tuple[str, ...]:
        return tuple(dict.fromkeys(r for _, r, _ in self.triples))

    # ---- queries ------------------------------------------------------------------
    def tails(self, head: str, relation: str) -> list[str]:
        return list(self._out.get((head, relation), ()))

    def heads(self, tail: str, relation: str) -> list[str]:
        return list(self._in.get((tail, relation), ()))

    def entities_of_type(self, etype: str) -> list[str]:
        return [e for e in self.entities if self.entity_types.get(e) == etype]

    def steps(self) -> list[str]:
        """The product's steps in process order (by step number)."""
        return sorted(self.tails(self.product, "has_step"), key=_step_key)

    def operations(self, step: str) -> list[str]:
        """A step's operations in process order (by operation number)."""
        return sorted(self.tails(step, "has_operation"), key=_operation_key)

    def all_operations(self) -> list[str]:
        return [op for s in self.steps() for op in self.operations(s)]

    # ---- interchange ----------------------------------------------------------------
    def to_dict(self) -> dict[str, Any]:
        return {
            "product": self.product,
            "graph_id": self.graph_id,
            "entities": [{"id": e, "type": self.entity_types[e]} for e in self.entities],
            "triples": [list(t) for t in self.triples],
        }

    @classmethod
    def from_dict(cls, data: Any, source: str = "<graph>") -> "KnowledgeGraph":
        """Parse the interchange format; :class:`GraphError` (naming ``source``) if malformed."""
        if not isinstance(data, dict):
            raise GraphError(f"{source}: expected a JSON object with 'product' and 'triples'")
        product, triples = data.get("product"), data.get("triples")
        if not isinstance(product, str) or not product:
            raise GraphError(f"{source}: 'product' must be a non-empty string")
        if not isinstance(triples, list) or not triples:
            raise GraphError(f"{source}: 'triples' must be a non-empty list of [head, relation, tail]")
        for i, t in enumerate(triples):
            if not (isinstance(t, list | tuple) and len(t) == 3 and all(isinstance(x, str) and x for x in t)):
                raise GraphError(f"{source}: triples[{i}] must be [head, relation, tail] strings, got {t!r}")
        types = None
        if "entities" in data:
            ents = data["entities"]
            if not isinstance(ents, list) or not all(
                    isinstance(e, dict) and isinstance(e.get("id"), str) and isinstance(e.get("type"), str)
                    for e in ents):
                raise GraphError(f"{source}: 'entities' must be a list of {{\"id\", \"type\"}} objects")
            types = {e["id"]: e["type"] for e in ents}
        graph_id = data.get("graph_id", product)
        try:
            return cls.build(product, [tuple(t) for t in triples], types, graph_id=str(graph_id))
        except GraphError as e:
            raise GraphError(f"{source}: {e}") from None

    @classmethod
    def load(cls, path: str | Path) -> "KnowledgeGraph":
        return cls.from_dict(read_graph_json(path), source=str(path))


def read_graph_json(path: str | Path) -> Any:
    """The parsed JSON of a graph file; :class:`GraphError` (one line) if missing or not JSON."""
    path = Path(path)
    try:
        return json.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise GraphError(f"{path}: no such graph file") from None
    except (UnicodeDecodeError, json.JSONDecodeError) as e:
        raise GraphError(f"{path}: not a valid UTF-8 JSON file ({e})") from None


def _step_key(entity: str) -> tuple[int, str]:
    parsed = schema.parse_step_id(entity)
    return (parsed[1] if parsed else 1 << 30, entity)


def _operation_key(entity: str) -> tuple[int, int, str]:
    parsed = schema.parse_operation_id(entity)
    return (parsed[1], parsed[2], entity) if parsed else (1 << 30, 1 << 30, entity)


def infer_entity_types(product: str, triples: list[Triple]) -> dict[str, str]:
    """Entity types from ids and relations, for interchange files without ``entities``.

    Ids decide steps and operations; relation slots decide the rest (``uses_tool`` tails are
    tools, ``at`` tails workspaces, ...). ``acts_on``/``acts_to`` tails stay parts unless
    another relation marks them as tools or workspaces.
    """
    types: dict[str, str] = {product: "product"}
    weak: dict[str, str] = {}
    strong_slot = {("hasaction", 1): "action", ("uses_tool", 1): "tool", ("uses_part", 1): "part",
                   ("at", 1): "workspace", ("hastype", 1): "type", ("hasdetail", 1): "detail",
                   ("has_step", 1): "step", ("has_operation", 1): "operation",
                   ("has_step", 0): "product", ("has_operation", 0): "step"}
    for h, r, t in triples:
        for entity, pos in ((h, 0), (t, 1)):
            if entity in types:
                continue
            if schema.parse_operation_id(entity):
                types[entity] = "operation"
            elif schema.parse_step_id(entity):
                types[entity] = "step"
            elif (r, pos) in strong_slot:
                types[entity] = strong_slot[(r, pos)]
            elif (r, pos) in {("acts_on", 1), ("acts_to", 1)}:
                weak.setdefault(entity, "part")
            elif pos == 0 and r in {"hasaction", "acts_on", "acts_to", "uses_tool", "uses_part", "at"}:
                types[entity] = "operation"
            elif pos == 0 and r == "hastype":
                weak.setdefault(entity, "part")
    for entity, etype in weak.items():
        types.setdefault(entity, etype)
    return types


OPERATION_ATTRIBUTES = ("hasaction", "acts_on", "acts_to", "uses_tool", "uses_part", "at", "hasdetail")


class GraphBuilder:
    """Builds a product graph step by step, numbering ids and adding the order relations.

    ``has_step``, ``has_operation``, ``next`` (consecutive steps; consecutive operations of
    a step) and ``hastype`` (for every part or tool used, from ``object_types``) are added by
    the builder; callers give only each step's title and each operation's attributes.
    """

    def __init__(self, product: str, object_types: dict[str, str] | None = None):
        self.product = product
        self.object_types = object_types or {}   # part/tool id -> its ``hastype`` tail
        self.types: dict[str, str] = {product: "product"}
        self.triples: list[Triple] = []
        self._steps: list[str] = []
        self._ops: dict[str, list[str]] = {}

    def _add(self, h: str, r: str, t: str, t_type: str) -> None:
        known = self.types.setdefault(t, t_type)
        if known != t_type:
            raise GraphError(f"entity {t!r} would be both a {known} and a {t_type}")
        self.triples.append((h, r, t))

    def add_step(self, detail: str | None = None, number: int | None = None) -> str:
        """Append a step (numbered next unless ``number`` is given); returns its id."""
        sid = schema.step_id(self.product, number if number is not None else len(self._steps) + 1)
        self._add(self.product, "has_step", sid, "step")
        if self._steps:
            self.triples.append((self._steps[-1], "next", sid))
        self._steps.append(sid)
        self._ops[sid] = []
        if detail:
            self._add(sid, "hasdetail", detail, "detail")
        return sid

    def add_operation(self, step: str, attributes: list[tuple[str, str, str]], number: int | None = None) -> str:
        """Append an operation to ``step``; ``attributes`` are (relation, tail, tail type)."""
        _, step_no = schema.parse_step_id(step)
        ops = self._ops[step]
        oid = schema.operation_id(self.product, step_no, number if number is not None else len(ops) + 1)
        self._add(step, "has_operation", oid, "operation")
        if ops:
            self.triples.append((ops[-1], "next", oid))
        ops.append(oid)
        for relation, tail, tail_type in attributes:
            if relation not in OPERATION_ATTRIBUTES:
                raise GraphError(f"{relation!r} is not an operation attribute")
            self._add(oid, relation, tail, tail_type)
        return oid

    def build(self, graph_id: str | None = None) -> KnowledgeGraph:
        used = dict.fromkeys(t for _, _, t in self.triples if self.types.get(t) in ("part", "tool"))
        for obj in used:
            if obj in self.object_types:
                self._add(obj, "hastype", self.object_types[obj], "type")
        return KnowledgeGraph.build(self.product, self.triples, self.types, graph_id=graph_id)


def operation_attributes(graph: KnowledgeGraph, op: str) -> list[tuple[str, str, str]]:
    """An operation's attribute triples as (relation, tail, tail type), in graph order."""
    return [(r, t, graph.entity_types[t]) for h, r, t in graph.triples if h == op and r in OPERATION_ATTRIBUTES]


def object_types(graph: KnowledgeGraph) -> dict[str, str]:
    """Part/tool id -> its ``hastype`` tail."""
    return {h: t for h, r, t in graph.triples if r == "hastype"}


def step_detail(graph: KnowledgeGraph, step: str) -> str | None:
    details = graph.tails(step, "hasdetail")
    return details[0] if details else None

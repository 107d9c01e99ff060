"""Lenient loading of graphs made elsewhere (a user's interchange file for ``assemmate ask``).

The pipeline's own graphs go through the strict :meth:`KnowledgeGraph.load` (any schema
violation is an error). A graph written by another tool may carry quirks the model can
still answer over; :func:`load_user_graph` repairs or ignores each one and reports it as
one warning line ``FILE: ["head", "relation", "tail"]: problem; what was done``:

- a malformed triple or ``entities`` entry, an unknown entity type, an entity declared twice
  with different types, a product declared as something else: ignored / repaired;
- an unknown relation, a duplicate triple: the triple is ignored;
- type inference: declared types win, then step/operation ids, then ``hastype`` (an entity
  with a ``hastype`` is a part, or a tool where it is some operation's ``uses_tool``), then
  the strict inference;
- an entity in two roles (e.g. a graspable tool that is also another operation's ``at``
  place): the triple is kept when both roles are objects (part, tool, workspace), which the
  model reads as an ordinary edge; any other type clash (a part as an action, a step in
  ``acts_on``) ignores the triple;
- a dangling reference (a step the product has no ``has_step`` to, an operation no step of
  the product has): the triple naming it is ignored;
- an operation without ``acts_on`` or ``hasaction``: accepted;
- a declared entity that no triple uses: ignored.

What cannot be repaired (not JSON, no product, no triples or no steps left) is one
:class:`GraphError` line.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from pipeline.errors import GraphError
from pipeline.graphs import schema
from pipeline.graphs.graph import KnowledgeGraph, Triple, infer_entity_types, read_graph_json

OBJECT_ROLES = frozenset({"part", "tool", "workspace"})


def _show(triple: Triple) -> str:
    return json.dumps(list(triple), ensure_ascii=False)


def load_user_graph(path: str | Path) -> tuple[KnowledgeGraph, list[str]]:
    """(graph, warnings) of a user's interchange file; :class:`GraphError` if unusable."""
    return user_graph_from_dict(read_graph_json(path), str(path))


def user_graph_from_dict(data: Any, source: str = "<graph>") -> tuple[KnowledgeGraph, list[str]]:
    """The lenient counterpart of :meth:`KnowledgeGraph.from_dict` (see the module doc)."""
    warnings: list[str] = []

    def warn(message: str) -> None:
        warnings.append(f"{source}: {message}")

    if not isinstance(data, dict):
        raise GraphError(f"{source}: expected a JSON object with 'product' and 'triples'")
    product, raw = data.get("product"), data.get("triples")
    if not isinstance(product, str) or not product:
        raise GraphError(f"{source}: 'product' must be a non-empty string")
    if not isinstance(raw, list) or not raw:
        raise GraphError(f"{source}: 'triples' must be a non-empty list of [head, relation, tail]")
    graph_id = str(data.get("graph_id") or product)

    # ---- triples: well-formed, known relations, no duplicates -------------------------
    triples: list[Triple] = []
    first: dict[Triple, int] = {}
    for i, t in enumerate(raw):
        if not (isinstance(t, list | tuple) and len(t) == 3 and all(isinstance(x, str) and x for x in t)):
            warn(f"triples[{i}] {json.dumps(t, ensure_ascii=False)} is not [head, relation, tail] strings; ignored")
            continue
        triple = (t[0], t[1], t[2])
        if triple[1] not in schema.RELATIONS:
            warn(f"{_show(triple)}: unknown relation {triple[1]!r}; ignored")
        elif triple in first:
            warn(f"{_show(triple)}: duplicate of triples[{first[triple]}]; ignored")
        else:
            first[triple] = i
            triples.append(triple)

    # ---- declared types -------------------------------------------------------------
    declared: dict[str, str] = {}
    ents = data.get("entities", [])
    if not isinstance(ents, list):
        warn("'entities' is not a list of {\"id\", \"type\"} objects; ignored, types are inferred")
        ents = []
    for i, e in enumerate(ents):
        if not (isinstance(e, dict) and isinstance(e.get("id"), str) and isinstance(e.get("type"), str)):
            warn(f"entities[{i}] {json.dumps(e, ensure_ascii=False)} is not an {{\"id\", \"type\"}} object; ignored")
        elif e["type"] not in schema.ENTITY_TYPES:
            warn(f"entity {e['id']!r} has unknown type {e['type']!r}; ignored, its type is inferred")
        elif declared.setdefault(e["id"], e["type"]) != e["type"]:
            warn(f"entity {e['id']!r} is declared both a {declared[e['id']]} and a {e['type']}; "
                 f"kept as a {declared[e['id']]}")
    if declared.get(product, "product") != "product":
        warn(f"product {product!r} is declared a {declared[product]}; it is the product")
    declared[product] = "product"
    used = {x for h, _, t in triples for x in (h, t)}
    for entity, etype in declared.items():
        if entity != product and entity not in used:
            warn(f"entity {entity!r} (declared a {etype}) is in no triple; ignored")

    types = _resolve_types(product, triples, declared)

    # ---- type clashes: two object roles are kept, anything else ignored ---------------
    typed: list[Triple] = []
    for h, r, t in triples:
        heads, tails = schema.RELATIONS[r]
        ht, tt = types.get(h), types.get(t)
        if r == "next" and ht != tt:
            warn(f"{_show((h, r, t))}: next joins a {ht} to a {tt}; ignored")
            continue
        clashes = [(e, actual, allowed) for e, actual, allowed in ((h, ht, heads), (t, tt, tails))
                   if actual not in allowed]
        if not clashes:
            typed.append((h, r, t))
        elif all(actual in OBJECT_ROLES and allowed <= OBJECT_ROLES for _, actual, allowed in clashes):
            e, actual, allowed = clashes[0]
            why = f" (it has hastype {', '.join(_tails(triples, e, 'hastype'))})" \
                if _tails(triples, e, "hastype") and e not in declared else ""
            warn(f"{_show((h, r, t))}: {e} is a {actual}{why}, and {r} expects a {'/'.join(sorted(allowed))}; "
                 f"kept, {e} plays both roles")
            typed.append((h, r, t))
        else:
            warn(f"{_show((h, r, t))}: joins a {ht} to a {tt}, but {r} joins "
                 f"{'/'.join(sorted(heads))} -> {'/'.join(sorted(tails))}; ignored")

    # ---- dangling steps / operations ---------------------------------------------------
    steps = {t for h, r, t in typed if h == product and r == "has_step"}
    operations = {t for h, r, t in typed if h in steps and r == "has_operation"}
    process = {"step": steps, "operation": operations}
    kept: list[Triple] = []
    for triple in typed:
        h, r, t = triple
        dangling = next((e for e in (h, t) if types[e] in process and e not in process[types[e]]), None)
        if dangling is None:
            kept.append(triple)
        elif types[dangling] == "step":
            warn(f"{_show(triple)}: {dangling} is not a step of {product} (no has_step); ignored")
        else:
            warn(f"{_show(triple)}: {dangling} is not an operation of any step of {product} "
                 f"(no has_operation); ignored")
    if not steps:
        raise GraphError(f"{source}: no steps: the graph needs [{product!r}, 'has_step', step] triples")

    # ---- operations missing attributes: accepted ------------------------------------------
    for op in sorted(operations):
        for relation, what in (("hasaction", "no action"), ("acts_on", "nothing it acts on")):
            if not _tails(kept, op, relation):
                warn(f"operation {op} has no {relation}; accepted ({what})")

    entities = {product} | {x for h, _, t in kept for x in (h, t)}
    graph = KnowledgeGraph(graph_id, product, tuple(kept), {e: types[e] for e in entities})
    return graph, warnings


def _tails(triples: list[Triple], head: str, relation: str) -> list[str]:
    return [t for h, r, t in triples if h == head and r == relation]


def _resolve_types(product: str, triples: list[Triple], declared: dict[str, str]) -> dict[str, str]:
    """Declared types, then step/operation ids, then ``hastype`` (part, or tool where it is a
    ``uses_tool`` tail), then the strict inference."""
    types = dict(declared)
    for h, r, t in triples:
        for e in (h, t):
            if e not in types:
                if schema.parse_operation_id(e):
                    types[e] = "operation"
                elif schema.parse_step_id(e):
                    types[e] = "step"
    tools = {t for _, r, t in triples if r == "uses_tool"}
    for h, r, _ in triples:
        if r == "hastype" and h not in types:
            types[h] = "tool" if h in tools else "part"
    for e, etype in infer_entity_types(product, triples).items():
        types.setdefault(e, etype)
    return types

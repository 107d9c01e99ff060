"""Random graphs for the generalisation test (the paper's "random graphs").

Three levels, scored separately downstream:
  step         whole steps (with their operations) of the source graphs, recombined in a
               random order under a new product id;
  operation    new steps whose operations are drawn one by one from all source operations
               (each a verbatim copy of a source operation);
  combination  new steps of new operations: an operation takes the shape (which relations
               it has, and its note) of one source operation and each relation's tails from
               another, so an action meets an object, a destination and a tool it was never
               seen with (:func:`novel_share` measures how often).
Ids are renumbered for the new product; every graph is validated against the schema.
New product ids look like real ones (``QX37K``) and never equal an existing product id.
"""

from __future__ import annotations

import random
import string

from pipeline.errors import ConfigError
from pipeline.graphs.graph import GraphBuilder, KnowledgeGraph, object_types, operation_attributes, step_detail

LEVELS = ("step", "operation", "combination")
MAX_OPERATIONS = 5          # operations of a new step at the operation and combination levels
_KEPT = ("hasdetail",)      # relations a recombined operation keeps from its shape: a note describes its own operation
Attributes = list[tuple[str, str, str]]


def new_product_id(rng: random.Random, taken: set[str]) -> str:
    """A fresh id in the corpus style: two letters, two digits, one letter (``QX37K``)."""
    while True:
        pid = (rng.choice(string.ascii_uppercase) + rng.choice(string.ascii_uppercase)
               + f"{rng.randrange(100):02d}" + rng.choice(string.ascii_uppercase))
        if pid not in taken:
            taken.add(pid)
            return pid


def random_graphs(sources: list[KnowledgeGraph], level: str, count: int, min_steps: int, max_steps: int,
                  seed: int, taken_ids: set[str]) -> list[KnowledgeGraph]:
    """``count`` random graphs at ``level`` built from ``sources``; ``taken_ids`` is extended."""
    if level not in LEVELS:
        raise ConfigError(f"split: random graph level must be one of {LEVELS}, got {level!r}")
    if min_steps < 1 or max_steps < min_steps:
        raise ConfigError(f"split: need 1 <= min_steps <= max_steps, got {min_steps}..{max_steps}")
    rng = random.Random(f"{seed}/{level}")
    steps = [(g, s) for g in sources for s in g.steps()]
    ops = [(g, op) for g, s in steps for op in g.operations(s)]
    donors = donors_by_relation(ops)
    if len(steps) < max_steps:
        raise ConfigError(f"split: {len(steps)} source steps cannot fill random graphs of {max_steps} steps")
    types: dict[str, str] = {}
    for g in sources:
        types.update(object_types(g))
    out = []
    for _ in range(count):
        builder = GraphBuilder(new_product_id(rng, taken_ids), types)
        n_steps = rng.randint(min_steps, max_steps)
        if level == "step":
            for g, s in rng.sample(steps, n_steps):
                sid = builder.add_step(step_detail(g, s))
                for op in g.operations(s):
                    builder.add_operation(sid, operation_attributes(g, op))
        else:
            for _ in range(n_steps):
                g, s = rng.choice(steps)
                sid = builder.add_step(step_detail(g, s))
                for g_op, op in rng.sample(ops, rng.randint(1, min(MAX_OPERATIONS, len(ops)))):
                    attributes = operation_attributes(g_op, op)
                    builder.add_operation(sid, attributes if level == "operation"
                                          else recombine(attributes, donors, rng))
        out.append(builder.build())
    return out


def donors_by_relation(ops: list[tuple[KnowledgeGraph, str]]) -> dict[str, list[Attributes]]:
    """relation -> the tails (as attribute triples) each source operation has for it."""
    donors: dict[str, list[Attributes]] = {}
    for g, op in ops:
        by_relation: dict[str, Attributes] = {}
        for attribute in operation_attributes(g, op):
            by_relation.setdefault(attribute[0], []).append(attribute)
        for relation, attributes in by_relation.items():
            donors.setdefault(relation, []).append(attributes)
    return donors


def recombine(shape: Attributes, donors: dict[str, list[Attributes]], rng: random.Random,
              tries: int = 8) -> Attributes:
    """An operation with ``shape``'s relations, each relation's tails taken whole from a
    random source operation that has it (so a multi-valued relation stays one operation's
    list). No entity is named twice (an object is not its own destination): a donor that
    would repeat one is redrawn, after ``tries`` the shape's own tails stand in, and if they
    repeat one too the relation is left out. Action and object come first in a shape and
    never collide, so every operation keeps both."""
    out: Attributes = []
    relations = list(dict.fromkeys(r for r, _, _ in shape))
    for relation in relations:
        own = [a for a in shape if a[0] == relation]
        named = {t for _, t, _ in out}
        draws = [] if relation in _KEPT else [rng.choice(donors[relation]) for _ in range(tries)]
        fresh = [c for c in [*draws, own] if not named & {t for _, t, _ in c}]
        out += fresh[0] if fresh else []
    return out


def operation_key(graph: KnowledgeGraph, op: str) -> tuple[tuple[str, ...], ...]:
    """(actions, objects, destinations, tools) of an operation: its combination."""
    return tuple(tuple(graph.tails(op, r)) for r in ("hasaction", "acts_on", "acts_to", "uses_tool"))


def novel_share(graphs: list[KnowledgeGraph], sources: list[KnowledgeGraph]) -> float:
    """Share of the operations of ``graphs`` whose combination (:func:`operation_key`) no
    operation of ``sources`` has."""
    known = {operation_key(g, op) for g in sources for op in g.all_operations()}
    keys = [operation_key(g, op) for g in graphs for op in g.all_operations()]
    return sum(k not in known for k in keys) / max(1, len(keys))

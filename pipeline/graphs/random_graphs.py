"""Random graphs for the generalisation test (the paper's "random graphs").

Two levels, scored separately downstream:
  step       whole steps (with their operations) of the source graphs, recombined in a
             random order under a new product id;
  operation  new steps whose operations are drawn one by one from all source operations.
Ids are renumbered for the new product; every graph is validated against the schema.
New product ids look like real ones (``QX37K``) and never equal an existing product id.
"""

from __future__ import annotations

import random
import string

from pipeline.errors import ConfigError
from pipeline.graphs.graph import GraphBuilder, KnowledgeGraph, object_types, operation_attributes, step_detail

LEVELS = ("step", "operation")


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
                for g_op, op in rng.sample(ops, rng.randint(1, min(5, len(ops)))):
                    builder.add_operation(sid, operation_attributes(g_op, op))
        out.append(builder.build())
    return out

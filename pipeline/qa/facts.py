"""Answerable facts of a graph (category, anchor, slots -> answer): what a question can ask.

A fact's answer is derived from the graph alone, so every question rendered from it is
answerable from that graph (tests re-derive each answer by querying the triples).

Single-hop categories follow one relation from the anchor; multi-hop ones chain several
(the ordered objects of a step, the parts/tools of a product in assembly order, the tool
of the operation after X, where the part acted on in a step goes).
"""

from __future__ import annotations

from dataclasses import dataclass, field

from pipeline.graphs.graph import KnowledgeGraph

SINGLE_HOP = ("action", "acts_on", "acts_to", "tool", "part_used", "where", "type", "detail",
              "next_step", "next_operation", "operations_of_step", "steps_of_product")
MULTI_HOP = ("step_objects", "product_parts", "product_tools", "tool_after_operation", "destination_in_step")
CATEGORIES = SINGLE_HOP + MULTI_HOP

# Verb forms for "Where does the part <verb> in step 2 go?"
PAST_PARTICIPLE = {"place": "placed", "insert": "inserted", "push": "pushed", "press": "pressed", "fit": "fitted",
                   "screw": "screwed", "mount": "mounted", "apply": "applied", "align": "aligned",
                   "turn": "turned", "hold": "held", "seal": "sealed", "heat": "heated", "tighten": "tightened"}


@dataclass(frozen=True)
class Fact:
    """One answerable fact.

    ``anchor`` is the entity the question is about; ``slots`` fills template fields other
    than the anchor (e.g. ``{"verb": "placed"}``); ``answer`` is the ordered entity list.
    """

    category: str
    anchor: str
    answer: tuple[str, ...]
    slots: tuple[tuple[str, str], ...] = field(default=())

    @property
    def kind(self) -> str:
        return "single" if self.category in SINGLE_HOP else "multi"


def _ordered_unique(items: list[str]) -> tuple[str, ...]:
    return tuple(dict.fromkeys(items))


def step_objects(graph: KnowledgeGraph, step: str) -> tuple[str, ...]:
    """Parts and tools of a step in order: per operation acts_on, acts_to (parts), uses_part, uses_tool."""
    items = []
    for op in graph.operations(step):
        items += graph.tails(op, "acts_on")
        items += [t for t in graph.tails(op, "acts_to") if graph.entity_types[t] == "part"]
        items += graph.tails(op, "uses_part") + graph.tails(op, "uses_tool")
    return _ordered_unique(items)


def graph_facts(graph: KnowledgeGraph) -> list[Fact]:
    """Every fact of ``graph`` in a stable order."""
    facts: list[Fact] = []

    def add(category: str, anchor: str, answer: list[str] | tuple[str, ...], **slots: str) -> None:
        if answer:
            facts.append(Fact(category, anchor, tuple(answer), tuple(sorted(slots.items()))))

    steps = graph.steps()
    add("steps_of_product", graph.product, steps)
    ops_in_order = graph.all_operations()
    product_objects = [o for s in steps for o in step_objects(graph, s)]
    add("product_parts", graph.product,
        _ordered_unique([o for o in product_objects if graph.entity_types[o] == "part"]))
    add("product_tools", graph.product,
        _ordered_unique([o for o in product_objects if graph.entity_types[o] == "tool"]))
    for step in steps:
        ops = graph.operations(step)
        add("operations_of_step", step, ops)
        add("next_step", step, graph.tails(step, "next"))
        add("detail", step, graph.tails(step, "hasdetail"))
        add("step_objects", step, step_objects(graph, step))
        tools = _ordered_unique([t for op in ops for t in graph.tails(op, "uses_tool")])
        if len(tools) == 1:
            add("tool", step, tools)
        by_action: dict[str, list[str]] = {}
        for op in ops:
            if graph.tails(op, "acts_to") and all(graph.entity_types[o] == "part" for o in graph.tails(op, "acts_on")):
                for action in graph.tails(op, "hasaction"):
                    by_action.setdefault(action, []).append(op)
        for action, action_ops in by_action.items():
            if len(action_ops) == 1 and action in PAST_PARTICIPLE:
                add("destination_in_step", step, graph.tails(action_ops[0], "acts_to"), verb=PAST_PARTICIPLE[action])
    for op in ops_in_order:
        add("action", op, graph.tails(op, "hasaction"))
        add("acts_on", op, graph.tails(op, "acts_on"))
        add("acts_to", op, graph.tails(op, "acts_to"))
        add("tool", op, graph.tails(op, "uses_tool"))
        add("part_used", op, graph.tails(op, "uses_part"))
        add("where", op, graph.tails(op, "at"))
        add("detail", op, graph.tails(op, "hasdetail"))
        nxt = graph.tails(op, "next")
        add("next_operation", op, nxt)
        if nxt:
            add("tool_after_operation", op, graph.tails(nxt[0], "uses_tool"))
    for obj in graph.entities:
        if graph.entity_types[obj] in ("part", "tool"):
            add("type", obj, graph.tails(obj, "hastype"))
    return facts

"""QA datasets from graphs: seeded sampling of (fact, template, mention style).

Record fields (``data/qa/*.json``; ``input``/``output`` are the published AssemMate format)::

    input            the question
    output           the answer: entity ids joined by ", " in order
    graph_id         the graph the question is asked against
    product          its product id
    kind             "single" | "multi"
    category         one of facts.CATEGORIES
    anchor           the entity the question is about
    answer_entities  the answer as a list
    template_id      "<category>/<index>"
    template_seen    whether the template is used in training
    register         "formal" | "shop_floor": the template's register
    mention          "id" | "words": how the anchor is named
    anchor_text      the anchor's mention as it stands in the question
"""

from __future__ import annotations

import random
import string
from collections import Counter
from typing import Any

from pipeline.graphs.graph import KnowledgeGraph
from pipeline.metrics import LIST_SEPARATOR
from pipeline.qa import mentions
from pipeline.qa.facts import PAST_PARTICIPLE, Fact, graph_facts
from pipeline.qa.templates import TEMPLATES, template_ids, template_register, template_text

QARecord = dict[str, Any]

# "what gets {acted} in op 2.1?": every action's past participle
PARTICIPLE = {**PAST_PARTICIPLE, "loosen": "loosened", "cool": "cooled", "lubricate": "lubricated",
              "clean": "cleaned", "inspect": "inspected", "adjust": "adjusted", "remove": "removed",
              "test": "tested", "mark": "marked", "pack": "packed"}


def template_fields(graph: KnowledgeGraph, fact: Fact) -> dict[str, str]:
    """What a template may use besides ``{x}``: the fact's slots, and for an operation with
    one action that action as ``{action}`` ("press") and ``{acted}`` ("pressed"), the way
    people ask "what gets pressed in op 2.1?" or "which tool do I press with?"."""
    fields = dict(fact.slots)
    actions = graph.tails(fact.anchor, "hasaction") if graph.entity_types[fact.anchor] == "operation" else []
    if len(actions) == 1 and actions[0] in PARTICIPLE:
        fields.update(action=actions[0], acted=PARTICIPLE[actions[0]])
    return fields


def fits(template_id: str, fields: dict[str, str]) -> bool:
    """Whether every field of the template (besides ``{x}``) is in ``fields``."""
    names = {name for _, name, _, _ in string.Formatter().parse(template_text(template_id)) if name}
    return names - {"x"} <= fields.keys()


def render_question(graph: KnowledgeGraph, fact: Fact, template_id: str, style: str,
                    rng: random.Random) -> tuple[str, str]:
    """(question, anchor mention) for ``fact`` in ``template_id`` (which must :func:`fits` the
    fact's :func:`template_fields`) and mention ``style``."""
    mention = mentions.render(fact.anchor, graph.entity_types[fact.anchor], style, rng, graph.product)
    template = template_text(template_id)
    text = template.format(x=mention, **template_fields(graph, fact))
    if template.startswith("{x}"):      # the mention stays as written ("op 2.1 of CV01S - which tool?")
        return text, mention
    return text[0].upper() + text[1:], mention


def make_record(graph: KnowledgeGraph, fact: Fact, template_id: str, style: str, seen: set[str],
                rng: random.Random) -> QARecord:
    question, mention = render_question(graph, fact, template_id, style, rng)
    return {
        "input": question,
        "output": LIST_SEPARATOR.join(fact.answer),
        "graph_id": graph.graph_id,
        "product": graph.product,
        "kind": fact.kind,
        "category": fact.category,
        "anchor": fact.anchor,
        "answer_entities": list(fact.answer),
        "template_id": template_id,
        "template_seen": template_id in seen,
        "register": template_register(template_id),
        "mention": style,
        "anchor_text": mention,
    }


def sample_graph_questions(graph: KnowledgeGraph, n: int, allowed_templates: set[str], seen: set[str],
                           seed: int, tag: str) -> list[QARecord]:
    """Up to ``n`` distinct questions about ``graph``, balanced over categories.

    Each draw picks a category uniformly among those the graph has facts for, then a fact,
    a template among ``allowed_templates`` and a mention style. Deterministic in
    (seed, tag, graph id).
    """
    rng = random.Random(f"{seed}/{tag}/{graph.graph_id}")
    by_category: dict[str, list[Fact]] = {}
    for fact in graph_facts(graph):
        by_category.setdefault(fact.category, []).append(fact)
    templates = {c: [t for t in template_ids(c) if t in allowed_templates] for c in TEMPLATES}
    categories = [c for c in by_category if templates[c]]
    records: dict[str, QARecord] = {}
    attempts = 0
    while len(records) < n and attempts < 20 * n and categories:
        attempts += 1
        category = rng.choice(categories)
        fact = rng.choice(by_category[category])
        fields = template_fields(graph, fact)
        choices = [t for t in templates[category] if fits(t, fields)]
        if not choices:
            continue
        record = make_record(graph, fact, rng.choice(choices), rng.choice(mentions.STYLES), seen, rng)
        records.setdefault(record["input"], record)
    return list(records.values())


def exhaustive_graph_questions(graph: KnowledgeGraph, allowed_templates: set[str], seen: set[str],
                               seed: int, tag: str, cap: int | None = None) -> list[QARecord]:
    """One question for every fact of ``graph`` (a seeded sample of ``cap`` if given).

    Used for test sets: every fact is asked once, in a random template and style (a fact
    that none of ``allowed_templates`` can phrase, for want of a field, is left out).
    """
    rng = random.Random(f"{seed}/{tag}/{graph.graph_id}")
    facts = graph_facts(graph)
    if cap is not None and len(facts) > cap:
        facts = [facts[i] for i in sorted(rng.sample(range(len(facts)), cap))]
    out = []
    for fact in facts:
        fields = template_fields(graph, fact)
        choices = [t for t in template_ids(fact.category) if t in allowed_templates and fits(t, fields)]
        if not choices:     # only templates that need a field this fact lacks are allowed
            continue
        out.append(make_record(graph, fact, rng.choice(choices), rng.choice(mentions.STYLES), seen, rng))
    return out


def category_counts(records: list[QARecord]) -> dict[str, int]:
    counts = Counter(r["category"] for r in records)
    return {c: counts[c] for c in sorted(counts)}

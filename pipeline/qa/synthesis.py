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

import itertools
import random
import re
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
# the everyday verbs people use for an action ("what am I checking in op 1.1?" for inspect),
# as (base, past participle); the action's own verb is always one of the choices
SYNONYMS: dict[str, tuple[tuple[str, str], ...]] = {
    "place": (("put", "put"), ("set", "set"), ("lay", "laid"), ("position", "positioned")),
    "insert": (("slide", "slid"), ("put", "put"), ("fit", "fitted")),
    "push": (("slide", "slid"), ("press", "pressed")),
    "press": (("push", "pushed"), ("drive", "driven")),
    "fit": (("install", "installed"), ("put", "put"), ("mount", "mounted")),
    "screw": (("thread", "threaded"), ("run", "run"), ("turn", "turned")),
    "mount": (("install", "installed"), ("attach", "attached"), ("fit", "fitted")),
    "apply": (("spread", "spread"), ("smear", "smeared"), ("put", "put")),
    "align": (("line up", "lined up"), ("orient", "oriented")),
    "turn": (("rotate", "rotated"), ("twist", "twisted")),
    "hold": (("grip", "gripped"), ("keep", "kept"), ("support", "supported")),
    "seal": (("close", "closed"), ("crimp", "crimped")),
    "heat": (("warm", "warmed"),),
    "tighten": (("torque", "torqued"), ("do up", "done up")),
    "loosen": (("undo", "undone"), ("slacken", "slackened"), ("back off", "backed off")),
    "cool": (("chill", "chilled"), ("let cool", "let cool")),
    "lubricate": (("grease", "greased"), ("oil", "oiled")),
    "clean": (("wash", "washed"), ("wipe", "wiped"), ("degrease", "degreased")),
    "inspect": (("check", "checked"), ("examine", "examined"), ("look over", "looked over")),
    "adjust": (("set", "set"), ("tune", "tuned")),
    "remove": (("take off", "taken off"), ("take out", "taken out")),
    "test": (("check", "checked"), ("try", "tried")),
    "mark": (("label", "labelled"), ("tag", "tagged")),
    "pack": (("box", "boxed"), ("wrap", "wrapped")),
}
# what a note is about, from its text ("what torque for op 2.3?"): the first pattern that
# matches the note names its {topic}
NOTE_TOPICS = ((re.compile(r"N_m\b|torque", re.I), "torque"), (re.compile(r"\bbar\b"), "test pressure"),
               (re.compile(r"°C|temperature", re.I), "temperature"), (re.compile(r"grease|oil\b", re.I), "grease"),
               (re.compile(r"\bmm\b"), "measurement"))


def _verbs(action: str) -> tuple[tuple[str, str], ...]:
    return ((action, PARTICIPLE[action]), *SYNONYMS.get(action, ()))


def _named(graph: KnowledgeGraph, entity: str) -> tuple[str, ...]:
    """A part or tool as people name it beside the anchor ("the valve body"; no product)."""
    return tuple(mentions.word_forms(entity, graph.entity_types[entity])) or (entity,)


def template_fields(graph: KnowledgeGraph, fact: Fact) -> dict[str, tuple[str, ...]]:
    """What a template may use besides ``{x}``, each field with the renderings it may take
    (one is drawn a question):

    - the fact's slots (one rendering each);
    - for an operation with one action, ``{action}`` ("press", "push") and ``{acted}``
      ("pressed", "pushed"): the action's verb and its everyday synonyms, the way people ask
      "what gets pushed in op 2.1?" (:data:`SYNONYMS`);
    - for an operation with one object (``acts_on``), ``{object}`` ("the valve body"), and
      with one tool, ``{tool}`` ("the torque wrench"), unless that entity is the answer:
      "where does the valve body go in op 1.2?";
    - for a note (``detail``), ``{topic}`` when its text says what it is about (torque,
      test pressure, temperature, grease, measurement: :data:`NOTE_TOPICS`).
    """
    fields: dict[str, tuple[str, ...]] = {k: (v,) for k, v in fact.slots}
    if graph.entity_types[fact.anchor] == "operation":
        actions = graph.tails(fact.anchor, "hasaction")
        if len(actions) == 1 and actions[0] in PARTICIPLE:
            verbs = _verbs(actions[0])
            fields.update(action=tuple(b for b, _ in verbs), acted=tuple(p for _, p in verbs))
        for name, relation in (("object", "acts_on"), ("tool", "uses_tool")):
            tails = graph.tails(fact.anchor, relation)
            if len(tails) == 1 and tails[0] not in fact.answer:
                fields[name] = _named(graph, tails[0])
    if fact.category == "detail" and fact.answer:
        topic = next((t for pattern, t in NOTE_TOPICS if pattern.search(fact.answer[0])), None)
        if topic:
            fields["topic"] = (topic,)
    return fields


def fits(template_id: str, fields: dict[str, tuple[str, ...]]) -> bool:
    """Whether every field of the template (besides ``{x}``) is in ``fields``."""
    names = {name for _, name, _, _ in string.Formatter().parse(template_text(template_id)) if name}
    return names - {"x"} <= fields.keys()


def renderings(template_id: str, mention: str, fields: dict[str, tuple[str, ...]]) -> set[str]:
    """Every question ``template_id`` can render for one anchor ``mention`` and the fact's
    :func:`template_fields` (``{action}`` and ``{acted}`` in step)."""
    names = [n for _, n, _, _ in string.Formatter().parse(template_text(template_id)) if n and n != "x"]
    verbs = range(len(fields["action"])) if "action" in fields else [0]
    others = [n for n in dict.fromkeys(names) if n not in ("action", "acted")]
    out = set()
    for verb in verbs:
        for combo in itertools.product(*(fields[n] for n in others)):
            values = dict(zip(others, combo))
            if "action" in fields:
                values.update(action=fields["action"][verb], acted=fields["acted"][verb])
            out.add(template_text(template_id).format(x=mention, **values))
    return out


def render_question(graph: KnowledgeGraph, fact: Fact, template_id: str, style: str,
                    rng: random.Random) -> tuple[str, str]:
    """(question, anchor mention) for ``fact`` in ``template_id`` (which must :func:`fits` the
    fact's :func:`template_fields`) and mention ``style``."""
    mention = mentions.render(fact.anchor, graph.entity_types[fact.anchor], style, rng, graph.product)
    template = template_text(template_id)
    fields = template_fields(graph, fact)
    verb = rng.randrange(len(fields["action"])) if "action" in fields else 0    # {action} and {acted} agree
    values = {name: (choices[verb] if name in ("action", "acted") else rng.choice(choices))
              for name, choices in fields.items()}
    text = template.format(x=mention, **values)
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

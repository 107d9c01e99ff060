"""QA synthesis: every answer is derivable from its graph, templates are held out, runs are
deterministic. Answers are re-derived here by querying raw triples, independently of
pipeline.qa.facts."""

from __future__ import annotations

import math
import random
import re
from collections import defaultdict

import pytest

from pipeline.graphs.random_graphs import LEVELS, random_graphs
from pipeline.graphs.subgraphs import sample_subgraphs
from pipeline.io import dumps_json
from pipeline.qa.facts import CATEGORIES, graph_facts
from pipeline.qa.synthesis import exhaustive_graph_questions, render_question, sample_graph_questions
from pipeline.qa.templates import REGISTERS, TEMPLATES, split_templates, template_ids, template_register, template_text

PARTICIPLES = {"place": "placed", "insert": "inserted", "push": "pushed", "press": "pressed", "fit": "fitted",
               "screw": "screwed", "mount": "mounted", "apply": "applied", "align": "aligned", "turn": "turned",
               "hold": "held", "seal": "sealed", "heat": "heated", "tighten": "tightened"}


def expected_answer(triples, types, product, category, anchor, slots):
    """The answer of (category, anchor) computed straight from the triple list."""
    out = defaultdict(list)
    for h, r, t in triples:
        out[(h, r)].append(t)

    def num(e):
        return tuple(int(x) for x in re.findall(r"\d+", e.rsplit("_Step", 1)[-1].rsplit("_Operation", 1)[-1]))

    steps = sorted(out[(product, "has_step")], key=num)
    ops = lambda s: sorted(out[(s, "has_operation")], key=num)  # noqa: E731

    def objects(step):
        seq = []
        for op in ops(step):
            seq += out[(op, "acts_on")] + [t for t in out[(op, "acts_to")] if types[t] == "part"]
            seq += out[(op, "uses_part")] + out[(op, "uses_tool")]
        return list(dict.fromkeys(seq))

    simple = {"action": "hasaction", "acts_on": "acts_on", "acts_to": "acts_to", "part_used": "uses_part",
              "where": "at", "type": "hastype", "detail": "hasdetail", "next_step": "next",
              "next_operation": "next", "operations_of_step": "has_operation"}
    if category == "steps_of_product":
        return steps
    if category == "tool":
        if types[anchor] == "step":
            return list(dict.fromkeys(t for op in ops(anchor) for t in out[(op, "uses_tool")]))
        return out[(anchor, "uses_tool")]
    if category == "operations_of_step":
        return ops(anchor)
    if category in simple:
        return out[(anchor, simple[category])]
    if category == "step_objects":
        return objects(anchor)
    if category in ("product_parts", "product_tools"):
        kind = "part" if category == "product_parts" else "tool"
        return list(dict.fromkeys(o for s in steps for o in objects(s) if types[o] == kind))
    if category == "tool_after_operation":
        return out[(out[(anchor, "next")][0], "uses_tool")]
    if category == "destination_in_step":
        action = {v: a for a, v in PARTICIPLES.items()}[dict(slots)["verb"]]
        hits = [op for op in ops(anchor) if out[(op, "acts_to")] and action in out[(op, "hasaction")]
                and all(types[o] == "part" for o in out[(op, "acts_on")])]
        assert len(hits) == 1
        return out[(hits[0], "acts_to")]
    raise AssertionError(category)


def check_answerable(graph, records):
    assert records
    for r in records:
        assert r["graph_id"] == graph.graph_id
        slots = ({"verb": next(v for v in PARTICIPLES.values() if f" {v} " in r["input"])}
                 if r["category"] == "destination_in_step" else {})
        want = expected_answer(graph.triples, graph.entity_types, graph.product, r["category"], r["anchor"], slots)
        assert r["answer_entities"] == want, r
        assert r["output"] == ", ".join(want)
        assert all(e in graph.entity_types for e in r["answer_entities"])
        assert r["anchor_text"] in r["input"]


@pytest.fixture(scope="module")
def seen_held():
    return split_templates(0.25, seed=0)


def test_every_test_question_is_answerable_from_its_graph(corpus_graphs, seen_held):
    seen, held = seen_held
    for g in corpus_graphs:
        check_answerable(g, exhaustive_graph_questions(g, seen | held, seen, seed=0, tag="test"))


def test_subgraph_and_random_questions_are_answerable(corpus_graphs, seen_held):
    seen, held = seen_held
    subs = sample_subgraphs(corpus_graphs[:12], 40, 2, 5, seed=1)
    rand = [g for level in LEVELS for g in random_graphs(corpus_graphs, level, 3, 4, 8, 0, set())]
    for g in subs + rand:
        check_answerable(g, sample_graph_questions(g, 60, seen, seen, seed=0, tag="train"))


def test_categories_and_templates():
    assert len(CATEGORIES) == 17
    assert all(len(TEMPLATES[c]) >= 8 for c in CATEGORIES)


def test_template_hold_out(corpus_graphs, seen_held):
    seen, held = seen_held
    assert not seen & held
    assert len(held) / (len(seen) + len(held)) >= 0.2
    for c in CATEGORIES:  # every category keeps templates of each register on both sides
        for register in REGISTERS:
            ids = set(template_ids(c, register))
            assert ids & seen and ids & held, (c, register)
    train = [r for g in corpus_graphs[:6] for r in sample_graph_questions(g, 200, seen, seen, 0, "train")]
    assert {r["template_id"] for r in train} <= seen
    assert all(r["template_seen"] for r in train)
    test = [r for g in corpus_graphs for r in exhaustive_graph_questions(g, seen | held, seen, 0, "test")]
    unseen = [r for r in test if not r["template_seen"]]
    assert 0.1 < len(unseen) / len(test) < 0.5
    assert {r["template_id"] for r in unseen} <= held
    assert {r["register"] for r in unseen} == set(REGISTERS)


def test_the_formal_split_does_not_depend_on_the_shop_floor_templates():
    seen, held = split_templates(0.25, seed=0)
    formal = {t for c in CATEGORIES for t in template_ids(c, "formal")}
    rng, want = random.Random("0/templates"), set()
    for c in CATEGORIES:     # the split before the shop-floor register existed
        want |= set(rng.sample(template_ids(c, "formal"), math.ceil(0.25 * len(template_ids(c, "formal")))))
    assert held & formal == want


def test_a_template_that_opens_with_the_mention_keeps_it_as_written(corpus_graphs):
    graph = corpus_graphs[0]
    fact = next(f for f in graph_facts(graph) if f.category == "next_step")
    template = next(t for t in template_ids("next_step") if template_text(t).startswith("{x}"))
    question, mention = render_question(graph, fact, template, "words", random.Random(0))
    assert question.startswith(mention) and template_register(template) == "shop_floor"


def test_questions_name_entities_by_id_and_in_words(corpus_graphs, seen_held):
    seen, _ = seen_held
    records = sample_graph_questions(corpus_graphs[0], 400, seen, seen, 0, "train")
    texts = " ".join(r["input"] for r in records)
    p = corpus_graphs[0].product
    assert f"{p}_Step" in texts and f"{p}_Operation" in texts
    assert re.search(rf"step \d+ of (the )?{p}", texts)
    assert re.search(rf"(the \w+ operation of step \d+|operation \d+\.\d+) of (the )?{p}", texts)


def test_same_seed_same_bytes_other_seed_other_bytes(corpus_graphs, seen_held):
    seen, held = seen_held

    def build(seed):
        subs = sample_subgraphs(corpus_graphs[:12], 30, 2, 5, seed)
        recs = [r for g in corpus_graphs[:12] + subs for r in sample_graph_questions(g, 20, seen, seen, seed, "train")]
        return dumps_json([g.to_dict() for g in subs]) + dumps_json(recs)

    assert build(0) == build(0)
    assert build(0) != build(1)


def test_template_fields_name_the_operation_s_verb_object_and_tool_but_never_the_answer(corpus_graphs):
    from pipeline.qa.synthesis import PARTICIPLE, SYNONYMS, template_fields

    assert set(SYNONYMS) == set(PARTICIPLE)           # every action has its everyday verbs
    seen_fields = set()
    for graph in corpus_graphs[:6]:
        for fact in graph_facts(graph):
            fields = template_fields(graph, fact)
            seen_fields |= fields.keys()
            if "action" in fields:
                assert len(fields["action"]) == len(fields["acted"]) >= 2
            for name in ("object", "tool"):
                for value in fields.get(name, ()):
                    assert value not in {w for a in fact.answer for w in (a, *word_forms_of(graph, a))}
    assert {"action", "acted", "object", "tool", "topic"} <= seen_fields


def word_forms_of(graph, entity):
    from pipeline.qa.mentions import word_forms
    return word_forms(entity, graph.entity_types[entity])


def test_a_rendered_question_uses_one_verb_for_action_and_acted(corpus_graphs):
    from pipeline.qa.synthesis import renderings, template_fields

    graph = corpus_graphs[0]
    fact = next(f for f in graph_facts(graph) if f.category == "acts_to" and "object" in template_fields(graph, f))
    fields = template_fields(graph, fact)
    template = next(t for t in template_ids("acts_to")
                    if "{object}" in template_text(t) and "{acted}" in template_text(t))
    options = renderings(template, "op 1.1", fields)
    assert len(options) == len(fields["acted"]) * len(fields["object"])
    for seed in range(5):
        question, _ = render_question(graph, fact, template, "id", random.Random(seed))
        assert question[0].upper() + question[1:] in {q[0].upper() + q[1:] for q in renderings(template, fact.anchor,
                                                                                                  fields)}

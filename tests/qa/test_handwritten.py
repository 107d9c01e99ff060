"""The hand-written test set: the committed file against the corpus, and bad records."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from pipeline.params import load_params
from pipeline.qa.facts import MULTI_HOP, graph_facts
from pipeline.qa.files import QAFileError
from pipeline.qa.handwritten import answer_questions, read_handwritten

REPO = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def params():
    return load_params(REPO / "params.yaml")


@pytest.fixture(scope="module")
def graphs(corpus_graphs):
    return {g.graph_id: g for g in corpus_graphs}


def test_the_committed_set_is_about_held_out_products_only_and_answers_from_their_graphs(params, graphs):
    held_out = set(params.split.test_products)
    records = read_handwritten(REPO / params.paths.handwritten, graphs, held_out)
    assert len(records) >= 300
    assert {r["graph_id"] for r in records} == held_out           # every held-out product, never a training one
    assert sum(r["kind"] == "multi" for r in records) >= 60
    assert {r["category"] for r in records} >= set(MULTI_HOP)


def test_hand_written_questions_are_not_the_synthesis_wording(params, graphs):
    """Not the synthesis code's wording: rendering every template of a record's category with
    every mention of its anchor (the id and each word form) and every value of its other
    fields (verbs, object and tool names) meets at most 2 % of the
    hand-written questions word for word. A few plain questions ("Which station is op 2.1 of
    the PRV20F done at?") are bound to coincide with some template; a set written from the
    templates would coincide nearly everywhere."""
    from pipeline.qa.mentions import word_forms
    from pipeline.qa.synthesis import fits, renderings, template_fields
    from pipeline.qa.templates import template_ids

    records = read_handwritten(REPO / params.paths.handwritten, graphs, set(params.split.test_products))
    facts = {g: {(f.category, f.anchor, f.slots): f for f in graph_facts(graphs[g])}
             for g in params.split.test_products}
    templated = []
    for r in records:
        fact = facts[r["graph_id"]][(r["category"], r["anchor"], tuple(sorted(r["slots"].items())))]
        graph = graphs[r["graph_id"]]
        fields = template_fields(graph, fact)
        mentions = [fact.anchor, *word_forms(fact.anchor, graph.entity_types[fact.anchor], graph.product)]
        rendered = {q.lower() for t in template_ids(fact.category) if fits(t, fields) for m in mentions
                    for q in renderings(t, m, fields)}
        if r["input"].lower() in rendered:
            templated.append(r["input"])
    assert len(templated) <= 0.02 * len(records), templated


def _record(graphs, product="CV06P", category="tool"):
    fact = next(f for f in graph_facts(graphs[product]) if f.category == category)
    return answer_questions([{"input": "which tool do I need here?", "graph_id": product, "category": category,
                              "anchor": fact.anchor, "slots": dict(fact.slots)}], graphs)[0]


def test_answers_come_from_the_graph_facts(graphs):
    record = _record(graphs)
    fact = next(f for f in graph_facts(graphs["CV06P"]) if f.category == "tool")
    assert record["answer_entities"] == list(fact.answer) and record["output"] == ", ".join(fact.answer)
    assert record["kind"] == "single" and record["product"] == "CV06P"


@pytest.mark.parametrize("change, message", [
    ({"graph_id": "CV01S"}, "not a held-out product"),
    ({"category": "colour"}, "category 'colour' is not one of"),
    ({"anchor": "CV06P_Operation99_1"}, "has no tool fact about 'CV06P_Operation99_1'"),
    ({"output": "Hammer", "answer_entities": ["Hammer"]}, "is not the graph's"),
    ({"input": ""}, "'input' must be a non-empty string"),
    ({"slots": {"verb": 3}}, "'slots' must be an object of strings"),
])
def test_a_bad_record_is_one_line_naming_the_file_and_the_record(tmp_path, graphs, change, message):
    good = _record(graphs)
    path = tmp_path / "handwritten.json"
    path.write_text(json.dumps([good, {**good, "input": "another wording", **change}]))
    with pytest.raises(QAFileError, match=message) as error:
        read_handwritten(path, graphs, {"CV06P", "CR10B"})
    assert str(error.value).startswith(f"{path}: record 1") and "\n" not in str(error.value)


def test_the_same_question_twice_and_a_file_that_is_not_a_list_are_refused(tmp_path, graphs):
    good = _record(graphs)
    path = tmp_path / "handwritten.json"
    path.write_text(json.dumps([good, {**good, "input": good["input"].upper()}]))
    with pytest.raises(QAFileError, match="appears twice"):
        read_handwritten(path, graphs, {"CV06P"})
    path.write_text(json.dumps({"input": "x"}))
    with pytest.raises(QAFileError, match="non-empty JSON list"):
        read_handwritten(path, graphs, {"CV06P"})
    with pytest.raises(QAFileError, match="no such file"):
        read_handwritten(tmp_path / "missing.json", graphs, {"CV06P"})

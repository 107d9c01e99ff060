"""Entity linking: every mention form the QA templates produce links back to its anchor."""

from __future__ import annotations

import pytest

from pipeline.alignment.linking import EntityLinker
from pipeline.qa.mentions import word_forms
from pipeline.qa.synthesis import exhaustive_graph_questions
from pipeline.qa.templates import split_templates


@pytest.mark.parametrize("question,expected", [
    ("What does HTRV16M_B0A_Operation1_1 act on?", ["HTRV16M_B0A_Operation1_1"]),
    ("Which operations are included in HTRV16M_B0A_Step7?", ["HTRV16M_B0A_Step7"]),
    ("What type is Spring_Seat?", ["Spring_Seat"]),
    ("What is the next step after step 1 of the HTRV16M_B0A?", ["HTRV16M_B0A_Step1"]),
    ("What tool is used in the second operation of step 3 of HTRV16M_B0A?", ["HTRV16M_B0A_Operation3_2"]),
    ("Where is operation 3.2 of HTRV16M_B0A performed?", ["HTRV16M_B0A_Operation3_2"]),
    ("What type is the spring seat?", ["Spring_Seat"]),
    ("What type is the sprng seat?", ["Spring_Seat"]),          # fuzzy
    ("List the parts of HTRV16M_B0A in assembly order.", ["HTRV16M_B0A"]),
])
def test_published_and_worded_mentions(corpus_graphs, question, expected):
    graph = next(g for g in corpus_graphs if g.product == "HTRV16M_B0A")
    assert EntityLinker(graph).anchors(question) == expected


def test_every_word_form_links_to_its_entity(corpus_graphs):
    for graph in corpus_graphs:
        linker = EntityLinker(graph)
        for entity in graph.entities:
            etype = graph.entity_types[entity]
            for form in word_forms(entity, etype):
                assert entity in linker.anchors(f"What about {form}?"), (entity, form)


def test_generated_test_questions_link_their_anchor(corpus_graphs):
    seen, held = split_templates(0.25, 0)
    missed = total = 0
    for graph in corpus_graphs[:6]:
        linker = EntityLinker(graph)
        for r in exhaustive_graph_questions(graph, seen | held, seen, 0, "test"):
            total += 1
            missed += r["anchor"] not in linker.anchors(r["input"])
    assert missed == 0, f"{missed}/{total} anchors not linked"


def test_no_links_in_unrelated_text(corpus_graphs):
    assert EntityLinker(corpus_graphs[0]).anchors("What is the weather like today?") == []


def test_numeric_ordinals_round_trip():
    from pipeline.qa.mentions import ordinal
    assert [ordinal(n) for n in (3, 16, 21, 22, 23, 111)] == ["third", "16th", "21st", "22nd", "23rd", "111th"]

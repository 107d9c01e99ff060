"""Entity linking: every mention form the QA templates produce links back to its anchor."""

from __future__ import annotations

from pathlib import Path

import pytest

from pipeline.alignment.linking import EntityLinker
from pipeline.qa.mentions import word_forms
from pipeline.qa.synthesis import exhaustive_graph_questions
from pipeline.qa.templates import split_templates

REPO = Path(__file__).resolve().parents[2]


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
            for form in word_forms(entity, etype, graph.product):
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


@pytest.mark.parametrize("question,expected", [
    ("op 2.1 on the htrv16m b0a, what gets cleaned?", ["HTRV16M_B0A_Operation2_1"]),
    ("HTRV16M_B0A 8.5, what goes under the screw heads?", ["HTRV16M_B0A_Operation8_5"]),
    ("tool for op 6.3?", ["HTRV16M_B0A_Operation6_3"]),                  # the graph's own product
    ("Name the tool needed for HTRV16M_B0A 6.3.", ["HTRV16M_B0A_Operation6_3"]),   # a full stop after it
    ("HTRV16M B0A step 10 op 3, which tools?", ["HTRV16M_B0A_Operation10_3"]),
    ("htrv16m_b0a step 6, fourth op - what sits there?", ["HTRV16M_B0A_Operation6_4"]),
    ("the third op of step 8 on the HTRV16M B0A", ["HTRV16M_B0A_Operation8_3"]),
    ("the 9th step of the HTRV16M_B0A, op 3", ["HTRV16M_B0A_Operation9_3"]),
    ("the 9th step of the HTRV16M_B0A, op 5", ["HTRV16M_B0A_Step9"]),     # no operation 9.5: the step
    ("last op of step 1 on the HTRV16M_B0A?", ["HTRV16M_B0A_Operation1_3"]),
    ("break step three of the htrv16m_b0a down", ["HTRV16M_B0A_Step3"]),
    ("In the 10th step of the htrv16m_b0a, what is mounted?", ["HTRV16M_B0A_Step10"]),
    ("the final step on the HTRV16M B0A", ["HTRV16M_B0A_Step10"]),
    ("every part on the htrv16m-b0a", ["HTRV16M_B0A"]),
    ("torque it to 2.5 Nm in step 4", ["HTRV16M_B0A_Step4"]),               # a measure is no operation
    ("what about op 1.9?", []),                                             # the graph has no operation 1.9
])
def test_shop_floor_references(corpus_graphs, question, expected):
    graph = next(g for g in corpus_graphs if g.product == "HTRV16M_B0A")
    assert EntityLinker(graph).anchors(question) == expected


@pytest.mark.parametrize("question,expected", [
    ("after the leak and function test, what's next?", ["CV02S_Step8"]),
    ("which tool do I use when I press the valve seat?", ["CV02S_Operation4_2", "Valve_Seat"]),
    ("tightening the end plug on the cv02s - which tool?", ["CV02S_Operation7_2", "End_Plug", "CV02S"]),
    ("ops for prepping the end plug, in order?", ["End_Plug"]),        # "prep" is not "prepare": no step
    ("list the operations of the cap, mark and pack step", ["CV02S_Step9"]),
    ("which operations go into fitting the o-ring to the valve seat?", ["CV02S_Step3", "Valve_Seat"]),
    ("what type is the valve seat?", ["Valve_Seat"]),          # a name inside a title names no step
    ("what do I do with the valve body?", ["Valve_Body"]),       # five operations act on it, no action said
])
def test_a_step_or_operation_named_by_what_happens_there(corpus_graphs, question, expected):
    graph = next(g for g in corpus_graphs if g.product == "CV02S")
    assert EntityLinker(graph).anchors(question) == expected


def test_hand_written_questions_mostly_link_their_anchor(corpus_graphs):
    # the hand-written test set's references, as its writers phrased them (85/348 linked
    # before these rules, 311 with the shop-floor references, 329 with content references:
    # "the leak test step", "when I crimp the lead seal")
    from pipeline.params import load_params
    from pipeline.qa.handwritten import read_handwritten

    params = load_params(REPO / "params.yaml")
    graphs = {g.graph_id: g for g in corpus_graphs}
    records = read_handwritten(REPO / params.paths.handwritten, graphs, set(params.split.test_products))
    linkers = {gid: EntityLinker(g) for gid, g in graphs.items()}
    linked = sum(r["anchor"] in linkers[r["graph_id"]].anchors(r["input"]) for r in records)
    assert linked >= 0.92 * len(records), f"{linked}/{len(records)}"


def test_no_links_in_unrelated_text(corpus_graphs):
    assert EntityLinker(corpus_graphs[0]).anchors("What is the weather like today?") == []


def test_numeric_ordinals_round_trip():
    from pipeline.qa.mentions import ordinal
    assert [ordinal(n) for n in (3, 16, 21, 22, 23, 111)] == ["third", "16th", "21st", "22nd", "23rd", "111th"]

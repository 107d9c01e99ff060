"""The keyword rule (pipeline.baselines.keyword_rule): keywords pick the category, the linker
the anchor, the graph the answer; scored by the model's own scoring."""

from __future__ import annotations

import pytest

from pipeline.alignment.inference import score_records
from pipeline.baselines.keyword_rule import KeywordRule


@pytest.mark.parametrize("question, answer", [
    ("What tool is used in step 2 of the TX01S?", ["Hex_Key_Wrench"]),
    ("tool for op 2.1 of the TX01S?", ["Hex_Key_Wrench"]),
    ("List the parts and tools of step 2 of the TX01S in order.",
     ["Spring_Seat", "Valve_Body", "Grease", "Hex_Key_Wrench"]),
    ("What comes after step 1 of the TX01S?", ["TX01S_Step2"]),
    ("Where is the part placed in step 1 of the TX01S?", ["Workbench"]),   # the fact of the verb asked
    ("What is applied in operation 1.2 of the TX01S?", ["Grease"]),
])
def test_the_rule_answers_from_the_graph(tiny_graph, question, answer):
    assert KeywordRule(0.88).entities(tiny_graph, question) == answer


def test_no_keyword_falls_back_to_the_anchors_most_asked_fact(tiny_graph):
    # no entity linked: the product; no keyword: its steps
    assert KeywordRule(0.88).entities(tiny_graph, "Tell me something?") == ["TX01S_Step1", "TX01S_Step2"]


def test_the_rule_is_scored_like_a_model(tiny_graph):
    records = [{"input": "What tool is used in step 2 of the TX01S?", "output": "Hex_Key_Wrench",
                "graph_id": "TX01S", "kind": "single"},
               {"input": "List the operations of step 1 of the TX01S in order.",
                "output": "TX01S_Operation1_1, TX01S_Operation1_2", "graph_id": "TX01S", "kind": "multi"},
               {"input": "What tool is used in step 1 of the TX01S?", "output": "Hex_Key_Wrench",
                "graph_id": "TX01S", "kind": "single"}]
    predictions, metrics = score_records(KeywordRule(0.88), records, {"TX01S": tiny_graph}, batch_size=2,
                                         timed_questions=1)
    assert [p["prediction"] for p in predictions][:2] == ["Hex_Key_Wrench", "TX01S_Operation1_1, TX01S_Operation1_2"]
    assert metrics["accuracy"] == 0.5 and metrics["nlcs"] == 1.0      # step 1 has no tool: a wrong answer
    assert metrics["context_tokens"] == 0 and metrics["timed_questions"] == 1

"""Text baselines: exact prompts on a small graph, and a retriever that keeps the answer."""

from __future__ import annotations

from pipeline.baselines.prompts import document_prompt, text_triple_prompt
from pipeline.baselines.retrieval import document_chunks, retrieve, triple_candidates


def count_words(text: str) -> int:
    return len(text.split())


def test_text_triple_prompt_exact():
    triples = [("TX01S_Operation2_1", "acts_on", "Spring_Seat"), ("Spring_Seat", "hastype", "graspable")]
    assert text_triple_prompt(triples, "What type is Spring_Seat?") == (
        "Knowledge: (TX01S_Operation2_1, acts_on, Spring_Seat); (Spring_Seat, hastype, graspable) "
        "# Task: Based on the assembly knowledge graph information above, answer the question "
        "# Question What type is Spring_Seat?")


def test_document_prompt_exact():
    assert document_prompt(["## Step 2", "| 2.1 | insert | Spring Seat |"], "What is inserted?") == (
        "Document: ## Step 2 | 2.1 | insert | Spring Seat | "
        "# Task: Based on the assembly knowledge graph information above, answer the question "
        "# Question What is inserted?")


def test_retriever_keeps_the_answer_bearing_triple(tiny_graph):
    texts, names = triple_candidates(tiny_graph)
    budget = 3 * 3   # three triples of three words each
    got = retrieve(texts, names, tiny_graph, ["TX01S_Operation2_1"], "What does TX01S_Operation2_1 act on?",
                   budget, count_words)
    chosen = [tiny_graph.triples[i] for i in got.indices]
    assert ("TX01S_Operation2_1", "acts_on", "Spring_Seat") in chosen
    assert got.truncated and got.tokens <= budget and len(chosen) == 3
    assert got.indices == sorted(got.indices)
    everything = retrieve(texts, names, tiny_graph, [], "anything", 10_000, count_words)
    assert not everything.truncated and len(everything.indices) == len(texts)


def test_document_chunks_carry_their_step_heading(tiny_doc_text, tiny_graph):
    chunks, names = document_chunks(tiny_doc_text, tiny_graph)
    row = next(c for c in chunks if "| 2.1 |" in c)
    assert row.startswith("## Step 2")
    assert {"Spring_Seat", "Valve_Body", "Hex_Key_Wrench", "TX01S_Step2", "TX01S_Operation2_1"} <= \
        names[chunks.index(row)]
    # the operation's row is the one chunk that names it: with room for one row, it is kept
    got = retrieve(chunks, names, tiny_graph, ["TX01S_Operation2_1"], "Which tool is used in TX01S_Operation2_1?",
                   count_words(row), count_words)
    assert [chunks[i] for i in got.indices] == [row] and got.truncated

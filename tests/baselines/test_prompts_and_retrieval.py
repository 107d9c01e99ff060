"""Text baselines: exact prompts on a small graph, mentions, and a retriever that keeps the answer."""

from __future__ import annotations

from pipeline.baselines.knowledge import document_chunks, triple_chunk, triple_chunks
from pipeline.baselines.prompts import knowledge_prompt
from pipeline.baselines.retrieval import retrieve
from pipeline.graphs.subgraphs import step_run

TASK_TEXT = "# Task: Based on the assembly knowledge graph information above, answer the question "


def count_words(text: str) -> int:
    return len(text.split())


def test_text_triple_prompt_exact():
    chunks = [triple_chunk(("TX01S_Operation2_1", "acts_on", "Spring_Seat")),
              triple_chunk(("Spring_Seat", "hastype", "graspable"))]
    prompt = knowledge_prompt("text_triple", chunks, "What type is Spring_Seat?")
    assert prompt.text == (
        "Knowledge: (TX01S_Operation2_1, acts_on, Spring_Seat); (Spring_Seat, hastype, graspable) "
        + TASK_TEXT + "# Question What type is Spring_Seat?")
    assert [prompt.text[s:e] for s, e, _ in prompt.mentions] == [
        "TX01S_Operation2_1", "Spring_Seat", "Spring_Seat", "graspable"]
    assert all(prompt.text[s:e] == entity for s, e, entity in prompt.mentions)
    assert prompt.text[prompt.task_start:].startswith("# Task:")


def test_document_prompt_exact(tiny_doc_text, tiny_graph):
    chunks = document_chunks(tiny_doc_text, tiny_graph)
    row = next(c for c in chunks if "| 2.1 |" in c.text)
    prompt = knowledge_prompt("document", [chunks[0], row], "What is inserted?")
    assert prompt.text == (
        "Document: # TX01S — Test valve "
        "## Step 2 — Fit the seat | 2.1 | insert | Spring Seat | Valve Body | Hex Key Wrench | Grease | Workbench | "
        "Chamfer down. | " + TASK_TEXT + "# Question What is inserted?")
    named = {entity: prompt.text[s:e] for s, e, entity in prompt.mentions}
    assert named["TX01S_Operation2_1"] == "2.1"
    assert named["TX01S_Step2"] == "Step 2"
    assert named["Hex_Key_Wrench"] == "Hex Key Wrench"
    assert named["insert"] == "insert"


def test_retriever_keeps_the_answer_bearing_triple(tiny_graph):
    chunks = triple_chunks(tiny_graph)
    budget = 3 * 3   # three triples of three words each
    got = retrieve(chunks, tiny_graph, ["TX01S_Operation2_1"], "What does TX01S_Operation2_1 act on?",
                   budget, count_words)
    chosen = [tiny_graph.triples[i] for i in got.indices]
    assert ("TX01S_Operation2_1", "acts_on", "Spring_Seat") in chosen
    assert got.truncated and got.tokens <= budget and len(chosen) == 3
    assert got.indices == sorted(got.indices)
    everything = retrieve(chunks, tiny_graph, [], "anything", 10_000, count_words)
    assert not everything.truncated and len(everything.indices) == len(chunks)


def test_document_chunks_carry_their_step_heading(tiny_doc_text, tiny_graph):
    chunks = document_chunks(tiny_doc_text, tiny_graph)
    row = next(c for c in chunks if "| 2.1 |" in c.text)
    assert row.text.startswith("## Step 2")
    assert {"Spring_Seat", "Valve_Body", "Hex_Key_Wrench", "TX01S_Step2", "TX01S_Operation2_1"} <= row.entities
    # the operation's row is the one chunk that names it: with room for one row, it is kept
    got = retrieve(chunks, tiny_graph, ["TX01S_Operation2_1"], "Which tool is used in TX01S_Operation2_1?",
                   count_words(row.text), count_words)
    assert [chunks[i] for i in got.indices] == [row] and got.truncated


def test_a_subgraphs_document_leaves_out_the_steps_it_lacks(tiny_doc_text, tiny_graph):
    sub = step_run(tiny_graph, 2, 2)
    texts = [c.text for c in document_chunks(tiny_doc_text, sub)]
    assert any("| 2.1 |" in t for t in texts)
    assert not any("Step 1" in t or "| 1.1 |" in t for t in texts)
    assert all(m[2] in sub.entities for c in document_chunks(tiny_doc_text, sub) for m in c.mentions)

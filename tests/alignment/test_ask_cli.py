"""`assemmate ask` on a hand-written graph file, a QA file, and bad inputs."""

from __future__ import annotations

import json

import pytest
import torch

from pipeline.alignment.checkpoint import build_qa_model, load_qa_model, save_qa_model
from pipeline.alignment.training import train
from pipeline.cli import main
from pipeline.metrics import accuracy, nlcs
from pipeline.params import load_params
from tests.alignment.conftest import align_params
from tests.alignment.test_model import settings


@pytest.fixture
def model_dir(tiny_bert_dir, tiny_qa, tmp_path):
    graph, dictionary, semantic, records = tiny_qa
    p = align_params(tiny_bert_dir, epochs=5)
    torch.manual_seed(0)
    model, inputs = build_qa_model(p, dictionary, semantic)
    examples = [inputs.example(graph, r["input"], r["answer_entities"], r["category"], r["anchor"]) for r in records]
    train(model, examples, inputs, {graph.graph_id: graph}, settings(p))
    save_qa_model(tmp_path / "qa", model, p, load_params().text_encoder, dictionary, semantic)
    return tmp_path / "qa"


@pytest.fixture
def graph_file(tiny_graph, tmp_path):
    """The tiny graph written by hand in the interchange format (triples only, no types)."""
    path = tmp_path / "graph.json"
    path.write_text(json.dumps({"product": tiny_graph.product, "triples": [list(t) for t in tiny_graph.triples]}))
    return path


def test_ask_answers_a_qa_file_and_prints_metrics(model_dir, graph_file, tiny_qa, tmp_path, capsys):
    records = tiny_qa[3]
    qa = tmp_path / "qa.json"
    qa.write_text(json.dumps([{"input": r["input"], "output": r["output"]} for r in records]))
    out = tmp_path / "pred.json"
    assert main(["ask", "--graph", str(graph_file), "--questions", str(qa), "--out", str(out),
                 "--model", str(model_dir)]) == 0
    predictions = json.loads(out.read_text())
    assert [p["input"] for p in predictions] == [r["input"] for r in records]
    assert set(predictions[0]) == {"input", "prediction", "output", "seconds"}
    printed = capsys.readouterr().out
    # the printed figures are those of the written predictions
    acc = sum(accuracy(p["prediction"], p["output"]) for p in predictions) / len(predictions)
    score = sum(nlcs(p["prediction"], p["output"]) for p in predictions) / len(predictions)
    assert f"Acc {acc:.4f}" in printed and f"nLCS {score:.4f}" in printed and "wJaccard" in printed
    assert all(not p["prediction"] or set(p["prediction"].split(", ")) <= set(tiny_qa[0].entities)
               for p in predictions)


def test_ask_one_question_prints_the_engine_answer(model_dir, graph_file, tiny_qa, capsys):
    graph, _, _, records = tiny_qa
    expected = load_qa_model(model_dir).answer(graph, records[0]["input"]).prediction
    assert main(["ask", "--graph", str(graph_file), "--model", str(model_dir), records[0]["input"]]) == 0
    assert capsys.readouterr().out.strip() == expected


@pytest.mark.parametrize("content, message", [
    ("{not json", "not a valid UTF-8 JSON"),
    ('{"product": "X"}', "'triples' must be a non-empty list"),
    # a graph made elsewhere has its quirks repaired (tests/graphs/test_user_graph.py); one with no steps cannot be
    ('{"product": "X", "triples": [["Valve", "hastype", "graspable"]]}', "no steps"),
])
def test_ask_bad_graph_is_one_clear_line(model_dir, tmp_path, capsys, content, message):
    bad = tmp_path / "bad.json"
    bad.write_text(content)
    assert main(["ask", "--graph", str(bad), "--model", str(model_dir), "What comes after X_Step1?"]) == 1
    err = capsys.readouterr().err
    assert err.startswith("error: ") and message in err and "Traceback" not in err


@pytest.mark.parametrize("content, message", [
    ('{"input": "q"}', "expected a JSON list"),
    ('[{"output": "a"}]', "item 0: 'input' must be a non-empty string"),
    ('[{"input": "q", "output": 3}]', "item 0: 'output' must be a string"),
])
def test_ask_bad_qa_file_is_one_clear_line(model_dir, graph_file, tmp_path, capsys, content, message):
    qa = tmp_path / "qa.json"
    qa.write_text(content)
    assert main(["ask", "--graph", str(graph_file), "--questions", str(qa), "--out", str(tmp_path / "p.json"),
                 "--model", str(model_dir)]) == 1
    err = capsys.readouterr().err
    assert message in err and not (tmp_path / "p.json").exists()


def test_ask_without_a_trained_model(graph_file, tmp_path, capsys):
    assert main(["ask", "--graph", str(graph_file), "--model", str(tmp_path / "none"), "What?"]) == 1
    assert "dvc repro" in capsys.readouterr().err


def quirky(tiny_graph) -> dict:
    """The tiny graph as another tool might write it: an operation without acts_on, a graspable
    tool that is also another operation's `at` place, an unknown relation, a duplicate triple
    and a dangling step (names the model knows, so nothing needs embedding)."""
    p = tiny_graph.product
    triples = [list(t) for t in tiny_graph.triples if t != (f"{p}_Operation1_1", "acts_on", "Valve_Body")]
    triples[triples.index([f"{p}_Operation1_2", "at", "Workbench"])] = [f"{p}_Operation1_2", "at", "Hex_Key_Wrench"]
    triples += [[f"{p}_Operation2_1", "flies_to", "Workbench"], list(tiny_graph.triples[0]),
                [f"{p}_Step2", "next", f"{p}_Step9"]]
    return {"product": p, "triples": triples}


def test_a_quirky_graph_runs_the_whole_answer_path(tiny_bert_dir, tiny_qa):
    from pipeline.alignment.checkpoint import build_qa_model
    from pipeline.alignment.inference import QAEngine
    from pipeline.encoders.link_prediction import to_graph_data
    from pipeline.user_graph import user_graph_from_dict

    tiny, dictionary, semantic, records = tiny_qa
    graph, warnings = user_graph_from_dict(quirky(tiny), "quirky.json")
    assert len(warnings) == 5
    assert to_graph_data(graph).edge_index.shape[1] == len(graph.triples)
    torch.manual_seed(1)
    model, inputs = build_qa_model(align_params(tiny_bert_dir), dictionary, semantic)
    op = f"{graph.product}_Operation1_1"
    example = inputs.example(graph, f"What does {op} act on?")
    batch = inputs.collate([example], {graph.graph_id: graph}, model.config.decoder)
    assert batch.node_features.shape[0] == len(graph.entities)
    engine = QAEngine(model, inputs)
    engine.prepare(graph)
    for question in [f"What does {op} act on?", f"Where is {graph.product}_Operation1_2 done?",
                     *(r["input"] for r in records)]:
        answer = engine.answer(graph, question)
        assert set(answer.entities) <= set(graph.entities)


def test_ask_prints_one_warning_a_quirk_then_answers(model_dir, tiny_qa, tmp_path, capsys):
    tiny, _, _, records = tiny_qa
    path = tmp_path / "quirky.json"
    path.write_text(json.dumps(quirky(tiny)))
    assert main(["ask", "--graph", str(path), "--model", str(model_dir), records[0]["input"]]) == 0
    out, err = capsys.readouterr()
    warnings = [line for line in err.splitlines() if line.startswith("warning: ")]
    assert all(line.startswith(f"warning: {path}: ") for line in warnings)
    for quirk in ("acts_on; accepted", "plays both roles", "unknown relation", "duplicate", "no has_step"):
        assert sum(quirk in line for line in warnings) == 1, (quirk, err)
    assert len(warnings) == 5 and "Traceback" not in err
    from pipeline.user_graph import load_user_graph

    graph, _ = load_user_graph(path)
    assert out.strip() == load_qa_model(model_dir).answer(graph, records[0]["input"]).prediction


def test_ask_reads_a_process_sheet_as_its_graph(model_dir, graph_file, tiny_doc_text, tiny_qa, tmp_path, capsys):
    sheet = tmp_path / "TX01S.md"
    sheet.write_text(tiny_doc_text)
    question = tiny_qa[3][0]["input"]
    assert main(["ask", "--graph", str(graph_file), question, "--model", str(model_dir)]) == 0
    from_graph = capsys.readouterr().out
    assert main(["ask", "--graph", str(sheet), question, "--model", str(model_dir)]) == 0
    assert capsys.readouterr().out == from_graph


def test_ask_refuses_a_bad_sheet_with_its_lines(model_dir, tiny_doc_text, tmp_path, capsys):
    sheet = tmp_path / "TX01S.md"
    sheet.write_text(tiny_doc_text.replace("Product:", "Produkt:"))
    assert main(["ask", "--graph", str(sheet), "which tool?", "--model", str(model_dir)]) == 1
    err = capsys.readouterr().err
    assert err.startswith(f"{sheet}:") and "Traceback" not in err

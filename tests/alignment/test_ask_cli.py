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
    train(model, [inputs.example(graph, r["input"], r["answer_entities"]) for r in records], inputs,
          {graph.graph_id: graph}, settings(p))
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
    ('{"product": "X", "triples": [["X", "has_step", "X_Step1"], ["X_Step1", "flies_to", "Moon"]]}', "flies_to"),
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

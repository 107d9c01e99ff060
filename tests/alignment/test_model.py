"""The graph QA model end to end on tiny backbones: training, freezing, decoding, checkpoints."""

from __future__ import annotations

import json

import pytest
import torch

from pipeline.alignment.checkpoint import build_qa_model, load_qa_model, save_qa_model
from pipeline.alignment.inference import QAEngine, score_records, timed_indices
from pipeline.alignment.training import TrainSettings, train
from pipeline.encoders.checkpoint import save_graph_encoder
from pipeline.encoders.flows import build_model as build_link_predictor
from pipeline.errors import ConfigError
from pipeline.params import load_params
from tests.alignment.conftest import MINILM, align_params


def settings(p, seed=0) -> TrainSettings:
    return TrainSettings.from_params(p, seed=seed)


def trained(p, tiny_qa, graph_encoder_dir=None):
    graph, dictionary, semantic, records = tiny_qa
    torch.manual_seed(0)
    model, inputs = build_qa_model(p, dictionary, semantic, graph_encoder_dir)
    examples = [inputs.example(graph, r["input"], r["answer_entities"], r["category"], r["anchor"]) for r in records]
    assert all(e.trainable(p.decoder) for e in examples)
    before = {k: v.clone() for k, v in model.backbone.state_dict().items()}
    curve = train(model, examples, inputs, {graph.graph_id: graph}, settings(p))
    return model, inputs, before, curve


@pytest.mark.sim   # 30 epochs of MiniLM (~45 s)
def test_training_overfits_20_examples_and_leaves_the_backbone_unchanged(tiny_qa):
    # the packaged MiniLM (the default backbone): a random tiny encoder reads questions too poorly
    graph, _, _, records = tiny_qa
    model, inputs, before, curve = trained(align_params(MINILM, epochs=30), tiny_qa)
    assert curve[-1].loss < 0.1 * curve[0].loss
    after = model.backbone.state_dict()
    assert all(torch.equal(before[k], after[k]) for k in before)
    assert not any(k.startswith("backbone.") for k in model.trainable_state())
    _, metrics = score_records(QAEngine(model, inputs), records, {graph.graph_id: graph})
    assert metrics["accuracy"] >= 0.95 and (metrics["nlcs"] is None or metrics["nlcs"] >= 0.9)
    assert metrics["context_tokens"] <= 125


def test_pointer_answers_only_graph_entities_untrained(tiny_bert_dir, tiny_qa):
    graph, dictionary, semantic, records = tiny_qa
    torch.manual_seed(1)
    model, inputs = build_qa_model(align_params(tiny_bert_dir, decoder="pointer"), dictionary, semantic)
    engine = QAEngine(model, inputs)
    for r in records:
        answer = engine.answer(graph, r["input"])
        assert set(answer.entities) <= set(graph.entities)
        assert len(answer.entities) == len(set(answer.entities))
        assert answer.prediction == ", ".join(answer.entities)


def test_batched_scoring_gives_the_batch_one_answers_and_times_a_spread_sample(tiny_bert_dir, tiny_qa):
    graph, dictionary, semantic, records = tiny_qa
    torch.manual_seed(1)
    model, inputs = build_qa_model(align_params(tiny_bert_dir), dictionary, semantic)
    engine = QAEngine(model, inputs)
    one, one_metrics = score_records(engine, records, {graph.graph_id: graph})
    many, many_metrics = score_records(engine, records, {graph.graph_id: graph}, batch_size=8, timed_questions=4)
    assert [p["prediction"] for p in many] == [p["prediction"] for p in one]
    assert [p["input"] for p in many] == [r["input"] for r in records]
    assert one_metrics["timed_questions"] == len(records) and many_metrics["timed_questions"] == 4
    assert [i for i, p in enumerate(many) if p["seconds"] is not None] == timed_indices(len(records), 4)
    assert many_metrics["seconds_per_question"] > 0
    assert untimed(many_metrics) == untimed(one_metrics)
    assert set(many_metrics["by_register"]) == {r["register"] for r in records}


def untimed(metrics: dict) -> dict:
    """Metrics without the batch-1 timing, at every level (the parts: by_register, ...)."""
    return {k: untimed(v) if isinstance(v, dict) else v for k, v in metrics.items()
            if k not in ("seconds_per_question", "timed_questions")}


def test_timed_indices_spread_over_the_set():
    assert timed_indices(10, None) == list(range(10))
    assert timed_indices(10, 20) == list(range(10))
    assert timed_indices(10, 3) == [0, 3, 6]
    assert timed_indices(1000, 100)[-1] == 990 and len(timed_indices(1000, 100)) == 100


def test_checkpoint_round_trip_gives_the_same_answers(tiny_bert_dir, tiny_qa, tmp_path):
    graph, dictionary, semantic, records = tiny_qa
    p = align_params(tiny_bert_dir, epochs=3)
    model, inputs, _, _ = trained(p, tiny_qa)
    text = load_params().text_encoder
    save_qa_model(tmp_path / "qa", model, p, text, dictionary, semantic)
    loaded = load_qa_model(tmp_path / "qa")
    original = QAEngine(model, inputs)
    assert [loaded.answer(graph, r["input"]).prediction for r in records] == \
           [original.answer(graph, r["input"]).prediction for r in records]
    config = json.loads((tmp_path / "qa" / "config.json").read_text())
    assert list(config["align"]) == list(p.model_dump()) and config["text_encoder"] == text.model_dump()


@pytest.mark.parametrize("change, message", [
    (lambda c: c["align"].update(context_tokens=3), r"qa/config.json: align.context_tokens: must be >= 8, got 3"),
    (lambda c: c["text_encoder"].update(poolin="mean"), r"qa/config.json: text_encoder.poolin: unknown key"),
    (lambda c: c["model"].update(decoder="generate"), r"qa/config.json: model.decoder .* does not match align"),
])
def test_a_checkpoint_config_is_validated_like_params(tiny_bert_dir, tiny_qa, tmp_path, change, message):
    _, dictionary, semantic, _ = tiny_qa
    p = align_params(tiny_bert_dir, epochs=1)
    torch.manual_seed(0)
    model, _ = build_qa_model(p, dictionary, semantic)
    save_qa_model(tmp_path / "qa", model, p, load_params().text_encoder, dictionary, semantic)
    path = tmp_path / "qa" / "config.json"
    config = json.loads(path.read_text())
    change(config)
    path.write_text(json.dumps(config))
    with pytest.raises(ConfigError, match=message):
        load_qa_model(tmp_path / "qa")


def test_loading_a_missing_model_is_a_clear_error(tmp_path):
    with pytest.raises(ConfigError, match="not a trained QA model"):
        load_qa_model(tmp_path / "nothing")


def test_paper_mode_uses_the_self_supervised_encoder(tiny_bert_dir, tiny_qa, tmp_path):
    graph, dictionary, semantic, records = tiny_qa
    gp = load_params().graph_encoder.model_copy(update={"init_dim": 8, "embed_dim": 12})
    save_graph_encoder(build_link_predictor(gp, gp.composition, dictionary.names, semantic), tmp_path / "ge")
    p = align_params(tiny_bert_dir, mode="paper", epochs=2)
    model, inputs, _, curve = trained(p, tiny_qa, tmp_path / "ge")
    assert model.gcn is None and model.projector.structural.net[0].in_features == 12
    save_qa_model(tmp_path / "qa", model, p, load_params().text_encoder, dictionary, semantic,
                  graph_encoder_dir=tmp_path / "ge")
    answer = load_qa_model(tmp_path / "qa").answer(graph, records[0]["input"])
    assert set(answer.entities) <= set(graph.entities)


@pytest.mark.sim   # 30 epochs of a causal backbone (~20 s)
def test_generate_decoder_with_a_tiny_llama(tiny_llama_dir, tiny_qa, tmp_path):
    graph, dictionary, semantic, records = tiny_qa
    p = align_params(tiny_llama_dir, decoder="generate", backbone={"kind": "causal"}, epochs=30, lr=1e-2,
                     max_answer_tokens=24)
    model, inputs, before, curve = trained(p, tiny_qa)
    assert curve[-1].loss < curve[0].loss
    assert all(torch.equal(before[k], v) for k, v in model.backbone.state_dict().items())
    constrained = QAEngine(model, inputs, p.max_answer_tokens, constrain=True)
    free = QAEngine(model, inputs, p.max_answer_tokens, constrain=False)
    for r in records[:6]:
        answer = constrained.answer(graph, r["input"])
        assert answer.entities and set(answer.entities) <= set(graph.entities)
        assert isinstance(free.answer(graph, r["input"]).prediction, str)
    save_qa_model(tmp_path / "qa", model, p, load_params().text_encoder, dictionary, semantic)
    assert load_qa_model(tmp_path / "qa").answer(graph, records[0]["input"]).prediction == \
        constrained.answer(graph, records[0]["input"]).prediction


def test_generate_needs_a_causal_backbone(tiny_bert_dir, tiny_qa):
    _, dictionary, semantic, _ = tiny_qa
    with pytest.raises(ConfigError, match="causal"):
        build_qa_model(align_params(tiny_bert_dir, decoder="generate"), dictionary, semantic)

"""The text baselines' inputs and model on the tiny sheet: mentions, training, LoRA, generation."""

from __future__ import annotations

import pytest
import torch

from pipeline.alignment.backbone import load_backbone
from pipeline.alignment.flows import ground
from pipeline.alignment.inference import score_records
from pipeline.alignment.training import TrainSettings, train
from pipeline.baselines.data import TextInputs, TextQAEngine
from pipeline.baselines.model import TextModelConfig, TextQAModel
from pipeline.errors import ConfigError, GraphError
from tests.alignment.conftest import MINILM


def build(method, backbone_dir, tiny_doc_text, decoder="pointer", budget=256, targets=("query", "value"),
          chat=False):
    torch.manual_seed(0)
    kind = "causal" if decoder == "generate" else "encoder"
    model = TextQAModel(TextModelConfig(method, decoder, max_answer_entities=32, lora_r=8, lora_alpha=16,
                                        lora_targets=targets, chat=chat),
                        load_backbone(str(backbone_dir), kind))
    inputs = TextInputs(model.backbone.tokenizer, model.layout, model.config.source, budget, 256, 0.88,
                        {"TX01S": tiny_doc_text})
    return model, inputs


def runs(positions: list[int]) -> list[list[int]]:
    """Consecutive token positions grouped (one group a mention)."""
    out: list[list[int]] = []
    for p in positions:
        if out and p == out[-1][-1] + 1:
            out[-1].append(p)
        else:
            out.append([p])
    return out


def fit(model, inputs, graph, records, epochs, lr=3e-3):
    examples = ground(inputs, records, {graph.graph_id: graph})     # as the baseline stage grounds them
    settings = TrainSettings(epochs, 4, lr, 0.0, 0.0, 1.0, 1e-5, 10, 0.1, 0)
    return examples, train(model, examples, inputs, {graph.graph_id: graph}, settings)


@pytest.mark.parametrize("method", ["text_triple", "document"])
def test_mentions_map_to_the_entities_tokens(method, tiny_bert_dir, tiny_qa, tiny_doc_text):
    graph, _, _, records = tiny_qa
    model, inputs = build(method, tiny_bert_dir, tiny_doc_text)
    tokenizer = model.backbone.tokenizer
    for r in records:
        e = inputs.example(graph, r["input"], r["answer_entities"])
        assert e.input_ids[0] == tokenizer.cls_token_id and e.input_ids[-1] == tokenizer.sep_token_id
        assert e.context_length == len(e.input_ids) <= 256     # the tiny backbone's window
        assert e.targets is not None or e.truncated            # every answer is mentioned unless cut
        assert set(e.candidates) <= set(graph.entities)
        for entity, positions in zip(e.candidates, e.mention_tokens):
            for run in runs(positions):         # each mention decodes to the entity's id, name or number
                text = tokenizer.decode([e.input_ids[i] for i in run]).replace(" ", "").replace("_", "")
                forms = {entity.lower().replace("_", ""), entity.split("_Operation")[-1].replace("_", "."),
                         entity.split("_")[-1].lower()}
                assert text in forms, (entity, text)
        question = tokenizer.decode([e.input_ids[i] for i in e.query_tokens])
        assert question.startswith("# task") and question.endswith(tokenizer.decode(
            tokenizer(r["input"], add_special_tokens=False)["input_ids"]))


def test_a_small_budget_truncates_and_keeps_the_prompt_within_it(tiny_bert_dir, tiny_qa, tiny_doc_text):
    graph, _, _, records = tiny_qa
    _, inputs = build("text_triple", tiny_bert_dir, tiny_doc_text, budget=40)
    for r in records:
        e = inputs.example(graph, r["input"], r["answer_entities"])
        question = len(inputs.tokenizer("Knowledge:  # Task: Based on the assembly knowledge graph information "
                                        "above, answer the question # Question " + r["input"],
                                        add_special_tokens=False)["input_ids"])
        assert e.truncated and e.context_length <= 40 + question + 2 + 4


@pytest.mark.sim   # MiniLM training (~55 s)
def test_text_triple_pointer_fits_20_examples_backbone_frozen(tiny_qa, tiny_doc_text):
    graph, _, _, records = tiny_qa
    model, inputs = build("text_triple", MINILM, tiny_doc_text)
    before = {k: v.clone() for k, v in model.backbone.state_dict().items()}
    assert {n.split(".")[0] for n, p in model.named_parameters() if p.requires_grad} == {"pointer"}
    examples, curve = fit(model, inputs, graph, records, 30)
    assert curve[-1].loss < 0.1 * curve[0].loss
    assert all(torch.equal(before[k], v) for k, v in model.backbone.state_dict().items())
    # the rest was cut: the budget leaves the longest questions (the worded mentions) less knowledge
    answerable = [r for r, e in zip(records, examples) if e.targets is not None]
    assert len(answerable) >= 14
    _, metrics = score_records(TextQAEngine(model, inputs), answerable, {graph.graph_id: graph})
    # far above chance (one of ~11 mentioned entities); list order from text alone is learnt slowly
    assert metrics["accuracy"] >= 0.75


def test_text_baseline_batched_scoring_gives_the_batch_one_answers(tiny_bert_dir, tiny_qa, tiny_doc_text):
    graph, _, _, records = tiny_qa
    torch.manual_seed(0)
    model, inputs = build("text_triple", tiny_bert_dir, tiny_doc_text)
    engine = TextQAEngine(model, inputs)
    one, _ = score_records(engine, records, {graph.graph_id: graph})
    many, metrics = score_records(engine, records, {graph.graph_id: graph}, batch_size=6, timed_questions=2)
    assert [p["prediction"] for p in many] == [p["prediction"] for p in one]
    assert metrics["timed_questions"] == 2


def test_lora_trains_the_adapters_only(tiny_bert_dir, tiny_qa, tiny_doc_text):
    graph, _, _, records = tiny_qa
    model, inputs = build("document_lora", tiny_bert_dir, tiny_doc_text)
    trained = {n for n, p in model.named_parameters() if p.requires_grad}
    assert trained and all("lora_" in n or n.startswith("pointer.") for n in trained)
    assert any("lora_" in n for n in trained)
    frozen = {n: p.clone() for n, p in model.named_parameters() if not p.requires_grad}
    lora = {n: p.clone() for n, p in model.named_parameters() if "lora_B" in n}
    fit(model, inputs, graph, records, 2)
    now = dict(model.named_parameters())
    assert all(torch.equal(frozen[n], now[n]) for n in frozen)
    assert any(not torch.equal(lora[n], now[n]) for n in lora)      # lora_B starts at 0


def test_unknown_lora_targets_are_a_config_error(tiny_bert_dir, tiny_doc_text):
    with pytest.raises(ConfigError, match="comparison.lora"):
        build("text_triple_lora", tiny_bert_dir, tiny_doc_text, targets=("no_such_module",))


@pytest.mark.sim   # ~7 s
def test_generate_frozen_trains_nothing_and_lora_generate_trains(tiny_llama_dir, tiny_qa, tiny_doc_text):
    graph, _, _, records = tiny_qa
    frozen, inputs = build("text_triple", tiny_llama_dir, tiny_doc_text, decoder="generate",
                           targets=("q_proj", "v_proj"))
    assert frozen.trainable_count() == 0
    engine = TextQAEngine(frozen, inputs, max_answer_tokens=12)
    for r in records[:5]:
        answer = engine.answer(graph, r["input"])               # constrained to the mentioned entities
        assert set(answer.entities) <= set(graph.entities)
    tuned, inputs = build("text_triple_lora", tiny_llama_dir, tiny_doc_text, decoder="generate",
                          targets=("q_proj", "v_proj"))
    assert tuned.trainable_count() > 0
    _, curve = fit(tuned, inputs, graph, records, 3, lr=1e-2)
    assert curve[-1].loss < curve[0].loss


def test_a_chat_model_reads_the_prompt_as_a_user_turn_and_answers_with_graph_entities(tiny_chat_llama_dir,
                                                                                      tiny_llama_dir, tiny_qa,
                                                                                      tiny_doc_text):
    """The zero-shot row's path (stage zero_shot) on a tiny config model: frozen, generating;
    a trained baseline on the same model keeps the bare layout, a model with no template is refused."""
    graph, _, _, records = tiny_qa
    bare, _ = build("text_triple", tiny_chat_llama_dir, tiny_doc_text, decoder="generate")
    assert bare.layout.suffix == ()
    with pytest.raises(ConfigError, match="no chat template"):
        build("text_triple", tiny_llama_dir, tiny_doc_text, decoder="generate", chat=True)
    model, inputs = build("text_triple", tiny_chat_llama_dir, tiny_doc_text, decoder="generate", chat=True)
    tokenizer = model.backbone.tokenizer
    assert model.trainable_count() == 0 and model.layout.suffix
    e = inputs.example(graph, records[0]["input"])
    assert tuple(e.input_ids[:len(model.layout.prefix)]) == model.layout.prefix
    assert tuple(e.input_ids[-len(model.layout.suffix):]) == model.layout.suffix
    assert tokenizer.decode(model.layout.prefix).replace(" ", "").endswith("user")
    engine = TextQAEngine(model, inputs, max_answer_tokens=8)
    for r in records[:3]:
        answer = engine.answer(graph, r["input"])
        assert answer.entities and set(answer.entities) <= set(e.candidates) | set(inputs.example(
            graph, r["input"]).candidates)


def test_random_graphs_have_no_document(tiny_bert_dir, tiny_qa, tiny_doc_text):
    graph, _, _, _ = tiny_qa
    _, inputs = build("document", tiny_bert_dir, tiny_doc_text)
    inputs.documents = {}
    with pytest.raises(GraphError, match="no process sheet"):
        inputs.example(graph, "What does TX01S_Operation2_1 act on?")

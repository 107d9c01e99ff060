"""Ablation switches really change what the backbone reads (token counts) and what is built."""

from __future__ import annotations

import pytest
import torch

from pipeline.alignment.checkpoint import build_qa_model
from pipeline.alignment.flows import ablation_params
from pipeline.errors import ConfigError
from pipeline.params import load_params
from tests.alignment.conftest import align_params

QUESTION = "What does TX01S_Operation2_1 act on?"


def grounded(ablation, tiny_bert_dir, tiny_qa):
    graph, dictionary, semantic, _ = tiny_qa
    torch.manual_seed(0)
    model, inputs = build_qa_model(align_params(tiny_bert_dir, ablation=ablation, decoder="pointer"), dictionary,
                                   semantic)
    example = inputs.example(graph, QUESTION, ["Spring_Seat"])
    batch = inputs.collate([example], {graph.graph_id: graph}, "pointer")
    return graph, model, example, batch


def test_no_relation_removes_exactly_the_relation_tokens(tiny_bert_dir, tiny_qa):
    graph, full_model, full, full_batch = grounded("none", tiny_bert_dir, tiny_qa)
    _, model, ablated, batch = grounded("no_relation", tiny_bert_dir, tiny_qa)
    relations = [n for n in full.tokens if n not in graph.entity_types]
    assert relations                                            # the tiny graph's tokens include relations
    assert ablated.tokens == [n for n in full.tokens if n in graph.entity_types]
    assert ablated.context_length == full.context_length - len(relations)
    assert model.encode(batch).inputs.shape[1] == ablated.context_length
    assert full_model.encode(full_batch).inputs.shape[1] == full.context_length


def test_no_entity_keeps_the_candidates_out_of_the_context(tiny_bert_dir, tiny_qa):
    graph, _, full, _ = grounded("none", tiny_bert_dir, tiny_qa)
    _, model, ablated, batch = grounded("no_entity", tiny_bert_dir, tiny_qa)
    entities = [n for n in full.tokens if n in graph.entity_types]
    assert ablated.tokens == full.tokens and ablated.targets == full.targets     # same choices
    assert ablated.context_length == full.context_length - len(entities)
    encoded = model.encode(batch)
    assert encoded.inputs.shape[1] == ablated.context_length
    keys, mask, _ = model.pointer_inputs(batch, encoded)
    graph_rows = encoded.graph[0]
    # an entity's key is its E_G row alone: nothing the backbone read reaches it
    for j, n in enumerate(ablated.tokens):
        if n in graph.entity_types:
            assert torch.equal(keys[0, j], graph_rows[j]) and mask[0, j]
    logits, _ = model(batch)
    assert torch.isfinite(logits[0, 0, ablated.targets[0]])


def test_no_gcn_builds_no_gcn_and_ignores_structure(tiny_bert_dir, tiny_qa):
    _, model, example, batch = grounded("no_gcn", tiny_bert_dir, tiny_qa)
    assert model.gcn is None and not any(n.startswith("gcn.") for n in model.trainable_state())
    rows = model.graph_token_embeddings(batch)
    batch.node_features = torch.randn_like(batch.node_features)          # other anchors, types, positions
    assert torch.equal(rows, model.graph_token_embeddings(batch))
    _, full_model, full, _ = grounded("none", tiny_bert_dir, tiny_qa)
    assert full_model.gcn is not None and example.context_length == full.context_length


def test_ablation_overrides_are_checked():
    align = load_params().align
    p = ablation_params(align, {"projector_activation": "softmax"}, 100, 1)
    assert (p.projector_activation, p.train_pairs, p.epochs, p.ablation) == ("softmax", 100, 1, "none")
    with pytest.raises(ConfigError, match=r"^params.yaml: comparison.ablations.odd.no_such_key: unknown key \("):
        ablation_params(align, {"no_such_key": 1}, 100, 1, name="odd")
    with pytest.raises(ConfigError, match="comparison.ablations.variant.ablation: must be 'none', 'no_gcn'"):
        ablation_params(align, {"ablation": "no_graph"}, 1, 1)

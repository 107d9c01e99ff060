"""The prompt layout, the graph-token budget and the anchor features."""

from __future__ import annotations

import torch

from pipeline.alignment.context import TASK, PromptLayout, hop_distances, select_graph_tokens
from pipeline.alignment.data import anchor_features
from pipeline.encoders.link_prediction import NUM_RELATIONS, RELATION_INDEX, to_graph_data
from pipeline.encoders.vocabulary import Dictionary
from tests.alignment.conftest import CHATML, _tokenizer


def test_hops_over_the_undirected_graph(tiny_graph):
    dist = hop_distances(tiny_graph, ["TX01S_Operation2_1"])
    assert dist["TX01S_Operation2_1"] == 0
    assert dist["Spring_Seat"] == dist["TX01S_Step2"] == dist["insert"] == 1
    assert dist["TX01S"] == 2


def test_budget_keeps_relations_and_the_nearest_entities_in_dictionary_order(tiny_graph):
    d = Dictionary.build([tiny_graph], seed=0)
    everything = select_graph_tokens(tiny_graph, ["TX01S_Operation2_1"], d, budget=1000)
    assert set(everything) == set(tiny_graph.entities) | set(tiny_graph.relations)
    small = select_graph_tokens(tiny_graph, ["TX01S_Operation2_1"], d, budget=len(tiny_graph.relations) + 4)
    assert len(small) == len(tiny_graph.relations) + 4
    assert set(tiny_graph.relations) <= set(small)
    entities = [n for n in small if n in tiny_graph.entity_types]
    assert "TX01S_Operation2_1" in entities
    assert all(hop_distances(tiny_graph, ["TX01S_Operation2_1"])[e] <= 1 for e in entities)
    assert small == d.order(small)


def test_leaves_beyond_one_hop_rank_after_everything(tiny_graph):
    d = Dictionary.build([tiny_graph], seed=0)
    dist = hop_distances(tiny_graph, ["TX01S"])
    types = tiny_graph.entity_types
    # from the product: everything within one hop, then non-leaves 2 and 3 hops away
    # (operations, then parts/tools/workspaces) before any action, type or detail beyond one hop
    wanted = {e for e in tiny_graph.entities if dist[e] <= 1 or types[e] not in ("action", "type", "detail")}
    tokens = select_graph_tokens(tiny_graph, ["TX01S"], d, budget=len(tiny_graph.relations) + len(wanted))
    assert {n for n in tokens if n in types} == wanted
    assert "place" not in tokens and "TX01S_Operation1_1" in tokens


def test_prompt_layout_counts_every_position():
    tok = _tokenizer()
    layout = PromptLayout.for_tokenizer(tok, causal=False)
    assert layout.prefix == (tok.cls_token_id,) and layout.suffix == (tok.sep_token_id,)
    ids = layout.text_ids(tok, "What comes after CV01S_Step1?")
    assert tok.decode(ids).startswith(tok.decode(tok(TASK, add_special_tokens=False)["input_ids"]))
    assert layout.length(10, len(ids)) == 1 + 2 + 10 + len(ids) + 1
    assert layout.graph_budget(125, len(ids), 96) == 125 - layout.length(0, len(ids))
    assert layout.graph_budget(125, 10, 5) == 5


def test_a_chat_turn_wraps_the_prompt_in_the_templates_own_markers():
    tok = _tokenizer()
    assert PromptLayout.chat_turn(tok) == PromptLayout.for_tokenizer(tok, causal=True)    # no template: bare
    tok.chat_template = CHATML
    layout = PromptLayout.chat_turn(tok)
    prompt = tok(TASK + "What comes after CV01S_Step1?", add_special_tokens=False)["input_ids"]
    wrapped = tok.decode(list(layout.prefix) + prompt + list(layout.suffix))
    assert wrapped == tok.decode(tok.apply_chat_template(
        [{"role": "user", "content": TASK + "What comes after CV01S_Step1?"}], add_generation_prompt=True,
        tokenize=True, return_dict=False))
    assert tok.decode(layout.suffix).replace(" ", "").endswith("assistant")
    assert layout.length(0, len(prompt)) == len(layout.prefix) + 2 + len(prompt) + len(layout.suffix)


def test_anchor_features_name_the_relation_to_each_anchor(tiny_graph):
    data = to_graph_data(tiny_graph)
    node = {n: i for i, n in enumerate(data.names)}
    feats = anchor_features(data, [node["TX01S_Operation2_1"]])
    assert feats.shape == (len(data.names), 2 * NUM_RELATIONS + 1)
    assert feats[node["TX01S_Operation2_1"], -1] == 1 and feats[:, -1].sum() == 1
    assert feats[node["Spring_Seat"], RELATION_INDEX["acts_on"]] == 1             # anchor -acts_on-> seat
    assert feats[node["TX01S_Step2"], NUM_RELATIONS + RELATION_INDEX["has_operation"]] == 1   # step -> anchor
    assert feats[node["Valve_Body"]].sum() == 1                                   # acts_to only
    assert feats[node["TX01S"]].sum() == 0                                        # two hops away
    assert torch.equal(anchor_features(data, []), torch.zeros_like(feats))

"""Link-prediction training, held-out evaluation, inductive embedding and checkpoints."""

from __future__ import annotations

import random

import torch

from pipeline.encoders.checkpoint import load_graph_encoder, save_graph_encoder
from pipeline.encoders.compgcn import CompGCNEncoder
from pipeline.encoders.link_prediction import (
    NUM_RELATIONS,
    EntityFeatures,
    LinkPredictor,
    TrainConfig,
    embed_graph,
    evaluate_link_prediction,
    hold_out_edges,
    to_graph_data,
    train_link_prediction,
)
from pipeline.encoders.vocabulary import Dictionary


def random_semantic(names, dim=16, seed=0):
    g = torch.Generator().manual_seed(seed)
    return torch.randn(len(names), dim, generator=g)


def small_model(names, semantic, layers=2, inductive=True):
    features = EntityFeatures(names, semantic, inductive, 16)
    return LinkPredictor(features, CompGCNEncoder(features.dim, NUM_RELATIONS, 16, 16, layers, "corr", 0.0), "distmult")


def test_hold_out_never_removes_an_entitys_last_edge(corpus_graphs):
    g = corpus_graphs[0]
    kept, held = hold_out_edges(g, 0.2, random.Random(0))
    assert held and set(kept) | set(held) == set(g.triples) and not set(kept) & set(held)
    touched = {e for h, _, t in kept for e in (h, t)}
    assert all(h in touched and t in touched for h, _, t in held)


def test_training_lowers_loss_and_beats_chance(corpus_graphs):
    graphs = corpus_graphs[:3]
    d = Dictionary.build(graphs, 0)
    model = small_model(d.names, random_semantic(d.names))
    held = {graphs[0].graph_id: hold_out_edges(graphs[0], 0.1, random.Random(0))[1]}
    data = [to_graph_data(g, [t for t in g.triples if t not in set(held.get(g.graph_id, []))]) for g in graphs]
    config = TrainConfig(epochs=8, batch_graphs=2, lr=0.01, label_smoothing=0.1, seed=0)
    curve = train_link_prediction(model, data, config)
    assert curve[-1] < curve[0]
    metrics = evaluate_link_prediction(model, graphs[:1], held)
    chance = sum(1 / r for r in range(1, len(graphs[0].entities) + 1)) / len(graphs[0].entities)
    assert metrics["queries"] == 2 * len(held[graphs[0].graph_id])
    assert metrics["mrr"] > chance


def test_inductive_embedding_of_an_unseen_graph(corpus_graphs, tiny_graph, tmp_path):
    graphs = corpus_graphs[:2]
    d = Dictionary.build(graphs, 0)
    model = small_model(d.names, random_semantic(d.names))
    train_link_prediction(model, [to_graph_data(g) for g in graphs], TrainConfig(2, 2, 0.01, 0.1, 0))
    save_graph_encoder(model, tmp_path / "enc")
    loaded, config = load_graph_encoder(tmp_path / "enc", d.names, random_semantic(d.names))
    assert config["inductive"] and config["encoder"]["composition"] == "corr"
    unseen = [n for n in tiny_graph.entities if n not in d.index]
    assert unseen  # the tiny test product's ids are new to the trained model
    extra = dict(zip(unseen, random_semantic(unseen, seed=5)))
    names, vectors = embed_graph(loaded, tiny_graph, extra)
    assert names == list(tiny_graph.entities) + list(tiny_graph.relations)
    assert vectors.shape == (len(names), 16) and torch.isfinite(vectors).all()
    again = embed_graph(loaded, tiny_graph, extra)[1]
    assert torch.equal(vectors, again)


def test_save_load_round_trip_gives_identical_embeddings(corpus_graphs, tmp_path):
    g = corpus_graphs[0]
    d = Dictionary.build([g], 0)
    sem = random_semantic(d.names)
    for inductive in (True, False):
        model = small_model(d.names, sem, inductive=inductive)
        train_link_prediction(model, [to_graph_data(g)], TrainConfig(1, 1, 0.01, 0.1, 0))
        save_graph_encoder(model, tmp_path / f"m{inductive}")
        loaded, _ = load_graph_encoder(tmp_path / f"m{inductive}", d.names, sem)
        assert torch.equal(embed_graph(model, g)[1], embed_graph(loaded, g)[1])

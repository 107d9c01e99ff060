"""Prefect flows of the encoder stages: ``text_encoder`` and ``graph_encoder``."""

from __future__ import annotations

import random
import time
from dataclasses import dataclass

import torch

from pipeline.encoders.compgcn import COMPOSITIONS, CompGCNEncoder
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
from pipeline.encoders.store import load_vectors
from pipeline.encoders.text import EmbeddingCache, TextEncoder
from pipeline.encoders.vocabulary import Dictionary
from pipeline.errors import ConfigError
from pipeline.graphs.graph import KnowledgeGraph, Triple
from pipeline.graphs.store import read_graphs
from pipeline.orchestration import get_run_logger, quote, results, stage_flow, stage_task
from pipeline.params.encoders import GraphEncoderParams, TextEncoderParams
from pipeline.reproducibility import seed_torch


def read_all_graphs(graph_dirs: list[str]) -> list[KnowledgeGraph]:
    return [g for d in graph_dirs for g in read_graphs(d)]


@dataclass
class SemanticResult:
    dictionary: Dictionary
    vectors: torch.Tensor          # [len(dictionary.names), dim], dictionary order
    model_fingerprint: str
    encoded: int                   # names encoded now (the rest came from the cache)
    seconds: float


@stage_flow("text_encoder")
def text_encoder_flow(graph_dirs: list[str], params: TextEncoderParams, seed: int, cache_dir: str) -> SemanticResult:
    """Embed every entity and relation name of every graph once; fix the token dictionary."""
    logger = get_run_logger()
    start = time.perf_counter()
    dictionary = Dictionary.build(read_all_graphs(graph_dirs), seed)
    encoder = TextEncoder(params.model_path, params.pooling, params.normalize, params.max_length,
                          params.batch_size, params.device)
    cache = EmbeddingCache(cache_dir, encoder.fingerprint)
    missing = sum(n not in cache.vectors for n in dictionary.names)
    logger.info("%d names, %d to encode with %s (%s pooling)", len(dictionary.names), missing, encoder.path.name,
                params.pooling)
    vectors = cache.embed(dictionary.names, encoder)
    matrix = torch.stack([vectors[n] for n in dictionary.names])
    return SemanticResult(dictionary, matrix, encoder.fingerprint, missing, time.perf_counter() - start)


def variant_settings(variant: str, p: GraphEncoderParams) -> tuple[int, str]:
    """(layers, composition) of a variant name: a composition, or ``none`` (no GCN layers)."""
    if variant == "none":
        return 0, p.composition
    if variant not in COMPOSITIONS:
        raise ConfigError(f"graph_encoder: unknown variant {variant!r}; use one of {COMPOSITIONS + ('none',)}")
    return p.layers, variant


def build_model(p: GraphEncoderParams, variant: str, names: list[str], semantic: torch.Tensor) -> LinkPredictor:
    layers, composition = variant_settings(variant, p)
    features = EntityFeatures(names, semantic, p.inductive, p.init_dim)
    encoder = CompGCNEncoder(features.dim, NUM_RELATIONS, p.init_dim, p.embed_dim, layers, composition, p.dropout,
                             p.skip)
    return LinkPredictor(features, encoder, p.score).to(p.device)


@dataclass
class VariantResult:
    variant: str
    model: LinkPredictor
    curve: list[float]
    metrics: dict[str, float]
    seconds: float


@stage_task(task_run_name="train-{variant}")
def train_variant_task(variant: str, p: GraphEncoderParams, names: list[str], semantic: torch.Tensor,
                       train_data: list, test_graphs: list[KnowledgeGraph], held_out: dict[str, list[Triple]],
                       seed: int) -> VariantResult:
    logger = get_run_logger()
    seed_torch(seed)
    model = build_model(p, variant, names, semantic)
    start = time.perf_counter()
    cfg = TrainConfig(p.epochs, p.batch_graphs, p.lr, p.label_smoothing, seed)
    curve = train_link_prediction(model, train_data, cfg, log=lambda m: logger.info("%s: %s", variant, m))
    metrics = evaluate_link_prediction(model, test_graphs, held_out)
    logger.info("%s: filtered MRR %.4f, Hits@1 %.3f, Hits@10 %.3f", variant, metrics["mrr"], metrics["hits@1"],
                metrics["hits@10"])
    return VariantResult(variant, model.cpu(), curve, metrics, time.perf_counter() - start)


@dataclass
class GraphEncoderResult:
    main: VariantResult
    variants: list[VariantResult]
    embeddings: dict[str, tuple[list[str], torch.Tensor]]   # graph id -> (names, [n, d])
    held_out_edges: int
    text_fingerprint: str                                    # the text encoder the inputs came from


@stage_flow("graph_encoder")
def graph_encoder_flow(graph_dirs: list[str], test_ids: list[str], dictionary_names: list[str],
                       params: GraphEncoderParams, seed: int, semantic_path: str) -> GraphEncoderResult:
    """Train the main model and the comparison variants on one split; embed every graph."""
    logger = get_run_logger()
    names, semantic, meta = load_vectors(semantic_path)
    if names != dictionary_names:
        raise ConfigError(f"{semantic_path} does not match the dictionary; rerun the text_encoder stage")
    graphs = read_all_graphs(graph_dirs)
    test = set(test_ids)
    rng = random.Random(f"{seed}/held-out")
    held_out: dict[str, list[Triple]] = {}
    train_data = []
    for g in graphs:   # every graph trains (self-supervised); test graphs lose their held-out edges
        if g.graph_id in test:
            kept, held_out[g.graph_id] = hold_out_edges(g, params.held_out_fraction, rng)
            train_data.append(to_graph_data(g, kept))
        else:
            train_data.append(to_graph_data(g))
    test_graphs = [g for g in graphs if g.graph_id in test]
    logger.info("%d graphs, %d triples; %d held-out test edges", len(graphs),
                sum(len(d.targets) for d in train_data), sum(map(len, held_out.values())))
    variants = [params.composition] + [v for v in params.compare if v != params.composition]
    # one variant at a time: each already uses every core
    runs = []
    for v in variants:
        runs += results([train_variant_task.submit(v, params, quote(names), quote(semantic), quote(train_data),
                                                   quote(test_graphs), quote(held_out), seed)])
    main = runs[0]
    embeddings = {g.graph_id: embed_graph(main.model, g) for g in graphs}
    logger.info("embedded %d graphs with the %s model", len(embeddings), main.variant)
    return GraphEncoderResult(main, runs, embeddings, sum(map(len, held_out.values())), meta.get("fingerprint", ""))

"""Self-supervised CompGCN training by link prediction, its evaluation, and graph embedding.

Every graph is its own small world: entities are scored only against entities of the same
graph (1-N scoring with label smoothing), both directions ((h, r, ?) and (t, r⁻¹, ?)).
Graphs are batched as disjoint unions (``torch_geometric.data.Batch``).

Evaluation holds out a share of each test graph's edges (never an entity's last edge),
embeds the graph from the remaining edges and ranks each held-out tail (and head) among the
graph's entities, filtering the other true answers: filtered MRR and Hits@1/3/10.
"""

from __future__ import annotations

import random
from collections import defaultdict
from collections.abc import Callable
from dataclasses import dataclass

import torch
from torch import Tensor, nn
from torch_geometric.data import Batch, Data

from pipeline.encoders.compgcn import CompGCNEncoder, link_prediction_loss, score_all
from pipeline.encoders.vocabulary import RELATION_NAMES
from pipeline.graphs.graph import KnowledgeGraph, Triple
from pipeline.reproducibility import seed_torch

RELATION_INDEX = {r: i for i, r in enumerate(RELATION_NAMES)}
NUM_RELATIONS = len(RELATION_NAMES)


class EntityFeatures(nn.Module):
    """Initial entity features: semantic name vectors (inductive) or a free table.

    ``inductive=True``: features are the fixed semantic vectors of the names, so any
    graph whose names can be embedded is encoded without retraining. ``False``: a learned
    embedding per dictionary name (transductive; unseen names raise ``KeyError``).
    """

    def __init__(self, names: list[str], semantic: Tensor | None, inductive: bool, dim: int):
        super().__init__()
        self.inductive = inductive
        self.index = {n: i for i, n in enumerate(names)}
        self.dim = semantic.shape[1] if inductive else dim
        if inductive:
            self.register_buffer("table", semantic.float(), persistent=False)
        else:
            self.table = nn.Parameter(torch.randn(len(names), dim) * 0.1)

    def forward(self, names: list[str], extra: dict[str, Tensor] | None = None) -> Tensor:
        if extra is not None:  # semantic vectors of names outside the dictionary (inductive only)
            rows = [self.table[self.index[n]] if n in self.index else extra[n].to(self.table.device) for n in names]
            return torch.stack(rows)
        return self.table[torch.tensor([self.index[n] for n in names], dtype=torch.long, device=self.table.device)]


@dataclass
class GraphData:
    """A graph ready for the encoder: its entity names and typed edges (message passing)."""

    graph_id: str
    names: list[str]           # entity names, row order of the encoder's input/output
    edge_index: Tensor         # [2, E] head -> tail
    edge_type: Tensor          # [E]
    targets: list[Triple]      # triples to predict (== message-passing triples in training)


def to_graph_data(graph: KnowledgeGraph, message_triples: list[Triple] | None = None,
                  targets: list[Triple] | None = None) -> GraphData:
    triples = list(graph.triples) if message_triples is None else message_triples
    names = list(graph.entities)
    idx = {n: i for i, n in enumerate(names)}
    edge_index = torch.tensor([[idx[h] for h, _, _ in triples], [idx[t] for _, _, t in triples]], dtype=torch.long)
    edge_type = torch.tensor([RELATION_INDEX[r] for _, r, _ in triples], dtype=torch.long)
    return GraphData(graph.graph_id, names, edge_index.reshape(2, -1), edge_type,
                     targets if targets is not None else triples)


def hold_out_edges(graph: KnowledgeGraph, fraction: float, rng: random.Random) -> tuple[list[Triple], list[Triple]]:
    """(kept, held_out): about ``fraction`` of the edges, never an entity's last edge."""
    degree: dict[str, int] = defaultdict(int)
    for h, _, t in graph.triples:
        degree[h] += 1
        degree[t] += 1
    order = list(graph.triples)
    rng.shuffle(order)
    want = round(fraction * len(order))
    held: set[Triple] = set()
    for h, r, t in order:
        if len(held) >= want:
            break
        if degree[h] > 1 and degree[t] > 1:
            held.add((h, r, t))
            degree[h] -= 1
            degree[t] -= 1
    return [tr for tr in graph.triples if tr not in held], [tr for tr in graph.triples if tr in held]


class LinkPredictor(nn.Module):
    """Entity features -> CompGCN encoder -> DistMult/TransE scores."""

    def __init__(self, features: EntityFeatures, encoder: CompGCNEncoder, score: str):
        super().__init__()
        self.features, self.encoder, self.score = features, encoder, score

    @property
    def device(self) -> torch.device:
        return self.features.table.device

    def encode(self, batch: Batch, names: list[str], extra: dict[str, Tensor] | None = None) -> tuple[Tensor, Tensor]:
        batch = batch.to(self.device)
        return self.encoder(self.features(names, extra), batch.edge_index, batch.edge_type)


def _batch(items: list[GraphData]) -> tuple[Batch, list[str], list[int]]:
    data = [Data(edge_index=g.edge_index, edge_type=g.edge_type, num_nodes=len(g.names)) for g in items]
    names = [n for g in items for n in g.names]
    offsets, acc = [], 0
    for g in items:
        offsets.append(acc)
        acc += len(g.names)
    return Batch.from_data_list(data), names, offsets


def _queries(items: list[GraphData], offsets: list[int]) -> tuple[Tensor, Tensor, Tensor, Tensor]:
    """Unique (entity, relation) queries of the batch, both directions, with their answers.

    Returns heads [Q], rels [Q] (inverse = r + R), graph of each query [Q], and
    answers as a sparse list of (query, node) pairs [2, A].
    """
    answers: dict[tuple[int, int], list[int]] = defaultdict(list)
    graph_of: dict[tuple[int, int], int] = {}
    for gi, (g, off) in enumerate(zip(items, offsets)):
        idx = {n: i + off for i, n in enumerate(g.names)}
        for h, r, t in g.targets:
            fwd, inv = (idx[h], RELATION_INDEX[r]), (idx[t], RELATION_INDEX[r] + NUM_RELATIONS)
            answers[fwd].append(idx[t])
            answers[inv].append(idx[h])
            graph_of[fwd] = graph_of[inv] = gi
    keys = list(answers)
    heads = torch.tensor([k[0] for k in keys], dtype=torch.long)
    rels = torch.tensor([k[1] for k in keys], dtype=torch.long)
    graphs = torch.tensor([graph_of[k] for k in keys], dtype=torch.long)
    pairs = torch.tensor([(q, a) for q, k in enumerate(keys) for a in answers[k]], dtype=torch.long).t()
    return heads, rels, graphs, pairs


@dataclass
class TrainConfig:
    epochs: int
    batch_graphs: int
    lr: float
    label_smoothing: float
    seed: int


def train_link_prediction(model: LinkPredictor, graphs: list[GraphData], cfg: TrainConfig,
                          log: Callable[[str], None] = lambda s: None) -> list[float]:
    """Train in place; returns the mean loss of every epoch."""
    seed_torch(cfg.seed)
    rng = random.Random(cfg.seed)
    opt = torch.optim.Adam(model.parameters(), lr=cfg.lr)
    curve = []
    for epoch in range(1, cfg.epochs + 1):
        model.train()
        order = list(range(len(graphs)))
        rng.shuffle(order)
        total, steps = 0.0, 0
        for i in range(0, len(order), cfg.batch_graphs):
            items = [graphs[j] for j in order[i:i + cfg.batch_graphs]]
            batch, names, offsets = _batch(items)
            heads, rels, qgraph, pairs = (t.to(model.device) for t in _queries(items, offsets))
            batch = batch.to(model.device)   # (encode moves it too; qgraph is compared with batch.batch)
            ent, rel = model.encode(batch, names)
            logits = score_all(ent[heads], rel[rels], ent, model.score)              # [Q, N]
            targets = torch.zeros_like(logits)
            targets[pairs[0], pairs[1]] = 1.0
            mask = (qgraph.unsqueeze(1) == batch.batch.unsqueeze(0)).float()         # same graph only
            loss = link_prediction_loss(logits, targets, mask, cfg.label_smoothing)
            opt.zero_grad()
            loss.backward()
            opt.step()
            total += loss.item()
            steps += 1
        curve.append(total / max(1, steps))
        log(f"epoch {epoch}/{cfg.epochs} loss {curve[-1]:.4f}")
    return curve


@torch.no_grad()
def evaluate_link_prediction(model: LinkPredictor, graphs: list[KnowledgeGraph],
                             held_out: dict[str, list[Triple]]) -> dict[str, float]:
    """Filtered MRR and Hits@1/3/10 of held-out edges, tails and heads, averaged; plus the
    MRR of each relation under ``by_relation``."""
    model.eval()
    ranks: list[float] = []
    relation_ranks: dict[str, list[float]] = defaultdict(list)
    for g in graphs:
        test = held_out.get(g.graph_id, [])
        if not test:
            continue
        test_set = set(test)
        kept = [t for t in g.triples if t not in test_set]
        data = to_graph_data(g, kept, test)
        batch, names, _ = _batch([data])
        ent, rel = model.encode(batch, names)
        idx = {n: i for i, n in enumerate(names)}
        true_tails: dict[tuple[int, int], set[int]] = defaultdict(set)
        for h, r, t in g.triples:
            true_tails[(idx[h], RELATION_INDEX[r])].add(idx[t])
            true_tails[(idx[t], RELATION_INDEX[r] + NUM_RELATIONS)].add(idx[h])
        for h, r, t in test:
            for q, rr, a in ((idx[h], RELATION_INDEX[r], idx[t]), (idx[t], RELATION_INDEX[r] + NUM_RELATIONS, idx[h])):
                scores = score_all(ent[q:q + 1], rel[rr:rr + 1], ent, model.score)[0]
                target = scores[a].item()
                others = torch.tensor(sorted(true_tails[(q, rr)] - {a}), dtype=torch.long, device=scores.device)
                if len(others):
                    scores[others] = -float("inf")
                ranks.append(1.0 + float((scores > target).sum()))
                relation_ranks[r].append(ranks[-1])
    if not ranks:
        return {"mrr": 0.0, "hits@1": 0.0, "hits@3": 0.0, "hits@10": 0.0, "queries": 0, "by_relation": {}}
    r = torch.tensor(ranks)
    return {"mrr": float((1 / r).mean()), "hits@1": float((r <= 1).float().mean()),
            "hits@3": float((r <= 3).float().mean()), "hits@10": float((r <= 10).float().mean()),
            "queries": len(ranks),
            "by_relation": {rel: round(float((1 / torch.tensor(v)).mean()), 4)
                            for rel, v in sorted(relation_ranks.items())}}


@torch.no_grad()
def embed_graph(model: LinkPredictor, graph: KnowledgeGraph,
                extra: dict[str, Tensor] | None = None) -> tuple[list[str], Tensor]:
    """Structural embedding of every entity and (forward) relation of ``graph``.

    Returns (names, vectors [n_entities + n_relations, embed_dim]) with entities first in
    ``graph.entities`` order, then ``graph.relations``. ``extra`` supplies semantic vectors
    of names outside the training dictionary (inductive embedding of a new graph).
    """
    model.eval()
    data = to_graph_data(graph)
    batch, names, _ = _batch([data])
    ent, rel = model.encode(batch, names, extra)
    rel_rows = torch.tensor([RELATION_INDEX[r] for r in graph.relations], dtype=torch.long, device=rel.device)
    return names + list(graph.relations), torch.cat([ent, rel[rel_rows]]).cpu()

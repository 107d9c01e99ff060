"""Questions -> model inputs: grounding, the token budget, and collation into a :class:`Batch`.

:class:`QAInputs` is shared by training and inference, so both see a question the same
way: link its entities (:class:`EntityLinker`), choose the graph tokens that fit the context
budget (:func:`select_graph_tokens`), tokenise the task text, and point the gold answer
entities (and, for the program decoder, the gold fact's anchor) at their token indices.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass

import torch

from pipeline.alignment.context import PromptLayout, select_graph_tokens
from pipeline.alignment.generation import answer_ids
from pipeline.alignment.linking import EntityLinker
from pipeline.alignment.model import ANCHOR_FEATURES, ORDER_FREQUENCIES, STRUCTURE_FEATURES, Batch
from pipeline.alignment.pointer import target_sequences
from pipeline.alignment.program import anchor_target, program_targets
from pipeline.encoders.link_prediction import NUM_RELATIONS, RELATION_INDEX, GraphData, to_graph_data
from pipeline.encoders.tokens import VectorLookup
from pipeline.encoders.vocabulary import Dictionary
from pipeline.graphs.graph import KnowledgeGraph
from pipeline.graphs.schema import ENTITY_TYPES

# (graph, semantic vectors of names outside the dictionary) -> (names, structural vectors
# [n, d_s]) of the graph's entities and relations (paper mode)
StructuralSource = Callable[[KnowledgeGraph, Mapping[str, torch.Tensor]], tuple[list[str], torch.Tensor]]


@dataclass
class Example:
    """One question, grounded in its graph."""

    graph_id: str
    question: str
    anchors: list[str]             # linked entities, question order
    tokens: list[str]              # graph token names, dictionary order
    text_ids: list[int]            # task + question ids
    answer: list[str]              # gold entities in order ([] when unknown)
    targets: list[int] | None      # their token indices; None if one is outside the tokens
    context_length: int
    category: str | None = None    # the fact asked for (program decoder; None when unknown)
    anchor: int | None = None      # the fact's anchor's token index; None if unknown or outside the tokens

    def trainable(self, decoder: str) -> bool:
        """Whether the example can be trained on: its answer (pointer, generate) or its
        query (program: category and anchor) lies in its tokens."""
        if decoder == "program":
            return self.category is not None and self.anchor is not None
        return self.targets is not None


def structure_features(graph: KnowledgeGraph, data: GraphData) -> torch.Tensor:
    """What each entity is and where it sits in the process: [N, STRUCTURE_FEATURES].

    Columns: the entity type one-hot (schema order), a flag for steps and operations, and
    a sinusoidal code of their position in process order (the product's steps; all its
    operations), so ordered answers ("in assembly order") can be read off the tokens.
    """
    types = {t: i for i, t in enumerate(ENTITY_TYPES)}
    position = {e: i for i, e in enumerate(graph.steps())}
    position.update({e: i for i, e in enumerate(graph.all_operations())})
    out = torch.zeros(len(data.names), STRUCTURE_FEATURES)
    freq = torch.tensor([1.0 / 2 ** k for k in range(ORDER_FREQUENCIES)])
    for i, name in enumerate(data.names):
        out[i, types[graph.entity_types[name]]] = 1.0
        if name in position:
            angle = position[name] * freq
            out[i, len(types)] = 1.0
            out[i, len(types) + 1:] = torch.cat([torch.sin(angle), torch.cos(angle)])
    return out


def anchor_features(data: GraphData, anchors: list[int]) -> torch.Tensor:
    """How each entity touches the question's anchors: [N, 2R + 1].

    Column r counts edges (anchor, r, entity), column R + r edges (entity, r, anchor), and
    the last column flags the anchors themselves. Message passing starts from these, so
    the encoder knows from its first layer which entities the question is about and how
    their neighbours relate to them.
    """
    out = torch.zeros(len(data.names), ANCHOR_FEATURES)
    if not anchors:
        return out
    is_anchor = torch.zeros(len(data.names), dtype=torch.bool)
    is_anchor[anchors] = True
    head, tail = data.edge_index
    forward = is_anchor[head]
    out.index_put_((tail[forward], data.edge_type[forward]), torch.ones(int(forward.sum())), accumulate=True)
    backward = is_anchor[tail]
    out.index_put_((head[backward], data.edge_type[backward] + NUM_RELATIONS), torch.ones(int(backward.sum())),
                   accumulate=True)
    out[anchors, -1] = 1.0
    return out


class QAInputs:
    """Builds :class:`Example` s and :class:`Batch` es for one backbone and token dictionary."""

    def __init__(self, tokenizer, layout: PromptLayout, dictionary: Dictionary, semantic: VectorLookup,
                 context_tokens: int, max_graph_tokens: int, fuzzy_cutoff: float,
                 structural: StructuralSource | None = None, ablation: str = "none"):
        self.tokenizer, self.layout, self.dictionary, self.semantic = tokenizer, layout, dictionary, semantic
        self.ablation = ablation          # no_relation / no_entity take those tokens out of the context
        self.context_tokens, self.max_graph_tokens, self.fuzzy_cutoff = context_tokens, max_graph_tokens, fuzzy_cutoff
        self.structural = structural
        self.extra_semantic: dict[str, torch.Tensor] = {}       # vectors of names outside the dictionary
        self._linkers: dict[str, EntityLinker] = {}
        self._structural: dict[str, VectorLookup] = {}
        self._graph_inputs: dict[str, tuple[GraphData, dict[str, int], torch.Tensor]] = {}

    # ---- examples ----------------------------------------------------------------------
    def linker(self, graph: KnowledgeGraph) -> EntityLinker:
        if graph.graph_id not in self._linkers or self._linkers[graph.graph_id].graph is not graph:
            self._linkers[graph.graph_id] = EntityLinker(graph, self.fuzzy_cutoff)
        return self._linkers[graph.graph_id]

    def example(self, graph: KnowledgeGraph, question: str, answer: list[str] | None = None,
                category: str | None = None, anchor: str | None = None) -> Example:
        """``question`` grounded in ``graph``; ``answer``, ``category`` and ``anchor`` (the gold
        fact, for training) are located among its tokens."""
        anchors = self.linker(graph).anchors(question)
        text = self.layout.text_ids(self.tokenizer, question)
        budget = self.layout.graph_budget(self.context_tokens, len(text), self.max_graph_tokens)
        tokens = select_graph_tokens(graph, anchors, self.dictionary, budget)
        if self.ablation == "no_relation":       # the same entities, without the relation rows
            tokens = [n for n in tokens if n in graph.entity_types]
        index = {n: i for i, n in enumerate(tokens)}
        answer = list(answer or [])
        targets = [index[a] for a in answer] if all(a in index for a in answer) else None
        in_context = sum(self.in_context(graph, n) for n in tokens)
        return Example(graph.graph_id, question, anchors, tokens, text, answer, targets,
                       self.layout.length(in_context, len(text)), category, anchor_target(tokens, anchor))

    def in_context(self, graph: KnowledgeGraph, token: str) -> bool:
        """Whether the backbone reads ``token`` (under no_entity, entities are candidates only)."""
        return not (self.ablation == "no_entity" and token in graph.entity_types)

    # ---- batches -----------------------------------------------------------------------
    def _semantic_rows(self, names: list[str]) -> torch.Tensor:
        return self.semantic.rows(names, self.extra_semantic, what="semantic embedding")

    def _structural_rows(self, graph: KnowledgeGraph, names: list[str]) -> torch.Tensor:
        if graph.graph_id not in self._structural:
            self._structural[graph.graph_id] = VectorLookup(*self.structural(graph, self.extra_semantic))
        return self._structural[graph.graph_id].rows(names, what="structural embedding")

    def collate(self, examples: list[Example], graphs: Mapping[str, KnowledgeGraph], decoder: str,
                with_targets: bool = True) -> Batch:
        """Pad ``examples`` into one batch (targets only when ``with_targets``)."""
        width = max(len(e.tokens) for e in examples)
        entity_mask = torch.zeros(len(examples), width, dtype=torch.bool)
        semantic = []
        for b, e in enumerate(examples):
            semantic.append(self._semantic_rows(e.tokens))
            for j, n in enumerate(e.tokens):
                entity_mask[b, j] = n in graphs[e.graph_id].entity_types
        batch = Batch(text_ids=[torch.tensor(e.text_ids, dtype=torch.long) for e in examples],
                      token_counts=[len(e.tokens) for e in examples], semantic=torch.cat(semantic),
                      token_rows=torch.zeros(0, dtype=torch.long), entity_mask=entity_mask)
        if self.ablation == "no_entity":
            batch.in_context = torch.tensor(
                [self.in_context(graphs[e.graph_id], n) for e in examples for n in e.tokens], dtype=torch.bool)
        if self.structural is None:
            self._anchored_graphs(batch, examples, graphs)
        else:
            batch.structural = torch.cat([self._structural_rows(graphs[e.graph_id], e.tokens) for e in examples])
            batch.token_rows = torch.arange(batch.structural.shape[0])
        if with_targets:
            if decoder == "pointer":
                batch.pointer_targets = target_sequences([e.targets or [] for e in examples], width)
            elif decoder == "program":
                batch.program_targets = program_targets([e.category for e in examples], [e.anchor for e in examples])
            else:
                batch.answer_ids = [torch.tensor(answer_ids(self.tokenizer, e.answer), dtype=torch.long)
                                    for e in examples]
        return batch

    def _graph_input(self, graph: KnowledgeGraph) -> tuple[GraphData, dict[str, int], torch.Tensor]:
        """(edges, node index, [semantic rows, structure features] [N, d_t + S]) of a graph, once."""
        cached = self._graph_inputs.get(graph.graph_id)
        if cached is None or cached[0].names != list(graph.entities):
            data = to_graph_data(graph)
            cached = (data, {n: i for i, n in enumerate(data.names)},
                      torch.cat([self._semantic_rows(data.names), structure_features(graph, data)], dim=1))
            self._graph_inputs[graph.graph_id] = cached
        return cached

    def _anchored_graphs(self, batch: Batch, examples: list[Example], graphs: Mapping[str, KnowledgeGraph]) -> None:
        """The disjoint union of the questions' graphs; node features [semantic, structure,
        anchor features]."""
        features, edges, types, entity_rows, relation_rows = [], [], [], [], []
        offset = 0
        for e in examples:
            data, node, semantic = self._graph_input(graphs[e.graph_id])
            features.append(torch.cat([semantic, anchor_features(data, [node[a] for a in e.anchors if a in node])],
                                      dim=1))
            edges.append(data.edge_index + offset)
            types.append(data.edge_type)
            for n in e.tokens:
                if n in node:
                    entity_rows.append(offset + node[n])
                    relation_rows.append(-1)
                else:
                    entity_rows.append(-1)
                    relation_rows.append(RELATION_INDEX[n])
            offset += len(data.names)
        # relation rows follow the N node rows in the model's structural table
        batch.token_rows = torch.tensor([r if r >= 0 else offset + q for r, q in zip(entity_rows, relation_rows)],
                                        dtype=torch.long)
        batch.node_features = torch.cat(features)
        batch.edge_index = torch.cat(edges, dim=1)
        batch.edge_type = torch.cat(types)

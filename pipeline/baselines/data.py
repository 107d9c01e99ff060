"""Questions -> text-baseline inputs: retrieval, the prompt, its mentions, collation, answering.

:class:`TextInputs` mirrors :class:`pipeline.alignment.data.QAInputs` for the text
baselines, so training (:func:`pipeline.alignment.training.train`) and scoring
(:func:`pipeline.alignment.inference.score_records`) run them unchanged.

Per question: link its entities, cut the graph's knowledge into chunks
(:mod:`pipeline.baselines.knowledge`), retrieve what fits
``min(retrieval_tokens, window - rest of the prompt)`` tokens, build the prompt, tokenise it
with offsets and map every entity mention to its tokens. The pointer's candidates are the
mentioned entities, in order of first mention.
"""

from __future__ import annotations

import time
from collections.abc import Mapping
from dataclasses import dataclass, replace
from functools import lru_cache

import torch
from torch.nn.utils.rnn import pad_sequence

from pipeline.alignment.context import PromptLayout
from pipeline.alignment.generation import SEPARATOR, answer_ids, greedy_generate
from pipeline.alignment.inference import Answer
from pipeline.alignment.linking import EntityLinker
from pipeline.alignment.pointer import target_sequences
from pipeline.baselines.knowledge import Chunk, document_chunks, triple_chunks
from pipeline.baselines.model import TextBatch, TextQAModel
from pipeline.baselines.prompts import knowledge_prompt, overhead
from pipeline.baselines.retrieval import retrieve
from pipeline.errors import GraphError
from pipeline.graphs.graph import KnowledgeGraph


@dataclass
class TextExample:
    graph_id: str
    question: str
    input_ids: list[int]           # [prefix] prompt [suffix]
    candidates: list[str]          # mentioned entities, first-mention order
    mention_tokens: list[list[int]]   # per candidate, its token positions in input_ids
    query_tokens: list[int]        # positions of the task + question tokens
    answer: list[str]
    targets: list[int] | None      # candidate indices of the answer; None if one is not mentioned
    truncated: bool                # the retriever left knowledge out
    context_length: int


class TextInputs:
    def __init__(self, tokenizer, layout: PromptLayout, source: str, retrieval_tokens: int, window: int,
                 fuzzy_cutoff: float, documents: Mapping[str, str] | None = None):
        if source == "document" and documents is None:
            raise GraphError("the document baselines need the products' process sheets")
        self.tokenizer, self.layout, self.source = tokenizer, layout, source
        self.retrieval_tokens, self.window, self.fuzzy_cutoff = retrieval_tokens, window, fuzzy_cutoff
        self.documents = documents or {}
        self._linkers: dict[str, EntityLinker] = {}
        self._chunks: dict[str, list[Chunk]] = {}
        self.count_tokens = lru_cache(maxsize=None)(
            lambda text: len(tokenizer(text, add_special_tokens=False)["input_ids"]))

    def chunks(self, graph: KnowledgeGraph) -> list[Chunk]:
        if graph.graph_id not in self._chunks:
            if self.source == "text_triple":
                self._chunks[graph.graph_id] = triple_chunks(graph)
            elif graph.product in self.documents:
                self._chunks[graph.graph_id] = document_chunks(self.documents[graph.product], graph)
            else:
                raise GraphError(f"graph {graph.graph_id}: no process sheet for product {graph.product} "
                                 "(random graphs have no document)")
        return self._chunks[graph.graph_id]

    def example(self, graph: KnowledgeGraph, question: str, answer: list[str] | None = None,
                category: str | None = None, anchor: str | None = None) -> TextExample:
        """``question`` with its retrieved knowledge; ``category`` and ``anchor`` (the gold
        fact, which :func:`pipeline.alignment.flows.ground` passes to any model's inputs) are
        not used: the baselines' pointer learns from the answer alone."""
        if graph.graph_id not in self._linkers:
            self._linkers[graph.graph_id] = EntityLinker(graph, self.fuzzy_cutoff)
        anchors = self._linkers[graph.graph_id].anchors(question)
        chunks = self.chunks(graph)
        specials = len(self.layout.prefix) + len(self.layout.suffix)
        room = self.window - specials - self.count_tokens(overhead(self.source, question)) - 2
        got = retrieve(chunks, graph, anchors, question, min(self.retrieval_tokens, max(0, room)),
                       lambda text: self.count_tokens(text) + 1)     # + 1: the separator
        prompt = knowledge_prompt(self.source, [chunks[i] for i in got.indices], question)
        encoded = self.tokenizer(prompt.text, add_special_tokens=False, return_offsets_mapping=True)
        shift = len(self.layout.prefix)
        ids = list(self.layout.prefix) + encoded["input_ids"][:self.window - specials] + list(self.layout.suffix)
        offsets = encoded["offset_mapping"][:self.window - specials]
        positions: dict[str, list[int]] = {}
        for start, end, entity in prompt.mentions:
            hit = [shift + i for i, (s, e) in enumerate(offsets) if s < end and e > start]
            if hit:
                positions.setdefault(entity, []).extend(hit)
        candidates = list(positions)
        index = {e: i for i, e in enumerate(candidates)}
        answer = list(answer or [])
        targets = [index[a] for a in answer] if all(a in index for a in answer) else None
        query = [shift + i for i, (s, _) in enumerate(offsets) if s >= prompt.task_start]
        return TextExample(graph.graph_id, question, ids, candidates, [sorted(set(positions[e])) for e in candidates],
                           query, answer, targets, got.truncated, len(ids))

    def collate(self, examples: list[TextExample], graphs: Mapping[str, KnowledgeGraph], decoder: str,
                with_targets: bool = True) -> TextBatch:
        """Pad ``examples`` into one batch (``graphs`` unused: the prompt holds the knowledge)."""
        pad = self.tokenizer.pad_token_id
        answers = ([torch.tensor(answer_ids(self.tokenizer, e.answer), dtype=torch.long) for e in examples]
                   if with_targets and decoder == "generate" else None)
        sequences = [torch.tensor(e.input_ids + (answers[b].tolist() if answers else []), dtype=torch.long)
                     for b, e in enumerate(examples)]
        ids = pad_sequence(sequences, batch_first=True, padding_value=pad)             # [B, L]
        lengths = torch.tensor([len(s) for s in sequences])
        mask = (torch.arange(ids.shape[1])[None] < lengths[:, None]).long()
        width = max(1, max(len(e.candidates) for e in examples))
        mentions = torch.zeros(len(examples), width, ids.shape[1])
        query = torch.zeros(len(examples), ids.shape[1])
        entity_mask = torch.zeros(len(examples), width, dtype=torch.bool)
        for b, e in enumerate(examples):
            for m, tokens in enumerate(e.mention_tokens):
                mentions[b, m, tokens] = 1.0 / len(tokens)
                entity_mask[b, m] = True
            query[b, e.query_tokens] = 1.0 / max(1, len(e.query_tokens))
        batch = TextBatch(ids, mask, mentions, query, entity_mask, [len(e.input_ids) - 1 for e in examples],
                          answer_ids=answers)
        if with_targets and decoder == "pointer":
            batch.pointer_targets = target_sequences([e.targets or [] for e in examples], width)
        return batch


class TextQAEngine:
    """Answers one question at a time, like :class:`pipeline.alignment.inference.QAEngine`."""

    def __init__(self, model: TextQAModel, inputs: TextInputs, max_answer_tokens: int = 96, constrain: bool = True):
        self.model, self.inputs = model.eval(), inputs
        self.max_answer_tokens, self.constrain = max_answer_tokens, constrain

    def prepare(self, graph: KnowledgeGraph) -> None:
        self.inputs.chunks(graph)            # fails early for a graph without knowledge text

    @torch.no_grad()
    def answer(self, graph: KnowledgeGraph, question: str) -> Answer:
        start = time.perf_counter()
        example = self.inputs.example(graph, question)
        model = self.model
        batch = self.inputs.collate([example], {}, model.config.decoder, with_targets=False).to(model.device)
        if model.pointer is not None and example.candidates:
            inputs, hidden, _ = model.encode(batch)
            entities = [example.candidates[i] for i in model.pointer.decode(*model.pointer_inputs(batch, inputs,
                                                                                                  hidden))[0]]
            prediction = SEPARATOR.join(entities)
        elif model.pointer is not None:
            entities, prediction = [], ""          # nothing mentioned: nothing to point at
        else:
            prompt = model.backbone.embed(batch.input_ids)                      # [1, L, H]
            prediction, entities = greedy_generate(model, prompt, model.backbone.tokenizer, self.max_answer_tokens,
                                                   example.candidates if self.constrain else None)
        return Answer(prediction, entities, example.context_length, time.perf_counter() - start)

    @torch.no_grad()
    def answer_batch(self, questions: list[tuple[KnowledgeGraph, str]]) -> list[Answer]:
        """The answers of :meth:`answer` for many (graph, question) pairs in one padded batch
        (pointer decoder; a generating model answers them one at a time), untimed."""
        model = self.model
        if model.pointer is None:
            return [replace(self.answer(g, q), seconds=None) for g, q in questions]
        examples = [self.inputs.example(g, q) for g, q in questions]
        answers = [Answer("", [], e.context_length, None) for e in examples]   # nothing mentioned: nothing to point at
        pointed = [b for b, e in enumerate(examples) if e.candidates]
        if pointed:
            batch = self.inputs.collate([examples[b] for b in pointed], {}, "pointer",
                                        with_targets=False).to(model.device)
            inputs, hidden, _ = model.encode(batch)
            for b, picks in zip(pointed, model.pointer.decode(*model.pointer_inputs(batch, inputs, hidden))):
                entities = [examples[b].candidates[i] for i in picks]
                answers[b] = Answer(SEPARATOR.join(entities), entities, examples[b].context_length, None)
        return answers

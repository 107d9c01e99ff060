"""Answering questions with a trained model and scoring QA sets.

:class:`QAEngine` wraps a :class:`GraphQAModel` and its :class:`QAInputs`. ``answer`` answers
one question (batch 1) and times everything a user waits for once the model is loaded:
linking, token choice, graph encoding, the backbone and decoding. ``answer_batch`` gives the
same answers for many questions at once (up to float rounding in the padded backbone), untimed.
Names a graph has that the token dictionary lacks are embedded by the text encoder first
(``prepare``), outside the timed part, as a new product's graph would be once when it is loaded.

:func:`score_records` answers a whole set in batches and times a spread sample of it at
batch 1 (DESIGN.md's inference time: wall clock a question, model loaded, batch 1).
"""

from __future__ import annotations

import time
from collections import defaultdict
from collections.abc import Callable, Mapping
from dataclasses import dataclass, replace
from typing import Protocol

import torch

from pipeline.alignment.data import Example, QAInputs
from pipeline.alignment.generation import SEPARATOR, greedy_generate
from pipeline.alignment.model import GraphQAModel
from pipeline.alignment.program import FactIndex
from pipeline.errors import GraphError
from pipeline.graphs.graph import KnowledgeGraph
from pipeline.metrics import accuracy, entity_sequence, nlcs, weighted_jaccard
from pipeline.progress import Progress

# names -> semantic vectors, for names outside the dictionary (the text encoder)
NameEmbedder = Callable[[list[str]], Mapping[str, torch.Tensor]]


@dataclass
class Answer:
    prediction: str
    entities: list[str]      # the answer's graph entities (pointer / constrained generation)
    context_length: int
    seconds: float | None    # wall clock at batch 1; None when answered in a batch


class QAEngine:
    def __init__(self, model: GraphQAModel, inputs: QAInputs, max_answer_tokens: int = 96,
                 constrain: bool = True, embed_names: NameEmbedder | None = None):
        self.model, self.inputs = model.eval(), inputs
        self.max_answer_tokens, self.constrain = max_answer_tokens, constrain
        self.embed_names = embed_names
        self._facts: dict[str, FactIndex] = {}

    def prepare(self, graph: KnowledgeGraph) -> None:
        """Embed the graph's names the dictionary has not seen (once per name) and index its
        facts (program decoder): what loading a graph costs once."""
        if self.model.program is not None:
            self.facts(graph)
        names = [*graph.entities, *graph.relations]
        missing = [n for n in names if n not in self.inputs.semantic.index and n not in self.inputs.extra_semantic]
        if missing:
            if self.embed_names is None:
                raise GraphError(f"graph {graph.graph_id}: {len(missing)} name(s) unknown to the model, e.g. "
                                 f"{missing[:3]}, and no text encoder to embed them")
            self.inputs.extra_semantic.update(self.embed_names(missing))

    @torch.no_grad()
    def answer(self, graph: KnowledgeGraph, question: str) -> Answer:
        start = time.perf_counter()
        example = self.inputs.example(graph, question)
        entities, prediction = self._decode(example, graph)
        return Answer(prediction, entities, example.context_length, time.perf_counter() - start)

    @torch.no_grad()
    def answer_batch(self, questions: list[tuple[KnowledgeGraph, str]]) -> list[Answer]:
        """The answers of :meth:`answer` for many (graph, question) pairs in one padded batch
        (pointer and program decoders; a generating model answers them one at a time), untimed."""
        model = self.model
        if model.config.decoder == "generate":
            return [replace(self.answer(g, q), seconds=None) for g, q in questions]
        examples = [self.inputs.example(g, q) for g, q in questions]
        graphs = {g.graph_id: g for g, _ in questions}
        answers = []
        for example, entities in zip(examples, self._choose(examples, graphs)):
            answers.append(Answer(SEPARATOR.join(entities), entities, example.context_length, None))
        return answers

    def _choose(self, examples: list[Example], graphs: Mapping[str, KnowledgeGraph]) -> list[list[str]]:
        """Each example's answer entities from one padded batch (pointer or program decoder)."""
        model = self.model
        batch = self.inputs.collate(examples, graphs, model.config.decoder, with_targets=False).to(model.device)
        keys, mask, query = model.pointer_inputs(batch, model.encode(batch))
        if model.pointer is not None:
            return [[e.tokens[i] for i in picks] for e, picks in zip(examples, model.pointer.decode(keys, mask, query))]
        category, anchor = model.program.log_probs(keys, mask, query)
        return [self.facts(graphs[e.graph_id]).execute(category[b], anchor[b], e.tokens, e.question)
                for b, e in enumerate(examples)]

    def facts(self, graph: KnowledgeGraph) -> FactIndex:
        """The graph's facts by (category, anchor), built once a graph (program decoder)."""
        index = self._facts.get(graph.graph_id)
        if index is None or index.graph is not graph:
            index = self._facts[graph.graph_id] = FactIndex(graph)
        return index

    def _decode(self, example: Example, graph: KnowledgeGraph) -> tuple[list[str], str]:
        model = self.model
        if model.config.decoder != "generate":
            entities = self._choose([example], {graph.graph_id: graph})[0]
            return entities, SEPARATOR.join(entities)
        batch = self.inputs.collate([example], {graph.graph_id: graph}, model.config.decoder,
                                    with_targets=False).to(model.device)
        prompt = model.prompt_sequences(batch)[0][0][None]        # [1, L, H]
        candidates = [n for n in example.tokens if n in graph.entity_types] if self.constrain else None
        prediction, entities = greedy_generate(model, prompt, model.backbone.tokenizer, self.max_answer_tokens,
                                               candidates)
        return entities, prediction


class Answerer(Protocol):
    """What :func:`score_records` needs of an engine (:class:`QAEngine`, a text baseline's)."""

    def prepare(self, graph: KnowledgeGraph) -> None: ...

    def answer(self, graph: KnowledgeGraph, question: str) -> Answer: ...

    def answer_batch(self, questions: list[tuple[KnowledgeGraph, str]]) -> list[Answer]: ...


def timed_indices(count: int, timed: int | None) -> list[int]:
    """``timed`` record indices spread evenly over ``count`` records (all when ``timed`` is
    None or not smaller): the questions whose batch-1 latency is measured."""
    if timed is None or timed >= count:
        return list(range(count))
    return sorted({i * count // timed for i in range(timed)})


def score_records(engine: Answerer, records: list[dict], graphs: Mapping[str, KnowledgeGraph],
                  log: Callable[[str], None] = lambda s: None, batch_size: int = 1,
                  timed_questions: int | None = None) -> tuple[list[dict], dict]:
    """Answer every record (``input``, ``output``, ``graph_id``, optional ``kind``/``category``).

    Records outside the timed sample (:func:`timed_indices`) are answered ``batch_size`` at
    a time (grouped by graph and question length, so padding stays small), then the timed
    ones one at a time with the model warm; their ``seconds`` make ``seconds_per_question``.
    ``batch_size`` 1 with ``timed_questions`` None times every question. ``log`` gets the
    questions answered of the total, the rate and the time left, at most every 30 s.

    Returns the predictions in record order (``input``, ``prediction``, ``output``,
    ``seconds`` (None for batched ones) and audit fields) and the metrics: single-hop Acc,
    multi-hop nLCS and wJaccard, mean in-context length, mean seconds a question,
    per-category accuracy.
    """
    for g in {r["graph_id"] for r in records}:
        engine.prepare(graphs[g])
    timed = set(timed_indices(len(records), timed_questions if batch_size > 1 else None))
    answers: dict[int, Answer] = {}
    batched = sorted((i for i in range(len(records)) if i not in timed),
                     key=lambda i: (records[i]["graph_id"], len(records[i]["input"]), i))
    progress = Progress(len(records), "answering", log, unit="question")   # at most every 30 s
    for start in range(0, len(batched), batch_size):
        chunk = batched[start:start + batch_size]
        answered = engine.answer_batch([(graphs[records[i]["graph_id"]], records[i]["input"]) for i in chunk])
        answers.update(zip(chunk, answered))
        progress.update(len(chunk))
    for i in sorted(timed):
        answers[i] = engine.answer(graphs[records[i]["graph_id"]], records[i]["input"])
        progress.update()
    progress.close()
    predictions = []
    for i, r in enumerate(records):
        a = answers[i]
        predictions.append({"input": r["input"], "prediction": a.prediction, "output": r["output"],
                            "seconds": None if a.seconds is None else round(a.seconds, 5),
                            "graph_id": r["graph_id"], "kind": r.get("kind"),
                            "category": r.get("category"), "level": r.get("level"),
                            "template_seen": r.get("template_seen"), "register": r.get("register"),
                            "context_length": a.context_length,
                            "correct": accuracy(a.prediction, r["output"])})
    return predictions, summarise(predictions)


def summarise(predictions: list[dict]) -> dict:
    """Metrics of a predictions list (see :func:`score_records`), and of its parts where the
    records say: per random-graph ``level`` (``by_level``), per template ``register``
    (``by_register``) and for templates seen in training or held out (``by_template``);
    multi-hop questions by the gold answer's length (``multi_hop_by_answer_length``: 1, 2-3, 4+)."""
    out = _metrics(predictions)
    multi = [p for p in predictions if p.get("kind") == "multi"]
    if multi:
        groups: dict[str, list[dict]] = {}
        for p in multi:
            groups.setdefault(answer_length_group(p["output"]), []).append(p)
        out["multi_hop_by_answer_length"] = {g: _metrics(groups[g]) for g in ANSWER_LENGTHS if g in groups}
    for key, field, name in (("by_level", "level", str), ("by_register", "register", str),
                             ("by_template", "template_seen", lambda seen: "seen" if seen else "held_out")):
        groups = sorted({name(p[field]) for p in predictions if p.get(field) is not None})
        if groups:
            out[key] = {g: _metrics([p for p in predictions if p.get(field) is not None and name(p[field]) == g])
                        for g in groups}
    return out


ANSWER_LENGTHS = ("1", "2-3", "4+")


def answer_length_group(output: str) -> str:
    """The answer-length group of a gold answer (entities joined by ", ")."""
    n = len(entity_sequence(output))
    return "1" if n <= 1 else "2-3" if n <= 3 else "4+"


def _metrics(predictions: list[dict]) -> dict:
    single = [p for p in predictions if p.get("kind") != "multi"]
    multi = [p for p in predictions if p.get("kind") == "multi"]
    by_category: dict[str, list[bool]] = defaultdict(list)
    for p in predictions:
        by_category[p.get("category") or "unknown"].append(accuracy(p["prediction"], p["output"]))
    mean = lambda xs: round(sum(xs) / len(xs), 4) if xs else None  # noqa: E731
    timed = [p["seconds"] for p in predictions if p.get("seconds") is not None]   # batch-1 latencies
    return {
        "questions": len(predictions), "single_hop": len(single), "multi_hop": len(multi),
        "accuracy": mean([float(accuracy(p["prediction"], p["output"])) for p in single]),
        "nlcs": mean([nlcs(p["prediction"], p["output"]) for p in multi]),
        "wjaccard": mean([weighted_jaccard(p["prediction"], p["output"]) for p in multi]),
        "multi_hop_exact": mean([float(accuracy(p["prediction"], p["output"])) for p in multi]),
        "context_tokens": mean([p["context_length"] for p in predictions]),
        "seconds_per_question": round(sum(timed) / len(timed), 5) if timed else None,
        "timed_questions": len(timed),
        "accuracy_by_category": {c: mean([float(x) for x in v]) for c, v in sorted(by_category.items())},
    }

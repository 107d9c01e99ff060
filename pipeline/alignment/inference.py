"""Answering questions with a trained model, one at a time (batch 1), and scoring QA sets.

:class:`QAEngine` wraps a :class:`GraphQAModel` and its :class:`QAInputs`. ``answer`` times
everything a user waits for once the model is loaded: linking, token choice, graph
encoding, the backbone and decoding. Names a graph has that the token dictionary lacks are
embedded by the text encoder first (``prepare``), outside the timed part, as a new product's
graph would be once when it is loaded.
"""

from __future__ import annotations

import time
from collections import defaultdict
from collections.abc import Callable, Mapping
from dataclasses import dataclass

import torch

from pipeline.alignment.data import Example, QAInputs
from pipeline.alignment.generation import SEPARATOR, greedy_generate
from pipeline.alignment.model import GraphQAModel
from pipeline.errors import GraphError
from pipeline.graphs.graph import KnowledgeGraph
from pipeline.metrics import accuracy, nlcs, weighted_jaccard

# names -> semantic vectors, for names outside the dictionary (the text encoder)
NameEmbedder = Callable[[list[str]], Mapping[str, torch.Tensor]]


@dataclass
class Answer:
    prediction: str
    entities: list[str]      # the answer's graph entities (pointer / constrained generation)
    context_length: int
    seconds: float


class QAEngine:
    def __init__(self, model: GraphQAModel, inputs: QAInputs, max_answer_tokens: int = 96,
                 constrain: bool = True, embed_names: NameEmbedder | None = None):
        self.model, self.inputs = model.eval(), inputs
        self.max_answer_tokens, self.constrain = max_answer_tokens, constrain
        self.embed_names = embed_names

    def prepare(self, graph: KnowledgeGraph) -> None:
        """Embed the graph's names the dictionary has not seen (once per name)."""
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

    def _decode(self, example: Example, graph: KnowledgeGraph) -> tuple[list[str], str]:
        model = self.model
        batch = self.inputs.collate([example], {graph.graph_id: graph}, model.config.decoder,
                                    with_targets=False).to(model.device)
        if model.pointer is not None:
            keys, mask, query = model.pointer_inputs(batch, model.encode(batch))
            entities = [example.tokens[i] for i in model.pointer.decode(keys, mask, query)[0]]
            return entities, SEPARATOR.join(entities)
        prompt = model.prompt_sequences(batch)[0][0][None]        # [1, L, H]
        candidates = [n for n in example.tokens if n in graph.entity_types] if self.constrain else None
        prediction, entities = greedy_generate(model, prompt, model.backbone.tokenizer, self.max_answer_tokens,
                                               candidates)
        return entities, prediction


def score_records(engine: QAEngine, records: list[dict], graphs: Mapping[str, KnowledgeGraph],
                  log: Callable[[str], None] = lambda s: None) -> tuple[list[dict], dict]:
    """Answer every record (``input``, ``output``, ``graph_id``, optional ``kind``/``category``).

    Returns the predictions (``input``, ``prediction``, ``output``, ``seconds`` and audit
    fields) and the metrics: single-hop Acc, multi-hop nLCS and wJaccard, mean in-context
    length, mean seconds a question, per-category accuracy.
    """
    for g in {r["graph_id"] for r in records}:
        engine.prepare(graphs[g])
    predictions = []
    for i, r in enumerate(records):
        a = engine.answer(graphs[r["graph_id"]], r["input"])
        predictions.append({"input": r["input"], "prediction": a.prediction, "output": r["output"],
                            "seconds": round(a.seconds, 5), "graph_id": r["graph_id"], "kind": r.get("kind"),
                            "category": r.get("category"), "level": r.get("level"),
                            "context_length": a.context_length,
                            "correct": accuracy(a.prediction, r["output"])})
        if (i + 1) % 500 == 0:
            log(f"{i + 1}/{len(records)} answered")
    return predictions, summarise(predictions)


def summarise(predictions: list[dict]) -> dict:
    """Metrics of a predictions list (see :func:`score_records`); random graphs' predictions
    (with a ``level``) are also scored per level under ``by_level``."""
    out = _metrics(predictions)
    levels = sorted({p["level"] for p in predictions if p.get("level")})
    if levels:
        out["by_level"] = {lvl: _metrics([p for p in predictions if p.get("level") == lvl]) for lvl in levels}
    return out


def _metrics(predictions: list[dict]) -> dict:
    single = [p for p in predictions if p.get("kind") != "multi"]
    multi = [p for p in predictions if p.get("kind") == "multi"]
    by_category: dict[str, list[bool]] = defaultdict(list)
    for p in predictions:
        by_category[p.get("category") or "unknown"].append(accuracy(p["prediction"], p["output"]))
    mean = lambda xs: round(sum(xs) / len(xs), 4) if xs else None  # noqa: E731
    return {
        "questions": len(predictions), "single_hop": len(single), "multi_hop": len(multi),
        "accuracy": mean([float(accuracy(p["prediction"], p["output"])) for p in single]),
        "nlcs": mean([nlcs(p["prediction"], p["output"]) for p in multi]),
        "wjaccard": mean([weighted_jaccard(p["prediction"], p["output"]) for p in multi]),
        "multi_hop_exact": mean([float(accuracy(p["prediction"], p["output"])) for p in multi]),
        "context_tokens": mean([p["context_length"] for p in predictions]),
        "seconds_per_question": round(sum(p["seconds"] for p in predictions) / max(1, len(predictions)), 5),
        "accuracy_by_category": {c: mean([float(x) for x in v]) for c, v in sorted(by_category.items())},
    }

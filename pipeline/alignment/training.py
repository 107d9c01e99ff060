"""Alignment tuning: train the projectors (and the anchored GCN, the pointer) around the
frozen backbone with the AssemMate loss; AdamW with warm-up and cosine decay.

Deterministic by seed: the example order of every epoch comes from ``random.Random(seed)``
and parameter initialisation from ``torch.manual_seed(seed)`` (set before building the model).
"""

from __future__ import annotations

import random
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Protocol

import torch
from transformers import get_cosine_schedule_with_warmup

from pipeline.alignment.data import Example, QAInputs
from pipeline.alignment.loss import alignment_loss
from pipeline.alignment.model import GraphQAModel
from pipeline.graphs.graph import KnowledgeGraph


@dataclass(frozen=True)
class TrainSettings:
    epochs: int
    batch_size: int
    lr: float
    weight_decay: float
    warmup_fraction: float
    grad_clip: float
    penalty_lambda: float
    penalty_k: int
    penalty_max_ratio: float
    seed: int


@dataclass
class EpochStats:
    epoch: int
    loss: float
    ce: float
    penalty: float
    accuracy: float        # teacher-forced choices that were argmax-correct (pointer) / tokens (generate)
    seconds: float


class Collator(Protocol):
    """What :func:`train` needs of a model's inputs (:class:`QAInputs`, or a text baseline's)."""

    def collate(self, examples: list, graphs: Mapping[str, KnowledgeGraph], decoder: str,
                with_targets: bool = True): ...


def trainable_parameters(model: torch.nn.Module) -> list[torch.nn.Parameter]:
    """Everything that requires grad: never the frozen backbone's own weights (LoRA adapters may)."""
    return [p for p in model.parameters() if p.requires_grad]


def length_bucketed_batches(examples: list[Example], batch_size: int, rng: random.Random,
                            window: int = 32) -> list[list[int]]:
    """Shuffled batches of similar context length (less padding, same examples per epoch).

    The order is shuffled, cut into windows of ``window`` batches, each window sorted by
    context length and cut into batches; then the batches are shuffled.
    """
    order = list(range(len(examples)))
    rng.shuffle(order)
    batches = []
    span = window * batch_size
    for i in range(0, len(order), span):
        chunk = sorted(order[i:i + span], key=lambda j: examples[j].context_length)
        batches += [chunk[k:k + batch_size] for k in range(0, len(chunk), batch_size)]
    rng.shuffle(batches)
    return batches


def train(model: GraphQAModel | torch.nn.Module, examples: list[Example], inputs: QAInputs | Collator,
          graphs: Mapping[str, KnowledgeGraph], settings: TrainSettings,
          log: Callable[[str], None] = lambda s: None) -> list[EpochStats]:
    """Train in place on ``examples`` (those whose answer lies in their context).

    ``model`` is a :class:`GraphQAModel` or any module with its ``forward(batch) -> (logits,
    targets)``, ``config.decoder`` and ``device`` (the text baselines' model).
    """
    rng = random.Random(settings.seed)
    params = trainable_parameters(model)
    optimizer = torch.optim.AdamW(params, lr=settings.lr, weight_decay=settings.weight_decay)
    steps = settings.epochs * len(length_bucketed_batches(examples, settings.batch_size, random.Random(0)))
    schedule = get_cosine_schedule_with_warmup(optimizer, round(settings.warmup_fraction * steps), steps)
    decoder = model.config.decoder
    curve = []
    for epoch in range(1, settings.epochs + 1):
        start = time.perf_counter()
        model.train()
        sums = {"loss": 0.0, "ce": 0.0, "penalty": 0.0}
        correct = scored = batches = 0
        for indices in length_bucketed_batches(examples, settings.batch_size, rng):
            chunk = [examples[j] for j in indices]
            batch = inputs.collate(chunk, graphs, decoder).to(model.device)
            logits, targets = model(batch)
            parts = alignment_loss(logits, targets, settings.penalty_lambda, settings.penalty_k,
                                   settings.penalty_max_ratio)
            optimizer.zero_grad(set_to_none=True)
            parts.total.backward()
            torch.nn.utils.clip_grad_norm_(params, settings.grad_clip)
            optimizer.step()
            schedule.step()
            valid = targets != -100
            correct += int((logits.argmax(-1)[valid] == targets[valid]).sum())
            scored += int(valid.sum())
            sums["loss"] += float(parts.total.detach())
            sums["ce"] += float(parts.ce.detach())
            sums["penalty"] += float(parts.penalty.detach())
            batches += 1
        stats = EpochStats(epoch, sums["loss"] / batches, sums["ce"] / batches, sums["penalty"] / batches,
                           correct / max(1, scored), time.perf_counter() - start)
        curve.append(stats)
        log(f"epoch {epoch}/{settings.epochs}: loss {stats.loss:.4f} (ce {stats.ce:.4f}, penalty {stats.penalty:.5f}), "
            f"choice accuracy {stats.accuracy:.3f}, {stats.seconds:.0f} s")
    model.eval()
    return curve

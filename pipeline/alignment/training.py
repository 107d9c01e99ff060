"""Alignment tuning: train the projectors (and the anchored GCN, the pointer) around the
frozen backbone with the AssemMate loss; AdamW with warm-up and cosine decay.

Deterministic by seed: the example order of every epoch comes from ``random.Random(seed)``
and parameter initialisation from ``torch.manual_seed(seed)`` (set before building the model).

Data-parallel when a ``torch.distributed`` process group is initialised
(:mod:`pipeline.distributed.data_parallel`): every rank walks the same batch order, takes
its shard of each batch and DistributedDataParallel averages the gradients.
"""

from __future__ import annotations

import math
import random
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Protocol

import torch

from pipeline.alignment.data import Example, QAInputs
from pipeline.alignment.loss import alignment_loss
from pipeline.alignment.model import GraphQAModel
from pipeline.distributed.data_parallel import all_reduce_sum, current_world
from pipeline.graphs.graph import KnowledgeGraph
from pipeline.params.align import AlignParams
from pipeline.progress import Progress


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

    @classmethod
    def from_params(cls, align: AlignParams, *, seed: int, epochs: int | None = None) -> TrainSettings:
        """The optimiser and loss settings of validated ``align`` params; ``epochs`` replaces
        ``align.epochs`` (the comparison's smaller budget)."""
        return cls(align.epochs if epochs is None else epochs, align.batch_size, align.lr, align.weight_decay,
                   align.warmup_fraction, align.grad_clip, align.penalty_lambda, align.penalty_k,
                   align.penalty_max_ratio, seed)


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


def warmup_cosine(optimizer: torch.optim.Optimizer, warmup_steps: int, total_steps: int
                  ) -> torch.optim.lr_scheduler.LambdaLR:
    """Learning-rate factor rising linearly from 0 over ``warmup_steps``, then half a cosine
    down to 0 at ``total_steps``: transformers' ``get_cosine_schedule_with_warmup``, whose
    module imports the Trainer stack and peft with it (2 s of every stage process)."""
    def factor(step: int) -> float:
        if step < warmup_steps:
            return step / max(1, warmup_steps)
        progress = (step - warmup_steps) / max(1, total_steps - warmup_steps)
        return max(0.0, 0.5 * (1.0 + math.cos(math.pi * progress)))
    return torch.optim.lr_scheduler.LambdaLR(optimizer, factor)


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
          log: Callable[[str], None] = lambda s: None, label: str = "train") -> list[EpochStats]:
    """Train in place on ``examples`` (those whose answer lies in their context).

    ``log`` gets the batches of each epoch as they go (``LABEL epoch 1/2: 120/250 batches,
    0.71 batch/s, 3 min left``, at most every 30 s: :class:`pipeline.progress.Progress`)
    and one summary line an epoch.

    ``model`` is a :class:`GraphQAModel` or any module with its ``forward(batch) -> (logits,
    targets)``, ``config.decoder`` and ``device`` (the text baselines' model). With a process
    group, each rank's loss is weighted by its share of the global batch (so the averaged
    gradient is the batch's) and the curve is the same on every rank.
    """
    world = current_world()
    rng = random.Random(settings.seed)
    params = trainable_parameters(model)
    optimizer = torch.optim.AdamW(params, lr=settings.lr, weight_decay=settings.weight_decay)
    steps = settings.epochs * len(length_bucketed_batches(examples, settings.batch_size, random.Random(0)))
    schedule = warmup_cosine(optimizer, round(settings.warmup_fraction * steps), steps)
    decoder = model.config.decoder
    forward = model
    if world.size > 1:
        # the frozen backbone has no gradients to sync; some projector rows miss some batches
        forward = torch.nn.parallel.DistributedDataParallel(model, find_unused_parameters=True,
                                                            forward_sync_buffers=False)
    curve = []
    for epoch in range(1, settings.epochs + 1):
        start = time.perf_counter()
        model.train()
        # summed over batches: each batch's loss parts weighted by this rank's share of it
        loss_sum = ce_sum = penalty_sum = 0.0
        correct = scored = batches = 0
        order = length_bucketed_batches(examples, settings.batch_size, rng)
        progress = Progress(len(order), f"{label} epoch {epoch}/{settings.epochs}", log, unit="batch")
        for indices in order:
            mine = world.shard(indices)
            share = len(mine) / len(indices)
            # a rank with no example of a short last batch still joins the gradient sync
            chunk = [examples[j] for j in mine or indices[:1]]
            batch = inputs.collate(chunk, graphs, decoder).to(model.device)
            logits, targets = forward(batch)
            parts = alignment_loss(logits, targets, settings.penalty_lambda, settings.penalty_k,
                                   settings.penalty_max_ratio)
            optimizer.zero_grad(set_to_none=True)
            (parts.total * (share * world.size)).backward()
            torch.nn.utils.clip_grad_norm_(params, settings.grad_clip)
            optimizer.step()
            schedule.step()
            batches += 1
            progress.update()
            if not mine:
                continue
            valid = targets != -100
            correct += int((logits.argmax(-1)[valid] == targets[valid]).sum())
            scored += int(valid.sum())
            loss_sum += float(parts.total.detach()) * share
            ce_sum += float(parts.ce.detach()) * share
            penalty_sum += float(parts.penalty.detach()) * share
        progress.close()
        loss_sum, ce_sum, penalty_sum, correct, scored = all_reduce_sum(
            [loss_sum, ce_sum, penalty_sum, correct, scored], model.device)
        stats = EpochStats(epoch, loss_sum / batches, ce_sum / batches, penalty_sum / batches,
                           correct / max(1, scored), time.perf_counter() - start)
        curve.append(stats)
        log(f"epoch {epoch}/{settings.epochs}: loss {stats.loss:.4f} (ce {stats.ce:.4f}, penalty {stats.penalty:.5f}), "
            f"choice accuracy {stats.accuracy:.3f}, {stats.seconds:.0f} s")
    model.eval()
    return curve

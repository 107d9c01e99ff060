"""Prefect flows of the ``align`` and ``evaluate`` stages."""

from __future__ import annotations

import functools
import json
import logging
import time
from dataclasses import dataclass, field, replace
from pathlib import Path

import torch

from pipeline.alignment.base import fine_tuning_records, load_base, product_fingerprints, start_from
from pipeline.alignment.checkpoint import build_qa_model, load_qa_model
from pipeline.alignment.data import Example, QAInputs
from pipeline.alignment.inference import Answerer, QAEngine, score_records
from pipeline.alignment.model import GraphQAModel
from pipeline.alignment.training import EpochStats, TrainSettings, train
from pipeline.distributed.fan_out import describe, fan_out
from pipeline.encoders.store import load_vectors
from pipeline.encoders.vocabulary import Dictionary
from pipeline.errors import ConfigError
from pipeline.graphs.graph import KnowledgeGraph
from pipeline.graphs.store import read_graphs
from pipeline.orchestration import get_run_logger, stage_flow
from pipeline.params.align import AlignParams, with_overrides
from pipeline.params.encoders import TextEncoderParams
from pipeline.params.parallel import ParallelParams
from pipeline.params.scoring import ScoringParams
from pipeline.qa.sampling import comparison_sample
from pipeline.reproducibility import seed_torch


def graphs_by_id(graph_dirs: list[str]) -> dict[str, KnowledgeGraph]:
    return {g.graph_id: g for d in graph_dirs for g in read_graphs(d)}


def read_records(path: str | Path) -> list[dict]:
    try:
        records = json.loads(Path(path).read_text(encoding="utf-8"))
    except (OSError, ValueError) as e:
        raise ConfigError(f"{path}: cannot read QA records ({e}); run the qa stage") from None
    return records


@dataclass
class AlignResult:
    model: GraphQAModel
    dictionary: Dictionary
    semantic: torch.Tensor
    curve: list[EpochStats]
    examples: int                  # trained on
    outside_budget: int            # pairs dropped: an answer entity (program: the anchor) outside the tokens
    mean_context: float
    trainable_parameters: int
    seconds: float
    inputs: QAInputs               # how the model sees a question (for scoring it right away)
    products: dict[str, str] = field(default_factory=dict)   # trained product -> graph fingerprint (base.py)
    init: dict = field(default_factory=lambda: {"from": "scratch"})   # where training started


def ground(inputs: QAInputs, records: list[dict], graphs: dict[str, KnowledgeGraph]) -> list[Example]:
    """Each QA record as a model :class:`Example` (its graph tokens chosen, answer located)."""
    missing = sorted({r["graph_id"] for r in records} - set(graphs))
    if missing:
        raise ConfigError(f"QA records name unknown graphs, e.g. {missing[:3]}; rerun the split and qa stages")
    return [inputs.example(graphs[r["graph_id"]], r["input"], r["answer_entities"], r.get("category"), r.get("anchor"))
            for r in records]


@dataclass(frozen=True)
class BaseStart:
    """Start from the promoted base in ``directory`` (``align.init: base``, :mod:`pipeline.alignment.base`)."""

    directory: str
    text_encoder: TextEncoderParams      # the current text encoder, which the base must share


@stage_flow("align")
def align_flow(train_path: str, graph_dirs: list[str], semantic_dir: str, graph_encoder_dir: str,
               params: AlignParams, seed: int, start: BaseStart | None = None) -> AlignResult:
    """Alignment tuning on the training QA pairs (their graphs: training subgraphs), from a
    fresh model or, with ``start``, fine-tuning the promoted base."""
    return fit_qa_model(train_path, graph_dirs, semantic_dir, graph_encoder_dir, params, seed, start=start)


def fit_qa_model(train_path: str, graph_dirs: list[str], semantic_dir: str, graph_encoder_dir: str,
                 params: AlignParams, seed: int, label: str = "align", start: BaseStart | None = None) -> AlignResult:
    """Build and train a QA model (inside a stage's flow: its logger reports the batches
    and epochs, ``label`` naming the training). With ``start`` the model starts from the
    base and trains on :func:`~pipeline.alignment.base.fine_tuning_records` with
    ``align.base``'s epochs and learning rate."""
    logger = get_run_logger()
    start_time = time.perf_counter()
    dictionary = Dictionary.load(f"{semantic_dir}/dictionary.json")
    names, semantic, _ = load_vectors(f"{semantic_dir}/vectors.safetensors")
    if names != dictionary.names:
        raise ConfigError(f"{semantic_dir}: vectors do not match the dictionary; rerun the text_encoder stage")
    graphs = graphs_by_id(graph_dirs)
    records = read_records(train_path)[:params.train_pairs]
    products = product_fingerprints(records, graphs)
    seed_torch(seed)
    model, inputs = build_qa_model(params, dictionary, semantic, graph_encoder_dir)
    settings = TrainSettings.from_params(params, seed=seed)
    init: dict = {"from": "scratch"}
    if start is not None:
        base = load_base(start.directory, params.base.md5, model, params, start.text_encoder)
        start_from(model, base)
        tuning = fine_tuning_records(records, products, base.products, params.base.replay, seed)
        records = tuning.records
        settings = replace(settings, epochs=params.base.epochs, lr=params.base.lr)
        init = {"from": "base", "base": start.directory, "base_md5": base.md5, "changed_products": tuning.changed,
                "new_pairs": tuning.new_pairs, "replayed_pairs": tuning.replayed_pairs}
        logger.info("from the base %s (md5 %s): %d pairs of %s, new or changed since, and %d replayed",
                    start.directory, base.md5, tuning.new_pairs, ", ".join(tuning.changed), tuning.replayed_pairs)
    grounded = ground(inputs, records, graphs)
    examples = [e for e in grounded if e.trainable(params.decoder)]
    trainable = sum(p.numel() for n, p in model.named_parameters() if not n.startswith("backbone."))
    logger.info("%s mode, %s decoder: %d pairs, %d with every answer entity (program: the anchor) in the "
                "context, %d trainable parameters", params.mode, params.decoder, len(grounded), len(examples),
                trainable)
    curve = train(model, examples, inputs, graphs, settings, log=logger.info, label=label)
    return AlignResult(model.cpu(), dictionary, semantic, curve, len(examples), len(grounded) - len(examples),
                       sum(e.context_length for e in grounded) / max(1, len(grounded)), trainable,
                       time.perf_counter() - start_time, inputs, products, init)


@dataclass
class EvaluationResult:
    predictions: dict[str, list[dict]]     # test set name -> predictions
    metrics: dict[str, dict]


def score_set(named_records: tuple[str, list[dict]], model_dir: str, graphs: dict[str, KnowledgeGraph],
              device: str, scoring: ScoringParams) -> tuple[list[dict], dict]:
    """Load the model in ``model_dir`` and score a (name, records) set (on a Dask worker:
    it logs to the worker's stderr)."""
    name, records = named_records
    return score_engine(name, load_qa_model(model_dir, device), records, graphs, scoring,
                        logger=logging.getLogger(__name__))


def score_engine(name: str, engine: Answerer, records: list[dict], graphs: dict[str, KnowledgeGraph],
                 scoring: ScoringParams, logger: logging.Logger | logging.LoggerAdapter | None = None
                 ) -> tuple[list[dict], dict]:
    """Score a ready engine (a :class:`QAEngine` or a text baseline's) on ``records``;
    progress to ``logger`` (default: the running flow's)."""
    logger = logger or get_run_logger()
    predictions, metrics = score_records(engine, records, graphs, log=lambda m: logger.info("%s: %s", name, m),
                                         batch_size=scoring.batch_size, timed_questions=scoring.timed_questions)
    logger.info("%s: accuracy %s, nLCS %s, wJaccard %s, %.1f context tokens, %s s a question", name,
                metrics["accuracy"], metrics["nlcs"], metrics["wjaccard"], metrics["context_tokens"],
                metrics["seconds_per_question"])
    return predictions, metrics


@stage_flow("evaluate")
def evaluate_flow(model_dir: str, qa_files: dict[str, str], graph_dirs: list[str], device: str,
                  parallel: ParallelParams, scoring: ScoringParams) -> EvaluationResult:
    """Score each QA file (held-out products, random graphs): batched, with a batch-1
    latency sample (``scoring``; :func:`pipeline.alignment.inference.score_records`).

    ``parallel.task_runner``: local scores the sets one after the other in this thread;
    dask scores the sets on the Dask cluster (:func:`score_set`: each worker loads the model).
    """
    graphs = graphs_by_id(graph_dirs)
    out = EvaluationResult({}, {})
    names = list(qa_files)
    if parallel.task_runner == "local":
        # in this thread: each set uses every core, and the timings must not share the CPU
        # with a worker pool (measured: 0.10 s a question in a worker thread, 0.06 s in the
        # main thread, same model)
        engine = load_qa_model(model_dir, device)
        scored = [score_engine(name, engine, read_records(qa_files[name]), graphs, scoring) for name in names]
    else:
        logger = get_run_logger()
        logger.info("scoring %d sets on %s", len(names), describe(parallel, local_workers=1))
        score = functools.partial(score_set, model_dir=model_dir, graphs=graphs, device=device, scoring=scoring)
        scored = fan_out(score, [(name, read_records(qa_files[name])) for name in names], parallel,
                         local_workers=1, progress=lambda n, total: logger.info("%d/%d sets scored", n, total))
    for name, (predictions, metrics) in zip(names, scored):
        out.predictions[name], out.metrics[name] = predictions, metrics
    return out


@dataclass
class AblationResult:
    params: AlignParams                    # the variant's align params
    fit: AlignResult
    predictions: dict[str, list[dict]]     # set name -> predictions on the comparison sample
    metrics: dict[str, dict]


def ablation_params(align: AlignParams, overrides: dict, train_pairs: int | None, epochs: int,
                    name: str = "variant") -> AlignParams:
    """``align`` with a variant's overrides (top-level align keys), on the comparison's
    training budget, validated like ``align`` itself (errors name ``comparison.ablations.NAME.KEY``)."""
    return with_overrides(align, {**overrides, "train_pairs": train_pairs, "epochs": epochs},
                          prefix=f"comparison.ablations.{name}")


@stage_flow("ablate")
def ablation_flow(name: str, train_path: str, qa_files: dict[str, str], sample_sizes: dict[str, int | None],
                  graph_dirs: list[str], semantic_dir: str, graph_encoder_dir: str, params: AlignParams,
                  scoring: ScoringParams, seed: int) -> AblationResult:
    """Train one variant of our model (``params``: see :func:`ablation_params`) and score it
    on the comparison sample of each QA file (:func:`pipeline.qa.sampling.comparison_sample`)."""
    fit = fit_qa_model(train_path, graph_dirs, semantic_dir, graph_encoder_dir, params, seed, label=name)
    graphs = graphs_by_id(graph_dirs)
    model, inputs = fit.model.to(params.device), fit.inputs
    engine = QAEngine(model, inputs, params.max_answer_tokens, params.constrain_generation)
    out = AblationResult(params, fit, {}, {})
    for set_name, path in qa_files.items():
        records = read_records(path)
        chosen = [records[i] for i in comparison_sample(records, sample_sizes[set_name], seed, set_name)]
        out.predictions[set_name], out.metrics[set_name] = score_engine(f"{name}-{set_name}", engine, chosen, graphs,
                                                                        scoring)
    return out

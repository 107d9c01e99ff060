"""Prefect flows of the ``baseline`` stage (train and score one text-knowledge baseline) and
of the ``keyword_rule`` stage (score the rule that needs no training)."""

from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path

from pipeline.alignment.checkpoint import open_backbone
from pipeline.alignment.flows import EvaluationResult, graphs_by_id, ground, read_records, score_engine
from pipeline.alignment.training import EpochStats, TrainSettings, train
from pipeline.baselines.data import TextInputs, TextQAEngine
from pipeline.baselines.keyword_rule import KeywordRule
from pipeline.baselines.model import TextModelConfig, TextQAModel
from pipeline.errors import ConfigError
from pipeline.io import atomic_directory, atomic_write_json, dumps_json
from pipeline.orchestration import get_run_logger, stage_flow
from pipeline.params.align import AlignParams, ComparisonParams
from pipeline.params.scoring import ScoringParams
from pipeline.qa.sampling import comparison_sample
from pipeline.reproducibility import seed_torch


@dataclass
class BaselineResult:
    config: TextModelConfig
    curve: list[EpochStats]               # empty when nothing is trainable
    train_pairs: int                      # grounded training pairs (0 when nothing is trainable)
    trained_on: int                       # of them, with every answer entity mentioned in the prompt
    trainable_parameters: int
    window: int                           # the backbone's context window
    predictions: dict[str, list[dict]]    # set name -> predictions on the comparison sample
    metrics: dict[str, dict]              # set name -> metrics, truncation and answer-in-context rates
    skipped: dict[str, str]               # set name -> why it was not scored
    seconds: float


def read_documents(documents_dir: str | Path) -> dict[str, str]:
    """Product id -> process sheet text (``<PRODUCT>.md``)."""
    paths = sorted(Path(documents_dir).glob("*.md"))
    if not paths:
        raise ConfigError(f"{documents_dir}: no process sheets (*.md)")
    return {p.stem: p.read_text(encoding="utf-8") for p in paths}


def context_window(model: TextQAModel) -> int:
    return int(getattr(model.backbone.model.config, "max_position_embeddings", 512))


@stage_flow("baseline")
def baseline_flow(method: str, train_path: str, qa_files: dict[str, str], graph_dirs: list[str], documents_dir: str,
                  align: AlignParams, comparison: ComparisonParams, scoring: ScoringParams, seed: int,
                  chat: bool = False) -> BaselineResult:
    """Train one baseline (align's backbone, decoder and optimiser; the comparison's budget)
    and score it on each QA file's comparison sample; ``chat``: the prompt as a chat turn."""
    logger = get_run_logger()
    start = time.perf_counter()
    graphs = graphs_by_id(graph_dirs)
    seed_torch(seed)
    config = TextModelConfig.from_params(method, align, comparison, chat)
    model = TextQAModel(config, open_backbone(align.backbone, align.device)).to(align.device)
    window = context_window(model)
    inputs = TextInputs(model.backbone.tokenizer, model.layout, config.source, comparison.retrieval_tokens, window,
                        align.fuzzy_cutoff, read_documents(documents_dir) if config.source == "document" else None)
    trainable = model.trainable_count()
    curve: list[EpochStats] = []
    grounded, examples = [], []
    if trainable:
        grounded = ground(inputs, read_records(train_path), graphs)    # the comparison's pairs (comparison_train)
        examples = [e for e in grounded if e.targets is not None]
        logger.info("%s (%s decoder): %d pairs, %d with every answer entity in the prompt, %d trainable parameters",
                    method, config.decoder, len(grounded), len(examples), trainable)
        settings = TrainSettings.from_params(align, epochs=comparison.epochs, seed=seed)
        curve = train(model, examples, inputs, graphs, settings, log=logger.info, label=method)
    else:
        logger.info("%s: nothing to train (a frozen backbone that generates): answering in context", method)
    engine = TextQAEngine(model.eval(), inputs, align.max_answer_tokens, align.constrain_generation)
    out = BaselineResult(config, curve, len(grounded), len(examples), trainable, window, {}, {}, {}, 0.0)
    sizes = {"test": comparison.test_questions, "random": comparison.random_questions}
    for name, path in qa_files.items():
        all_records = read_records(path)
        chosen = [all_records[i] for i in comparison_sample(all_records, sizes[name], seed, name)]
        if config.source == "document" and any(graphs[r["graph_id"]].product not in inputs.documents for r in chosen):
            out.skipped[name] = "no process sheet exists for these graphs (random graphs have no document)"
            logger.info("%s: %s not scored: %s", method, name, out.skipped[name])
            continue
        seen = [inputs.example(graphs[r["graph_id"]], r["input"], r["answer_entities"]) for r in chosen]
        predictions, metrics = score_engine(f"{method}-{name}", engine, chosen, graphs, scoring)
        metrics["truncation_rate"] = round(sum(e.truncated for e in seen) / max(1, len(seen)), 4)
        metrics["answer_in_context_rate"] = round(sum(e.targets is not None for e in seen) / max(1, len(seen)), 4)
        out.predictions[name], out.metrics[name] = predictions, metrics
    out.seconds = time.perf_counter() - start
    return out


def write_baseline(result: BaselineResult, epochs: int, predictions_dir: str | Path, report_path: str | Path,
                   header: dict) -> None:
    """``predictions_dir/{set}.json`` (all or nothing) and ``report_path``: ``header``, then the
    training (``epochs`` of it, 0 when nothing was trained), its cost and each set's metrics
    (what ``compare`` reads of a baseline)."""
    with atomic_directory(predictions_dir) as tmp:
        for name, predictions in result.predictions.items():
            (tmp / f"{name}.json").write_text(dumps_json(predictions), encoding="utf-8")
    last = result.curve[-1] if result.curve else None
    atomic_write_json(report_path, {
        **header, "source": result.config.source, "lora": result.config.lora, "decoder": result.config.decoder,
        "context_window": result.window, "train_pairs": result.train_pairs, "trained_on": result.trained_on,
        "epochs": epochs if last else 0, "trainable_parameters": result.trainable_parameters,
        "final_loss": round(last.loss, 5) if last else None, "seconds": round(result.seconds, 1),
        **result.metrics, "not_scored": result.skipped,
    })


@stage_flow("keyword_rule")
def keyword_rule_flow(qa_files: dict[str, str], graph_dirs: list[str], fuzzy_cutoff: float,
                      scoring: ScoringParams) -> EvaluationResult:
    """Score the keyword rule on every question of each QA file (evaluate's sets), with
    evaluate's metrics and latency sample."""
    graphs = graphs_by_id(graph_dirs)
    rule = KeywordRule(fuzzy_cutoff)
    out = EvaluationResult({}, {})
    for name, path in qa_files.items():
        out.predictions[name], out.metrics[name] = score_engine(name, rule, read_records(path), graphs, scoring)
    return out

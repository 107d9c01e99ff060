"""Prefect flow of the ``qa`` stage: one mapped task per graph, deterministic by seed."""

from __future__ import annotations

import json
import math
import random
from dataclasses import dataclass
from pathlib import Path

from pipeline.errors import GraphError
from pipeline.graphs.graph import KnowledgeGraph
from pipeline.graphs.store import read_graphs
from pipeline.orchestration import get_run_logger, quote, results, stage_flow, stage_task
from pipeline.params.data import QAParams
from pipeline.qa.paraphrase import paraphrase_records
from pipeline.qa.synthesis import QARecord, exhaustive_graph_questions, sample_graph_questions
from pipeline.qa.templates import split_templates


@dataclass
class QADatasets:
    train: list[QARecord]
    test: list[QARecord]
    random: list[QARecord]
    seen_templates: set[str]
    held_out_templates: set[str]


@stage_task(task_run_name="sample-{tag}-{product}")
def sample_task(graphs: list[KnowledgeGraph], product: str, n_per_graph: int, allowed: set[str], seen: set[str],
                seed: int, tag: str) -> list[QARecord]:
    """Sampled questions for one product's graphs (its whole graph and its subgraphs)."""
    return [r for g in graphs for r in sample_graph_questions(g, n_per_graph, allowed, seen, seed, tag)]


@stage_task(task_run_name="all-facts-{tag}-{product}")
def exhaustive_task(graphs: list[KnowledgeGraph], product: str, allowed: set[str], seen: set[str], seed: int,
                    tag: str, cap: int | None) -> list[QARecord]:
    """One question per fact (or ``cap`` of them) for each of ``graphs``."""
    return [r for g in graphs for r in exhaustive_graph_questions(g, allowed, seen, seed, tag, cap)]


def by_product(graphs: list[KnowledgeGraph]) -> dict[str, list[KnowledgeGraph]]:
    """Graphs grouped by product, in first-appearance order (one mapped task a product)."""
    groups: dict[str, list[KnowledgeGraph]] = {}
    for g in graphs:
        groups.setdefault(g.product, []).append(g)
    return groups


def load_split_graphs(splits_path: str, graph_dirs: list[str]) -> dict[str, list[KnowledgeGraph]]:
    """The graphs of every split of ``splits.json`` ({"train": [ids], ...}), by split name."""
    path = Path(splits_path)
    if not path.is_file():
        raise GraphError(f"{path}: not found (run the split stage)")
    splits = json.loads(path.read_text(encoding="utf-8"))
    graphs = {g.graph_id: g for d in graph_dirs for g in read_graphs(d)}
    missing = sorted({i for ids in splits.values() for i in ids} - graphs.keys())
    if missing:
        raise GraphError(f"{path} names graphs that no graph directory holds: {', '.join(missing[:5])}")
    return {name: [graphs[i] for i in ids] for name, ids in splits.items()}


@stage_flow("qa")
def qa_flow(splits_path: str, graph_dirs: list[str], params: QAParams, seed: int) -> QADatasets:
    """Training pairs from the training graphs and subgraphs (seen templates only); test
    pairs for every fact of the test graphs; random-graph pairs per level (all templates)."""
    logger = get_run_logger()
    splits = load_split_graphs(splits_path, graph_dirs)
    train_graphs = splits["train"] + splits["train_subgraphs"]
    test_graphs = splits["test"]
    random_graphs = {k.removeprefix("random_"): v for k, v in splits.items() if k.startswith("random_")}
    seen, held = split_templates(params.holdout_fraction, seed)
    every = seen | held
    per_graph = math.ceil(params.train_pairs / max(1, len(train_graphs)))
    # Prefect's per-task bookkeeping costs tens of milliseconds, so work is mapped per
    # product (12 + 6 + one task a random level), not per graph.
    train_futures = [sample_task.submit(quote(gs), p, per_graph, seen, seen, seed, "train")
                     for p, gs in by_product(train_graphs).items()]
    test_futures = [exhaustive_task.submit(quote(gs), p, every, seen, seed, "test", params.test_questions_per_graph)
                    for p, gs in by_product(test_graphs).items()]
    random_futures = [(level, exhaustive_task.submit(quote(graphs), level, every, seen, seed, f"random-{level}",
                                                     params.random_questions_per_graph))
                      for level, graphs in random_graphs.items()]
    train = [r for rs in results(train_futures, "training products") for r in rs]
    if len(train) > params.train_pairs:
        keep = sorted(random.Random(f"{seed}/train-subsample").sample(range(len(train)), params.train_pairs))
        train = [train[i] for i in keep]
    if len(train) < params.train_pairs:
        logger.warning("only %d distinct training questions exist (asked for %d)", len(train), params.train_pairs)
    test = [r for rs in results(test_futures, "test products") for r in rs]
    rand = []
    for (level, _), records in zip(random_futures, results([f for _, f in random_futures], "random levels")):
        rand += [{**r, "level": level} for r in records]
    if params.paraphrase.enabled:
        train = paraphrase_records(train, params.paraphrase, logger)
    logger.info("QA pairs: %d train, %d test, %d random", len(train), len(test), len(rand))
    return QADatasets(train, test, rand, seen, held)

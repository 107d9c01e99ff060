"""Prefect flows of the graph stages: ``ingest`` (documents -> graphs) and ``split``.

Flows return data; the stage scripts write it. Problems in user input are returned as
values, not raised inside the flow, so Prefect never prints a traceback for them.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from pipeline.errors import ConfigError, DocumentError, DocumentErrors
from pipeline.graphs.document import AssemblyDocument, parse_document
from pipeline.graphs.graph import KnowledgeGraph
from pipeline.graphs.random_graphs import LEVELS, random_graphs
from pipeline.graphs.store import read_graphs
from pipeline.graphs.subgraphs import sample_subgraphs
from pipeline.orchestration import get_run_logger, quote, results, stage_flow, stage_task


@dataclass
class ParseOutcome:
    path: str
    document: AssemblyDocument | None
    graph: KnowledgeGraph | None
    errors: list[DocumentError]


@stage_task(task_run_name="parse-{path}")
def parse_task(path: str) -> ParseOutcome:
    try:
        document = parse_document(path)
    except DocumentErrors as e:
        return ParseOutcome(path, None, None, e.errors)
    return ParseOutcome(path, document, document.to_graph(), [])


def document_paths(paths: list[str | Path]) -> list[str]:
    """Expand directories to their ``*.md`` files; sorted, so runs are deterministic."""
    out: list[str] = []
    for p in map(Path, paths):
        if p.is_dir():
            out += sorted(str(x) for x in p.glob("*.md"))
        else:
            out.append(str(p))
    return out


@stage_flow("ingest")
def ingest_flow(paths: list[str]) -> list[ParseOutcome]:
    """Parse every document (one mapped task each); outcomes in input order."""
    logger = get_run_logger()
    outcomes = results(parse_task.map(paths))
    ok = sum(o.document is not None for o in outcomes)
    logger.info("parsed %d/%d documents", ok, len(outcomes))
    return outcomes


def raise_for_errors(outcomes: list[ParseOutcome]) -> None:
    """Raise every document's errors, then the corpus-level ones: a product defined twice,
    or a name that two documents give different entity types or object types."""
    errors = [e for o in outcomes for e in o.errors]
    if errors:
        raise DocumentErrors(errors)
    products: dict[str, str] = {}
    kinds: dict[str, tuple[str, str]] = {}      # entity -> (type, first document)
    for o in outcomes:
        pid = o.document.product
        if pid in products:
            errors.append(DocumentError(o.path, 0, f"product {pid} is also defined in {products[pid]}"))
        products.setdefault(pid, o.path)
        object_types = {h: t for h, r, t in o.graph.triples if r == "hastype"}
        for entity, etype in o.graph.entity_types.items():
            kind = f"{etype} ({object_types[entity]})" if entity in object_types else etype
            first = kinds.setdefault(entity, (kind, o.path))
            if first[0] != kind and etype not in ("detail",):
                errors.append(DocumentError(o.path, 0, f"{entity!r} is a {kind} here but a {first[0]} in {first[1]}; "
                                                       "one name must mean one kind of object across documents"))
    if errors:
        raise DocumentErrors(errors)


@dataclass
class SplitResult:
    train: list[KnowledgeGraph]
    test: list[KnowledgeGraph]
    subgraphs: list[KnowledgeGraph]
    random: dict[str, list[KnowledgeGraph]]   # level -> graphs


@stage_task()
def random_graphs_task(sources: list[KnowledgeGraph], count: int, min_steps: int, max_steps: int,
                       seed: int, taken_ids: list[str]) -> dict[str, list[KnowledgeGraph]]:
    """Every level in one task: they share the set of taken ids, so ids are unique across levels."""
    taken = set(taken_ids)
    return {level: random_graphs(sources, level, count, min_steps, max_steps, seed, taken) for level in LEVELS}


@stage_flow("split")
def split_flow(graph_dir: str, test_products: list[str], subgraphs: int, min_steps: int,
               max_steps: int, random_per_level: int, random_min_steps: int, random_max_steps: int,
               seed: int) -> SplitResult:
    """Train/test split by product, training subgraphs, random graphs at every level.

    Flows take paths and parameters, never graphs: Prefect records flow parameters.
    """
    logger = get_run_logger()
    graphs = read_graphs(graph_dir)
    unknown = sorted(set(test_products) - {g.product for g in graphs})
    if unknown:
        raise ConfigError(f"split.test_products names products without a document: {', '.join(unknown)}")
    train = [g for g in graphs if g.product not in test_products]
    test = [g for g in graphs if g.product in test_products]
    # Random graphs recombine the training products only: they test generalisation to new
    # structure over the known vocabulary, and every graph trains the graph encoder, so
    # test products' steps must not reach them.
    random = random_graphs_task.submit(quote(train), random_per_level, random_min_steps, random_max_steps, seed,
                                       sorted(g.product for g in graphs))
    subs = sample_subgraphs(train, subgraphs, min_steps, max_steps, seed)
    logger.info("%d training graphs -> %d subgraphs; %d test graphs", len(train), len(subs), len(test))
    result = SplitResult(train, test, subs, results([random])[0])
    logger.info("random graphs: %s", {k: len(v) for k, v in result.random.items()})
    return result

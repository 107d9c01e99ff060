"""The hand-written test set: questions over the held-out products in people's words.

The questions were written by hand, not by :mod:`pipeline.qa.synthesis`, before any tuning
against them, and are never trained on (their products are held out by ``split``). Each
record names the fact it asks for, ``(category, anchor, slots)`` of
:func:`pipeline.qa.facts.graph_facts`, and carries that fact's answer, so a reader can check
a record without running anything and the evaluate stage can check that the graphs still
give the committed answers:

    {"input": "what do I grab to tighten the locknut in step 6?",
     "graph_id": "CV06P", "category": "tool", "anchor": "CV06P_Operation6_2", "slots": {},
     "kind": "single", "answer_entities": ["Torque_Wrench"], "output": "Torque_Wrench"}

:func:`answer_questions` fills ``kind``, ``answer_entities`` and ``output`` from the graphs
(how the committed file was answered: ``assemmate handwritten FILE``); :func:`read_handwritten`
validates the file at the evaluate stage's boundary, one clear line per fault.
"""

from __future__ import annotations

import json
from collections.abc import Iterable, Mapping
from pathlib import Path

from pipeline.graphs.graph import KnowledgeGraph
from pipeline.graphs.store import read_graphs
from pipeline.params.paths import PathsParams
from pipeline.qa.facts import CATEGORIES, Fact, graph_facts
from pipeline.qa.files import QAFileError

QUESTION_FIELDS = ("input", "graph_id", "category", "anchor", "slots")
ANSWER_FIELDS = ("kind", "answer_entities", "output")


def _facts(graph: KnowledgeGraph) -> dict[tuple[str, str, tuple[tuple[str, str], ...]], Fact]:
    return {(f.category, f.anchor, f.slots): f for f in graph_facts(graph)}


def _where(path: str | Path, index: int, record: dict) -> str:
    question = record.get("input")
    return f"{path}: record {index}" + (f" ({question!r:.70})" if isinstance(question, str) else "")


def _check_question(record: object, where: str, graphs: Mapping[str, KnowledgeGraph],
                    held_out: set[str] | None, facts_of: dict[str, dict]) -> Fact:
    """The fact a record asks for, or a QAFileError naming what is wrong."""
    if not isinstance(record, dict):
        raise QAFileError(f"{where}: expected an object with {', '.join(QUESTION_FIELDS)}")
    for key in ("input", "graph_id", "category", "anchor"):
        if not isinstance(record.get(key), str) or not record[key].strip():
            raise QAFileError(f"{where}: {key!r} must be a non-empty string")
    slots = record.get("slots", {})
    if not isinstance(slots, dict) or not all(isinstance(k, str) and isinstance(v, str) for k, v in slots.items()):
        raise QAFileError(f"{where}: 'slots' must be an object of strings")
    graph_id, category = record["graph_id"], record["category"]
    if held_out is not None and graph_id not in held_out:
        raise QAFileError(f"{where}: graph {graph_id!r} is not a held-out product (split.test_products: "
                          f"{', '.join(sorted(held_out))}); a hand-written question must never be about "
                          "a training graph")
    if graph_id not in graphs:
        raise QAFileError(f"{where}: no graph {graph_id!r} (known: {', '.join(sorted(graphs))})")
    if category not in CATEGORIES:
        raise QAFileError(f"{where}: category {category!r} is not one of {', '.join(CATEGORIES)}")
    if graph_id not in facts_of:
        facts_of[graph_id] = _facts(graphs[graph_id])
    fact = facts_of[graph_id].get((category, record["anchor"], tuple(sorted(slots.items()))))
    if fact is None:
        raise QAFileError(f"{where}: graph {graph_id} has no {category} fact about {record['anchor']!r}"
                          + (f" with {slots}" if slots else ""))
    return fact


def answer_questions(questions: Iterable[dict], graphs: Mapping[str, KnowledgeGraph],
                     held_out: set[str] | None = None, source: str = "questions") -> list[dict]:
    """Records with ``kind``, ``answer_entities`` and ``output`` from the graphs' facts
    (any answer already present is replaced); ``input`` stripped, ``slots`` always present."""
    facts_of: dict[str, dict] = {}
    records = []
    for i, q in enumerate(questions):
        fact = _check_question(q, _where(source, i, q if isinstance(q, dict) else {}), graphs, held_out, facts_of)
        records.append({"input": q["input"].strip(), "graph_id": q["graph_id"], "product": q["graph_id"],
                        "category": fact.category, "anchor": fact.anchor, "slots": dict(fact.slots),
                        "kind": fact.kind, "answer_entities": list(fact.answer), "output": ", ".join(fact.answer)})
    return records


def read_handwritten(path: str | Path, graphs: Mapping[str, KnowledgeGraph], held_out: set[str]) -> list[dict]:
    """The committed set, checked: every record well-formed, about a held-out product, asking
    for a fact its graph has, with that fact's answer (a changed graph names the record)."""
    try:
        data = json.loads(Path(path).read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise QAFileError(f"{path}: no such file (the hand-written test set is committed with the repository)"
                          ) from None
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as e:
        raise QAFileError(f"{path}: not a valid UTF-8 JSON file ({e})") from None
    if not isinstance(data, list) or not data:
        raise QAFileError(f"{path}: expected a non-empty JSON list of question records")
    facts_of: dict[str, dict] = {}
    seen: set[tuple[str, str]] = set()
    for i, record in enumerate(data):
        where = _where(path, i, record if isinstance(record, dict) else {})
        fact = _check_question(record, where, graphs, held_out, facts_of)
        if record.get("answer_entities") != list(fact.answer) or record.get("output") != ", ".join(fact.answer) \
                or record.get("kind") != fact.kind:
            raise QAFileError(f"{where}: its answer {record.get('output')!r} is not the graph's "
                              f"({', '.join(fact.answer)!r}); the graph changed since the set was answered: "
                              f"`assemmate handwritten {path}` re-answers it (review the questions too)")
        key = (record["graph_id"], record["input"].strip().lower())
        if key in seen:
            raise QAFileError(f"{where}: the same question about {record['graph_id']} appears twice")
        seen.add(key)
    return data


def scored_sets(paths: PathsParams, held_out: Iterable[str]) -> dict[str, str]:
    """Evaluate's sets, name -> file: the synthesized ``test`` and ``random`` and the
    ``handwritten`` questions, whose committed file is checked against the product graphs
    first (:func:`read_handwritten`), before anything is scored."""
    read_handwritten(paths.handwritten, {g.graph_id: g for g in read_graphs(paths.graphs)}, set(held_out))
    return {**paths.qa_files(), "handwritten": paths.handwritten}

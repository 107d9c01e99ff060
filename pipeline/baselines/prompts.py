"""Prompts of the text-knowledge baselines, in the task wording of DESIGN.md's prompt.

  text triple  ``Knowledge: (h, r, t); (h, r, t); ... # Task: ... # Question {question}``
  document     ``Document: {chunk} ... {chunk} # Task: ... # Question {question}``

Entity ids are written as they are (``CV01S_Operation1_1``, ``Spring_Seat``), so an
answer can be copied from the context. The knowledge is what a retriever
(:mod:`pipeline.baselines.retrieval`) chose to fit the backbone's context.
"""

from __future__ import annotations

from pipeline.alignment.context import TASK
from pipeline.graphs.graph import Triple


def triple_text(triple: Triple) -> str:
    h, r, t = triple
    return f"({h}, {r}, {t})"


def text_triple_prompt(triples: list[Triple], question: str) -> str:
    return "Knowledge: " + "; ".join(triple_text(t) for t in triples) + " " + TASK + question


def document_prompt(chunks: list[str], question: str) -> str:
    return "Document: " + " ".join(chunks) + " " + TASK + question

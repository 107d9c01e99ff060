"""Prompts of the text-knowledge baselines, in the task wording of DESIGN.md's prompt.

  text triple  ``Knowledge: (h, r, t); (h, r, t); ... # Task: ... # Question {question}``
  document     ``Document: {chunk} ... {chunk} # Task: ... # Question {question}``

The knowledge is what a retriever (:mod:`pipeline.baselines.retrieval`) chose to fit the
context, in source order. A :class:`Prompt` keeps the chunks' entity mentions, shifted to
prompt offsets, and where the task text starts (the pointer's query reads from there on).
"""

from __future__ import annotations

from dataclasses import dataclass

from pipeline.alignment.context import TASK
from pipeline.baselines.knowledge import Chunk, Mention

HEADERS = {"text_triple": ("Knowledge: ", "; "), "document": ("Document: ", " ")}   # method -> (header, separator)


@dataclass(frozen=True)
class Prompt:
    text: str
    mentions: tuple[Mention, ...]    # prompt character spans of entity mentions
    task_start: int                  # offset of "# Task: ..."


def knowledge_prompt(source: str, chunks: list[Chunk], question: str) -> Prompt:
    """The prompt of ``source`` (text_triple | document) over ``chunks``."""
    header, separator = HEADERS[source]
    text, mentions = header, []
    for i, chunk in enumerate(chunks):
        if i:
            text += separator
        mentions += [(len(text) + s, len(text) + e, entity) for s, e, entity in chunk.mentions]
        text += chunk.text
    text += " "
    return Prompt(text + TASK + question, tuple(mentions), len(text))


def overhead(source: str, question: str) -> str:
    """The prompt's text apart from its knowledge (to count what the knowledge may use)."""
    return knowledge_prompt(source, [], question).text

"""Entity linking: which entities of a graph does a question mention?

Understands every way the QA templates and people name an entity (see
:mod:`pipeline.qa.mentions`):

  ids         ``CV01S_Operation3_2``, ``CV01S_Step3``, ``Spring_Seat``, ``CV01S``
  steps       "step 3 of (the) CV01S", "the third step of (the) CV01S", "CV01S step 3"
  operations  "operation 3.2 of CV01S", "operation 2 of step 3 of the CV01S",
              "the second operation (of|in) step 3 of (the) CV01S"
  names       "the spring seat", "Spring Seat" (case-insensitive, longest match first),
              and close misspellings of a name (difflib ratio >= ``fuzzy_cutoff``)

Links are found left to right without overlaps; longer and more specific mentions win
(an operation mention beats the step and product inside it).
"""

from __future__ import annotations

import difflib
import re
from dataclasses import dataclass
from functools import lru_cache

from pipeline.graphs import schema
from pipeline.graphs.graph import KnowledgeGraph
from pipeline.qa.mentions import ORDINALS

_ORDINAL = {w: i for i, w in enumerate(ORDINALS) if i}
_ORD = "|".join(sorted(_ORDINAL, key=len, reverse=True)) + r"|\d+(?:st|nd|rd|th)"


def _ordinal_value(word: str) -> int:
    word = word.lower()
    return _ORDINAL[word] if word in _ORDINAL else int(word[:-2])
_NAMED_TYPES = ("part", "tool", "workspace")


@dataclass(frozen=True)
class Link:
    entity: str
    start: int          # character span in the question
    end: int
    how: str            # "id" | "words" | "name" | "fuzzy"


def _product_pattern(products: list[str]) -> str:
    return "|".join(re.escape(p) for p in sorted(products, key=len, reverse=True))


@lru_cache(maxsize=64)
def _patterns(products: tuple[str, ...]) -> list[tuple[re.Pattern, str]]:
    p = _product_pattern(list(products))
    the = r"(?:the\s+)?"
    return [
        (re.compile(rf"\boperation\s+(?P<step>\d+)\.(?P<op>\d+)\s+of\s+{the}(?P<product>{p})\b", re.I), "op"),
        (re.compile(rf"\boperation\s+(?P<op>\d+)\s+(?:of|in)\s+step\s+(?P<step>\d+)\s+of\s+{the}(?P<product>{p})\b",
                    re.I), "op"),
        (re.compile(rf"\b(?P<opw>{_ORD})\s+operation\s+(?:of|in)\s+step\s+(?P<step>\d+)\s+of\s+{the}(?P<product>{p})\b",
                    re.I), "op"),
        (re.compile(rf"\bstep\s+(?P<step>\d+)\s+of\s+{the}(?P<product>{p})\b", re.I), "step"),
        (re.compile(rf"\b(?P<stepw>{_ORD})\s+step\s+of\s+{the}(?P<product>{p})\b", re.I), "step"),
        (re.compile(rf"\b(?P<product>{p})(?:'s)?\s+step\s+(?P<step>\d+)\b", re.I), "step"),
    ]


def _canonical_product(text: str, products: list[str]) -> str:
    return next(p for p in products if p.lower() == text.lower())


class EntityLinker:
    """Links question text to the entities of one graph."""

    def __init__(self, graph: KnowledgeGraph, fuzzy_cutoff: float = 0.88):
        self.graph = graph
        self.fuzzy_cutoff = fuzzy_cutoff
        self.entities = set(graph.entities)
        self.products = sorted({graph.product} | {e for e in graph.entities if graph.entity_types[e] == "product"})
        # name forms of parts/tools/workspaces, lower-case, longest first
        self.names: dict[str, str] = {}
        for e in graph.entities:
            if graph.entity_types[e] in _NAMED_TYPES:
                self.names[schema.id_to_name(e).lower()] = e
        # a name matches written with spaces or underscores (its id), longest name first
        self._name_re = re.compile(
            r"(?<![\w-])("
            + "|".join(re.escape(n).replace(r"\ ", "[ _]") for n in sorted(self.names, key=len, reverse=True))
            + r")(?![\w-])", re.I) if self.names else None
        # ids of steps and operations; products are matched last (they prefix other ids).
        # Actions, types and details are answers, never anchors.
        ids = sorted((e for e in graph.entities if graph.entity_types[e] in ("step", "operation")),
                     key=len, reverse=True)
        self._id_re = re.compile(r"(?<![\w-])(" + "|".join(re.escape(i) for i in ids) + r")(?![\w-])") if ids else None

    def link(self, question: str) -> list[Link]:
        """Non-overlapping links in question order."""
        found: list[Link] = []
        taken = [False] * len(question)

        def claim(link: Link) -> None:
            if link.entity in self.entities and not any(taken[link.start:link.end]):
                for i in range(link.start, link.end):
                    taken[i] = True
                found.append(link)

        # worded step/operation mentions first: they contain the product id
        for pattern, kind in _patterns(tuple(self.products)):
            for m in pattern.finditer(question):
                product = _canonical_product(m["product"], self.products)
                step = int(m["step"]) if m.groupdict().get("step") else _ordinal_value(m["stepw"])
                if kind == "op":
                    op = int(m["op"]) if m.groupdict().get("op") else _ordinal_value(m["opw"])
                    entity = schema.operation_id(product, step, op)
                else:
                    entity = schema.step_id(product, step)
                claim(Link(entity, m.start(), m.end(), "words"))
        if self._id_re:  # exact ids
            for m in self._id_re.finditer(question):
                claim(Link(m.group(1), m.start(1), m.end(1), "id"))
        if self._name_re:
            for m in self._name_re.finditer(question):
                claim(Link(self.names[m.group(1).lower().replace("_", " ")], m.start(1), m.end(1), "name"))
        for m in re.finditer(r"\b[A-Z][A-Z0-9]*(?:_[A-Z0-9]+)*\b", question):  # bare product ids
            if m.group(0) in self.products:
                claim(Link(m.group(0), m.start(), m.end(), "id"))
        if not any(link.how in ("name", "id") and self.graph.entity_types[link.entity] in _NAMED_TYPES
                   for link in found):
            self._fuzzy(question, taken, claim)
        return sorted(found, key=lambda link: link.start)

    def _fuzzy(self, question: str, taken: list[bool], claim) -> None:
        """Close misspellings of part/tool/workspace names over free word windows."""
        words = [(m.start(), m.end()) for m in re.finditer(r"[\w\-./]+", question)]
        best: tuple[float, int, int, str] | None = None
        for size in (4, 3, 2, 1):
            for i in range(len(words) - size + 1):
                start, end = words[i][0], words[i + size - 1][1]
                if any(taken[start:end]):
                    continue
                text = question[start:end].lower().replace("_", " ")
                for hit in difflib.get_close_matches(text, self.names, n=1, cutoff=self.fuzzy_cutoff):
                    ratio = difflib.SequenceMatcher(None, text, hit).ratio()
                    if best is None or ratio > best[0]:
                        best = (ratio, start, end, hit)
        if best:
            claim(Link(self.names[best[3]], best[1], best[2], "fuzzy"))

    def anchors(self, question: str) -> list[str]:
        """The linked entities, in question order, without repeats."""
        return list(dict.fromkeys(link.entity for link in self.link(question)))

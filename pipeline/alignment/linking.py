"""Entity linking: which entities of a graph does a question mention?

Understands every way the QA templates and people name an entity (see
:mod:`pipeline.qa.mentions`):

  ids         ``CV01S_Operation3_2``, ``CV01S_Step3``, ``Spring_Seat``, ``CV01S``
  operations  "operation 3.2 of CV01S", "op 2.1", "CVL12M 9.3", "6.1 on the RV20M",
              "operation 2 of step 3 of the CV01S", "step 10 op 3", "step 3, second operation",
              "the first op of step 1", "the last op of step 7", "the 9th step of the CR10B, op 5"
  steps       "step 3 of (the) CV01S", "the third step of (the) CV01S", "CV01S step 3",
              "step three", "the 4th step", "the last step of the PRV20F"
  products    "CV01S", "cv01s", "HTRV16M B0A"
  names       "the spring seat", "Spring Seat" (case-insensitive, longest match first),
              and close misspellings of a name (difflib ratio >= ``fuzzy_cutoff``)
  content     a step by what its title says ("the leak test step", "mounting the bonnet"),
              an operation by its action and object ("when I crimp the lead seal"), only
              when the question names no step or operation otherwise

A step or operation reference may leave the product out (it is then the graph's own), and
names it in any case, with a space or an underscore. It links only when the graph has that
step or operation: a bare "2.5" in a graph without an operation 2.5 is left alone, and so
is a measure ("1.5 mm").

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
from pipeline.qa.mentions import CARDINALS, ORDINALS

_ORDINAL = {w: i for i, w in enumerate(ORDINALS) if i}
_ORD = "|".join(sorted(_ORDINAL, key=len, reverse=True)) + r"|\d+(?:st|nd|rd|th)"
_CARDINAL = {w: i for i, w in enumerate(CARDINALS) if i}
_NUMBER = r"\d+|" + "|".join(sorted(_CARDINAL, key=len, reverse=True))
_LAST = ("last", "final")
_NAMED_TYPES = ("part", "tool", "workspace")
# a decimal that is a measure, not an operation: "2.5 mm", "1.5 Nm", "0.5 x"
_MEASURE = r"(?!\s*(?:mm|cm|m\b|nm|n·m|bar|kg|g\b|ml|l\b|°|%|x\b|deg))"


@dataclass(frozen=True)
class Link:
    entity: str
    start: int          # character span in the question
    end: int
    how: str            # "reference" (a step, operation or product) | "id" | "name" | "fuzzy" | "content"


def _number_value(word: str) -> int:
    """"3", "three", "third", "3rd" -> 3."""
    word = word.lower()
    if word in _CARDINAL:
        return _CARDINAL[word]
    if word in _ORDINAL:
        return _ORDINAL[word]
    return int(word[:-2]) if word[-2:].isalpha() else int(word)


def _product_pattern(products: tuple[str, ...]) -> str:
    """Product ids in any case, each underscore written as "_", " ", "-" or nothing."""
    return "|".join(r"[\s_\-]?".join(re.escape(part) for part in p.split("_"))
                    for p in sorted(products, key=len, reverse=True))


def _product_key(text: str) -> str:
    return re.sub(r"[\s_\-]", "", text).lower()


@lru_cache(maxsize=64)
def _references(products: tuple[str, ...]) -> list[tuple[re.Pattern, str]]:
    """Step and operation references, most specific first, each with an optional product
    just before ("CVL12M 9.3", "RV20M: step 8"), inside ("the 9th step of the CR10B, op 5")
    or after ("6.1 on the RV20M", "step 6 of the cv06p"). Kinds: "op" | "step" | "last"."""
    p = _product_pattern(products)
    before = rf"(?:(?P<pre>{p})(?:'s)?[\s,:;\-–—]*)?"
    inside = rf"(?:\s+(?:of|on|in|for)\s+(?:the\s+)?(?P<mid>{p}))?"
    after = rf"(?:[\s,]*(?:(?:of|on|in|for|from|at)\s+)?(?:the\s+)?(?P<post>{p})(?!\w))?"
    sep = r"\s*[,:;\-–—]?\s*"
    op_word = r"(?:op|operation)\.?"
    steps = (rf"step\s*(?P<step>{_NUMBER})", rf"(?P<stepw>{_ORD})\s+step")
    ops = (rf"{op_word}\s*(?P<op>\d+)", rf"(?P<opw>{_ORD}|{'|'.join(_LAST)})\s+{op_word}")
    cores = [(rf"\b{op_word}\s*(?P<step>\d+)\s*\.\s*(?P<op>\d+)\b", "op")]                 # op 2.1
    for step in steps:
        for op in ops:
            cores.append((rf"\b(?:the\s+)?{op}\s+(?:of|in|on)\s+(?:the\s+)?{step}\b", "op"))   # op 2 of step 3
            cores.append((rf"\b(?:the\s+)?{step}{inside}{sep}(?:the\s+)?{op}\b", "op"))     # step 3, second op
    cores += [
        (rf"(?<![\w.])(?P<step>\d+)\.(?P<op>\d+)(?!\w|\.\w){_MEASURE}", "op"),            # 9.3, "9.3."
        (rf"\b{steps[0]}\b", "step"),                                                       # step 7, step three
        (rf"\b(?:the\s+)?{steps[1]}\b", "step"),                                            # the 4th step
        (rf"\b(?:the\s+)?(?:{'|'.join(_LAST)})\s+step\b", "last"),                          # the last step
    ]
    return [(re.compile(before + core + after, re.I), kind) for core, kind in cores]


_STOP = frozenset("a an and the of to in on into onto with for from at by is it its as or up off over out "
                  "step steps op ops operation operations".split())
_TITLE_SHARE = 0.6      # share of a step title's words a question must contain to name that step


def _stem(word: str) -> str:
    """A crude stem that meets its inflections: "pressing", "pressed", "press" -> "pres";
    "fitting", "fit" -> "fit"; "mounting", "mount" -> "mount"."""
    for suffix in ("ing", "ed", "es", "s", "e"):
        if word.endswith(suffix) and len(word) - len(suffix) >= 3:
            word = word[:-len(suffix)]
            break
    return word[:-1] if len(word) > 3 and word[-1] == word[-2] else word


def _content_words(text: str) -> set[str]:
    """Stems of the words of ``text`` that carry content (no articles, no "step"/"op")."""
    return {_stem(w) for w in re.findall(r"[a-z0-9]+", text.lower().replace("_", " ")) if w not in _STOP}


class EntityLinker:
    """Links question text to the entities of one graph."""

    def __init__(self, graph: KnowledgeGraph, fuzzy_cutoff: float = 0.88):
        self.graph = graph
        self.fuzzy_cutoff = fuzzy_cutoff
        self.entities = set(graph.entities)
        self.products = sorted({graph.product} | {e for e in graph.entities if graph.entity_types[e] == "product"})
        self._products_by_key = {_product_key(p): p for p in self.products}
        self._product_re = re.compile(rf"(?<![\w-])({_product_pattern(tuple(self.products))})(?![\w-])", re.I)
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
        # content references: a step's title words, an operation's action and objects
        self._titles = {st: _content_words(" ".join(graph.tails(st, "hasdetail"))) for st in graph.steps()}
        self._op_content = [(op, {_stem(a.lower()) for a in graph.tails(op, "hasaction")},
                             set(graph.tails(op, "acts_on"))) for st in self._titles for op in graph.operations(st)]
        # "the last step" / "the last op of step 7": the highest numbers present
        self._last: dict[tuple, int] = {}
        for e in ids:
            if step := schema.parse_step_id(e):
                self._last[step[:1]] = max(step[1], self._last.get(step[:1], 0))
            elif op := schema.parse_operation_id(e):
                self._last[op[:2]] = max(op[2], self._last.get(op[:2], 0))

    def link(self, question: str) -> list[Link]:
        """Non-overlapping links in question order."""
        found: list[Link] = []
        taken = [False] * len(question)

        def claim(link: Link | None) -> None:
            if link and link.entity in self.entities and not any(taken[link.start:link.end]):
                for i in range(link.start, link.end):
                    taken[i] = True
                found.append(link)

        # step and operation references first: they contain the product
        for pattern, kind in _references(tuple(self.products)):
            for m in pattern.finditer(question):
                claim(self._reference(m, kind))
        if self._id_re:  # exact ids
            for m in self._id_re.finditer(question):
                claim(Link(m.group(1), m.start(1), m.end(1), "id"))
        if self._name_re:
            for m in self._name_re.finditer(question):
                claim(Link(self.names[m.group(1).lower().replace("_", " ")], m.start(1), m.end(1), "name"))
        for m in self._product_re.finditer(question):
            claim(Link(self._products_by_key[_product_key(m.group(1))], m.start(1), m.end(1), "reference"))
        if not any(link.how in ("name", "id") and self.graph.entity_types[link.entity] in _NAMED_TYPES
                   for link in found):
            self._fuzzy(question, taken, claim)
        if not any(self.graph.entity_types[link.entity] in ("step", "operation") for link in found):
            found += self._content(question, found)
        return sorted(found, key=lambda link: link.start)

    def _content(self, question: str, found: list[Link]) -> list[Link]:
        """A step or operation named by what happens there, as an empty span at the question's
        start (it claims no characters: the object's name keeps its own link).

        An operation: the only one whose action the question says, outside the names it
        links, on an object it links ("when I crimp the lead seal"). A step: the best share
        of its title's words (>= _TITLE_SHARE, at least two, no tie), one of them outside
        the linked names ("the leak test step"; not "the type of the cover plate", whose
        name is in a title). A question that says "step" or "operations" tries the step
        first."""
        masked = list(question)
        for link in found:
            masked[link.start:link.end] = " " * (link.end - link.start)
        outside, words = _content_words("".join(masked)), _content_words(question)
        objects = {link.entity for link in found}

        def operation() -> str | None:
            ops = [op for op, actions, acted in self._op_content if actions & outside and acted & objects]
            return ops[0] if len(ops) == 1 else None

        def step() -> str | None:
            scored = sorted(((len(title & words) / len(title), len(title & words), st)
                             for st, title in self._titles.items() if title & outside), reverse=True)
            if scored and scored[0][0] >= _TITLE_SHARE and scored[0][1] >= 2 and (
                    len(scored) == 1 or scored[1][:2] != scored[0][:2]):
                return scored[0][2]
            return None

        order = (step, operation) if re.search(r"\b(?:steps?|operations|ops)\b", question, re.I) else (operation, step)
        for find in order:
            if entity := find():
                return [Link(entity, 0, 0, "content")]
        return []

    def _reference(self, m: re.Match, kind: str) -> Link | None:
        """The step or operation a :func:`_references` match names (None: the graph has no
        last step to name)."""
        groups = m.groupdict()
        named = groups.get("pre") or groups.get("mid") or groups.get("post")
        product = self._products_by_key[_product_key(named)] if named else self.graph.product
        if kind == "last":
            step = self._last.get((product,))
            return Link(schema.step_id(product, step), m.start(), m.end(), "reference") if step else None
        step = _number_value(groups.get("step") or groups["stepw"])
        if kind == "step":
            return Link(schema.step_id(product, step), m.start(), m.end(), "reference")
        op_word = (groups.get("op") or groups["opw"]).lower()
        op = self._last.get((product, step)) if op_word in _LAST else _number_value(op_word)
        return Link(schema.operation_id(product, step, op), m.start(), m.end(), "reference") if op else None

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

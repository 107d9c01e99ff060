"""The keyword rule: the simplest thing that could answer these questions, no training.

Link the question's entities with the model's own linker (:class:`EntityLinker`), pick the
fact category from keywords (the first rule below whose category the graph has a fact
for, about a linked entity), and answer with that fact (:func:`pipeline.qa.facts.graph_facts`:
the anchor's neighbours by the category's relations). No backbone, no weights.

It is the floor a learned model has to clear: the ``keyword_rule`` stage scores it on the
evaluate stage's sets, and the comparison puts it beside our model. The keywords were
written from the categories' relations and both registers' templates; their writer had
read the ~40 hand-written questions the linker then missed (``benchmarks/linking_coverage.py``'s
list), so its hand-written figure may flatter it a little.

:class:`KeywordRule` answers like a QA engine (:class:`pipeline.alignment.inference.Answerer`),
so :func:`pipeline.alignment.inference.score_records` scores it with the model's metrics.
"""

from __future__ import annotations

import re
import time

from pipeline.alignment.inference import Answer
from pipeline.alignment.linking import EntityLinker
from pipeline.graphs.graph import KnowledgeGraph
from pipeline.metrics import LIST_SEPARATOR
from pipeline.qa.facts import PAST_PARTICIPLE, Fact, graph_facts

# keyword -> categories, most specific first; a category applies only when the graph has
# that fact about a linked entity (the anchor's type settles "tool of a step or of an op")
RULES: list[tuple[str, tuple[str, ...]]] = [
    (r"\btools?\b.*\b(next|after|following)\b|\b(next|after|following)\b.*\btools?\b", ("tool_after_operation",)),
    (r"\b(next|after|following|then|once|done|finished)\b", ("next_operation", "next_step")),
    (r"\bparts?\b.*\b(and|&|plus)\b.*\btools?\b|\btools?\b.*\band\b.*\bparts?\b|\bkit\b|\bobjects\b|everything",
     ("step_objects", "product_parts")),
    (r"\b(where|destination|into|onto|end up|go(es)?|put)\b.*\bpart\b|\bpart\b.*\b(where|destination|go(es)?)\b",
     ("destination_in_step",)),
    (r"\bparts\b", ("product_parts", "step_objects")),
    (r"\btools\b", ("product_tools",)),
    (r"\b(operations|ops)\b|\bbreak\b.*\bdown\b", ("operations_of_step",)),
    (r"\bsteps\b", ("steps_of_product",)),
    (r"\btool\b", ("tool",)),
    (r"consumable|auxiliary|\baux\b|helper part|extra (part|bits?)|material|used up", ("part_used", "type")),
    (r"\btype\b|graspable|classed|classified|kind of (object|thing)|category", ("type",)),
    (r"station|workspace|\bbench\b|location|\bwhere\b.*\b(done|do i do)\b", ("where",)),
    (r"\b(where|destination|into|onto|end up|lands?|target|put|goes?)\b", ("acts_to",)),
    (r"\bnotes?\b|details?|\bspec\b|instruction|sheet|\bsays?\b|written|special", ("detail",)),
    (r"\baction\b|what do i (actually )?do|\bmove\b", ("action",)),
    (r"object|work(ing|s)? on|handl|workpiece|mov(ed|ing)|acts? (on|upon)|part or tool", ("acts_on",)),
]
# no keyword matched: the one thing most often asked about an anchor of this type
DEFAULT = {"operation": "acts_on", "step": "operations_of_step", "product": "steps_of_product",
           "part": "type", "tool": "type"}


class KeywordRule:
    """Answers questions about any prepared graph: keyword -> category -> the anchor's fact."""

    def __init__(self, fuzzy_cutoff: float):
        self.fuzzy_cutoff = fuzzy_cutoff
        self._graphs: dict[str, tuple[EntityLinker, dict[tuple[str, str], list[Fact]]]] = {}

    def prepare(self, graph: KnowledgeGraph) -> None:
        """Index the graph's facts by (category, anchor) and build its linker (once a graph)."""
        if graph.graph_id in self._graphs:
            return
        facts: dict[tuple[str, str], list[Fact]] = {}
        for fact in graph_facts(graph):
            facts.setdefault((fact.category, fact.anchor), []).append(fact)
        self._graphs[graph.graph_id] = (EntityLinker(graph, self.fuzzy_cutoff), facts)

    def entities(self, graph: KnowledgeGraph, question: str) -> list[str]:
        """The answer's entities (empty when no rule finds a fact)."""
        self.prepare(graph)
        linker, facts = self._graphs[graph.graph_id]
        anchors = linker.anchors(question) or [graph.product]
        text = question.lower()
        categories = [c for pattern, cats in RULES if re.search(pattern, text) for c in cats]
        categories += [DEFAULT[t] for a in anchors if (t := graph.entity_types[a]) in DEFAULT]
        for category in categories:
            for anchor in anchors:
                found = facts.get((category, anchor))
                if found:
                    return list(_pick(found, text).answer)
        return []

    def answer(self, graph: KnowledgeGraph, question: str) -> Answer:
        start = time.perf_counter()
        entities = self.entities(graph, question)
        return Answer(LIST_SEPARATOR.join(entities), entities, 0, time.perf_counter() - start)

    def answer_batch(self, questions: list[tuple[KnowledgeGraph, str]]) -> list[Answer]:
        answers = []
        for graph, question in questions:
            entities = self.entities(graph, question)
            answers.append(Answer(LIST_SEPARATOR.join(entities), entities, 0, None))
        return answers


def _pick(facts: list[Fact], text: str) -> Fact:
    """destination_in_step has one fact a verb: the one whose verb the question uses."""
    for fact in facts:
        verb = dict(fact.slots).get("verb")
        if verb and (verb in text or any(v in text for v, p in PAST_PARTICIPLE.items() if p == verb)):
            return fact
    return facts[0]

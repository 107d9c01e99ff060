"""Benchmark: the simplest rule that could answer these questions, scored like the model.

The rule: link the question's entities with the model's own linker
(:mod:`pipeline.alignment.linking`), pick the fact category from keywords (the first rule
below whose category the graph has a fact for, about a linked entity), and answer with
that fact (:func:`pipeline.qa.facts.graph_facts`: the anchor's neighbours by the
category's relations). No training, no backbone. The keywords were written from the
categories' relations and both registers' templates; their writer had read the ~40
hand-written questions the linker then missed (linking_coverage.py's list), so the
hand-written figure may flatter the rule a little.

It scores the evaluate stage's sets (held-out products, random graphs, the hand-written
questions) with the metrics of ``reports/qa_metrics.json`` and prints both side by side,
so the neural model's share of a figure is what it adds over the rule.

    .venv/bin/python benchmarks/keyword_rule.py
"""

from __future__ import annotations

import json
import re
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from pipeline.alignment.flows import graphs_by_id  # noqa: E402
from pipeline.alignment.linking import EntityLinker  # noqa: E402
from pipeline.graphs.graph import KnowledgeGraph  # noqa: E402
from pipeline.metrics import LIST_SEPARATOR, accuracy, nlcs, weighted_jaccard  # noqa: E402
from pipeline.params import load_params  # noqa: E402
from pipeline.qa.facts import PAST_PARTICIPLE, Fact, graph_facts  # noqa: E402
from pipeline.qa.files import read_questions  # noqa: E402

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
    """Answers questions about one graph by keyword -> category -> the anchor's fact."""

    def __init__(self, graph: KnowledgeGraph, fuzzy_cutoff: float):
        self.graph = graph
        self.linker = EntityLinker(graph, fuzzy_cutoff)
        self.facts: dict[tuple[str, str], list[Fact]] = {}
        for fact in graph_facts(graph):
            self.facts.setdefault((fact.category, fact.anchor), []).append(fact)

    def answer(self, question: str) -> str:
        anchors = self.linker.anchors(question) or [self.graph.product]
        text = question.lower()
        categories = [c for pattern, cats in RULES if re.search(pattern, text) for c in cats]
        categories += [DEFAULT[t] for a in anchors if (t := self.graph.entity_types[a]) in DEFAULT]
        for category in categories:
            for anchor in anchors:
                facts = self.facts.get((category, anchor))
                if facts:
                    return LIST_SEPARATOR.join(self._pick(facts, text).answer)
        return ""

    @staticmethod
    def _pick(facts: list[Fact], text: str) -> Fact:
        """destination_in_step has one fact a verb: the one whose verb the question uses."""
        for fact in facts:
            verb = dict(fact.slots).get("verb")
            if verb and (verb in text or any(v in text for v, p in PAST_PARTICIPLE.items() if p == verb)):
                return fact
        return facts[0]


def score(records: list[dict], rules: dict[str, KeywordRule]) -> dict:
    single = [r for r in records if r.get("kind") != "multi"]
    multi = [r for r in records if r.get("kind") == "multi"]
    answer = {id(r): rules[r["graph_id"]].answer(r["input"]) for r in records}
    mean = lambda xs: round(100 * sum(xs) / len(xs), 1) if xs else None  # noqa: E731
    return {"questions": len(records),
            "accuracy": mean([accuracy(answer[id(r)], r["output"]) for r in single]),
            "nlcs": mean([nlcs(answer[id(r)], r["output"]) for r in multi]),
            "wjaccard": mean([weighted_jaccard(answer[id(r)], r["output"]) for r in multi]),
            "multi_hop_exact": mean([accuracy(answer[id(r)], r["output"]) for r in multi])}


def main() -> int:
    params = load_params(REPO / "params.yaml")
    paths = params.paths
    graphs = graphs_by_id([str(REPO / d) for d in paths.graph_dirs])
    rules = {g: KeywordRule(graph, params.align.fuzzy_cutoff) for g, graph in graphs.items()}
    sets = {**{name: REPO / path for name, path in paths.qa_files().items()}, "handwritten": REPO / paths.handwritten}
    metrics_file = REPO / paths.qa_metrics
    model = json.loads(metrics_file.read_text()) if metrics_file.is_file() else {}
    report = {}
    for name, path in sets.items():
        rule = score(read_questions(path), rules)
        ours = {k: (round(100 * v, 1) if isinstance(v, float) else v) for k, v in model.get(name, {}).items()
                if k in rule}
        report[name] = {"keyword_rule": rule, "model": ours or None}
    print(json.dumps(report, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

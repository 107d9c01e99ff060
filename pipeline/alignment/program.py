"""The program decoder: the model chooses a query, the graph answers it.

A question over graph G asks for one fact (:mod:`pipeline.qa.facts`): a category c (which
relations to follow) about an anchor entity a. From the backbone's reading of the question
(query q [H], the mean of its outputs over the text) and of the graph tokens (keys k_i [H],
as the pointer's) the decoder scores both parts of that query:

    log p(c)      = log_softmax(W_2 gelu(W_1 q))_c                   c in CATEGORIES
    log p(a = i)  = log_softmax_i(<W_q q, W_k k_i> / sqrt(H))        over the entity tokens

and answers with the best pair the graph has a fact for,

    (c*, a*) = argmax_{(c, a) : G has fact (c, a)} log p(c) + log p(a)

by reading that fact off the graph: its entities, in the graph's own order (steps and
operations in process order, a step's objects operation by operation). A list therefore
comes out whole and ordered, or not at all; and the answer is always a fact of the graph.

Training is two choices a question, scored like the pointer's: logits [B, 2, W] (row 0
the category, row 1 the anchor among the M tokens; W = max(C, M), padding -inf) against
targets [B, 2] (``IGNORE`` where a question's anchor is not among its tokens).
"""

from __future__ import annotations

import math
import re
from collections.abc import Sequence

import torch
import torch.nn.functional as F
from torch import Tensor, nn

from pipeline.alignment.pointer import IGNORE
from pipeline.graphs.graph import KnowledgeGraph
from pipeline.qa.facts import CATEGORIES, PAST_PARTICIPLE, Fact, graph_facts

CATEGORY_INDEX = {c: i for i, c in enumerate(CATEGORIES)}
_BASE_VERB = {participle: verb for verb, participle in PAST_PARTICIPLE.items()}


class ProgramDecoder(nn.Module):
    def __init__(self, hidden: int, categories: int = len(CATEGORIES)):
        super().__init__()
        self.category = nn.Sequential(nn.Linear(hidden, hidden), nn.GELU(), nn.Linear(hidden, categories))
        self.w_q = nn.Linear(hidden, hidden, bias=False)
        self.w_k = nn.Linear(hidden, hidden, bias=False)
        self.scale = 1 / math.sqrt(hidden)

    def scores(self, keys: Tensor, mask: Tensor, query: Tensor) -> tuple[Tensor, Tensor]:
        """(category logits [B, C], anchor logits [B, M]; -inf where ``mask`` is False)."""
        anchor = torch.einsum("bh,bmh->bm", self.w_q(query), self.w_k(keys)) * self.scale
        return self.category(query), anchor.masked_fill(~mask, float("-inf"))

    def forward(self, keys: Tensor, mask: Tensor, query: Tensor) -> Tensor:
        """Training logits [B, 2, W]: the category choice, then the anchor choice."""
        category, anchor = self.scores(keys, mask, query)
        width = max(category.shape[1], anchor.shape[1])
        pad = lambda x: F.pad(x, (0, width - x.shape[1]), value=float("-inf"))  # noqa: E731
        return torch.stack([pad(category), pad(anchor)], dim=1)

    @torch.no_grad()
    def log_probs(self, keys: Tensor, mask: Tensor, query: Tensor) -> tuple[Tensor, Tensor]:
        """Normalised scores: (log p(c) [B, C], log p(a) [B, M])."""
        category, anchor = self.scores(keys, mask, query)
        return category.log_softmax(-1), anchor.log_softmax(-1)


def program_targets(categories: Sequence[str | None], anchors: Sequence[int | None]) -> Tensor:
    """[B, 2] targets: the category's index and the anchor's token index (``IGNORE`` if unknown)."""
    rows = [[CATEGORY_INDEX[c] if c in CATEGORY_INDEX else IGNORE, IGNORE if a is None else a]
            for c, a in zip(categories, anchors)]
    return torch.tensor(rows, dtype=torch.long)


class FactIndex:
    """A graph's facts by (category, anchor): what a program can be executed against."""

    def __init__(self, graph: KnowledgeGraph):
        self.graph = graph
        self.facts: dict[tuple[str, str], list[Fact]] = {}
        for fact in graph_facts(graph):
            self.facts.setdefault((fact.category, fact.anchor), []).append(fact)
        self.categories_of: dict[str, list[int]] = {}
        for category, anchor in self.facts:
            self.categories_of.setdefault(anchor, []).append(CATEGORY_INDEX[category])

    def execute(self, category_logp: Tensor, anchor_logp: Tensor, tokens: Sequence[str], question: str) -> list[str]:
        """The answer of the best executable (category, anchor): ``category_logp`` [C],
        ``anchor_logp`` [M] over ``tokens`` (padding past them ignored). [] when no token
        of the question's has a fact."""
        best, best_score = None, float("-inf")
        anchor_logp, category_logp = anchor_logp.tolist(), category_logp.tolist()
        for i, token in enumerate(tokens):
            if anchor_logp[i] == float("-inf"):
                continue
            for c in self.categories_of.get(token, ()):
                score = category_logp[c] + anchor_logp[i]
                if score > best_score:
                    best, best_score = (CATEGORIES[c], token), score
        if best is None:
            return []
        return list(choose_fact(self.facts[best], question).answer)


def choose_fact(facts: list[Fact], question: str) -> Fact:
    """Among facts of one (category, anchor) that differ by a slot (the verb of "where does
    the part placed in step 2 go?"), the one whose slot the question names; else the first."""
    if len(facts) == 1:
        return facts[0]
    text = question.lower()
    for fact in facts:
        for _, value in fact.slots:
            words = {value, _BASE_VERB.get(value, value)}
            if any(re.search(rf"\b{re.escape(w)}", text) for w in words):
                return fact
    return facts[0]


def anchor_target(tokens: Sequence[str], anchor: str | None) -> int | None:
    """The anchor's token index, or None when it is not among the question's tokens."""
    if anchor is None:
        return None
    try:
        return list(tokens).index(anchor)
    except ValueError:
        return None

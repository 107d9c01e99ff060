"""What the backbone reads for one question: the prompt layout and the graph-token budget.

The prompt of DESIGN.md ("Method details"), one soft token per graph token::

    [prefix] <kg_start> E_G(1) .. E_G(m) <kg_end> # Task: Based on the assembly knowledge
    graph information above, answer the question # Question {question} [suffix]

``prefix``/``suffix`` are the backbone's own special tokens (``[CLS]``/``[SEP]`` for a BERT
encoder, ``<s>`` for a LLaMA), or for a frozen instruct model reading text (the baselines)
the turn markers of its chat template around the prompt (:meth:`PromptLayout.chat_turn`).
The in-context length is every position the backbone reads:
``len(prefix) + 2 + m + len(text) + len(suffix)`` (a graph token counts 1).

A whole product graph has 150-300 entities and relations, more than a 125-token context
allows, so the graph tokens of a question are chosen under a budget
(:func:`select_graph_tokens`): the graph's relations, then its entities nearest the
question's anchors (hops over the undirected graph), ties broken by the token dictionary.
Actions, types and details are leaves that answer one-hop questions only, so beyond one
hop from an anchor they rank after everything else. The chosen tokens are laid out in
dictionary order, as the paper's unordered representation of the graph.
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass

from pipeline.encoders.vocabulary import Dictionary
from pipeline.graphs.graph import KnowledgeGraph

TASK = "# Task: Based on the assembly knowledge graph information above, answer the question # Question "
LEAF_TYPES = ("action", "type", "detail")
_FAR = 1_000          # rank offset of leaves beyond one hop (and of unreachable entities)


def hop_distances(graph: KnowledgeGraph, sources: list[str]) -> dict[str, int]:
    """Breadth-first hops from ``sources`` over the undirected graph (unreached: absent)."""
    adjacent: dict[str, list[str]] = {e: [] for e in graph.entities}
    for h, _, t in graph.triples:
        adjacent[h].append(t)
        adjacent[t].append(h)
    dist = {s: 0 for s in sources if s in adjacent}
    queue = deque(dist)
    while queue:
        e = queue.popleft()
        for n in adjacent[e]:
            if n not in dist:
                dist[n] = dist[e] + 1
                queue.append(n)
    return dist


def select_graph_tokens(graph: KnowledgeGraph, anchors: list[str], dictionary: Dictionary, budget: int) -> list[str]:
    """At most ``budget`` token names of ``graph`` (relations first, then entities by
    distance from ``anchors``; the product stands in when nothing is anchored), in
    dictionary order."""
    relations = list(graph.relations)[:budget]
    dist = hop_distances(graph, anchors or [graph.product])
    position = {n: i for i, n in enumerate(dictionary.order(graph.entities))}

    def rank(e: str) -> tuple[int, int]:
        hops = dist.get(e, _FAR)
        if hops > 1 and graph.entity_types[e] in LEAF_TYPES:
            hops += _FAR
        return hops, position[e]

    entities = sorted(graph.entities, key=rank)[:max(0, budget - len(relations))]
    return dictionary.order(entities + relations)


@dataclass(frozen=True)
class PromptLayout:
    """Token ids around the soft graph tokens, for one backbone's tokenizer."""

    prefix: tuple[int, ...]     # e.g. [CLS] or <s>
    suffix: tuple[int, ...]     # e.g. [SEP]

    @classmethod
    def for_tokenizer(cls, tokenizer, causal: bool) -> "PromptLayout":
        if causal:
            bos = tokenizer.bos_token_id
            return cls(() if bos is None else (bos,), ())
        return cls((tokenizer.cls_token_id,), (tokenizer.sep_token_id,))

    @classmethod
    def chat_turn(cls, tokenizer) -> "PromptLayout":
        """The prompt as the one user turn of ``tokenizer``'s chat template, the answer as the
        assistant's (SmolLM2-Instruct: ``<|im_start|>system ... <|im_end|> <|im_start|>user\n``
        before, ``<|im_end|>\n<|im_start|>assistant\n`` after): how an instruct model is
        prompted. A tokenizer without a chat template gets :meth:`for_tokenizer`'s causal layout."""
        if not getattr(tokenizer, "chat_template", None):
            return cls.for_tokenizer(tokenizer, causal=True)
        marker = "\x00"          # a character no template writes: the prompt's place in the turn
        text = tokenizer.apply_chat_template([{"role": "user", "content": marker}], tokenize=False,
                                             add_generation_prompt=True)
        before, after = text.split(marker)
        ids = lambda part: tuple(tokenizer(part, add_special_tokens=False)["input_ids"])  # noqa: E731
        return cls(ids(before), ids(after))

    def text_ids(self, tokenizer, question: str) -> list[int]:
        """Ids of the task text and the question (no special tokens)."""
        return tokenizer(TASK + question, add_special_tokens=False)["input_ids"]

    def length(self, graph_tokens: int, text_tokens: int) -> int:
        """In-context length: every position the backbone reads."""
        return len(self.prefix) + 2 + graph_tokens + text_tokens + len(self.suffix)

    def graph_budget(self, context_tokens: int, text_tokens: int, max_graph_tokens: int) -> int:
        """Graph tokens that fit a ``context_tokens`` context next to ``text_tokens`` of text."""
        return max(1, min(max_graph_tokens, context_tokens - self.length(0, text_tokens)))

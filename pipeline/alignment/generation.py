"""Free-text answers of causal backbones (the paper's decoder): targets and greedy decoding.

An answer is written as its entity ids, each tokenised on its own, joined by the tokens of
the separator ``", "``, closed by EOS::

    ids(e_1) sep ids(e_2) sep ... ids(e_k) eos

Training scores those tokens (teacher forcing). Decoding is greedy with a key/value cache.
Constrained decoding (``constrain: true``) walks a trie of the graph's entity token
sequences: inside an entity only its continuations are allowed, at an entity's end also the
separator or EOS, so the output is always a list of the graph's entities. Unconstrained
decoding takes the argmax over the whole vocabulary and returns the decoded text.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import torch
from torch import Tensor

SEPARATOR = ", "


def entity_ids(tokenizer, entity: str) -> list[int]:
    return tokenizer(entity, add_special_tokens=False)["input_ids"]


def separator_ids(tokenizer) -> list[int]:
    return tokenizer(SEPARATOR.strip(), add_special_tokens=False)["input_ids"]


def answer_ids(tokenizer, entities: list[str]) -> list[int]:
    """Target ids of an ordered entity answer (see module docstring)."""
    out: list[int] = []
    for i, e in enumerate(entities):
        if i:
            out += separator_ids(tokenizer)
        out += entity_ids(tokenizer, e)
    return out + [tokenizer.eos_token_id]


@dataclass
class _Node:
    children: dict[int, "_Node"] = field(default_factory=dict)
    entity: str | None = None        # set where a whole entity's ids end


class EntityTrie:
    """Token-id trie of a set of entities."""

    def __init__(self, tokenizer, entities: list[str]):
        self.root = _Node()
        for e in entities:
            node = self.root
            for t in entity_ids(tokenizer, e):
                node = node.children.setdefault(t, _Node())
            node.entity = node.entity or e


class ConstrainedState:
    """Where a constrained answer is: inside an entity, or in a separator."""

    def __init__(self, trie: EntityTrie, separator: list[int], eos: int):
        self.trie, self.separator, self.eos = trie, separator, eos
        self.node, self.sep_left = trie.root, []
        self.entities: list[str] = []
        self.done = False

    def allowed(self) -> list[int]:
        if self.sep_left:
            return [self.sep_left[0]]
        out = list(self.node.children)
        if self.node.entity is not None:
            out += [self.separator[0], self.eos] if self.separator else [self.eos]
        return out

    def advance(self, token: int) -> bool:
        """Take ``token``; False when the answer is complete (EOS)."""
        if self.sep_left:
            self.sep_left = self.sep_left[1:]
            return True
        if token in self.node.children:
            self.node = self.node.children[token]
            return True
        self.entities.append(self.node.entity)
        if token == self.eos:
            self.done = True
            return False
        self.node, self.sep_left = self.trie.root, self.separator[1:]
        return True


@torch.no_grad()
def greedy_generate(model, prompt_embeds: Tensor, tokenizer, max_tokens: int,
                    candidates: list[str] | None = None) -> tuple[str, list[str]]:
    """Greedy answer of one prompt ``prompt_embeds`` [1, L, H].

    With ``candidates`` the answer is constrained to them (returns their ids joined by
    ", " and the entity list); without, the decoded text and an empty list.
    """
    backbone = model.backbone
    state = (ConstrainedState(EntityTrie(tokenizer, candidates), separator_ids(tokenizer), tokenizer.eos_token_id)
             if candidates else None)
    past, inputs, generated = None, prompt_embeds, []
    for _ in range(max_tokens):
        out = backbone.model(inputs_embeds=inputs, past_key_values=past, use_cache=True)
        past, logits = out.past_key_values, out.logits[0, -1]                  # [V]
        if state is not None:
            allowed = torch.tensor(state.allowed(), dtype=torch.long, device=logits.device)
            token = int(allowed[logits[allowed].argmax()])
            if not state.advance(token):
                break
        else:
            token = int(logits.argmax())
            if token == tokenizer.eos_token_id:
                break
        generated.append(token)
        inputs = backbone.embed(torch.tensor([[token]], device=logits.device))
    if state is not None:
        if not state.done and not state.sep_left and state.node.entity is not None:
            state.entities.append(state.node.entity)        # ran out of tokens at an entity's end
        return SEPARATOR.join(state.entities), state.entities
    return SEPARATOR.join(tokenizer.decode(part, skip_special_tokens=True).strip()
                          for part in _split(generated, separator_ids(tokenizer))), []


def _split(ids: list[int], separator: list[int]) -> list[list[int]]:
    """``ids`` cut at every occurrence of ``separator`` (the entity pieces of an answer)."""
    parts, current, i, n = [], [], 0, len(separator)
    while i < len(ids):
        if n and ids[i:i + n] == separator:
            parts.append(current)
            current, i = [], i + n
        else:
            current.append(ids[i])
            i += 1
    return [p for p in parts + [current] if p]

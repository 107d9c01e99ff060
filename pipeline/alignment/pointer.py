"""The pointer answer decoder: answers are chosen among the graph's own entity tokens.

At decoding step t a GRU state s_t (started from the question context q) scores every
candidate entity token k_i and a learned stop choice:

    s_0 = tanh(W_init q)
    logit_t(i)    = <W_q s_t, W_k k_i> / sqrt(d)       for candidate i (masked if not allowed)
    logit_t(stop) = <W_q s_t, w_stop> / sqrt(d)
    s_{t+1} = GRU(k_{a_t}, s_t)                         a_t: the entity chosen (gold in training)

A single-entity answer is one pick then stop; an ordered list picks one entity per step.
Already chosen entities are masked, so a list never repeats. Because choices are indices
into the candidate set, the decoder cannot name an entity that is not in the graph.

Shapes: keys [B, M, H], mask [B, M] (True = allowed), query [B, H];
teacher-forced logits [B, T, M + 1] with index M = stop.
"""

from __future__ import annotations

import math

import torch
from torch import Tensor, nn

IGNORE = -100


class PointerDecoder(nn.Module):
    def __init__(self, hidden: int, max_steps: int = 24):
        super().__init__()
        self.w_init = nn.Linear(hidden, hidden)
        self.w_q = nn.Linear(hidden, hidden, bias=False)
        self.w_k = nn.Linear(hidden, hidden, bias=False)
        self.stop = nn.Parameter(torch.randn(hidden) / math.sqrt(hidden))
        self.cell = nn.GRUCell(hidden, hidden)
        self.max_steps = max_steps
        self.scale = 1 / math.sqrt(hidden)

    def _logits(self, state: Tensor, projected_keys: Tensor, allowed: Tensor) -> Tensor:
        """Choice logits [B, M + 1] from the state [B, H] and ``W_k k`` [B, M, H] (projected
        once per question: the keys do not change between steps)."""
        q = self.w_q(state)                                                # [B, H]
        cand = torch.einsum("bh,bmh->bm", q, projected_keys) * self.scale  # [B, M]
        cand = cand.masked_fill(~allowed, float("-inf"))   # not a choice at all (the loss skips -inf)
        stop = (q @ self.stop).unsqueeze(-1) * self.scale                  # [B, 1]
        return torch.cat([cand, stop], dim=-1)                             # [B, M + 1]

    def forward(self, keys: Tensor, mask: Tensor, query: Tensor, targets: Tensor) -> Tensor:
        """Teacher-forced logits [B, T, M + 1] for gold index sequences ``targets`` [B, T].

        ``targets`` hold candidate indices, then ``M`` (stop), then ``IGNORE`` padding.
        """
        batch, m, _ = keys.shape
        state = torch.tanh(self.w_init(query))
        projected = self.w_k(keys)                                         # [B, M, H]
        allowed = mask.clone()
        out = []
        for t in range(targets.shape[1]):
            out.append(self._logits(state, projected, allowed))
            gold = targets[:, t]
            picked = (gold >= 0) & (gold < m)
            index = gold.clamp(0, m - 1)
            chosen = keys[torch.arange(batch), index]                      # [B, H]
            state = torch.where(picked.unsqueeze(-1), self.cell(chosen, state), state)
            allowed = allowed.clone()
            allowed[torch.arange(batch)[picked], index[picked]] = False
        return torch.stack(out, dim=1)

    @torch.no_grad()
    def decode(self, keys: Tensor, mask: Tensor, query: Tensor, max_steps: int | None = None) -> list[list[int]]:
        """Greedy decoding: candidate indices per example, in order, until stop."""
        batch, m, _ = keys.shape
        state = torch.tanh(self.w_init(query))
        projected = self.w_k(keys)                                   # [B, M, H]
        allowed = mask.clone()
        done = torch.zeros(batch, dtype=torch.bool, device=keys.device)
        answers: list[list[int]] = [[] for _ in range(batch)]
        for _ in range(max_steps or self.max_steps):
            choice = self._logits(state, projected, allowed).argmax(-1)   # stop is always finite
            stop = choice == m
            for b in range(batch):
                if not done[b] and not stop[b]:
                    answers[b].append(int(choice[b]))
            done |= stop
            if done.all():
                break
            picked = ~done
            index = choice.clamp(0, m - 1)
            state = torch.where(picked.unsqueeze(-1), self.cell(keys[torch.arange(batch), index], state), state)
            allowed = allowed.clone()
            allowed[torch.arange(batch)[picked], index[picked]] = False
        return answers


def target_sequences(answers: list[list[int]], num_candidates: int) -> Tensor:
    """Gold index lists -> [B, T] teacher-forcing targets: indices, stop (= M), IGNORE padding.

    ``num_candidates`` is M, the padded candidate count of the batch.
    """
    length = max(len(a) for a in answers) + 1
    out = torch.full((len(answers), length), IGNORE, dtype=torch.long)
    for b, a in enumerate(answers):
        out[b, :len(a)] = torch.tensor(a, dtype=torch.long)
        out[b, len(a)] = num_candidates
    return out

"""The AssemMate training loss (DESIGN.md, "Method details"):

    L = L_ce + min(L_penalty, max_ratio * L_ce)
    L_penalty = lambda / N * sum_i sum_{j <= k} topk_logits[i, j] ** 2

over the N scored positions i (targets not equal to ``ignore_index``); ``topk_logits[i]`` are
the k largest logits of position i. Logits of -inf (choices masked out, e.g. by the pointer
decoder) are no choice at all and add nothing to the penalty. The penalty keeps logits small, and the cap keeps it
from ever outweighing a tenth (``max_ratio``) of the cross-entropy.
"""

from __future__ import annotations

from dataclasses import dataclass

import torch
import torch.nn.functional as F
from torch import Tensor


@dataclass(frozen=True)
class LossParts:
    total: Tensor
    ce: Tensor
    penalty: Tensor


def alignment_loss(logits: Tensor, targets: Tensor, lam: float = 1e-5, k: int = 10, max_ratio: float = 0.1,
                   ignore_index: int = -100) -> LossParts:
    """logits [N, V] (or [..., V]), targets [N] (or [...]) class indices."""
    logits = logits.reshape(-1, logits.shape[-1])
    targets = targets.reshape(-1)
    valid = targets != ignore_index
    scored = logits[valid]
    if scored.numel() == 0:
        zero = logits.sum() * 0.0
        return LossParts(zero, zero, zero)
    ce = F.cross_entropy(scored, targets[valid])
    top = scored.topk(min(k, scored.shape[-1]), dim=-1).values
    top = top.masked_fill(torch.isinf(top), 0.0)
    penalty = lam / scored.shape[0] * (top ** 2).sum()
    return LossParts(ce + torch.minimum(penalty, max_ratio * ce), ce, penalty)

"""The dual projectors that turn graph token matrices into soft tokens of the backbone.

    E_s = act(MLP_struct(E_structural))     [m, d_s]
    E_t = act(MLP_sem(E_semantic))          [m, d_t]
    E_G = concat(E_s, E_t)  (feature axis)  [m, hidden],  d_s + d_t = hidden

Each MLP has two layers (Linear, GELU, Linear); ``act`` is the paper's softmax over the
feature axis or ``none`` (identity).
"""

from __future__ import annotations

import torch
from torch import Tensor, nn

from pipeline.alignment.choices import ACTIVATIONS


class Projector(nn.Module):
    """Two-layer MLP ``in_dim -> hidden_dim -> out_dim`` with an optional output softmax."""

    def __init__(self, in_dim: int, out_dim: int, hidden_dim: int | None = None, activation: str = "softmax"):
        super().__init__()
        if activation not in ACTIVATIONS:
            raise ValueError(f"projector activation must be one of {ACTIVATIONS}, got {activation!r}")
        hidden_dim = hidden_dim or max(in_dim, out_dim)
        self.net = nn.Sequential(nn.Linear(in_dim, hidden_dim), nn.GELU(), nn.Linear(hidden_dim, out_dim))
        self.activation = activation

    def forward(self, x: Tensor) -> Tensor:
        y = self.net(x)
        return torch.softmax(y, dim=-1) if self.activation == "softmax" else y


class GraphTokenProjector(nn.Module):
    """E_structural [.., m, d_struct] and E_semantic [.., m, d_sem] -> E_G [.., m, hidden]."""

    def __init__(self, struct_dim: int, sem_dim: int, hidden_size: int, activation: str = "softmax"):
        super().__init__()
        self.struct_out = hidden_size // 2
        self.structural = Projector(struct_dim, self.struct_out, activation=activation)
        self.semantic = Projector(sem_dim, hidden_size - self.struct_out, activation=activation)

    def forward(self, structural: Tensor, semantic: Tensor) -> Tensor:
        return torch.cat([self.structural(structural), self.semantic(semantic)], dim=-1)

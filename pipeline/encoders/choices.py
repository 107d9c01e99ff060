"""The encoders' choice lists, light enough for params loading (no torch).

:mod:`pipeline.encoders.compgcn` and :mod:`pipeline.encoders.text` re-import them;
:mod:`pipeline.params.encoders` and :mod:`pipeline.params.align` type their sections with them.
"""

from __future__ import annotations

COMPOSITIONS = ("sub", "mult", "corr")      # CompGCN's composition of entity and relation states
SCORES = ("distmult", "transe")             # link-prediction scores
VARIANTS = COMPOSITIONS + ("none",)         # graph_encoder.compare: a composition, or no GCN layers
POOLINGS = ("mean", "cls")                  # text encoder: over the tokens | the [CLS] token

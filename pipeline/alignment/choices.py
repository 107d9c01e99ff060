"""The alignment model's choice lists, light enough for params loading (no torch).

:mod:`pipeline.alignment.model`, :mod:`pipeline.alignment.projectors` and
:mod:`pipeline.alignment.backbone` re-import them; :mod:`pipeline.params.align` types the
``align`` section with them.
"""

from __future__ import annotations

MODES = ("anchored", "paper")                              # where the structural rows come from
DECODERS = ("pointer", "program", "generate")              # how an answer is read off the backbone
ABLATIONS = ("none", "no_gcn", "no_relation", "no_entity")  # the paper's Table 3 (see model.py)
ACTIVATIONS = ("softmax", "none")                          # on each projector's output
BACKBONE_KINDS = ("encoder", "causal")                     # AutoModel | AutoModelForCausalLM

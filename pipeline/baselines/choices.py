"""The text baselines' names, light enough for params loading (no torch).

:mod:`pipeline.baselines.model` re-imports them; :mod:`pipeline.params.align` types
``comparison.baselines`` with them.
"""

from __future__ import annotations

# the paper's Table 2 rows: knowledge as text (the graph's triples | the process sheet),
# with the backbone frozen or with LoRA adapters on its attention
METHODS = ("text_triple", "text_triple_lora", "document", "document_lora")

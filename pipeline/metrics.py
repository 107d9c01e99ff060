"""The QA metrics of DESIGN.md, defined once.

- ``normalise``: lower-case; ``_`` and ``-`` to space; drop other punctuation; collapse spaces.
- ``accuracy`` (single-hop): normalise(prediction) == normalise(gold).
- ``nlcs`` (multi-hop): LCS(pred, gold) / max(len(pred), len(gold)) over entity sequences;
  1.0 when both are empty.
- ``weighted_jaccard`` (multi-hop): sum_e min(count_pred(e), count_gold(e)) /
  sum_e max(count_pred(e), count_gold(e)); 1.0 when both are empty.

An answer string is turned into an entity sequence by splitting on ``", "`` (the list
separator of DESIGN.md) and normalising each element; empty elements are dropped. (Splitting
must come first: normalise drops commas.)
"""

from __future__ import annotations

import re
from collections import Counter
from collections.abc import Sequence

LIST_SEPARATOR = ", "
_PUNCT = re.compile(r"[^\w\s]", re.UNICODE)


def normalise(text: str) -> str:
    text = text.lower().replace("_", " ").replace("-", " ")
    text = _PUNCT.sub("", text)
    return " ".join(text.split())


def entity_sequence(answer: str) -> list[str]:
    """``"Spring_Seat, O-Ring_12x2"`` -> ``["spring seat", "o ring 12x2"]``."""
    return [e for e in (normalise(part) for part in answer.split(LIST_SEPARATOR)) if e]


def accuracy(prediction: str, gold: str) -> float:
    return float(normalise(prediction) == normalise(gold))


def _lcs_length(a: Sequence[str], b: Sequence[str]) -> int:
    prev = [0] * (len(b) + 1)
    for x in a:
        cur = [0]
        for j, y in enumerate(b, start=1):
            cur.append(prev[j - 1] + 1 if x == y else max(prev[j], cur[j - 1]))
        prev = cur
    return prev[-1]


def nlcs(prediction: str, gold: str) -> float:
    pred, ref = entity_sequence(prediction), entity_sequence(gold)
    if not pred and not ref:
        return 1.0
    return _lcs_length(pred, ref) / max(len(pred), len(ref))


def weighted_jaccard(prediction: str, gold: str) -> float:
    pred, ref = Counter(entity_sequence(prediction)), Counter(entity_sequence(gold))
    keys = pred.keys() | ref.keys()
    if not keys:
        return 1.0
    return sum(min(pred[k], ref[k]) for k in keys) / sum(max(pred[k], ref[k]) for k in keys)


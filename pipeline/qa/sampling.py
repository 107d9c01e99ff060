"""The question sample every method of the comparison is scored on.

Per group (a random graph's ``level``; one group for the held-out products) an equal share
of ``n``; within a group up to half multi-hop questions, the rest single-hop, drawn with a
seeded RNG. Acc is scored on single-hop and nLCS / wJaccard on multi-hop questions only, so
the over-sampled multi-hop share does not bias either figure; it makes nLCS less noisy.
"""

from __future__ import annotations

import random


def comparison_sample(records: list[dict], n: int | None, seed: int, name: str) -> list[int]:
    """Indices (ascending) of the ``n`` records scored (all when ``n`` is None or too large)."""
    if n is None or n >= len(records):
        return list(range(len(records)))
    rng = random.Random(f"{seed}/comparison/{name}")
    groups: dict[object, list[int]] = {}
    for i, r in enumerate(records):
        groups.setdefault(r.get("level"), []).append(i)
    chosen: list[int] = []
    for g, (_, members) in enumerate(sorted(groups.items(), key=lambda kv: str(kv[0]))):
        quota = n // len(groups) + (1 if g < n % len(groups) else 0)
        multi = [i for i in members if records[i].get("kind") == "multi"]
        single = [i for i in members if records[i].get("kind") != "multi"]
        take_multi = min(len(multi), quota // 2)
        take_single = min(len(single), quota - take_multi)
        chosen += rng.sample(multi, take_multi) + rng.sample(single, take_single)
    return sorted(chosen)


def training_sample(records: list[dict], n: int | None, seed: int) -> list[int]:
    """Indices (ascending) of ``n`` training records, seeded and stratified by ``product``.

    Each product keeps its share of ``n`` (largest remainders round), so a small budget
    still covers every product and family; training files are grouped by product, so their
    first ``n`` records would not. Each product's records are taken from the front of one
    seeded shuffle of them, so budgets are nested: a smaller budget's pairs are a subset of
    a larger one's whenever no product's quota shrinks (always for budgets >= 2x apart), and
    a sample-efficiency curve adds pairs instead of redrawing them. All records when ``n``
    is None or too large.
    """
    if n is None or n >= len(records):
        return list(range(len(records)))
    groups: dict[str, list[int]] = {}
    for i, r in enumerate(records):
        groups.setdefault(str(r.get("product")), []).append(i)
    exact = {p: n * len(m) / len(records) for p, m in groups.items()}
    quota = {p: int(x) for p, x in exact.items()}
    for p in sorted(exact, key=lambda p: (quota[p] - exact[p], p))[:n - sum(quota.values())]:
        quota[p] += 1
    chosen: list[int] = []
    for p in sorted(groups):
        order = list(groups[p])
        random.Random(f"{seed}/comparison/train/{p}").shuffle(order)
        chosen += order[:quota[p]]
    return sorted(chosen)

"""The pointer decoder only ever returns graph entities, and learns ordered lists."""

from __future__ import annotations

import torch

from pipeline.alignment.loss import alignment_loss
from pipeline.alignment.pointer import IGNORE, PointerDecoder, target_sequences


def test_pointer_never_returns_a_masked_or_missing_candidate():
    torch.manual_seed(0)
    dec = PointerDecoder(16, max_steps=10)
    for trial in range(20):
        m = 3 + trial % 5
        keys = torch.randn(4, m, 16)
        mask = torch.rand(4, m) > 0.4
        mask[:, 0] = True
        for b, answer in enumerate(dec.decode(keys, mask, torch.randn(4, 16))):
            assert all(0 <= i < m and mask[b, i] for i in answer)
            assert len(answer) == len(set(answer))          # never repeats


def test_target_sequences_layout():
    t = target_sequences([[2], [0, 3, 1]], num_candidates=5)
    assert t.tolist() == [[2, 5, IGNORE, IGNORE], [0, 3, 1, 5]]


def test_pointer_overfits_single_and_list_answers():
    torch.manual_seed(0)
    m, h = 6, 16
    keys = torch.randn(5, m, h)
    query = torch.randn(5, h)
    mask = torch.ones(5, m, dtype=torch.bool)
    gold = [[3], [0, 4, 2], [5], [1, 2], [4, 0, 3, 1]]
    targets = target_sequences(gold, m)
    dec = PointerDecoder(h)
    opt = torch.optim.AdamW(dec.parameters(), lr=0.01)
    for _ in range(300):
        loss = alignment_loss(dec(keys, mask, query, targets), targets).total
        opt.zero_grad()
        loss.backward()
        opt.step()
    assert dec.decode(keys, mask, query) == gold


def test_masked_training_stays_finite():
    torch.manual_seed(0)
    dec = PointerDecoder(8)
    keys, query = torch.randn(2, 4, 8), torch.randn(2, 8)
    mask = torch.tensor([[True, True, False, False], [True, True, True, True]])   # padded candidates
    targets = target_sequences([[1, 0], [3]], 4)
    loss = alignment_loss(dec(keys, mask, query, targets), targets).total
    loss.backward()
    assert torch.isfinite(loss) and all(torch.isfinite(p.grad).all() for p in dec.parameters() if p.grad is not None)

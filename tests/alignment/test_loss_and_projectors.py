"""The capped top-k logit penalty on hand-worked numbers; projector shapes."""

import math

import pytest
import torch

from pipeline.alignment.loss import alignment_loss
from pipeline.alignment.projectors import GraphTokenProjector, Projector

LOGITS = torch.tensor([[2.0, 0.0], [0.0, 1.0]])
TARGETS = torch.tensor([0, 1])
# CE by hand: row 1 -log(e^2 / (e^2 + 1)) = log(1 + e^-2); row 2 log(1 + e^-1)
CE = (math.log(1 + math.exp(-2)) + math.log(1 + math.exp(-1))) / 2      # 0.2200950
TOP1_SQUARES = 2.0 ** 2 + 1.0 ** 2                                          # k = 1: top logits 2 and 1


def test_penalty_below_the_cap_is_added_in_full():
    parts = alignment_loss(LOGITS, TARGETS, lam=1e-3, k=1, max_ratio=0.1)
    penalty = 1e-3 / 2 * TOP1_SQUARES                                        # 0.0025 < 0.1 * CE
    assert parts.ce.item() == pytest.approx(CE, abs=1e-6)
    assert parts.penalty.item() == pytest.approx(penalty, abs=1e-7)
    assert parts.total.item() == pytest.approx(CE + penalty, abs=1e-6)


def test_penalty_above_the_cap_is_capped_at_max_ratio_ce():
    parts = alignment_loss(LOGITS, TARGETS, lam=0.1, k=1, max_ratio=0.1)    # penalty 0.25 > 0.022
    assert parts.penalty.item() == pytest.approx(0.25, abs=1e-7)
    assert parts.total.item() == pytest.approx(1.1 * CE, abs=1e-6)


def test_k_larger_than_vocabulary_and_ignored_positions():
    logits = torch.cat([LOGITS, torch.tensor([[9.0, 9.0]])])
    targets = torch.tensor([0, 1, -100])                                    # third position not scored
    parts = alignment_loss(logits, targets, lam=1e-3, k=10)
    assert parts.penalty.item() == pytest.approx(1e-3 / 2 * (4 + 0 + 0 + 1), abs=1e-7)
    assert parts.ce.item() == pytest.approx(CE, abs=1e-6)


def test_projectors_shapes_and_softmax():
    proj = GraphTokenProjector(struct_dim=6, sem_dim=4, hidden_size=9, activation="softmax")
    out = proj(torch.randn(2, 5, 6), torch.randn(2, 5, 4))
    assert out.shape == (2, 5, 9)
    assert torch.allclose(out[..., :4].sum(-1), torch.ones(2, 5), atol=1e-5)   # structural half
    assert torch.allclose(out[..., 4:].sum(-1), torch.ones(2, 5), atol=1e-5)   # semantic half
    raw = Projector(6, 3, activation="none")(torch.randn(5, 6))
    assert raw.shape == (5, 3) and not torch.allclose(raw.sum(-1), torch.ones(5))
    with pytest.raises(ValueError):
        Projector(6, 3, activation="relu")


def test_masked_choices_add_nothing_to_the_penalty():
    logits = torch.tensor([[2.0, float("-inf"), 0.0], [float("-inf"), 0.0, 1.0]], requires_grad=True)
    parts = alignment_loss(logits, TARGETS.new_tensor([0, 2]), lam=1e-3, k=3)
    assert parts.penalty.item() == pytest.approx(1e-3 / 2 * (4 + 0 + 0 + 1), abs=1e-7)
    assert parts.ce.item() == pytest.approx(CE, abs=1e-6)
    parts.total.backward()
    assert torch.isfinite(logits.grad).all()

"""CompGCN layer and encoder: shapes, equivariance, corr = circular correlation, learning."""

from __future__ import annotations

import pytest
import torch

from pipeline.encoders.compgcn import (
    COMPOSITIONS,
    CompGCNConv,
    CompGCNEncoder,
    circular_correlation,
    compose,
    link_prediction_loss,
    score_all,
)


def toy_graph(n=6, r=3, e=10, seed=0):
    g = torch.Generator().manual_seed(seed)
    edge_index = torch.randint(0, n, (2, e), generator=g)
    edge_type = torch.randint(0, r, (e,), generator=g)
    return edge_index, edge_type


def test_corr_equals_direct_circular_correlation_loop():
    torch.manual_seed(0)
    a, b = torch.randn(7), torch.randn(7)
    d = a.shape[0]
    direct = torch.tensor([sum(a[i] * b[(i + k) % d] for i in range(d)) for k in range(d)])
    assert torch.allclose(circular_correlation(a, b), direct, atol=1e-5)
    assert torch.allclose(compose(a[None], b[None], "corr")[0], direct, atol=1e-5)
    # batched, even length
    A, B = torch.randn(4, 8), torch.randn(4, 8)
    loop = torch.tensor([[sum(A[q, i] * B[q, (i + k) % 8] for i in range(8)) for k in range(8)] for q in range(4)])
    assert torch.allclose(circular_correlation(A, B), loop, atol=1e-5)


def test_sub_and_mult():
    h, z = torch.tensor([[1.0, 2.0]]), torch.tensor([[3.0, 5.0]])
    assert compose(h, z, "sub").tolist() == [[-2.0, -3.0]]
    assert compose(h, z, "mult").tolist() == [[3.0, 10.0]]
    with pytest.raises(ValueError):
        compose(h, z, "bogus")


@pytest.mark.parametrize("composition", COMPOSITIONS)
def test_layer_output_shapes(composition):
    edge_index, edge_type = toy_graph()
    conv = CompGCNConv(8, 5, composition)
    x, rel = torch.randn(6, 8), torch.randn(6, 8)   # 2R = 6 relation rows
    out, rel_out = conv(x, edge_index, edge_type, rel)
    assert out.shape == (6, 5) and rel_out.shape == (6, 5)


@pytest.mark.parametrize("composition", COMPOSITIONS)
def test_layer_is_permutation_equivariant(composition):
    torch.manual_seed(0)
    edge_index, edge_type = toy_graph(n=7, e=14)
    conv = CompGCNConv(8, 8, composition).eval()
    x, rel = torch.randn(7, 8), torch.randn(6, 8)
    perm = torch.randperm(7)
    inv = torch.empty_like(perm)
    inv[perm] = torch.arange(7)
    out, _ = conv(x, edge_index, edge_type, rel)
    out_p, _ = conv(x[perm], inv[edge_index], edge_type, rel)
    assert torch.allclose(out_p, out[perm], atol=1e-5)


def test_encoder_shapes_and_zero_layer_baseline():
    edge_index, edge_type = toy_graph()
    x = torch.randn(6, 12)
    for layers in (0, 1, 2):
        encoder = CompGCNEncoder(12, 3, init_dim=8, embed_dim=10, num_layers=layers, composition="corr", dropout=0.1)
        ent, rel = encoder(x, edge_index, edge_type)
        assert ent.shape == (6, 10) and rel.shape == (6, 10)
    baseline = CompGCNEncoder(12, 3, 8, 10, num_layers=0, composition="corr", dropout=0.1)
    assert len(baseline.layers) == 0


def test_encoder_takes_any_input_features():
    """Question-conditioned use: extra per-entity columns (e.g. a mention flag)."""
    edge_index, edge_type = toy_graph()
    x = torch.cat([torch.randn(6, 12), torch.zeros(6, 1)], dim=1)
    x[2, -1] = 1.0
    enc = CompGCNEncoder(13, 3, 8, 10, num_layers=2, composition="corr", dropout=0.1).eval()
    a, _ = enc(x, edge_index, edge_type)
    x2 = x.clone()
    x2[2, -1] = 0.0
    b, _ = enc(x2, edge_index, edge_type)
    assert not torch.allclose(a, b)


@pytest.mark.parametrize("score", ["distmult", "transe"])
def test_link_prediction_loss_falls_on_a_toy_graph(score):
    torch.manual_seed(0)
    n, r = 8, 2
    edge_index = torch.tensor([[0, 1, 2, 3, 4, 5, 6], [1, 2, 3, 4, 5, 6, 7]])
    edge_type = torch.tensor([0, 1, 0, 1, 0, 1, 0])
    x = torch.randn(n, 6)
    enc = CompGCNEncoder(6, r, 8, 8, num_layers=2, composition="corr", dropout=0.0)
    opt = torch.optim.Adam(enc.parameters(), lr=0.01)
    targets = torch.zeros(7, n)
    targets[torch.arange(7), edge_index[1]] = 1
    mask = torch.ones(7, n)
    losses = []
    for _ in range(60):
        ent, rel = enc(x, edge_index, edge_type)
        logits = score_all(ent[edge_index[0]], rel[edge_type], ent, score)
        loss = link_prediction_loss(logits, targets, mask, 0.1)
        opt.zero_grad()
        loss.backward()
        opt.step()
        losses.append(loss.item())
    assert losses[-1] < 0.6 * losses[0]

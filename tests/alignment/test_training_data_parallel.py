"""Data-parallel alignment tuning: two gloo processes on the CPU train what one trains."""

from __future__ import annotations

import json
import os
import socket

import pytest
import torch
import torch.distributed as dist
import torch.multiprocessing as mp

from pipeline.alignment.checkpoint import build_qa_model
from pipeline.alignment.training import TrainSettings, train
from tests.alignment.conftest import align_params

pytestmark = pytest.mark.sim   # two gloo processes


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _fit(backbone_dir, tiny_qa, batch_size: int) -> tuple[list[float], list[float], torch.Tensor]:
    """(loss curve, accuracy curve, the trained parameters as one vector)."""
    graph, dictionary, semantic, records = tiny_qa
    # the pointer: its variable-length target lists weight unequal shards hardest, and a tiny
    # random encoder learns it within 6 epochs (the program decoder's category head does not)
    p = align_params(backbone_dir, epochs=6, batch_size=batch_size, decoder="pointer")
    torch.manual_seed(0)
    model, inputs = build_qa_model(p, dictionary, semantic)
    examples = [inputs.example(graph, r["input"], r["answer_entities"], r["category"], r["anchor"]) for r in records]
    settings = TrainSettings.from_params(p, seed=0)
    curve = train(model, examples, inputs, {graph.graph_id: graph}, settings)
    trained = torch.cat([t.detach().flatten() for t in model.trainable_state().values()])
    return [s.loss for s in curve], [s.accuracy for s in curve], trained


def _rank(rank: int, size: int, port: int, backbone_dir, tiny_qa, batch_size: int, out: str) -> None:
    os.environ.update(MASTER_ADDR="127.0.0.1", MASTER_PORT=str(port))
    torch.set_num_threads(1)
    dist.init_process_group("gloo", rank=rank, world_size=size)
    try:
        losses, accuracies, trained = _fit(backbone_dir, tiny_qa, batch_size)
    finally:
        dist.destroy_process_group()
    torch.save(trained, f"{out}/rank{rank}.pt")
    with open(f"{out}/rank{rank}.json", "w") as f:
        json.dump({"losses": losses, "accuracies": accuracies}, f)


def test_two_gloo_processes_follow_the_one_process_curve(tiny_bert_dir, tiny_qa, tmp_path):
    # 20 examples in batches of 6: the last batch of 2 leaves a rank one example, so the
    # weighting of unequal shards is exercised too
    losses, accuracies, single = _fit(tiny_bert_dir, tiny_qa, batch_size=6)
    mp.spawn(_rank, args=(2, _free_port(), tiny_bert_dir, tiny_qa, 6, str(tmp_path)), nprocs=2, join=True)
    ranks = [json.loads((tmp_path / f"rank{r}.json").read_text()) for r in range(2)]
    assert ranks[0] == ranks[1]                       # every rank logs the same curve
    weights = [torch.load(tmp_path / f"rank{r}.pt", weights_only=True) for r in range(2)]
    assert torch.equal(weights[0], weights[1])       # and holds the same model
    assert losses[-1] < 0.7 * losses[0]              # it learns at all
    for one, two in zip(losses, ranks[0]["losses"]):
        assert abs(one - two) <= 0.05 * one + 1e-3, (losses, ranks[0]["losses"])
    # the same model as one process, as a whole: Adam's per-element steps amplify the float
    # summation order of the two ranks' gradients in single elements (max 0.03 of 14,416
    # at 2cc93d9's synthesis), while the whole vector differs by 1.8 %
    assert (single - weights[0]).norm() <= 0.05 * single.norm()

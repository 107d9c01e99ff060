"""The learning-rate schedule of alignment training (pipeline.alignment.training.warmup_cosine)."""

import subprocess
import sys

import pytest
import torch

from pipeline.alignment.training import warmup_cosine


def _rates(make, steps: int) -> list[float]:
    optimizer = torch.optim.SGD([torch.nn.Parameter(torch.zeros(1))], lr=0.5)
    schedule = make(optimizer)
    rates = []
    for _ in range(steps):
        rates.append(optimizer.param_groups[0]["lr"])
        optimizer.step()
        schedule.step()
    return rates


@pytest.mark.parametrize("warmup, total", [(0, 10), (3, 40), (12, 250), (40, 40)])
def test_the_schedule_is_transformers_cosine_with_warmup(warmup, total):
    from transformers import get_cosine_schedule_with_warmup

    ours = _rates(lambda o: warmup_cosine(o, warmup, total), total + 2)
    theirs = _rates(lambda o: get_cosine_schedule_with_warmup(o, warmup, total), total + 2)
    assert ours == pytest.approx(theirs, abs=1e-12)
    assert ours[0] == (0.0 if warmup else 0.5)
    if warmup < total:
        assert max(ours) == pytest.approx(0.5) and ours[total] == pytest.approx(0.0, abs=1e-12)


def test_training_imports_no_peft():
    # peft costs 2 s of every stage process; only the +LoRA baselines need it
    code = "import sys, pipeline.alignment.flows, pipeline.baselines.flows; print('peft' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"

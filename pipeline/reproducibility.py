"""One seed, one result: how every training in the pipeline seeds torch.

``torch.manual_seed`` alone is not enough on a multi-threaded CPU: some kernels in the
backward pass (align's, through the frozen backbone) reduce in an order that depends on
how the threads split the work, so two trainings of one configuration drifted apart after
a few hundred steps (docs/qa-model.md, "Determinism"). Deterministic algorithms pick the
order-fixed kernels; on this machine they cost about 2 % of an align batch. ``warn_only`` keeps the
CUDA paths running where an op has no deterministic kernel (PyG's scatter on CUDA): there
torch warns instead of raising, and bit-equality is not promised.
"""

from __future__ import annotations

import torch


def seed_torch(seed: int) -> None:
    """Seed torch's generators and switch to its deterministic kernels (process-wide)."""
    torch.manual_seed(seed)
    torch.use_deterministic_algorithms(True, warn_only=True)

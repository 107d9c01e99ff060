"""Data-parallel projector training with ``torch.distributed``, launched by ``torchrun``.

Every process (rank) builds the same model from the same seed and walks the same seeded
batch order; rank ``r`` of ``W`` takes examples ``r, r + W, ...`` of each global batch, and
:class:`torch.nn.parallel.DistributedDataParallel` averages the gradients, so ``W``
processes train what one process trains, up to the float order of the sums. The backend is
gloo on the CPU and NCCL on CUDA (one GPU a rank). Only rank 0 writes outputs.

``stages/align.py`` calls :func:`launch` when ``parallel.align_processes`` > 1; under
``torchrun`` it calls :func:`init_from_environment` instead.
"""

from __future__ import annotations

import os
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import torch
import torch.distributed as dist

from pipeline.errors import AssemMateError

TORCHRUN_VARIABLES = ("RANK", "WORLD_SIZE", "LOCAL_RANK", "MASTER_ADDR", "MASTER_PORT")


@dataclass(frozen=True)
class World:
    rank: int
    size: int

    @property
    def is_main(self) -> bool:
        return self.rank == 0

    def shard(self, indices: list[int]) -> list[int]:
        """This rank's share of a global batch: every ``size``-th index from ``rank``."""
        return indices[self.rank::self.size]


def current_world() -> World:
    """The initialised process group's rank and size, or ``World(0, 1)`` without one."""
    if dist.is_available() and dist.is_initialized():
        return World(dist.get_rank(), dist.get_world_size())
    return World(0, 1)


def under_torchrun() -> bool:
    """Whether this process was started by ``torchrun`` (its rendezvous variables are set)."""
    return all(key in os.environ for key in TORCHRUN_VARIABLES)


def separate_prefect_home() -> None:
    """Give each rank above 0 a Prefect home of its own (``<home>/rank-N``): every rank runs
    the stage's flow on a temporary server, and they must not share one SQLite database.
    Call before :mod:`pipeline.orchestration` is imported (it fixes ``PREFECT_HOME``)."""
    rank = int(os.environ.get("RANK", "0"))
    if rank > 0:
        home = Path(os.environ.get("PREFECT_HOME", Path.cwd() / ".prefect"))
        os.environ["PREFECT_HOME"] = str(home / f"rank-{rank}")


def init_from_environment(device: str) -> tuple[World, str]:
    """Join the ``torchrun`` process group: gloo for ``cpu``, NCCL for ``cuda`` (this rank's
    GPU is ``cuda:LOCAL_RANK``). Returns the world and the device this rank trains on."""
    if device.startswith("cuda"):
        local = int(os.environ["LOCAL_RANK"])
        if local >= torch.cuda.device_count():
            raise AssemMateError(f"align: rank {local} needs cuda:{local}, but {torch.cuda.device_count()} "
                                 "CUDA devices are visible; lower parallel.align_processes")
        torch.cuda.set_device(local)
        dist.init_process_group("nccl")
        return current_world(), f"cuda:{local}"
    dist.init_process_group("gloo")
    return current_world(), device


def all_reduce_sum(values: list[float], device: torch.device | str = "cpu") -> list[float]:
    """Element-wise sums of ``values`` over the ranks (the values themselves with one rank)."""
    if current_world().size == 1:
        return values
    total = torch.tensor(values, dtype=torch.float64, device=device)
    dist.all_reduce(total)
    return total.tolist()


def finish() -> None:
    if dist.is_available() and dist.is_initialized():
        dist.destroy_process_group()


def launch(script: str, processes: int) -> None:
    """Run ``script`` in ``processes`` ranks on this machine (``torchrun --standalone``) and
    wait; a failed rank fails the launch (torchrun stops the others)."""
    command = [sys.executable, "-m", "torch.distributed.run", "--standalone", f"--nproc-per-node={processes}",
               script]
    env = {**os.environ, "OMP_NUM_THREADS": os.environ.get("OMP_NUM_THREADS", str(max(1, (os.cpu_count() or 1)
                                                                                      // processes)))}
    status = subprocess.run(command, env=env, check=False).returncode
    if status != 0:
        raise AssemMateError(f"{script}: {processes} data-parallel processes failed (exit status {status}); "
                             "the first rank's error is above")

"""The typed ``parallel`` section of ``params.yaml``: where fan-out tasks run and how many
processes train the projectors.

It arrives in :attr:`pipeline.config.Params.extra` and is checked like every other section:
an unknown, missing or mistyped key is a :class:`ConfigError` naming it.
"""

from __future__ import annotations

from dataclasses import dataclass

from pipeline.config import Params, checked_section
from pipeline.errors import ConfigError

TASK_RUNNERS = ("local", "dask")


def _require(ok: bool, key: str, what: str, value: object) -> None:
    if not ok:
        raise ConfigError(f"params: 'params.yaml.parallel.{key}' must be {what}, got {value!r}")


@dataclass(frozen=True)
class ParallelParams:
    task_runner: str            # local: each stage's own pool | dask: a Dask cluster (prefect-dask)
    dask_address: str | None    # dask: scheduler address ("tcp://host:8786"); null: a local cluster per run
    dask_workers: int           # dask, no address: worker processes of the local cluster (one thread each)
    align_processes: int        # align: data-parallel training processes (torchrun; one a GPU, gloo on the CPU)

    def __post_init__(self) -> None:
        _require(self.task_runner in TASK_RUNNERS, "task_runner", f"one of {', '.join(TASK_RUNNERS)}",
                 self.task_runner)
        _require(self.dask_address is None or "://" in self.dask_address, "dask_address",
                 "null or a scheduler address such as tcp://host:8786", self.dask_address)
        _require(self.dask_workers >= 1, "dask_workers", ">= 1", self.dask_workers)
        _require(self.align_processes >= 1, "align_processes", ">= 1", self.align_processes)


def parallel_params(params: Params) -> ParallelParams:
    if "parallel" not in params.extra:
        raise ConfigError("params: missing section 'parallel' in params.yaml")
    return checked_section(ParallelParams, params.extra["parallel"], "params.yaml.parallel")

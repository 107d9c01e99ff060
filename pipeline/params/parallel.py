"""The ``parallel`` section of params.yaml: where fan-out tasks run (each stage's process
pool or a Dask cluster) and how many processes train the projectors (docs/scaling.md)."""

from __future__ import annotations

from typing import Annotated, Literal

from pydantic import Field

from pipeline.distributed.choices import TASK_RUNNERS
from pipeline.params.base import Section, rule


class ParallelParams(Section):
    task_runner: Literal[TASK_RUNNERS]  # local: each stage's own pool | dask: a Dask cluster (distributed)
    dask_address: Annotated[str, rule(lambda v: "://" in v, "null or a scheduler address such as tcp://host:8786")
                            ] | None    # dask: the scheduler; null: a local cluster per run
    dask_workers: Annotated[int, Field(ge=1)]     # dask, no address: local cluster's worker processes (1 thread each)
    align_processes: Annotated[int, Field(ge=1)]  # align: data-parallel training processes (torchrun)

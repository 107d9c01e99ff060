"""Prefect task runners: the local process pool and a local Dask cluster run the same tasks."""

from __future__ import annotations

import os

import pytest

from pipeline.distributed.task_runners import describe, task_runner
from pipeline.errors import ConfigError
from pipeline.orchestration import quote, results, stage_flow, stage_task
from pipeline.params import ParallelParams, load_params


def _square(x: int, table: list[int]) -> tuple[int, int]:
    return x * table[x], os.getpid()


square = stage_task(name="square")(_square)


@stage_task(name="refuse")
def refuse(x: int) -> int:
    raise ConfigError(f"bad input {x}")


@stage_flow("fan-out")
def fan_out(parallel: ParallelParams, n: int, fail: bool = False) -> list[tuple[int, int]]:
    with task_runner(parallel, local_workers=2) as runner:
        table = list(range(n))     # a large input, quoted as the stages quote theirs
        futures = [runner.submit(refuse, {"x": x}) if fail else runner.submit(square, {"x": x, "table": quote(table)})
                   for x in range(n)]
        return results(futures, "squares")


@pytest.mark.parametrize("kind", ["local", "dask"])
@pytest.mark.sim   # a Prefect server, worker processes, a Dask cluster
def test_tasks_run_in_worker_processes_and_return_in_order(kind):
    parallel = ParallelParams(task_runner=kind, dask_address=None, dask_workers=2, align_processes=1)
    out = fan_out(parallel, 8)
    assert [v for v, _ in out] == [x * x for x in range(8)]
    assert os.getpid() not in {pid for _, pid in out}


@pytest.mark.sim   # a Dask cluster
def test_a_project_error_in_a_dask_task_reaches_the_stage_as_itself():
    with pytest.raises(ConfigError, match="bad input 0"):
        fan_out(ParallelParams(task_runner="dask", dask_address=None, dask_workers=1, align_processes=1), 2,
                fail=True)


def test_repository_default_is_the_local_pool():
    parallel = load_params().parallel
    assert parallel.task_runner == "local" and parallel.align_processes == 1
    assert describe(parallel, 2) == "2 local processes"
    dask = parallel.model_copy(update={"task_runner": "dask", "dask_address": "tcp://10.0.0.5:8786"})
    assert describe(dask, 2) == "the Dask scheduler at tcp://10.0.0.5:8786"


@pytest.mark.parametrize("changes, key", [({"task_runner": "ray"}, "task_runner"),
                                          ({"dask_address": "10.0.0.5"}, "dask_address"),
                                          ({"dask_workers": 0}, "dask_workers"),
                                          ({"align_processes": 0}, "align_processes")])
def test_bad_parallel_params_name_the_key(changes, key):
    values = {"task_runner": "local", "dask_address": None, "dask_workers": 2, "align_processes": 1, **changes}
    with pytest.raises(ConfigError, match=f"^params.yaml: parallel.{key}: must be"):
        ParallelParams.checked(values, prefix="parallel")

"""pipeline.params.parallel: task runners from pipeline.distributed.choices."""

from __future__ import annotations

import pytest

from pipeline.distributed.choices import TASK_RUNNERS
from pipeline.params import ParallelParams
from tests.params.conftest import error_of


def test_task_runners_are_the_distributed_packages_own():
    assert ParallelParams.model_fields["task_runner"].annotation.__args__ == TASK_RUNNERS


@pytest.mark.parametrize("mutate, message", [
    (lambda d: d["parallel"].update(task_runner="ray"), "parallel.task_runner: must be 'local' or 'dask', got 'ray'"),
    (lambda d: d["parallel"].update(dask_address="10.0.0.5"),
     "parallel.dask_address: must be null or a scheduler address such as tcp://host:8786, got '10.0.0.5'"),
    (lambda d: d["parallel"].update(dask_workers=0), "parallel.dask_workers: must be >= 1, got 0"),
    (lambda d: d["parallel"].update(align_processes=True), "parallel.align_processes: must be an integer, got True"),
])
def test_parallel_is_checked(mutate, message):
    assert error_of(mutate) == f"params.yaml: {message}"


def test_a_dask_address_is_accepted(raw):
    from pipeline.params import validate_params

    raw["parallel"].update(task_runner="dask", dask_address="tcp://10.0.0.5:8786")
    assert validate_params(raw, "params.yaml").parallel.dask_address == "tcp://10.0.0.5:8786"

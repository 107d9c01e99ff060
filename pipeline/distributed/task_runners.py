"""Where a stage's fan-out tasks run: a local process pool, or a Dask cluster (prefect-dask).

Scene rendering, grasp episodes and (with Dask) evaluation submit their tasks to the runner
that :func:`task_runner` starts, so ``parallel.task_runner: dask`` moves them onto a cluster
without touching the stages. With ``parallel.dask_address: null`` a local Dask cluster is
started for the run (what the tests use); with an address the tasks go to that scheduler,
whose workers need this repository at the same path and the same environment, and must
reach the Prefect API (docs/scaling.md).
"""

from __future__ import annotations

import contextlib
import logging
import os
from collections.abc import Iterator
from typing import Any

from pipeline.distributed.choices import TASK_RUNNERS  # noqa: F401  (re-exported)
from pipeline.params.parallel import ParallelParams


@contextlib.contextmanager
def workers_share_this_api() -> Iterator[None]:
    """Point worker processes at this process's Prefect API (its temporary server), else
    each worker starts a temporary server of its own (seconds and a core each). Their logs
    go to stderr only: shipped to the API, the last of them would race the temporary
    server's shutdown. A ``PREFECT_API_URL`` already set (a real server) is kept."""
    previous = os.environ.get("PREFECT_API_URL")
    previous_logging = os.environ.get("PREFECT_LOGGING_TO_API_ENABLED")
    os.environ["PREFECT_LOGGING_TO_API_ENABLED"] = "false"
    if not previous:
        from prefect.server.api.server import SubprocessASGIServer

        server = SubprocessASGIServer()   # the running temporary server of this process
        if server.server_process is not None:
            os.environ["PREFECT_API_URL"] = server.api_url
    try:
        yield
    finally:
        if previous is None:
            os.environ.pop("PREFECT_API_URL", None)
        if previous_logging is None:
            os.environ.pop("PREFECT_LOGGING_TO_API_ENABLED", None)
        else:
            os.environ["PREFECT_LOGGING_TO_API_ENABLED"] = previous_logging


def describe(parallel: ParallelParams, local_workers: int) -> str:
    """For the stage's log line: "2 local processes", "a local Dask cluster of 2 workers", ..."""
    if parallel.task_runner == "local":
        return f"{local_workers} local processes"
    if parallel.dask_address is None:
        return f"a local Dask cluster of {parallel.dask_workers} workers"
    return f"the Dask scheduler at {parallel.dask_address}"


def _dask_task_runner_class() -> type:
    from prefect.utilities.annotations import BaseAnnotation
    from prefect_dask import DaskTaskRunner

    class QuoteUnwrappingDaskTaskRunner(DaskTaskRunner):
        """``DaskTaskRunner`` that hands ``quote()``d parameters to the task unwrapped: on the
        way to a Dask worker a quote (a tuple) arrives as a plain tuple, not its value."""

        def submit(self, task, parameters, wait_for=None, dependencies=None):
            unwrapped = {k: v.unwrap() if isinstance(v, BaseAnnotation) else v for k, v in parameters.items()}
            return super().submit(task, unwrapped, wait_for=wait_for, dependencies=dependencies)

    return QuoteUnwrappingDaskTaskRunner


def build_task_runner(parallel: ParallelParams, local_workers: int) -> Any:
    """An unstarted Prefect task runner (use it as a context manager, then
    ``runner.submit(task, parameters)``).

    local: ``ProcessPoolTaskRunner(local_workers)``: rendering and simulation hold the GIL,
    so threads would share one core. dask: ``DaskTaskRunner`` on ``dask_address``, or on a
    ``distributed.LocalCluster`` of ``dask_workers`` single-threaded worker processes.
    """
    if parallel.task_runner == "local":
        from prefect.task_runners import ProcessPoolTaskRunner

        return ProcessPoolTaskRunner(max_workers=local_workers)
    DaskTaskRunner = _dask_task_runner_class()
    logging.getLogger("distributed").setLevel(logging.WARNING)   # its INFO lines would flood the stage's log
    if parallel.dask_address is not None:
        return DaskTaskRunner(address=parallel.dask_address)
    return DaskTaskRunner(cluster_class="distributed.LocalCluster",
                          cluster_kwargs={"n_workers": parallel.dask_workers, "threads_per_worker": 1,
                                          "processes": True, "dashboard_address": None,
                                          "silence_logs": logging.ERROR})


@contextlib.contextmanager
def task_runner(parallel: ParallelParams, local_workers: int) -> Iterator[Any]:
    """A started task runner (:func:`build_task_runner`) whose workers report to this
    process's Prefect API; shut down (the local cluster with it) on exit."""
    with workers_share_this_api(), build_task_runner(parallel, local_workers) as runner:
        yield runner

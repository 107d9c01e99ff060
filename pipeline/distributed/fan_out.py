"""Fan-out: a plain function over a list of items, in worker processes or on a Dask cluster.

Scene rendering, grasp episodes and (with Dask) evaluation call :func:`fan_out`, so
``parallel.task_runner: dask`` moves their work onto a cluster without touching the stages:

- ``local``: a ``concurrent.futures.ProcessPoolExecutor`` of ``local_workers`` processes,
  started with ``spawn`` (as Prefect's process pool did: SAPIEN, ManiSkill and torch do not
  survive a fork after they initialised). Rendering and simulation hold the GIL, so threads
  would share one core; each process gets ``cpu_count // local_workers`` torch threads.
  With one worker the items run inline, in this process.
- ``dask``: a ``distributed.Client`` on ``parallel.dask_address``, or on a
  ``distributed.LocalCluster`` of ``dask_workers`` single-threaded worker processes started
  for the call (``dask_address: null``, what the tests use). A remote cluster's workers need
  this repository at the same path and the same environment (docs/scaling.md).

``fn`` and the items must pickle (a module-level function, or a ``functools.partial`` of
one carrying the arguments every item shares). Each item runs in :func:`_run_item`, the one
place where a failure is handled: the stage's ``reset`` clears the worker's caches (a
renderer, an env), then the item is retried up to ``retries`` times, so a retry starts
clean. A project error (:class:`pipeline.errors.AssemMateError`) is not retried: it comes
back to the stage as a value and is raised there as itself, one clear line for the user.
Nothing here imports Prefect: workers do not talk to the Prefect API, and log to stderr.
"""

from __future__ import annotations

import concurrent.futures
import contextlib
import functools
import logging
import multiprocessing
import os
import sys
from collections.abc import Callable, Iterable, Iterator
from typing import Any

from pipeline.distributed.choices import TASK_RUNNERS  # noqa: F401  (re-exported)
from pipeline.errors import AssemMateError
from pipeline.params.parallel import ParallelParams

log = logging.getLogger(__name__)

Progress = Callable[[int, int], None]    # (results collected, in item order; items)


def describe(parallel: ParallelParams, local_workers: int) -> str:
    """For the stage's log line: "2 local processes", "a local Dask cluster of 2 workers", ..."""
    if parallel.task_runner == "local":
        return f"{local_workers} local processes" if local_workers > 1 else "this process"
    if parallel.dask_address is None:
        return f"a local Dask cluster of {parallel.dask_workers} workers"
    return f"the Dask scheduler at {parallel.dask_address}"


def fan_out(fn: Callable[[Any], Any], items: Iterable[Any], parallel: ParallelParams, local_workers: int, *,
            retries: int = 0, reset: Callable[[], None] | None = None, progress: Progress | None = None) -> list:
    """``[fn(item) for item in items]``, run where ``parallel`` says; results in item order.

    A failing item calls ``reset()`` (in the worker that ran it) and is retried ``retries``
    times; a project error is raised here as itself (the first in item order), anything
    else (after its retries, or a crashed worker) as whatever the worker raised. ``reset``
    also runs once the fan-out is done wherever worker state outlives it (inline, or on a
    remote Dask cluster's workers), so the next call does not reuse it. ``progress`` is
    called about every tenth result.
    """
    items = list(items)
    run = functools.partial(_run_item, fn, retries, reset)
    if parallel.task_runner == "local" and local_workers <= 1:
        try:
            return _collect([_Done(run, item) for item in items], progress)
        finally:
            _call_reset(reset)
    if parallel.task_runner == "local":
        context = multiprocessing.get_context("spawn")
        threads = max(1, (os.cpu_count() or 1) // local_workers)
        with concurrent.futures.ProcessPoolExecutor(local_workers, mp_context=context, initializer=_worker_init,
                                                    initargs=(threads,)) as pool:
            futures = [pool.submit(run, _Packed(item)) for item in items]
            try:
                return _collect(futures, progress)
            except BaseException:
                for future in futures:
                    future.cancel()
                raise
    with _dask_client(parallel) as client:
        futures = client.map(run, [_Packed(item) for item in items], pure=False)
        try:
            return _collect(futures, progress)
        except BaseException:
            client.cancel(futures)
            raise
        finally:
            if parallel.dask_address is not None and reset is not None:   # its workers outlive this call
                with contextlib.suppress(Exception):
                    client.run(_call_reset, reset)


class _Packed:
    """An item on its way to a worker, opaque to Dask, which walks a collection argument for
    futures and tasks (work on large lists of records; older Dask versions took a tuple
    starting with a callable for a task). The shared arguments ride in ``fn`` (a partial)."""

    __slots__ = ("value",)

    def __init__(self, value: Any):
        self.value = value


class _Failed:
    """A project error as a value: not retried, not logged with a traceback by the pool or
    Dask, raised by the stage. Rebuilt without calling the error's ``__init__`` (pickle
    would call it with the message alone, wrong for errors such as ``DocumentError``)."""

    __slots__ = ("error",)

    def __init__(self, error: AssemMateError):
        self.error = error

    def __reduce__(self):
        return _failed, (type(self.error), self.error.args, dict(vars(self.error)))


def _failed(cls: type[AssemMateError], args: tuple, state: dict) -> _Failed:
    error = cls.__new__(cls)
    error.args = args
    vars(error).update(state)
    return _Failed(error)


def _run_item(fn: Callable[[Any], Any], retries: int, reset: Callable[[], None] | None, item: Any) -> Any:
    """``fn(item)`` in a worker; on a failure ``reset()``, then a retry (project errors: none)."""
    value = item.value if isinstance(item, _Packed) else item
    name = getattr(fn, "__name__", None) or getattr(getattr(fn, "func", None), "__name__", "task")
    for attempt in range(retries + 1):
        try:
            return fn(value)
        except AssemMateError as e:
            _call_reset(reset)
            return _Failed(e)
        except Exception as e:
            _call_reset(reset)
            if attempt == retries:
                raise
            log.warning("%s failed (%s: %s); retry %d of %d", name, type(e).__name__, e, attempt + 1, retries)
    raise AssertionError("unreachable")


def _call_reset(reset: Callable[[], None] | None) -> None:
    if reset is None:
        return
    try:
        reset()
    except Exception as e:   # a reset that fails must not hide the error it follows
        log.warning("resetting worker state failed: %s: %s", type(e).__name__, e)


class _Done:
    """An inline result with a future's ``result()``: computed when asked, in item order."""

    def __init__(self, run: Callable[[Any], Any], item: Any):
        self._run, self._item = run, item

    def result(self) -> Any:
        return self._run(self._item)


def _collect(futures: list[Any], progress: Progress | None) -> list:
    out = []
    step = max(1, len(futures) // 10)
    for done, future in enumerate(futures, start=1):
        value = future.result()
        if isinstance(value, _Failed):
            raise value.error
        out.append(value)
        if progress is not None and len(futures) > 1 and (done % step == 0 or done == len(futures)):
            progress(done, len(futures))
    return out


def _worker_init(threads: int) -> None:
    """A local worker process: its share of the cores for torch and OpenMP (two grasp
    workers of two threads each on 2 cores took 9-22 % longer a pick than of one each, by
    kind of episode), and its logging (:func:`_worker_logging`)."""
    os.environ["OMP_NUM_THREADS"] = str(threads)     # read when torch is first imported ...
    if "torch" in sys.modules:                       # ... or set on a torch already there
        sys.modules["torch"].set_num_threads(threads)
    _worker_logging()


def _worker_logging() -> None:
    """A worker process logs the project's INFO lines to stderr, once (not also through a
    root handler that importing Prefect's logging set-up may have added)."""
    logger = logging.getLogger("pipeline")
    if not logger.handlers:
        handler = logging.StreamHandler(sys.stderr)
        handler.setFormatter(logging.Formatter("%(asctime)s | %(levelname)-7s | %(name)s - %(message)s",
                                               "%H:%M:%S"))
        logger.addHandler(handler)
        logger.setLevel(logging.INFO)
        logger.propagate = False


@contextlib.contextmanager
def _dask_client(parallel: ParallelParams) -> Iterator[Any]:
    """A client of the scheduler at ``dask_address``, or of a local cluster for this call."""
    from distributed import Client, LocalCluster

    logging.getLogger("distributed").setLevel(logging.WARNING)   # its INFO lines would flood the stage's log
    if parallel.dask_address is not None:
        with Client(parallel.dask_address) as client:
            client.run(_worker_logging)
            yield client
        return
    with LocalCluster(n_workers=parallel.dask_workers, threads_per_worker=1, processes=True,
                      dashboard_address=None, silence_logs=logging.ERROR) as cluster, Client(cluster) as client:
        client.run(_worker_logging)
        yield client

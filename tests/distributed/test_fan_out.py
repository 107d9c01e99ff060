"""fan_out: the local process pool, a local Dask cluster and the inline path run the same items."""

from __future__ import annotations

import functools
import os

import pytest

from pipeline.distributed.fan_out import _run_item, describe, fan_out
from pipeline.errors import ConfigError, DocumentError
from pipeline.params import ParallelParams, load_params

# --------------------------------------------------------------------------- worker functions
# (module level: a spawned worker imports them by name)

_STATE: dict[str, int] = {}   # a worker cache, as the scene and grasp workers keep theirs


def square(x: int, table: list[int]) -> tuple[int, int]:
    return x * table[x], os.getpid()


def refuse(x: int) -> int:
    raise ConfigError(f"bad input {x}")


def refuse_with_a_location(x: int) -> int:
    raise DocumentError("docs/a.md", 3 + x, "no title")


def shape(item: object) -> tuple[str, object]:
    return type(item).__name__, item


def flaky(x: int) -> tuple[int, int]:
    """Fails while its cache is dirty; the first call of each process dirties it."""
    if _STATE.get("dirty"):
        raise RuntimeError("stale renderer")
    _STATE["calls"] = _STATE.get("calls", 0) + 1
    if _STATE["calls"] == 1:
        _STATE["dirty"] = 1
        raise RuntimeError("first call fails")
    return x, os.getpid()


def torch_threads(x: int) -> int:
    import torch

    return torch.get_num_threads()


def reset_state() -> None:
    _STATE.pop("dirty", None)
    _STATE["resets"] = _STATE.get("resets", 0) + 1


def _parallel(kind: str = "local", dask_workers: int = 2) -> ParallelParams:
    return ParallelParams(task_runner=kind, dask_address=None, dask_workers=dask_workers, align_processes=1)


@pytest.fixture(autouse=True)
def clean_state():
    _STATE.clear()
    yield
    _STATE.clear()


# --------------------------------------------------------------------------- pure logic (inline)


def test_inline_results_in_item_order_with_progress():
    seen = []
    out = fan_out(functools.partial(square, table=list(range(20))), range(20), _parallel(), local_workers=1,
                  progress=lambda done, total: seen.append((done, total)))
    assert [v for v, _ in out] == [x * x for x in range(20)]
    assert {pid for _, pid in out} == {os.getpid()}
    assert seen == [(k, 20) for k in range(2, 21, 2)]


def test_a_retry_succeeds_after_the_reset():
    assert fan_out(flaky, [7, 8], _parallel(), local_workers=1, retries=1, reset=reset_state)[0][0] == 7
    assert _STATE["resets"] == 2       # once on the failure, once when the inline fan-out ends


def test_without_the_reset_the_retry_fails_too():
    with pytest.raises(RuntimeError, match="stale renderer"):
        fan_out(flaky, [7], _parallel(), local_workers=1, retries=3)


def test_the_reset_runs_on_every_failure_and_the_last_error_is_raised():
    calls = []

    def boom(x):
        calls.append(x)
        raise ValueError(f"boom {calls.count(x)}")

    with pytest.raises(ValueError, match="boom 3"):
        _run_item(boom, 2, lambda: calls.append("reset"), 1)
    assert calls == [1, "reset", 1, "reset", 1, "reset"]


def test_a_project_error_is_not_retried_but_resets():
    calls = []

    def bad(x):
        calls.append(x)
        raise ConfigError("params: bad")

    with pytest.raises(ConfigError, match="^params: bad$"):
        fan_out(bad, [1, 2], _parallel(), local_workers=1, retries=2, reset=lambda: calls.append("reset"))
    assert calls == [1, "reset", "reset"]    # item 1 once, its reset, the reset at the end; item 2 never ran


def test_repository_default_is_the_local_pool():
    parallel = load_params().parallel
    assert parallel.task_runner == "local" and parallel.align_processes == 1
    assert describe(parallel, 2) == "2 local processes"
    assert describe(parallel, 1) == "this process"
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


# --------------------------------------------------------------------------- worker processes


@pytest.mark.parametrize("kind", ["local", "dask"])
@pytest.mark.sim   # worker processes, a Dask cluster
def test_items_run_in_worker_processes_and_return_in_order(kind):
    out = fan_out(functools.partial(square, table=list(range(8))), range(8), _parallel(kind), local_workers=2)
    assert [v for v, _ in out] == [x * x for x in range(8)]
    assert os.getpid() not in {pid for _, pid in out}


@pytest.mark.sim   # worker processes
def test_each_local_worker_gets_its_share_of_the_cores_for_torch(monkeypatch):
    monkeypatch.setenv("OMP_NUM_THREADS", "2")           # what the workers would inherit (torch: at most the cores)
    monkeypatch.setattr(os, "cpu_count", lambda: 2)      # in this process, where the share is computed
    assert fan_out(torch_threads, range(4), _parallel(), local_workers=2) == [1] * 4


@pytest.mark.sim   # worker processes
def test_a_retry_in_a_worker_process_succeeds_after_the_reset():
    out = fan_out(flaky, range(4), _parallel(), local_workers=2, retries=1, reset=reset_state)
    assert [v for v, _ in out] == list(range(4))
    assert os.getpid() not in {pid for _, pid in out}


@pytest.mark.parametrize("kind", ["local", "dask"])
@pytest.mark.sim   # worker processes, a Dask cluster
def test_a_project_error_in_a_worker_reaches_the_stage_as_itself(kind):
    with pytest.raises(ConfigError, match="^bad input 0$"):
        fan_out(refuse, range(2), _parallel(kind, dask_workers=1), local_workers=2)
    with pytest.raises(DocumentError, match="^docs/a.md:3: no title$") as caught:   # rebuilt, not re-__init__ed
        fan_out(refuse_with_a_location, range(2), _parallel(kind, dask_workers=1), local_workers=2)
    assert (caught.value.path, caught.value.line) == ("docs/a.md", 3)


@pytest.mark.sim   # a Dask cluster
def test_tuples_and_lists_reach_a_dask_worker_intact():
    items = [(square, 2), [1, (2, 3)], ("name", [{"a": (1, 2)}]), {"k": (len, "x")}]
    out = fan_out(shape, items, _parallel("dask", dask_workers=1), local_workers=1)
    assert out == [(type(item).__name__, item) for item in items]

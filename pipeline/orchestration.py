"""Prefect set-up shared by every stage: no server, no network, state inside the repo.

Import ``flow`` and ``task`` from here, not from ``prefect``: this module sets Prefect's
environment (before Prefect is first imported) so that a flow runs on a temporary local
server with analytics off and its home in ``.prefect/`` (git-ignored). ``run_stage`` is the
entry point of every ``stages/*.py`` script: it tags every flow run of the stage with the
DVC stage's name and this run of it (the report's stage timings), and turns the project's
own errors into one clear line on stderr and exit status 1, never a traceback.
"""

from __future__ import annotations

import functools
import os
import sys
import uuid
from collections.abc import Callable, Iterable
from pathlib import Path
from typing import Any

PREFECT_DEFAULTS = {
    "PREFECT_HOME": str(Path.cwd() / ".prefect"),
    "PREFECT_SERVER_ANALYTICS_ENABLED": "false",
    "PREFECT_SERVER_EPHEMERAL_STARTUP_TIMEOUT_SECONDS": "120",
    "PREFECT_SERVER_LOGGING_LEVEL": "CRITICAL",   # the temporary server's shutdown noise
    "PREFECT_LOGGING_LEVEL": "WARNING",
    "PREFECT_LOGGING_SETTINGS_PATH": str(Path(__file__).with_name("prefect_logging.yml")),
    "PREFECT_UI_ENABLED": "false",
    "DO_NOT_TRACK": "1",
}
for _key, _value in PREFECT_DEFAULTS.items():
    os.environ.setdefault(_key, _value)

from prefect import flow, tags, task  # noqa: E402  (environment first)
from prefect.cache_policies import NO_CACHE  # noqa: E402
from prefect.futures import as_completed  # noqa: E402
from prefect.logging import get_run_logger  # noqa: E402
from prefect.utilities.annotations import quote  # noqa: E402

from pipeline.errors import AssemMateError  # noqa: E402

__all__ = ["stage_flow", "stage_task", "results", "quote", "get_run_logger", "run_stage", "stage_name", "tags"]

STAGE_TAG = "dvc-stage:"      # + the DVC stage's name, on every flow run of the stage ...
INVOCATION_TAG = "stage-run:"  # ... + an id of this run of its script (a stage may run several flows)


class _Outcome:
    """What a task or flow returns to Prefect: the value, or a project error as a value.

    Prefect logs a raised exception with a traceback, and a user's bad input deserves one
    clear line instead. Being neither a collection nor a dataclass, an outcome is also not
    walked by Prefect's future resolution, which costs seconds on large results.
    """

    __slots__ = ("value", "error")

    def __init__(self, value: Any = None, error: AssemMateError | None = None):
        self.value = value
        self.error = error


def _unwrap(outcome: _Outcome) -> Any:
    if outcome.error is not None:
        raise outcome.error
    return outcome.value


def _catching(fn: Callable[..., Any]) -> Callable[..., Any]:
    @functools.wraps(fn)
    def inner(*args: Any, **kwargs: Any) -> _Outcome:
        try:
            return _Outcome(fn(*args, **kwargs))
        except AssemMateError as e:
            return _Outcome(error=e)
    return inner


def stage_task(**task_kwargs: Any) -> Callable[[Callable[..., Any]], Any]:
    """``@task`` without result caching whose project errors travel as values.

    Collect its futures with :func:`results`, which re-raises the first such error. Pass
    large inputs (graph lists) wrapped in :func:`quote` so Prefect does not walk them.
    """
    def decorate(fn: Callable[..., Any]) -> Any:
        return task(_catching(fn), cache_policy=NO_CACHE, **task_kwargs)
    return decorate


def results(futures: Iterable[Any], what: str | None = None) -> list[Any]:
    """Results of task futures in submission order; re-raises a task's project error here.

    With ``what``, logs progress ("40/160 graphs") as tasks finish, about every tenth.
    """
    futures = list(futures)
    if what and len(futures) > 1:
        logger = get_run_logger()
        step = max(1, len(futures) // 10)
        for done, _ in enumerate(as_completed(futures), start=1):
            if done % step == 0 or done == len(futures):
                logger.info("%d/%d %s", done, len(futures), what)
    return [_unwrap(f.result()) for f in futures]


def stage_flow(name: str) -> Callable[[Callable[..., Any]], Callable[..., Any]]:
    """``@flow(name=...)`` whose project errors are re-raised after the flow, untraced."""
    def decorate(fn: Callable[..., Any]) -> Callable[..., Any]:
        # Flows take domain objects (graphs, params); pydantic validation of them is not wanted.
        prefect_flow = flow(_catching(fn), name=name, validate_parameters=False)

        @functools.wraps(fn)
        def run(*args: Any, **kwargs: Any) -> Any:
            return _unwrap(prefect_flow(*args, **kwargs))
        run.prefect_flow = prefect_flow  # type: ignore[attr-defined]
        return run
    return decorate


def stage_name(argv: list[str] | None = None) -> str:
    """The DVC stage a ``stages/NAME.py [VARIANT]`` command runs (dvc.yaml's commands):
    ``NAME``, or ``NAME@VARIANT`` for a foreach stage's variant."""
    argv = sys.argv if argv is None else argv
    name = Path(argv[0]).stem
    return f"{name}@{argv[1]}" if len(argv) > 1 else name


def run_stage(main: Callable[[], None]) -> None:
    """Run a stage's ``main``, its flow runs tagged with the stage (:data:`STAGE_TAG`) and
    this run of it (:data:`INVOCATION_TAG`); project errors become one message and exit
    status 1."""
    try:
        with tags(f"{STAGE_TAG}{stage_name()}", f"{INVOCATION_TAG}{uuid.uuid4().hex}"):
            main()
    except AssemMateError as e:
        print(f"error: {e}", file=sys.stderr)
        raise SystemExit(1) from None
    except KeyboardInterrupt:
        print("interrupted: this stage wrote none of its outputs (DVC removed the previous ones before it ran; "
              "`make restore` brings back the last committed run)", file=sys.stderr)
        raise SystemExit(130) from None

"""What produced a run: the lock's stage hashes, params off the committed defaults, and the
wall time of each stage's last run, from its Prefect flow runs (for the report's provenance
block)."""

from __future__ import annotations

import hashlib
import json
import subprocess
import sys
from collections.abc import Iterable
from dataclasses import dataclass
from datetime import datetime
from pathlib import Path

import yaml

from pipeline.errors import ConfigError
from pipeline.orchestration import INVOCATION_TAG, STAGE_TAG


@dataclass(frozen=True)
class LockedStage:
    name: str
    entry_md5: str           # md5 of the stage's whole dvc.lock entry (cmd, deps, params, outs)
    outs: dict[str, str]     # output path -> its md5 as DVC recorded it


@dataclass(frozen=True)
class FlowTiming:
    stage: str               # the DVC stage, "@name" for a foreach stage's variant (baseline@document)
    seconds: float           # from its first flow run's start to its last one's end
    finished: str            # ISO time, UTC


def locked_stages(lock_path: str | Path = "dvc.lock") -> list[LockedStage]:
    """Every stage of ``dvc.lock`` in its order there (none before a first ``dvc repro``)."""
    path = Path(lock_path)
    if not path.exists():
        return []
    try:
        stages = (yaml.safe_load(path.read_text(encoding="utf-8")) or {}).get("stages", {})
    except yaml.YAMLError as e:
        raise ConfigError(f"{path}: not a DVC lock file ({e})") from None
    out = []
    for name, entry in stages.items():
        digest = hashlib.md5(json.dumps(entry, sort_keys=True).encode()).hexdigest()
        outs = {o["path"]: o.get("md5", "") for o in entry.get("outs", [])}
        out.append(LockedStage(name, digest, outs))
    return out


def changed_params() -> dict[str, dict]:
    """``dvc params diff`` of the workspace against the last commit: ``{"qa.train_pairs":
    {"old": 6000, "new": 400}}``; empty for the committed (default) profile."""
    proc = subprocess.run([sys.executable, "-m", "dvc", "params", "diff", "--json"], capture_output=True, text=True)
    if proc.returncode != 0:
        raise ConfigError(f"`dvc params diff` failed: {proc.stderr.strip() or proc.stdout.strip()}")
    diff = json.loads(proc.stdout or "{}")
    return {key: {"old": change.get("old"), "new": change.get("new")}
            for changes in diff.values() for key, change in sorted(changes.items())}


def stage_timings(runs: Iterable[tuple[list[str], datetime, datetime]]) -> list[FlowTiming]:
    """Each DVC stage's last run from its completed flow runs ``(tags, start, end)``
    (:func:`pipeline.orchestration.run_stage`'s tags): the flow runs of the stage's
    latest invocation, from the first start to the last end; oldest finished first.
    Untagged runs (a flow called outside a stage script) are left out."""
    invocations: dict[tuple[str, str], list[tuple[datetime, datetime]]] = {}
    for run_tags, start, end in runs:
        stage = next((t[len(STAGE_TAG):] for t in run_tags if t.startswith(STAGE_TAG)), None)
        invocation = next((t for t in run_tags if t.startswith(INVOCATION_TAG)), None)
        if stage is not None and invocation is not None:
            invocations.setdefault((stage, invocation), []).append((start, end))
    latest: dict[str, FlowTiming] = {}
    for (stage, _), spans in invocations.items():
        first, last = min(s for s, _ in spans), max(e for _, e in spans)
        timing = FlowTiming(stage, (last - first).total_seconds(), last.isoformat(timespec="seconds"))
        if stage not in latest or timing.finished > latest[stage].finished:
            latest[stage] = timing
    return sorted(latest.values(), key=lambda t: t.finished)


def flow_timings(page: int = 200) -> list[FlowTiming]:
    """:func:`stage_timings` of every completed flow run in this repository's Prefect
    database (call inside a flow: the client then talks to that flow's API). Stages run in
    another checkout, whose outputs came through DVC's cache, have no flow run here."""
    from prefect.client.orchestration import get_client
    from prefect.client.schemas.filters import FlowRunFilter, FlowRunFilterState, FlowRunFilterStateType
    from prefect.client.schemas.objects import StateType
    from prefect.client.schemas.sorting import FlowRunSort

    completed = FlowRunFilter(state=FlowRunFilterState(type=FlowRunFilterStateType(any_=[StateType.COMPLETED])))
    runs = []
    with get_client(sync_client=True) as client:
        while True:     # the API returns at most `page` runs a call
            batch = client.read_flow_runs(flow_run_filter=completed, sort=FlowRunSort.START_TIME_DESC,
                                          limit=page, offset=len(runs))
            runs += batch
            if len(batch) < page:
                break
    return stage_timings((list(r.tags or []), r.start_time, r.end_time) for r in runs
                         if r.start_time is not None and r.end_time is not None)

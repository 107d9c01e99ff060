"""What produced a run: the lock's stage hashes, params off the committed defaults, and the
wall time of each stage's last Prefect flow run (for the report's provenance block)."""

from __future__ import annotations

import hashlib
import json
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import yaml

from pipeline.errors import ConfigError


@dataclass(frozen=True)
class LockedStage:
    name: str
    entry_md5: str           # md5 of the stage's whole dvc.lock entry (cmd, deps, params, outs)
    outs: dict[str, str]     # output path -> its md5 as DVC recorded it


@dataclass(frozen=True)
class FlowTiming:
    stage: str               # flow name, "@name" for a foreach stage's variant (baseline@document)
    seconds: float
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


def flow_timings() -> list[FlowTiming]:
    """The last completed flow run of every stage, from this repository's Prefect database
    (call inside a flow: the client then talks to that flow's API)."""
    from prefect.client.orchestration import get_client
    from prefect.client.schemas.filters import (
        FlowFilter,
        FlowFilterId,
        FlowRunFilter,
        FlowRunFilterState,
        FlowRunFilterStateType,
    )
    from prefect.client.schemas.objects import StateType
    from prefect.client.schemas.sorting import FlowRunSort

    completed = FlowRunFilter(state=FlowRunFilterState(type=FlowRunFilterStateType(any_=[StateType.COMPLETED])))
    latest: dict[str, FlowTiming] = {}
    with get_client(sync_client=True) as client:
        for flow in client.read_flows():
            # newest first; enough for every variant of a foreach stage (the API caps at 200)
            runs = client.read_flow_runs(flow_filter=FlowFilter(id=FlowFilterId(any_=[flow.id])),
                                         flow_run_filter=completed, sort=FlowRunSort.START_TIME_DESC, limit=200)
            for run in runs:
                stage = flow.name
                variant = run.parameters.get("name") or run.parameters.get("method")
                if isinstance(variant, str):
                    stage = f"{stage}@{variant}"
                if stage in latest or run.start_time is None or run.end_time is None:
                    continue
                latest[stage] = FlowTiming(stage, (run.end_time - run.start_time).total_seconds(),
                                           run.end_time.isoformat(timespec="seconds"))
    return sorted(latest.values(), key=lambda t: t.finished)

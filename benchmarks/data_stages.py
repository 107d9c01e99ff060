"""Benchmark: ingest + split + qa at the paper's scale (22,000 training pairs), wall clock.

Runs the three stage scripts, as `dvc repro` does, in a scratch copy of the inputs with
profiles/paper.yaml applied, and prints seconds per stage and in total.

    .venv/bin/python benchmarks/data_stages.py [--profile paper]
"""

from __future__ import annotations

import argparse
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import yaml

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from pipeline.cli import profile_overrides  # noqa: E402
from pipeline.config import apply_overrides  # noqa: E402

STAGES = ("ingest", "split", "qa")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--profile", default="paper", help="profile in profiles/ ('none' for params.yaml as is)")
    args = parser.parse_args()
    params = yaml.safe_load((REPO / "params.yaml").read_text())
    if args.profile != "none":
        params = apply_overrides(params, profile_overrides(args.profile, REPO / "profiles"))
    with tempfile.TemporaryDirectory(prefix="assemmate-bench-") as tmp:
        work = Path(tmp)
        shutil.copytree(REPO / "data" / "documents", work / "data" / "documents")
        (work / "params.yaml").write_text(yaml.safe_dump(params))
        env = {**os.environ, "PREFECT_HOME": str(work / ".prefect")}
        timings = {}
        for stage in STAGES:
            start = time.perf_counter()
            subprocess.run([sys.executable, str(REPO / "stages" / f"{stage}.py")], cwd=work, env=env, check=True,
                           stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
            timings[stage] = time.perf_counter() - start
        import json
        pairs = json.loads((work / "reports" / "qa.json").read_text())["pairs"]
    total = sum(timings.values())
    print(f"profile={args.profile} pairs={pairs}")
    print(" ".join(f"{s}={t:.1f}s" for s, t in timings.items()))
    print(f"ingest+split+qa: {total:.1f} s (target < 60 s)")


if __name__ == "__main__":
    main()

"""Benchmark: wall-clock seconds of pipeline stages, run as `dvc repro` runs them.

Copies the inputs to a scratch directory (empty caches, fresh Prefect home), applies a
profile, runs every stage up to the last one asked for, and prints the seconds of the
stages asked for and their total.

    .venv/bin/python benchmarks/stage_times.py                        # ingest+split+qa, paper profile (target < 60 s)
    .venv/bin/python benchmarks/stage_times.py --profile none --stages text_encoder graph_encoder   # target < 300 s
"""

from __future__ import annotations

import argparse
import json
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
from pipeline.params import apply_overrides  # noqa: E402

ORDER = ("ingest", "split", "qa", "text_encoder", "graph_encoder")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--profile", default="paper", help="profile in profiles/ ('none': params.yaml as is)")
    parser.add_argument("--stages", nargs="+", default=["ingest", "split", "qa"], choices=ORDER,
                        help="stages to time (their upstream stages run too, untimed)")
    args = parser.parse_args()
    params = yaml.safe_load((REPO / "params.yaml").read_text())
    if args.profile != "none":
        params = apply_overrides(params, profile_overrides(args.profile, REPO / "profiles"))
    last = max(ORDER.index(s) for s in args.stages)
    timings: dict[str, float] = {}
    with tempfile.TemporaryDirectory(prefix="assemmate-bench-") as tmp:
        work = Path(tmp)
        documents = params["ingest"]["documents_dir"]
        shutil.copytree(REPO / documents, work / documents)
        (work / "params.yaml").write_text(yaml.safe_dump(params))
        env = {**os.environ, "PREFECT_HOME": str(work / ".prefect")}
        for stage in ORDER[:last + 1]:
            start = time.perf_counter()
            subprocess.run([sys.executable, str(REPO / "stages" / f"{stage}.py")], cwd=work, env=env, check=True,
                           stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
            timings[stage] = time.perf_counter() - start
        qa = work / params["paths"]["qa_report"]
        pairs = json.loads(qa.read_text())["pairs"] if qa.exists() else {}
    timed = {s: timings[s] for s in args.stages}
    print(f"profile={args.profile} qa_pairs={pairs}")
    print(" ".join(f"{s}={t:.1f}s" for s, t in timings.items()))
    print(f"{'+'.join(timed)}: {sum(timed.values()):.1f} s")


if __name__ == "__main__":
    main()

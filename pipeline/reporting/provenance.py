"""Where a report's figures came from: code revision, pipeline lock, hardware."""

from __future__ import annotations

import hashlib
import os
import platform
import subprocess
from pathlib import Path


def git_revision() -> str:
    """``HEAD``'s short hash, ``+dirty`` when tracked files other than the pipeline's own
    records (dvc.lock, reports/, which a running `dvc repro` rewrites) differ from it
    ("unknown" outside git)."""
    try:
        head = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True,
                              check=True).stdout.strip()
        dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no", "--", ".",
                                ":!dvc.lock", ":!reports"], capture_output=True, text=True, check=True).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return "unknown"
    return head + ("+dirty" if dirty else "")


def file_md5(path: str | Path) -> str | None:
    try:
        return hashlib.md5(Path(path).read_bytes()).hexdigest()
    except OSError:
        return None


def hardware(device: str) -> str:
    """E.g. "2 CPU cores (x86_64), torch 2.14.1" or the CUDA device's name."""
    import torch

    where = f"{os.cpu_count()} CPU cores ({platform.machine()})"
    if device.startswith("cuda") and torch.cuda.is_available():
        where = f"{torch.cuda.get_device_name(torch.device(device))}, " + where
    return f"{where}, torch {torch.__version__}"

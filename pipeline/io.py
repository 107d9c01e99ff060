"""Atomic file output: a stage either writes all of an output or none of it.

Every writer goes to a temporary sibling path first and is renamed into place, so an
interrupted or failing stage never leaves a partial file or directory behind.
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import os
import shutil
import tempfile
from collections.abc import Iterator
from pathlib import Path
from typing import Any


def atomic_write_bytes(path: str | Path, data: bytes) -> None:
    """Write ``data`` to ``path`` via a temporary file in the same directory + rename."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(data)
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        raise


def atomic_write_text(path: str | Path, text: str) -> None:
    atomic_write_bytes(path, text.encode("utf-8"))


def dumps_json(obj: Any) -> str:
    """Canonical JSON used for every artifact: stable key order, UTF-8, trailing newline."""
    return json.dumps(obj, ensure_ascii=False, indent=1, sort_keys=False) + "\n"


def atomic_write_json(path: str | Path, obj: Any) -> None:
    atomic_write_text(path, dumps_json(obj))


@contextlib.contextmanager
def atomic_directory(path: str | Path) -> Iterator[Path]:
    """Yield a fresh temporary directory that replaces ``path`` only if the block succeeds.

    >>> with atomic_directory("data/graphs") as tmp:   # doctest: +SKIP
    ...     (tmp / "CV01S.json").write_text("...")
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent))
    old = None
    try:
        yield tmp
        if path.exists():
            old = path.with_name(f".{path.name}.old-{os.getpid()}")
            os.replace(path, old)
        os.replace(tmp, path)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        if old is not None and not path.exists():
            os.replace(old, path)   # put the previous output back
        raise
    if old is not None:
        shutil.rmtree(old) if old.is_dir() else old.unlink()


def directory_md5(directory: str | Path) -> str:
    """md5 of a directory's files, names included: of the sorted lines ``RELPATH<TAB>MD5``
    (the md5 of the file's bytes). Equal iff the directories hold the same files."""
    directory = Path(directory)
    lines = [f"{path.relative_to(directory).as_posix()}\t{hashlib.md5(path.read_bytes()).hexdigest()}\n"
             for path in sorted(p for p in directory.rglob("*") if p.is_file())]
    return hashlib.md5("".join(lines).encode("utf-8")).hexdigest()

"""Atomic outputs: all or nothing, and the previous output survives a failure."""

import os

import pytest

from pipeline import io


def test_failure_inside_the_block_keeps_the_old_directory(tmp_path):
    out = tmp_path / "graphs"
    with io.atomic_directory(out) as tmp:
        (tmp / "a.json").write_text("old")
    with pytest.raises(RuntimeError):
        with io.atomic_directory(out) as tmp:
            (tmp / "a.json").write_text("new")
            raise RuntimeError("stage failed")
    assert (out / "a.json").read_text() == "old"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["graphs"]


def test_failed_swap_puts_the_old_directory_back(tmp_path, monkeypatch):
    out = tmp_path / "graphs"
    with io.atomic_directory(out) as tmp:
        (tmp / "a.json").write_text("old")
    real = os.replace
    calls = []

    def flaky(src, dst):
        calls.append(dst)
        if len(calls) == 2:          # moving the new directory into place fails
            raise OSError("disk full")
        return real(src, dst)

    monkeypatch.setattr(io.os, "replace", flaky)
    with pytest.raises(OSError):
        with io.atomic_directory(out) as tmp:
            (tmp / "a.json").write_text("new")
    assert (out / "a.json").read_text() == "old"


def test_atomic_write_leaves_no_temporary_file(tmp_path):
    io.atomic_write_json(tmp_path / "m.json", {"a": 1})
    assert [p.name for p in tmp_path.iterdir()] == ["m.json"]

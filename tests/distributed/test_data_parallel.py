"""torch.distributed helpers: shards, worlds, the torchrun launch and per-rank Prefect homes."""

from __future__ import annotations

import os

import pytest

from pipeline.distributed import data_parallel
from pipeline.distributed.data_parallel import World, current_world
from pipeline.errors import AssemMateError


def test_shards_of_a_batch_cover_it_once():
    batch = [7, 3, 9, 1, 4]
    shards = [World(r, 2).shard(batch) for r in range(2)]
    assert shards == [[7, 9, 4], [3, 1]]
    assert World(0, 1).shard(batch) == batch
    assert World(2, 3).shard([5, 6]) == []        # a short batch may leave a rank nothing


def test_without_a_process_group_the_world_is_one_process():
    assert current_world() == World(0, 1)
    assert data_parallel.all_reduce_sum([1.5, 2]) == [1.5, 2]


def test_ranks_above_zero_get_a_prefect_home_of_their_own(monkeypatch, tmp_path):
    monkeypatch.setenv("PREFECT_HOME", str(tmp_path))
    monkeypatch.setenv("RANK", "0")
    data_parallel.separate_prefect_home()
    assert os.environ["PREFECT_HOME"] == str(tmp_path)
    monkeypatch.setenv("RANK", "1")
    data_parallel.separate_prefect_home()
    assert os.environ["PREFECT_HOME"] == str(tmp_path / "rank-1")


@pytest.mark.sim   # torchrun
def test_a_failing_rank_fails_the_launch_with_a_clear_error(tmp_path):
    script = tmp_path / "fails.py"
    script.write_text("import os, sys\nsys.exit(3 if os.environ['RANK'] == '1' else 0)\n")
    with pytest.raises(AssemMateError, match="2 data-parallel processes failed"):
        data_parallel.launch(str(script), 2)


@pytest.mark.sim   # torchrun, two processes
def test_launch_runs_every_rank(tmp_path):
    script = tmp_path / "ranks.py"
    script.write_text("import os, pathlib\n"
                      f"pathlib.Path({str(tmp_path)!r}, 'rank' + os.environ['RANK'])"
                      ".write_text(os.environ['WORLD_SIZE'])\n")
    data_parallel.launch(str(script), 2)
    assert sorted(p.name for p in tmp_path.glob("rank?")) == ["rank0", "rank1"]
    assert (tmp_path / "rank1").read_text() == "2"

"""Vision fixtures: the object catalogue of the real corpus, built once per session."""

from __future__ import annotations

from pathlib import Path

import pytest

from pipeline.vision.objects import build_objects


@pytest.fixture(scope="session")
def objects_dir(corpus_graphs, tmp_path_factory) -> Path:
    directory = tmp_path_factory.mktemp("objects")
    build_objects(corpus_graphs, directory)
    return directory

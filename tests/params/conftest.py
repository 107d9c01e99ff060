"""The repository's raw params.yaml, and the one-line error a mutated copy of it gives."""

from __future__ import annotations

import copy
from collections.abc import Callable

import pytest
import yaml

from pipeline.errors import ConfigError
from pipeline.params import validate_params
from tests.conftest import REPO

RAW = yaml.safe_load((REPO / "params.yaml").read_text(encoding="utf-8"))


def error_of(mutate: Callable[[dict], object], check_devices: bool = True) -> str:
    """The ConfigError message of params.yaml changed by ``mutate`` (fails if it validates)."""
    data = copy.deepcopy(RAW)
    mutate(data)
    with pytest.raises(ConfigError) as info:
        validate_params(data, "params.yaml", check_devices=check_devices)
    message = str(info.value)
    assert "\n" not in message
    return message


@pytest.fixture
def raw() -> dict:
    """A fresh deep copy of params.yaml as parsed."""
    return copy.deepcopy(RAW)

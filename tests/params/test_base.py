"""pipeline.params.base: strict types, one-line errors naming the dotted key and what is
allowed, device checks."""

from __future__ import annotations

import sys
from typing import Annotated

import pytest
from pydantic import Field, ValidationError

from pipeline.errors import ConfigError
from pipeline.params.base import Device, Section, dotted, low_high, rule


class Inner(Section):
    ratio: Annotated[float, Field(gt=0, le=1)]
    pair: Annotated[list[float], low_high(0)]


class Outer(Section):
    count: Annotated[int, Field(ge=1)] | None
    odd: Annotated[int, rule(lambda v: v % 2 == 1, "odd")]
    name: str
    flag: bool
    inner: Inner
    items: Annotated[list[Annotated[float, Field(gt=0)]], Field(min_length=2, max_length=2)]
    device: Device


GOOD = {"count": 3, "odd": 1, "name": "x", "flag": True, "inner": {"ratio": 1, "pair": [0, 2]}, "items": [1, 2.5],
        "device": "cpu"}


def check(**changes) -> str:
    with pytest.raises(ConfigError) as info:
        Outer.checked({**GOOD, **changes}, "f.yaml", "top")
    return str(info.value)


def test_ints_do_for_floats_but_bools_and_strings_are_no_numbers():
    ok = Outer.checked(GOOD)
    assert ok.inner.ratio == 1.0 and isinstance(ok.inner.ratio, float) and ok.items == [1.0, 2.5]
    assert check(count=True) == "f.yaml: top.count: must be an integer, got True"
    assert check(count="3") == "f.yaml: top.count: must be an integer, got '3'"
    assert check(count=3.0) == "f.yaml: top.count: must be an integer, got 3.0"
    assert check(inner={"ratio": True, "pair": [0, 1]}) == "f.yaml: top.inner.ratio: must be a number, got True"
    assert check(inner={"ratio": "0.5", "pair": [0, 1]}) == "f.yaml: top.inner.ratio: must be a number, got '0.5'"
    assert check(flag=1) == "f.yaml: top.flag: must be true or false, got 1"
    assert check(name=3) == "f.yaml: top.name: must be a string, got 3"
    assert check(items=(1, 2)) == "f.yaml: top.items: must be a list, got (1, 2)"
    assert check(inner=5) == "f.yaml: top.inner: must be a mapping, got 5"


def test_ranges_say_what_is_allowed():
    assert check(count=0) == "f.yaml: top.count: must be null or >= 1, got 0"
    assert check(inner={"ratio": 0, "pair": [0, 1]}) == "f.yaml: top.inner.ratio: must be in (0, 1], got 0"
    assert check(inner={"ratio": 2, "pair": [0, 1]}) == "f.yaml: top.inner.ratio: must be in (0, 1], got 2"
    assert check(items=[1, -1]) == "f.yaml: top.items[1]: must be > 0, got -1"
    assert check(items=[1]) == "f.yaml: top.items: must have exactly 2 items, got [1]"
    assert check(odd=4) == "f.yaml: top.odd: must be odd, got 4"
    assert check(inner={"ratio": 1, "pair": [2, 1]}) == \
        "f.yaml: top.inner.pair: must be [low, high] with 0 <= low <= high, got [2, 1]"


def test_several_problems_are_one_line():
    message = check(count=0, name=None, extra=1)
    assert message == ("f.yaml: top.count: must be null or >= 1, got 0; top.name: must be a string, got None; "
                       "top.extra: unknown key (allowed: count, odd, name, flag, inner, items, device)")


def test_direct_construction_validates_too():
    with pytest.raises(ValidationError):
        Outer(**{**GOOD, "odd": 2})
    assert Outer(**GOOD).model_copy(update={"odd": 3}).odd == 3      # a copy is not validated again


def test_dotted_paths():
    assert dotted(("grasp", "gripper", "finger_depth_mm", 0)) == "grasp.gripper.finger_depth_mm[0]"
    assert dotted(()) == ""


def test_devices(monkeypatch):
    assert check(device="gpu") == "f.yaml: top.device: must be cpu, or cuda[:N] on a machine with CUDA, got 'gpu'"
    assert check(device="cudax").endswith("got 'cudax'")

    class NoCuda:
        class cuda:
            @staticmethod
            def is_available():
                return False

    monkeypatch.setitem(sys.modules, "torch", NoCuda)         # cuda asks torch, and only cuda does
    assert check(device="cuda:1").endswith("top.device: must be cpu, or cuda[:N] on a machine with CUDA, got 'cuda:1'")
    assert Outer.checked({**GOOD, "device": "cuda:1"}, check_devices=False).device == "cuda:1"
    NoCuda.cuda.is_available = staticmethod(lambda: True)
    assert Outer.checked({**GOOD, "device": "cuda"}).device == "cuda"


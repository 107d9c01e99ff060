"""Typed, validated ``params.yaml``: one pydantic model a section, checked whole on load.

:func:`load_params` validates every section of the file, so a typo anywhere (an unknown
section or key, a missing key, a value of the wrong type, out of range or breaking a rule
between keys) fails the first stage that runs, in seconds, as one
:class:`~pipeline.errors.ConfigError` line naming the dotted key and what is allowed::

    params.yaml: grasp.gripper.angels: unknown key (allowed: max_width_mm, ...)
    params.yaml: align.context_tokens: must be >= 8, got 3

The sections live in one module a concern (:mod:`.paths`, :mod:`.data`, :mod:`.encoders`, :mod:`.align`,
:mod:`.vision`, :mod:`.grasp`, :mod:`.parallel`) on the :class:`~.base.Section` base;
checkpoints and profiles are checked by the same models (``Section.checked``).
"""

from __future__ import annotations

import copy
from pathlib import Path
from typing import Annotated, Any, ClassVar

import yaml
from pydantic import Field, ValidationInfo, model_validator

from pipeline.errors import ConfigError
from pipeline.params.align import (
    AlignParams,
    BackboneParams,
    ComparisonParams,
    EfficiencyParams,
    GCNParams,
    LoraParams,
    check_ablations,
    with_overrides,
)
from pipeline.params.base import FieldError, Section
from pipeline.params.data import IngestParams, ParaphraseParams, QAParams, SplitParams
from pipeline.params.encoders import GraphEncoderParams, TextEncoderParams
from pipeline.params.grasp import CasesParams, GraspParams, GripperParams, MllmParams, OcclusionParams
from pipeline.params.parallel import ParallelParams
from pipeline.params.paths import PathsParams
from pipeline.params.scoring import ScoringParams
from pipeline.params.vision import CameraParams, DetectorParams, LightingParams, ScenesParams

__all__ = [
    "PARAMS_FILE", "Params", "load_params", "validate_params", "apply_overrides", "Section", "FieldError",
    "IngestParams", "SplitParams", "ParaphraseParams", "QAParams", "TextEncoderParams", "GraphEncoderParams",
    "BackboneParams", "GCNParams", "AlignParams", "LoraParams", "ComparisonParams", "EfficiencyParams",
    "with_overrides",
    "CameraParams", "LightingParams", "ScenesParams", "DetectorParams",
    "CasesParams", "GripperParams", "OcclusionParams", "MllmParams", "GraspParams", "ParallelParams",
    "ScoringParams", "PathsParams",
]

PARAMS_FILE = Path("params.yaml")


class Params(Section):
    """Every section of params.yaml; nothing else is allowed at the top level."""

    NOUN: ClassVar[str] = "section"

    seed: Annotated[int, Field(ge=0)]  # global seed: every random choice derives from it
    paths: PathsParams                 # every file and directory a stage reads or writes
    ingest: IngestParams
    split: SplitParams
    qa: QAParams
    text_encoder: TextEncoderParams
    graph_encoder: GraphEncoderParams
    align: AlignParams
    comparison: ComparisonParams
    scoring: ScoringParams
    scenes: ScenesParams
    detector: DetectorParams
    grasp: GraspParams
    parallel: ParallelParams

    @model_validator(mode="after")
    def _ablations(self, info: ValidationInfo) -> Params:
        check_ablations(self.align, self.comparison, info)
        return self

    @model_validator(mode="after")
    def _unseen_products(self) -> Params:
        # the grasp cases are the QA test products' questions: the detector must know their parts
        robot = sorted(set(self.scenes.unseen_products) & set(self.split.test_products))
        if robot:
            raise FieldError("scenes.unseen_products", f"must not hold split.test_products (the grasp loop's "
                                                       f"products, which the detector must learn): {', '.join(robot)}")
        listed = self.scenes.products
        if listed is not None and not set(self.scenes.unseen_products) < set(listed):
            raise FieldError("scenes.unseen_products", f"must be some, not all, of scenes.products "
                                                       f"({', '.join(listed)}), got "
                                                       f"{', '.join(self.scenes.unseen_products) or 'none'}")
        return self


def validate_params(data: Any, where: str, *, check_devices: bool = True) -> Params:
    """Raw params (a parsed params.yaml) validated, or a one-line :class:`ConfigError`
    ``WHERE: dotted.key: problem``. ``check_devices=False``: a ``cuda`` device need not
    exist on this machine (a profile for another one)."""
    return Params.checked(data, where, check_devices=check_devices)


def load_params(path: str | Path = PARAMS_FILE) -> Params:
    """params.yaml read and validated whole (see the module docstring)."""
    path = Path(path)
    try:
        data = yaml.safe_load(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise ConfigError(f"{path}: not found (run from the repository root)") from None
    except yaml.YAMLError as e:
        raise ConfigError(f"{path}: not valid YAML: {' '.join(str(e).split())}") from None
    return validate_params(data, str(path))


def apply_overrides(data: dict[str, Any], overrides: dict[str, Any]) -> dict[str, Any]:
    """A copy of raw params ``data`` with dotted ``{"qa.train_pairs": 22000}`` overrides set;
    every key must already exist (validate the result with :func:`validate_params`)."""
    out = copy.deepcopy(data)
    for dotted, value in overrides.items():
        node = out
        *parents, leaf = dotted.split(".")
        for key in parents:
            if not isinstance(node.get(key), dict):
                raise ConfigError(f"override {dotted!r}: no section {key!r} in params")
            node = node[key]
        if leaf not in node:
            raise ConfigError(f"override {dotted!r}: no key {leaf!r} in params")
        node[leaf] = value
    return out

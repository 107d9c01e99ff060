"""Typed access to ``params.yaml``: one dataclass per stage section, checked on load.

A missing or unknown key, or a value of the wrong type, is a :class:`ConfigError` naming
the key, never a KeyError deep inside a stage.
"""

from __future__ import annotations

import dataclasses
import types
import typing
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, TypeVar

import yaml

from pipeline.errors import ConfigError

PARAMS_FILE = Path("params.yaml")


@dataclass(frozen=True)
class IngestParams:
    documents_dir: str


@dataclass(frozen=True)
class SplitParams:
    test_products: list[str]
    subgraphs: int
    min_steps: int
    max_steps: int
    random_graphs_per_level: int
    random_min_steps: int
    random_max_steps: int


@dataclass(frozen=True)
class ParaphraseParams:
    enabled: bool
    base_url: str
    model: str
    api_key_env: str
    timeout_s: float


@dataclass(frozen=True)
class QAParams:
    train_pairs: int
    holdout_fraction: float
    test_questions_per_graph: int | None
    random_questions_per_graph: int | None
    paraphrase: ParaphraseParams


@dataclass(frozen=True)
class TextEncoderParams:
    model_path: str
    pooling: str
    normalize: bool
    max_length: int
    batch_size: int
    device: str


@dataclass(frozen=True)
class GraphEncoderParams:
    composition: str
    score: str
    init_dim: int
    embed_dim: int
    layers: int
    dropout: float
    skip: bool
    inductive: bool
    epochs: int
    batch_graphs: int
    lr: float
    label_smoothing: float
    held_out_fraction: float
    compare: list[str]
    device: str


@dataclass(frozen=True)
class BackboneParams:
    model_path: str
    kind: str
    load_in_4bit: bool


@dataclass(frozen=True)
class GCNParams:
    init_dim: int
    embed_dim: int
    layers: int
    composition: str
    dropout: float


@dataclass(frozen=True)
class AlignParams:
    mode: str
    backbone: BackboneParams
    decoder: str
    constrain_generation: bool
    max_answer_tokens: int
    max_answer_entities: int
    projector_activation: str
    context_tokens: int
    max_graph_tokens: int
    fuzzy_cutoff: float
    gcn: GCNParams
    train_pairs: int | None
    epochs: int
    batch_size: int
    lr: float
    weight_decay: float
    warmup_fraction: float
    grad_clip: float
    penalty_lambda: float
    penalty_k: int
    penalty_max_ratio: float
    device: str
    ablation: str = "none"            # none | no_gcn | no_relation | no_entity (see pipeline.alignment.model)


@dataclass(frozen=True)
class LoraParams:
    r: int
    alpha: int
    target_modules: list[str]


@dataclass(frozen=True)
class ComparisonParams:
    train_pairs: int
    epochs: int
    test_questions: int | None
    random_questions: int | None
    retrieval_tokens: int
    lora: LoraParams
    ablations: dict[str, dict]


@dataclass(frozen=True)
class Params:
    seed: int
    ingest: IngestParams
    split: SplitParams
    qa: QAParams
    text_encoder: TextEncoderParams
    graph_encoder: GraphEncoderParams
    align: AlignParams
    comparison: ComparisonParams
    extra: dict[str, Any] = field(default_factory=dict)  # sections of later stages


T = TypeVar("T")


# Range and choice checks: (section, key) -> (test, what it must be)
CHECKS: dict[tuple[str, str], tuple[Any, str]] = {
    ("split", "subgraphs"): (lambda v: v >= 0, ">= 0"),
    ("split", "min_steps"): (lambda v: v >= 1, ">= 1"),
    ("split", "random_graphs_per_level"): (lambda v: v >= 0, ">= 0"),
    ("split", "random_min_steps"): (lambda v: v >= 1, ">= 1"),
    ("qa", "train_pairs"): (lambda v: v >= 0, ">= 0"),
    ("qa", "holdout_fraction"): (lambda v: 0 <= v < 1, "in [0, 1)"),
    ("qa", "test_questions_per_graph"): (lambda v: v is None or v >= 1, "null or >= 1"),
    ("qa", "random_questions_per_graph"): (lambda v: v is None or v >= 1, "null or >= 1"),
    ("text_encoder", "pooling"): (lambda v: v in ("mean", "cls"), "mean or cls"),
    ("text_encoder", "max_length"): (lambda v: v >= 1, ">= 1"),
    ("text_encoder", "batch_size"): (lambda v: v >= 1, ">= 1"),
    ("text_encoder", "device"): (lambda v: _device_ok(v), "cpu, or cuda[:N] on a machine with CUDA"),
    ("graph_encoder", "composition"): (lambda v: v in ("sub", "mult", "corr"), "sub, mult or corr"),
    ("graph_encoder", "score"): (lambda v: v in ("distmult", "transe"), "distmult or transe"),
    ("graph_encoder", "init_dim"): (lambda v: v >= 1, ">= 1"),
    ("graph_encoder", "embed_dim"): (lambda v: v >= 1, ">= 1"),
    ("graph_encoder", "layers"): (lambda v: v >= 0, ">= 0"),
    ("graph_encoder", "dropout"): (lambda v: 0 <= v < 1, "in [0, 1)"),
    ("graph_encoder", "epochs"): (lambda v: v >= 1, ">= 1"),
    ("graph_encoder", "batch_graphs"): (lambda v: v >= 1, ">= 1"),
    ("graph_encoder", "lr"): (lambda v: v > 0, "> 0"),
    ("graph_encoder", "label_smoothing"): (lambda v: 0 <= v < 1, "in [0, 1)"),
    ("graph_encoder", "held_out_fraction"): (lambda v: 0 < v < 1, "in (0, 1)"),
    ("graph_encoder", "compare"): (lambda v: all(x in ("sub", "mult", "corr", "none") for x in v),
                                   "a list of sub, mult, corr, none"),
    ("graph_encoder", "device"): (lambda v: _device_ok(v), "cpu, or cuda[:N] on a machine with CUDA"),
    ("align", "mode"): (lambda v: v in ("anchored", "paper"), "anchored or paper"),
    ("align", "decoder"): (lambda v: v in ("pointer", "generate"), "pointer or generate"),
    ("align", "max_answer_tokens"): (lambda v: v >= 1, ">= 1"),
    ("align", "max_answer_entities"): (lambda v: v >= 1, ">= 1"),
    ("align", "projector_activation"): (lambda v: v in ("softmax", "none"), "softmax or none"),
    ("align", "context_tokens"): (lambda v: v >= 8, ">= 8"),
    ("align", "max_graph_tokens"): (lambda v: v >= 1, ">= 1"),
    ("align", "fuzzy_cutoff"): (lambda v: 0 < v <= 1, "in (0, 1]"),
    ("align", "train_pairs"): (lambda v: v is None or v >= 1, "null or >= 1"),
    ("align", "epochs"): (lambda v: v >= 1, ">= 1"),
    ("align", "batch_size"): (lambda v: v >= 1, ">= 1"),
    ("align", "lr"): (lambda v: v > 0, "> 0"),
    ("align", "weight_decay"): (lambda v: v >= 0, ">= 0"),
    ("align", "warmup_fraction"): (lambda v: 0 <= v < 1, "in [0, 1)"),
    ("align", "grad_clip"): (lambda v: v > 0, "> 0"),
    ("align", "penalty_lambda"): (lambda v: v >= 0, ">= 0"),
    ("align", "penalty_k"): (lambda v: v >= 1, ">= 1"),
    ("align", "penalty_max_ratio"): (lambda v: v >= 0, ">= 0"),
    ("align", "device"): (lambda v: _device_ok(v), "cpu, or cuda[:N] on a machine with CUDA"),
    ("align", "ablation"): (lambda v: v in ("none", "no_gcn", "no_relation", "no_entity"),
                            "none, no_gcn, no_relation or no_entity"),
    ("comparison", "train_pairs"): (lambda v: v >= 1, ">= 1"),
    ("comparison", "epochs"): (lambda v: v >= 1, ">= 1"),
    ("comparison", "test_questions"): (lambda v: v is None or v >= 1, "null or >= 1"),
    ("comparison", "random_questions"): (lambda v: v is None or v >= 1, "null or >= 1"),
    ("comparison", "retrieval_tokens"): (lambda v: v >= 16, ">= 16"),
    ("comparison", "ablations"): (lambda v: all(isinstance(o, dict) for o in v.values()),
                                  "a mapping of name -> align overrides"),
    ("lora", "r"): (lambda v: v >= 1, ">= 1"),
    ("backbone", "kind"): (lambda v: v in ("encoder", "causal"), "encoder or causal"),
    ("gcn", "composition"): (lambda v: v in ("sub", "mult", "corr"), "sub, mult or corr"),
    ("gcn", "layers"): (lambda v: v >= 0, ">= 0"),
    ("gcn", "dropout"): (lambda v: 0 <= v < 1, "in [0, 1)"),
}


def _device_ok(device: str) -> bool:
    if device == "cpu":
        return True
    if device.startswith("cuda"):
        import torch

        return torch.cuda.is_available()
    return False


def _coerce(cls: type[T], data: Any, where: str) -> T:
    if not isinstance(data, dict):
        raise ConfigError(f"params: '{where}' must be a mapping")
    hints = typing.get_type_hints(cls)
    names = {f.name for f in dataclasses.fields(cls) if f.name != "extra"}
    unknown = set(data) - names
    if unknown and "extra" not in hints:
        raise ConfigError(f"params: unknown key(s) {', '.join(sorted(unknown))} in '{where}'")
    missing = names - set(data)
    if missing:
        raise ConfigError(f"params: missing key(s) {', '.join(sorted(missing))} in '{where}'")
    values = {name: _value(hints[name], data[name], f"{where}.{name}") for name in names}
    section = where.rsplit(".", 1)[-1]
    for name, value in values.items():
        check = CHECKS.get((section, name))
        if check and not check[0](value):
            raise ConfigError(f"params: '{where}.{name}' must be {check[1]}, got {value!r}")
    if "extra" in hints:
        values["extra"] = {k: data[k] for k in unknown}
    return cls(**values)


def _value(hint: Any, value: Any, where: str) -> Any:
    if dataclasses.is_dataclass(hint):
        return _coerce(hint, value, where)
    origin = typing.get_origin(hint)
    if origin in (typing.Union, types.UnionType):
        options = typing.get_args(hint)
        if value is None and type(None) in options:
            return None
        hint = next(o for o in options if o is not type(None))
        origin = typing.get_origin(hint)
    if origin is list:
        (item,) = typing.get_args(hint)
        if not isinstance(value, list):
            raise ConfigError(f"params: '{where}' must be a list")
        return [_value(item, v, f"{where}[{i}]") for i, v in enumerate(value)]
    if hint is float and isinstance(value, int) and not isinstance(value, bool):
        return float(value)
    if hint in (int, float, str, bool) and (not isinstance(value, hint) or (hint is int and isinstance(value, bool))):
        raise ConfigError(f"params: '{where}' must be {hint.__name__}, got {value!r}")
    return value


def checked_section(cls: type[T], data: dict[str, Any], where: str) -> T:
    """A params section built from a mapping with the load-time type and range checks;
    ``where`` names it in errors and ends with the section's key (e.g. ``...align``)."""
    return _coerce(cls, data, where)


def load_params(path: str | Path = PARAMS_FILE) -> Params:
    path = Path(path)
    try:
        data = yaml.safe_load(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise ConfigError(f"{path}: not found (run from the repository root)") from None
    except yaml.YAMLError as e:
        raise ConfigError(f"{path}: not valid YAML: {e}") from None
    return _coerce(Params, data, str(path))


def apply_overrides(data: dict[str, Any], overrides: dict[str, Any]) -> dict[str, Any]:
    """A copy of raw params ``data`` with dotted ``{"qa.train_pairs": 22000}`` overrides set."""
    import copy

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

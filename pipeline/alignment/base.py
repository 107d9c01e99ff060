"""The promoted base model: promoting a trained QA model, and starting ``align`` from it.

A team promotes a model it trusts (``assemmate promote``): ``models/qa`` is copied to
``align.base.path`` (``models/base/qa``), ``dvc add`` tracks it (``models/base/qa.dvc`` in git,
the files in DVC's cache and the team's remote) and its md5 goes into ``align.base.md5``.
With ``align.init: base`` the next ``align`` then

1. loads the base, refusing one whose md5 is not ``align.base.md5`` or that was built with
   other settings than params.yaml's (backbone, model, text encoder): one line naming what
   differs (:func:`load_base`);
2. fine-tunes it on the training pairs of the products whose graph is new or changed since
   the base was trained (each model records its products' graph fingerprints,
   :func:`product_fingerprints`), plus a seeded replay sample of the other products' pairs
   against forgetting (:func:`fine_tuning_records`).

The QA model is inductive (it reads a graph through its entities' name vectors), so a grown
dictionary changes nothing in its parameters: the base's trainable state loads as it is.
"""

from __future__ import annotations

import hashlib
import json
import shutil
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from pathlib import Path

import torch
from safetensors import SafetensorError
from safetensors.torch import load_file

from pipeline.alignment.checkpoint import read_config
from pipeline.alignment.model import GraphQAModel
from pipeline.errors import ConfigError
from pipeline.graphs.graph import KnowledgeGraph
from pipeline.io import atomic_directory, directory_md5
from pipeline.params.align import AlignParams
from pipeline.params.encoders import TextEncoderParams
from pipeline.qa.sampling import training_sample

MODEL_FILE = "model.safetensors"
# the text encoder's settings that decide a name's vector (batch size and device do not)
TEXT_ENCODER_KEYS = ("model_path", "pooling", "normalize", "max_length")


def graph_fingerprint(graph: KnowledgeGraph) -> str:
    """md5 of a graph's triples (sorted) and entity types: equal iff the graph is the same."""
    content = json.dumps([sorted(graph.triples), sorted(graph.entity_types.items())])
    return hashlib.md5(content.encode("utf-8")).hexdigest()


def product_fingerprints(records: Iterable[dict], graphs: Mapping[str, KnowledgeGraph]) -> dict[str, str]:
    """product -> fingerprint of its whole graph, for every product the records name."""
    products = sorted({str(r["product"]) for r in records})
    missing = [p for p in products if p not in graphs]
    if missing:
        raise ConfigError(f"QA records name products without a graph, e.g. {missing[:3]}; rerun the ingest stage")
    return {p: graph_fingerprint(graphs[p]) for p in products}


def promote(model_dir: str | Path, base_dir: str | Path) -> str:
    """Copy a trained model directory to ``base_dir`` (all or nothing); returns its md5."""
    model_dir = Path(model_dir)
    try:
        read_config(model_dir)      # a trained QA model's config, or a ConfigError naming its file
        config = json.loads((model_dir / "config.json").read_text(encoding="utf-8"))
    except (OSError, ValueError) as e:
        raise ConfigError(f"{model_dir}: not a trained QA model ({e}); run `dvc repro align`") from None
    if not (model_dir / MODEL_FILE).is_file():
        raise ConfigError(f"{model_dir}: not a trained QA model (no {MODEL_FILE}); run `dvc repro align`")
    if not isinstance(config.get("trained_products"), dict):
        raise ConfigError(f"{model_dir}/config.json: records no trained_products (trained before bases existed); "
                          "retrain it with `dvc repro align`, then promote it")
    with atomic_directory(base_dir) as tmp:
        shutil.copytree(model_dir, tmp, dirs_exist_ok=True)
    return directory_md5(base_dir)


@dataclass(frozen=True)
class Base:
    """A loaded base: where it is, its md5, trainable state and the products it knew."""

    directory: Path
    md5: str
    state: dict[str, torch.Tensor]
    products: dict[str, str]          # product -> graph fingerprint when the base was trained


def _difference(base: dict, current: dict, prefix: str) -> str | None:
    for key in sorted(set(base) | set(current)):
        if base.get(key) != current.get(key):
            return f"{prefix}{key} {base.get(key)!r}, params.yaml's {current.get(key)!r}"
    return None


def load_base(directory: str | Path, expected_md5: str, model: GraphQAModel, params: AlignParams,
              text_encoder: TextEncoderParams) -> Base:
    """The base in ``directory`` if its md5 is ``expected_md5`` and it was built like
    ``model`` (the fresh model of the current params) with the same backbone and text
    encoder; else one :class:`ConfigError` line saying what differs and what to do."""
    directory = Path(directory)
    scratch = "or train from scratch (align.init: scratch)"
    if not (directory / "config.json").is_file():
        raise ConfigError(f"{directory}: no base model here; `dvc pull {directory}.dvc` fetches the promoted one "
                          f"(`assemmate promote` makes one), {scratch}")
    md5 = directory_md5(directory)
    if md5 != expected_md5:
        raise ConfigError(f"{directory}: its md5 is {md5}, align.base.md5 names {expected_md5}; set align.base.md5 "
                          f"to start from this base, `dvc checkout {directory}.dvc` for the named one, {scratch}")
    model_dict, base_params, base_text = read_config(directory)
    config = json.loads((directory / "config.json").read_text(encoding="utf-8"))
    text_now = {k: getattr(text_encoder, k) for k in TEXT_ENCODER_KEYS}
    text_then = {k: getattr(base_text, k) for k in TEXT_ENCODER_KEYS}
    differs = (_difference(model_dict, model.config.to_dict(), "model.")
               or _difference(base_params.backbone.model_dump(), params.backbone.model_dump(), "align.backbone.")
               or _difference(text_then, text_now, "text_encoder."))
    if differs:
        raise ConfigError(f"{directory}: the base was built with {differs}; promote a model trained with these "
                          f"params, {scratch}")
    products = config.get("trained_products")
    if not isinstance(products, dict):
        raise ConfigError(f"{directory}/config.json: records no trained_products; promote a model trained at this "
                          f"revision, {scratch}")
    try:
        state = load_file(str(directory / MODEL_FILE))
    except (OSError, SafetensorError) as e:
        raise ConfigError(f"{directory}/{MODEL_FILE}: cannot read it ({e}); `dvc checkout {directory}.dvc`") from None
    return Base(directory, md5, state, {str(k): str(v) for k, v in products.items()})


def start_from(model: GraphQAModel, base: Base) -> None:
    """Load the base's trainable state into ``model`` (the frozen backbone stays as loaded)."""
    missing, unexpected = model.load_state_dict(base.state, strict=False)
    missing = [k for k in missing if not k.startswith("backbone.")]
    if missing or unexpected:
        raise ConfigError(f"{base.directory}/{MODEL_FILE}: does not fit the model of params.yaml "
                          f"(missing {missing[:3]}, unexpected {unexpected[:3]})")


@dataclass(frozen=True)
class FineTuning:
    """What ``align.init: base`` trains on."""

    records: list[dict]               # the new products' pairs, then the replayed ones
    changed: list[str]                # products new or changed since the base
    new_pairs: int
    replayed_pairs: int


def fine_tuning_records(records: list[dict], fingerprints: Mapping[str, str], base_products: Mapping[str, str],
                        replay: float, seed: int) -> FineTuning:
    """Every pair of a product new or changed since the base (its fingerprint differs),
    plus ``round(replay x new pairs)`` pairs of the unchanged products (seeded, each
    product its share: :func:`pipeline.qa.sampling.training_sample`). A ConfigError when
    no product changed: there is nothing to fine-tune on."""
    changed = sorted(p for p, fp in fingerprints.items() if base_products.get(p) != fp)
    if not changed:
        raise ConfigError("align.init base: every training product is as the base saw it (same graphs), so there "
                          "is nothing to fine-tune on; add or change a product first, or set align.init: scratch")
    fresh = [r for r in records if str(r["product"]) in changed]
    old = [r for r in records if str(r["product"]) not in changed]
    replayed = [old[i] for i in training_sample(old, min(len(old), round(replay * len(fresh))), seed)]
    return FineTuning(fresh + replayed, changed, len(fresh), len(replayed))

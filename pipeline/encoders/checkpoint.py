"""Saving and loading the trained graph encoder: ``model.safetensors`` + ``config.json``.

``config.json`` holds the encoder's constructor arguments, the score, the feature mode and
the fingerprint of the text encoder whose vectors the model was trained on (an inductive
model must be fed vectors of the same text encoder).
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import torch
from safetensors import SafetensorError
from safetensors.torch import load_file, save_file

from pipeline.encoders.compgcn import CompGCNEncoder
from pipeline.encoders.link_prediction import EntityFeatures, LinkPredictor
from pipeline.errors import ConfigError
from pipeline.io import atomic_directory, dumps_json


def save_graph_encoder(model: LinkPredictor, directory: str | Path, **info: Any) -> None:
    """Write the model (all or nothing) to ``directory``."""
    with atomic_directory(directory) as tmp:
        state = {k: v.detach().cpu().contiguous() for k, v in model.state_dict().items()}
        save_file(state, str(tmp / "model.safetensors"))
        config = {"encoder": model.encoder.config, "score": model.score, "inductive": model.features.inductive,
                  "feature_dim": model.features.dim,
                  "names": None if model.features.inductive else list(model.features.index), **info}
        (tmp / "config.json").write_text(dumps_json(config), encoding="utf-8")


def load_graph_encoder(directory: str | Path, names: list[str],
                       semantic: torch.Tensor | None) -> tuple[LinkPredictor, dict]:
    """The saved model, its entity features built over ``names``/``semantic`` (inductive)."""
    directory = Path(directory)
    try:
        config = json.loads((directory / "config.json").read_text(encoding="utf-8"))
        state = load_file(str(directory / "model.safetensors"))
        if config["inductive"]:
            if semantic is None or semantic.shape[1] != config["feature_dim"]:
                raise ValueError(f"an inductive model needs {config['feature_dim']}-d semantic vectors of the text "
                                 f"encoder it was trained on ({config.get('text_encoder', '?')})")
            features = EntityFeatures(names, semantic, True, config["feature_dim"])
        else:
            features = EntityFeatures(config["names"], None, False, config["feature_dim"])
        model = LinkPredictor(features, CompGCNEncoder(**config["encoder"]), config["score"])
        model.load_state_dict(state, strict=True)
    except (OSError, ValueError, KeyError, TypeError, RuntimeError, SafetensorError) as e:
        raise ConfigError(f"{directory}: cannot load the graph encoder ({e}); run the graph_encoder stage") from None
    return model.eval(), config

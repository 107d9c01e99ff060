"""Building, saving and loading a trained QA model (``models/qa/``).

A model directory is self-contained apart from the backbone and the text encoder, which it
names (local path or package) with their fingerprints:

  model.safetensors      the trained parameters (GCN, projectors, <kg_start>/<kg_end>, pointer)
  config.json            model config, align params, backbone, text encoder settings
  dictionary.json        the token dictionary
  semantic.safetensors   the dictionary's name vectors
  graph_encoder/         paper mode: the self-supervised CompGCN that makes its structural rows
"""

from __future__ import annotations

import json
import shutil
from pathlib import Path
from typing import Any

import torch
from safetensors import SafetensorError
from safetensors.torch import load_file, save_file

from pipeline.alignment.backbone import Backbone, load_backbone
from pipeline.alignment.data import QAInputs, StructuralSource
from pipeline.alignment.inference import NameEmbedder, QAEngine
from pipeline.alignment.model import GraphQAModel, ModelConfig
from pipeline.encoders.checkpoint import load_graph_encoder
from pipeline.encoders.link_prediction import embed_graph
from pipeline.encoders.store import load_vectors, save_vectors
from pipeline.encoders.tokens import VectorLookup
from pipeline.encoders.vocabulary import Dictionary
from pipeline.errors import ConfigError
from pipeline.io import atomic_directory, dumps_json
from pipeline.params.align import AlignParams, BackboneParams
from pipeline.params.encoders import TextEncoderParams

DEFAULT_DIR = Path("models/qa")


def model_config(p: AlignParams, semantic_dim: int, structural_dim: int) -> ModelConfig:
    gcn = ({"init_dim": p.gcn.init_dim, "embed_dim": p.gcn.embed_dim, "num_layers": p.gcn.layers,
            "composition": p.gcn.composition, "dropout": p.gcn.dropout} if p.mode == "anchored" else {})
    return ModelConfig(p.mode, p.decoder, semantic_dim, p.gcn.embed_dim if p.mode == "anchored" else structural_dim,
                       p.projector_activation, gcn, p.max_answer_entities, p.ablation)


def open_backbone(p: BackboneParams, device: str) -> Backbone:
    return load_backbone(p.model_path, p.kind, device, p.load_in_4bit)


def make_inputs(model: GraphQAModel, p: AlignParams, dictionary: Dictionary, semantic: VectorLookup,
                structural: StructuralSource | None) -> QAInputs:
    return QAInputs(model.backbone.tokenizer, model.layout, dictionary, semantic, p.context_tokens,
                    p.max_graph_tokens, p.fuzzy_cutoff, structural, p.ablation)


def paper_structural_source(graph_encoder_dir: str | Path, dictionary: Dictionary,
                            semantic: torch.Tensor) -> tuple[StructuralSource, int]:
    """The self-supervised graph encoder as a structural source (embeds any graph), and its width."""
    link_predictor, config = load_graph_encoder(graph_encoder_dir, dictionary.names, semantic)

    def source(graph, extra_semantic):
        return embed_graph(link_predictor, graph, dict(extra_semantic) or None)

    return source, int(config["encoder"]["embed_dim"])


def build_qa_model(params: AlignParams, dictionary: Dictionary, semantic: torch.Tensor,
                   graph_encoder_dir: str | Path | None = None) -> tuple[GraphQAModel, QAInputs]:
    """A fresh (untrained) model and its inputs; ``semantic`` [len(dictionary), d_t] are the
    dictionary's name vectors. Paper mode needs ``graph_encoder_dir``. Seed torch first."""
    if params.mode == "paper" and graph_encoder_dir is None:
        raise ConfigError("align.mode 'paper' needs the graph_encoder stage's model (models/graph_encoder)")
    backbone = open_backbone(params.backbone, params.device)
    structural, width = (paper_structural_source(graph_encoder_dir, dictionary, semantic)
                         if params.mode == "paper" else (None, 0))
    model = GraphQAModel(model_config(params, semantic.shape[1], width), backbone).to(params.device)
    return model, make_inputs(model, params, dictionary, VectorLookup(dictionary.names, semantic), structural)


def text_name_embedder(p: TextEncoderParams, cache_dir: str | Path = ".cache/text_encoder") -> NameEmbedder:
    """Embeds unseen names with the text encoder the model was trained with (loaded on first use)."""
    state: dict[str, Any] = {}

    def embed(names: list[str]):
        from pipeline.encoders.text import EmbeddingCache, TextEncoder

        if "encoder" not in state:
            state["encoder"] = TextEncoder(p.model_path, p.pooling, p.normalize, p.max_length, p.batch_size, p.device)
            state["cache"] = EmbeddingCache(cache_dir, state["encoder"].fingerprint)
        return state["cache"].embed(names, state["encoder"])

    return embed


def save_qa_model(directory: str | Path, model: GraphQAModel, params: AlignParams, text_encoder: TextEncoderParams,
                  dictionary: Dictionary, semantic: torch.Tensor, graph_encoder_dir: str | Path | None = None,
                  **info: Any) -> None:
    """Write the model directory (all or nothing)."""
    with atomic_directory(directory) as tmp:
        state = {k: v.detach().cpu().contiguous() for k, v in model.trainable_state().items()}
        save_file(state, str(tmp / "model.safetensors"))
        dictionary.save(tmp / "dictionary.json")
        save_vectors(tmp / "semantic.safetensors", dictionary.names, semantic)
        if model.config.mode == "paper":
            shutil.copytree(graph_encoder_dir, tmp / "graph_encoder")
        config = {"model": model.config.to_dict(), "align": params.model_dump(),
                  "text_encoder": text_encoder.model_dump(), **info}
        (tmp / "config.json").write_text(dumps_json(config), encoding="utf-8")


MATCHING = ("mode", "decoder", "projector_activation", "max_answer_entities", "ablation")   # model <-> align


def read_config(directory: str | Path) -> tuple[dict, AlignParams, TextEncoderParams]:
    """A model directory's config.json: (its model config, its align and text_encoder
    params validated as params.yaml's, errors naming the file). A ``cuda`` device need not
    exist here (the model may be loaded onto another device)."""
    path = Path(directory) / "config.json"
    config = json.loads(path.read_text(encoding="utf-8"))
    if not isinstance(config, dict):
        raise ConfigError(f"{path}: must be a mapping")
    p = AlignParams.checked(config.get("align"), str(path), "align", check_devices=False)
    text = TextEncoderParams.checked(config.get("text_encoder"), str(path), "text_encoder", check_devices=False)
    model = config.get("model")
    if not isinstance(model, dict):
        raise ConfigError(f"{path}: model: must be a mapping")
    wrong = [k for k in MATCHING if model.get(k) != getattr(p, k)]
    if wrong:
        raise ConfigError(f"{path}: model.{wrong[0]} ({model.get(wrong[0])!r}) does not match "
                          f"align.{wrong[0]} ({getattr(p, wrong[0])!r})")
    return model, p, text


def load_qa_model(directory: str | Path = DEFAULT_DIR, device: str | None = None) -> QAEngine:
    """A ready :class:`QAEngine` from a model directory (``device`` overrides the saved one)."""
    directory = Path(directory)
    try:
        model_dict, p, text_params = read_config(directory)
        state = load_file(str(directory / "model.safetensors"))
        dictionary = Dictionary.load(directory / "dictionary.json")
        names, semantic, _ = load_vectors(directory / "semantic.safetensors")
    except (OSError, ValueError, KeyError, TypeError, SafetensorError) as e:
        raise ConfigError(f"{directory}: not a trained QA model ({e}); run `dvc repro align`") from None
    device = device or p.device
    backbone = open_backbone(p.backbone, device)
    structural = (paper_structural_source(directory / "graph_encoder", dictionary, semantic)[0]
                  if p.mode == "paper" else None)
    model = GraphQAModel(ModelConfig(**model_dict), backbone)
    missing, unexpected = model.load_state_dict(state, strict=False)
    missing = [k for k in missing if not k.startswith("backbone.")]
    if missing or unexpected:
        raise ConfigError(f"{directory}: model.safetensors does not match its config.json "
                          f"(missing {missing[:3]}, unexpected {unexpected[:3]})")
    model = model.to(device).eval()
    inputs = make_inputs(model, p, dictionary, VectorLookup(names, semantic), structural)
    return QAEngine(model, inputs, p.max_answer_tokens, p.constrain_generation, text_name_embedder(text_params))

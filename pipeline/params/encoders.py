"""The encoder stages' sections of params.yaml: ``text_encoder`` (the semantic name encoder)
and ``graph_encoder`` (CompGCN trained self-supervised by link prediction)."""

from __future__ import annotations

from typing import Annotated, Literal

from pydantic import Field

from pipeline.encoders.choices import COMPOSITIONS, POOLINGS, SCORES, VARIANTS
from pipeline.params.base import Device, Section


class TextEncoderParams(Section):
    model_path: str                    # package:NAME (NAME.get_model_path()) or a local model dir
    pooling: Literal[POOLINGS]         # mean (over tokens) | cls
    normalize: bool                    # L2-normalise the vectors
    max_length: Annotated[int, Field(ge=1)]   # tokens per name
    batch_size: Annotated[int, Field(ge=1)]   # 1: each vector depends on its name alone (bitwise reproducible)
    device: Device


class GraphEncoderParams(Section):
    composition: Literal[COMPOSITIONS]     # the model used downstream
    score: Literal[SCORES]
    init_dim: Annotated[int, Field(ge=1)]  # entity/relation size entering the first layer
    embed_dim: Annotated[int, Field(ge=1)]  # output size; = the backbone's hidden size
    layers: Annotated[int, Field(ge=0)]    # CompGCN layers
    dropout: Annotated[float, Field(ge=0, lt=1)]
    skip: bool                             # linear path around the GCN layers (input features -> output)
    inductive: bool                        # entity inputs = semantic vectors; false = a free table
    epochs: Annotated[int, Field(ge=1)]
    batch_graphs: Annotated[int, Field(ge=1)]   # graphs per optimisation step (disjoint union)
    lr: Annotated[float, Field(gt=0)]
    label_smoothing: Annotated[float, Field(ge=0, lt=1)]    # 1-N scoring targets
    held_out_fraction: Annotated[float, Field(gt=0, lt=1)]  # share of each test graph's edges held out
    compare: list[Literal[VARIANTS]]       # extra variants trained for the report (none = no GCN layers)
    device: Device

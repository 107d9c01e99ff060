"""Named vectors on disk: one safetensors file holding ``vectors`` [n, d] and, in its
metadata, the ``names`` of the rows (JSON list) plus free string metadata.

This is the format of ``data/embeddings/semantic/vectors.safetensors`` and of every
``data/embeddings/structural/<graph_id>.safetensors``. Load with :func:`load_vectors` or
with plain safetensors (``safe_open(path, "pt").metadata()["names"]``).
"""

from __future__ import annotations

import json
from pathlib import Path

import torch
from safetensors import SafetensorError, safe_open
from safetensors.torch import save

from pipeline.errors import GraphError
from pipeline.io import atomic_write_bytes


def save_vectors(path: str | Path, names: list[str], vectors: torch.Tensor, **metadata: str) -> None:
    """Write atomically; ``vectors`` must be [len(names), d]."""
    if vectors.ndim != 2 or vectors.shape[0] != len(names):
        raise ValueError(f"vectors {tuple(vectors.shape)} do not match {len(names)} names")
    atomic_write_bytes(path, save({"vectors": vectors.float().contiguous()},
                                  metadata={"names": json.dumps(names), **metadata}))


def load_vectors(path: str | Path) -> tuple[list[str], torch.Tensor, dict[str, str]]:
    """(names, vectors [n, d], other metadata)."""
    try:
        with safe_open(str(path), framework="pt") as f:
            meta = dict(f.metadata() or {})
            vectors = f.get_tensor("vectors")
        names = json.loads(meta.pop("names", "[]"))
    except (OSError, ValueError, KeyError, SafetensorError) as e:
        raise GraphError(f"{path}: not a vectors file ({e})") from None
    if len(names) != vectors.shape[0]:
        raise GraphError(f"{path}: {len(names)} names for {vectors.shape[0]} vectors")
    return names, vectors, meta

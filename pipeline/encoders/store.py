"""Named vectors on disk: one safetensors file holding ``vectors`` [n, d] and, in its
metadata, the ``names`` of the rows (JSON list) plus free string metadata.

This is the format of ``data/embeddings/semantic.safetensors`` and of every
``data/embeddings/structural/<graph_id>.safetensors``. Load with :func:`load_vectors` or
with plain safetensors (``safe_open(path, "pt").metadata()["names"]``).
"""

from __future__ import annotations

import json
import os
import tempfile
from pathlib import Path

import torch
from safetensors import safe_open
from safetensors.torch import save_file

from pipeline.errors import GraphError


def save_vectors(path: str | Path, names: list[str], vectors: torch.Tensor, **metadata: str) -> None:
    """Write atomically; ``vectors`` must be [len(names), d]."""
    if vectors.ndim != 2 or vectors.shape[0] != len(names):
        raise ValueError(f"vectors {tuple(vectors.shape)} do not match {len(names)} names")
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    os.close(fd)
    try:
        save_file({"vectors": vectors.float().contiguous()}, tmp, metadata={"names": json.dumps(names), **metadata})
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def load_vectors(path: str | Path) -> tuple[list[str], torch.Tensor, dict[str, str]]:
    """(names, vectors [n, d], other metadata)."""
    try:
        with safe_open(str(path), framework="pt") as f:
            meta = dict(f.metadata() or {})
            vectors = f.get_tensor("vectors")
    except (OSError, ValueError, KeyError) as e:
        raise GraphError(f"{path}: not a vectors file ({e})") from None
    names = json.loads(meta.pop("names", "[]"))
    if len(names) != vectors.shape[0]:
        raise GraphError(f"{path}: {len(names)} names for {vectors.shape[0]} vectors")
    return names, vectors, meta

"""The scenes stage's splits, and what the later stages read of its annotations without
the renderer (the layout itself: :mod:`pipeline.vision.dataset`)."""

from __future__ import annotations

import json
from pathlib import Path

SPLITS = ("train", "val", "test")      # ultralytics' splits, labels indexing the detector's head (data.yaml)
UNSEEN = "unseen"                      # the unseen products' scenes, labels indexing the catalogue
CLASSIFIER = "classifier"              # scenes for the part classifier only (labels as data.yaml's, never YOLO's)


def view_products(scenes_dir: Path) -> dict[str, str]:
    """View stem (``scene_NNNN_vK``) -> the product its scene was built for, from the
    annotations in ``scenes_dir`` (the stage's output directory)."""
    found = {}
    for path in sorted((scenes_dir / "annotations").glob("*.json")):
        annotation = json.loads(path.read_text(encoding="utf-8"))
        for view in annotation["views"]:
            found[Path(view["image"]).stem] = annotation["product"]
    return found

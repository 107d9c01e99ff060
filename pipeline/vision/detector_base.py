"""A promoted detector as the starting point of the next ``detector`` stage (``detector.init: base``).

``assemmate promote detector`` copies ``models/detector`` (safetensors weights and
``detector.json``) to ``detector.base.path``; with ``detector.init: base`` the stage builds
the network from the yaml for the current dataset's classes and starts it from the base:

- every tensor whose shape fits is copied;
- the class rows of the head's score convolutions (``cv3.N.2``, a row a class)
  are copied **by class name**, so a class keeps what it learnt when a product adds classes
  or the catalogue's order changes, and a new class starts from the fresh initialisation.

Loading goes through ultralytics' own trainer (a :class:`SegmentationTrainer` whose
``get_model`` applies the transfer), so its optimiser, EMA and checkpoints see the started
weights; nothing is unpickled.
"""

from __future__ import annotations

import json
import re
import shutil
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import torch
from safetensors import SafetensorError
from safetensors.torch import load_file

from pipeline.errors import ConfigError
from pipeline.io import atomic_directory, directory_md5

WEIGHTS_FILE = "weights.safetensors"     # as pipeline.vision.detector writes them
META_FILE = "detector.json"
# the head's class-score outputs: in ultralytics' Detect/Segment head cv2 predicts boxes and
# cv3 class scores, one branch a scale, each ending in a 1x1 conv with a row a class
CLASS_ROWS = re.compile(r"\.cv3\.\d+\.2\.(weight|bias)$")


def promote_detector(model_dir: str | Path, base_dir: str | Path) -> str:
    """Copy a trained detector directory to ``base_dir`` (all or nothing); returns its md5."""
    model_dir = Path(model_dir)
    if not (model_dir / META_FILE).is_file() or not (model_dir / WEIGHTS_FILE).is_file():
        raise ConfigError(f"{model_dir}: not a trained detector (no {META_FILE} and {WEIGHTS_FILE}); "
                          "run `dvc repro detector`")
    with atomic_directory(base_dir) as tmp:
        shutil.copytree(model_dir, tmp, dirs_exist_ok=True)
    return directory_md5(base_dir)


@dataclass(frozen=True)
class DetectorBase:
    directory: Path
    md5: str
    state: dict[str, torch.Tensor]
    names: dict[int, str]                 # the base's class ids -> names


def load_detector_base(directory: str | Path, expected_md5: str, model_yaml: str) -> DetectorBase:
    """The promoted detector in ``directory`` if its md5 is ``expected_md5`` and it is the
    architecture ``model_yaml``; else one ConfigError line saying what to do."""
    directory = Path(directory)
    scratch = "or train from scratch (detector.init: scratch)"
    if not (directory / META_FILE).is_file():
        raise ConfigError(f"{directory}: no promoted detector here; `dvc pull {directory}.dvc` fetches it "
                          f"(`assemmate promote detector` makes one), {scratch}")
    md5 = directory_md5(directory)
    if md5 != expected_md5:
        raise ConfigError(f"{directory}: its md5 is {md5}, detector.base.md5 names {expected_md5}; set "
                          f"detector.base.md5 to start from it, {scratch}")
    try:
        meta = json.loads((directory / META_FILE).read_text(encoding="utf-8"))
        state = load_file(str(directory / WEIGHTS_FILE))
        names = {int(k): str(v) for k, v in meta["names"].items()}
        architecture = meta["model"]
    except (OSError, ValueError, KeyError, TypeError, AttributeError, SafetensorError) as e:
        raise ConfigError(f"{directory}: not a trained detector ({e}); `dvc checkout {directory}.dvc`") from None
    if architecture != model_yaml:
        raise ConfigError(f"{directory}: the base is a {architecture}, detector.model is {model_yaml}; promote a "
                          f"detector of that architecture, {scratch}")
    return DetectorBase(directory, md5, state, names)


def transfer_state(base: DetectorBase, own: Mapping[str, torch.Tensor], names: Mapping[int, str]
                   ) -> tuple[dict[str, torch.Tensor], dict[str, int]]:
    """The state to load into a fresh network (``own``: its state dict, classes ``names``):
    shape-fitting tensors from the base, class rows of the head matched by name. Returns
    (state, counts of tensors copied whole / by class / left fresh, and classes carried)."""
    rows = [(new, old) for new, name in names.items()
            for old, base_name in base.names.items() if base_name == name]
    state: dict[str, torch.Tensor] = {}
    counts = {"copied": 0, "by_class": 0, "fresh": 0, "classes_carried": len(rows)}
    for key, target in own.items():
        source = base.state.get(key)
        by_class = (source is not None and CLASS_ROWS.search(key) is not None
                    and source.shape[0] == len(base.names) and target.shape[0] == len(names)
                    and source.shape[1:] == target.shape[1:])
        if by_class and (len(base.names) != len(names) or dict(base.names) != dict(names)):
            merged = target.detach().clone()
            for new, old in rows:
                merged[new] = source[old]
            state[key] = merged
            counts["by_class"] += 1
        elif source is not None and source.shape == target.shape:
            state[key] = source
            counts["copied"] += 1
        else:
            counts["fresh"] += 1
    return state, counts


def from_base_trainer(base: DetectorBase, names: Mapping[int, str], report: dict[str, Any]) -> type:
    """An ultralytics segmentation trainer whose fresh network starts from ``base``;
    ``report`` receives the transfer counts (:func:`transfer_state`)."""
    from ultralytics.models.yolo.segment import SegmentationTrainer

    class FromBaseTrainer(SegmentationTrainer):
        def get_model(self, cfg: Any = None, weights: Any = None, verbose: bool = True) -> Any:
            model = super().get_model(cfg, weights, verbose)
            state, counts = transfer_state(base, model.state_dict(), names)
            model.load_state_dict(state, strict=False)
            report.update(counts)
            return model

    return FromBaseTrainer

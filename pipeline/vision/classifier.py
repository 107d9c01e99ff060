"""The part classifier of the two-stage detector: which class an object's crop shows.

The first stage (YOLO11-seg trained class-agnostic) finds the objects and their masks; this
network names each one from its native-resolution RGB-D crop (:mod:`pipeline.vision.crops`),
where a part of 8 mm is 12 px wide instead of the 6 px it has in YOLO's 320 px input.

Architecture (a small VGG-style net)::

    crop (B, 5, S, S) -> 4 x [conv3x3-BN-ReLU, conv3x3-BN-ReLU, maxpool2]  (widths w, 2w, 4w, 4w)
                      -> global mean (B, 4w) ++ scale (B, 1) -> Linear-ReLU-Dropout -> Linear (B, classes)

A top view has no up: training turns and flips each batch at random, and at inference the
probabilities may be averaged over ``rotations`` quarter turns of each crop (test-time
augmentation, stored with the network).

Stored as ``classifier.safetensors`` with ``classifier.json`` (class names in logit order,
crop size, width, rotations), so loading unpickles nothing.
"""

from __future__ import annotations

import json
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import torch
from safetensors.torch import load_file, save_file
from torch import nn

from pipeline.errors import AssemMateError
from pipeline.io import atomic_write_json
from pipeline.vision.crops import Crops

WEIGHTS_FILE = "classifier.safetensors"
META_FILE = "classifier.json"
HIDDEN = 128   # the head's hidden width


class ClassifierError(AssemMateError):
    """A missing or malformed part classifier."""


def _block(inputs: int, outputs: int) -> nn.Sequential:
    return nn.Sequential(
        nn.Conv2d(inputs, outputs, 3, padding=1, bias=False), nn.BatchNorm2d(outputs), nn.ReLU(inplace=True),
        nn.Conv2d(outputs, outputs, 3, padding=1, bias=False), nn.BatchNorm2d(outputs), nn.ReLU(inplace=True),
        nn.MaxPool2d(2))


class PartClassifier(nn.Module):
    """Logits over ``classes`` classes from (B, 5, S, S) crops and their (B,) scales."""

    def __init__(self, classes: int, width: int, dropout: float = 0.2):
        super().__init__()
        self.features = nn.Sequential(_block(5, width), _block(width, 2 * width), _block(2 * width, 4 * width),
                                      _block(4 * width, 4 * width))
        self.head = nn.Sequential(nn.Linear(4 * width + 1, HIDDEN), nn.ReLU(inplace=True), nn.Dropout(dropout),
                                  nn.Linear(HIDDEN, classes))

    def forward(self, crops: torch.Tensor, scales: torch.Tensor) -> torch.Tensor:
        pooled = self.features(crops).mean(dim=(2, 3))                  # (B, 4w)
        return self.head(torch.cat([pooled, scales[:, None]], dim=1))   # (B, classes)


def _augment(crops: torch.Tensor, colour_jitter: float, rng: np.random.Generator) -> torch.Tensor:
    """A random quarter turn and flip of the batch (a top view has no up) and a gain
    of +-``colour_jitter`` on each colour channel of each crop."""
    crops = torch.rot90(crops, int(rng.integers(4)), dims=(2, 3))
    if rng.random() < 0.5:
        crops = crops.flip(3)
    gain = 1 + colour_jitter * (2 * torch.from_numpy(rng.random((len(crops), 3, 1, 1), dtype=np.float32)) - 1)
    crops = crops.clone()
    crops[:, :3] *= gain
    return crops


def train_classifier(train: Crops, val: Crops, classes: list[str], width: int, epochs: int, batch: int, lr: float,
                     seed: int, colour_jitter: float = 0.08, label_smoothing: float = 0.05, device: str = "cpu",
                     log: Callable[[str], None] = lambda s: None) -> tuple[PartClassifier, dict]:
    """Train on ``train`` (AdamW, one-cycle learning rate peaking at ``lr``) on ``device``
    and return the network (eval mode, on the CPU) with ``{"seconds", "epochs",
    "train_crops", "val_crops", "val_accuracy"}``. Deterministic by ``seed`` on one device."""
    if len(train) < batch:
        raise ClassifierError(f"{len(train)} training crops, fewer than a batch of {batch}")
    torch.manual_seed(seed)
    rng = np.random.default_rng(seed)
    net = PartClassifier(len(classes), width).to(device)
    images, scales, labels = (torch.from_numpy(a) for a in (train.images, train.scales, train.labels))
    steps_per_epoch = len(train) // batch
    optimiser = torch.optim.AdamW(net.parameters(), lr=lr, weight_decay=1e-4)
    schedule = torch.optim.lr_scheduler.OneCycleLR(optimiser, max_lr=lr, total_steps=epochs * steps_per_epoch)
    start = time.perf_counter()
    for epoch in range(epochs):
        net.train()
        order = torch.from_numpy(rng.permutation(len(train)))
        for step in range(steps_per_epoch):
            chosen = order[step * batch:(step + 1) * batch]
            logits = net(_augment(images[chosen], colour_jitter, rng).to(device), scales[chosen].to(device))
            loss = nn.functional.cross_entropy(logits, labels[chosen].to(device), label_smoothing=label_smoothing)
            optimiser.zero_grad()
            loss.backward()
            optimiser.step()
            schedule.step()
        accuracy = classifier_accuracy(net, val)
        log(f"classifier epoch {epoch + 1}/{epochs}: loss {loss.item():.3f}, val accuracy "
            f"{accuracy if accuracy is None else round(accuracy, 3)} ({time.perf_counter() - start:.0f} s)")
    net = net.cpu().eval()
    return net, {"seconds": round(time.perf_counter() - start, 1), "epochs": epochs, "train_crops": len(train),
                 "val_crops": len(val), "val_accuracy": classifier_accuracy(net, val)}


@torch.no_grad()
def class_probabilities(net: PartClassifier, crops: Crops, batch: int = 256, rotations: int = 1) -> np.ndarray:
    """(N, classes) softmax probabilities of ``crops``, on the device the network is on,
    averaged over the first ``rotations`` quarter turns of each crop (1: the crop as it is;
    4: every turn, what a top view cannot tell apart)."""
    if not 1 <= rotations <= 4:
        raise ClassifierError(f"rotations must be 1 to 4 quarter turns, got {rotations}")
    net.eval()
    device = next(net.parameters()).device
    out = []
    for k in range(0, len(crops), batch):
        images = torch.from_numpy(crops.images[k:k + batch]).to(device)           # (B, 5, S, S)
        scales = torch.from_numpy(crops.scales[k:k + batch]).to(device)           # (B,)
        turns = [torch.softmax(net(torch.rot90(images, turn, dims=(2, 3)), scales), dim=1) for turn in range(rotations)]
        out.append(torch.stack(turns).mean(0).cpu())                               # (B, classes)
    return torch.cat(out).numpy() if out else np.zeros((0, net.head[-1].out_features), np.float32)


def classifier_accuracy(net: PartClassifier, crops: Crops, rotations: int = 1) -> float | None:
    """Top-1 accuracy on labelled ``crops`` (None when there are none), the probabilities
    averaged over ``rotations`` quarter turns (:func:`class_probabilities`)."""
    if not len(crops):
        return None
    return float((class_probabilities(net, crops, rotations=rotations).argmax(1) == crops.labels).mean())


@dataclass(frozen=True)
class SavedClassifier:
    """A part classifier as :func:`load_classifier` reads it back."""

    net: PartClassifier       # eval mode, on the CPU
    classes: list[str]        # in logit order
    crop_px: int              # the crops' side
    rotations: int            # quarter turns averaged at inference (:func:`class_probabilities`)


def save_classifier(net: PartClassifier, classes: list[str], size: int, width: int, out: Path,
                    rotations: int = 1) -> None:
    """``classifier.safetensors`` + ``classifier.json`` into the directory ``out``."""
    save_file({k: v.contiguous() for k, v in net.state_dict().items()}, str(out / WEIGHTS_FILE))
    atomic_write_json(out / META_FILE, {"classes": classes, "crop_px": size, "width": width, "rotations": rotations})


def load_classifier(directory: Path) -> SavedClassifier:
    """The classifier saved in ``directory`` (one saved before rotations were stored: 1)."""
    try:
        meta = json.loads((directory / META_FILE).read_text())
        state = load_file(str(directory / WEIGHTS_FILE))
        net = PartClassifier(len(meta["classes"]), int(meta["width"]))
        net.load_state_dict(state)
        rotations = int(meta.get("rotations", 1))
    except (OSError, ValueError, KeyError, RuntimeError) as e:
        raise ClassifierError(f"{directory}: not a trained part classifier ({e}); run `dvc repro detector`") from None
    if not 1 <= rotations <= 4:
        raise ClassifierError(f"{directory / META_FILE}: rotations must be 1 to 4 quarter turns, got {rotations}")
    return SavedClassifier(net.eval(), list(meta["classes"]), int(meta["crop_px"]), rotations)

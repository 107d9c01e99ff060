"""The part classifier: shapes, learning a separable task, safe save and load."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from pipeline.vision.classifier import (
    ClassifierError,
    PartClassifier,
    class_probabilities,
    classifier_accuracy,
    load_classifier,
    save_classifier,
    train_classifier,
)
from pipeline.vision.crops import Crops


def _crops(n: int, seed: int) -> Crops:
    """Two classes told apart by size alone (the scale feature) and by a bright centre."""
    rng = np.random.default_rng(seed)
    labels = rng.integers(0, 2, n)
    images = rng.random((n, 5, 16, 16), dtype=np.float32) * 0.2
    images[labels == 1, :3, 6:10, 6:10] += 0.8
    scales = np.where(labels == 1, 0.7, -0.7).astype(np.float32) + rng.normal(0, 0.1, n).astype(np.float32)
    return Crops(images, scales, labels.astype(np.int64))


def test_the_network_maps_crops_and_scales_to_class_logits():
    net = PartClassifier(classes=7, width=4)
    logits = net(torch.zeros(3, 5, 32, 32), torch.zeros(3))
    assert logits.shape == (3, 7)


def test_training_learns_a_separable_task_deterministically():
    train, val = _crops(96, 0), _crops(48, 1)
    net, report = train_classifier(train, val, ["Small", "Large"], width=4, epochs=15, batch=16, lr=0.01, seed=3)
    assert report["val_accuracy"] >= 0.9 and report["train_crops"] == 96
    again, _ = train_classifier(train, val, ["Small", "Large"], width=4, epochs=15, batch=16, lr=0.01, seed=3)
    assert np.allclose(class_probabilities(net, val), class_probabilities(again, val), atol=1e-5)


def test_a_saved_classifier_loads_to_the_same_probabilities(tmp_path):
    net = PartClassifier(classes=2, width=4).eval()
    save_classifier(net, ["Small", "Large"], size=16, width=4, out=tmp_path, rotations=4)
    loaded = load_classifier(tmp_path)
    crops = _crops(5, 2)
    assert loaded.classes == ["Small", "Large"] and loaded.crop_px == 16 and loaded.rotations == 4
    assert np.allclose(class_probabilities(net, crops), class_probabilities(loaded.net, crops))
    assert classifier_accuracy(loaded.net, Crops(crops.images[:0], crops.scales[:0], crops.labels[:0])) is None


class _HalvesNet(torch.nn.Module):
    """Logits = the brightness of a crop's top, bottom and left half: it sees the crop's turn."""

    def __init__(self):
        super().__init__()
        self.anchor = torch.nn.Parameter(torch.zeros(1))      # a device to run on

    def forward(self, crops: torch.Tensor, scales: torch.Tensor) -> torch.Tensor:
        half = crops.shape[-1] // 2
        return 4 * torch.stack([crops[:, 0, :half].mean((1, 2)), crops[:, 0, half:].mean((1, 2)),
                                crops[:, 0, :, :half].mean((1, 2))], dim=1)


def test_four_rotations_average_the_quarter_turns_and_ignore_the_crops_turn():
    net = _HalvesNet()
    crops = _crops(4, 5)
    crops.images[:, :, :8] += 0.5            # brighter on top: the turns disagree
    def turned(k: int) -> Crops:
        return Crops(np.ascontiguousarray(np.rot90(crops.images, k, axes=(2, 3))), crops.scales, crops.labels)
    each = [class_probabilities(net, turned(k)) for k in range(4)]
    averaged = class_probabilities(net, crops, rotations=4)
    assert not np.allclose(each[0], each[1], atol=1e-2)
    assert np.allclose(averaged, np.mean(each, axis=0), atol=1e-6)
    assert np.allclose(averaged, class_probabilities(net, turned(1), rotations=4), atol=1e-6)
    assert np.allclose(class_probabilities(net, crops, rotations=1), each[0])
    with pytest.raises(ClassifierError, match="rotations must be 1 to 4"):
        class_probabilities(net, crops, rotations=5)


def test_a_classifier_saved_before_rotations_were_stored_loads_with_none(tmp_path):
    save_classifier(PartClassifier(classes=2, width=4), ["A", "B"], size=16, width=4, out=tmp_path)
    (tmp_path / "classifier.json").write_text('{"classes": ["A", "B"], "crop_px": 16, "width": 4}')
    assert load_classifier(tmp_path).rotations == 1
    (tmp_path / "classifier.json").write_text('{"classes": ["A", "B"], "crop_px": 16, "width": 4, "rotations": 9}')
    with pytest.raises(ClassifierError, match="rotations must be 1 to 4 quarter turns, got 9"):
        load_classifier(tmp_path)


def test_a_missing_or_foreign_classifier_is_a_clear_error(tmp_path):
    with pytest.raises(ClassifierError, match="not a trained part classifier.*dvc repro detector"):
        load_classifier(tmp_path)
    save_classifier(PartClassifier(classes=2, width=4), ["A", "B"], size=16, width=4, out=tmp_path)
    (tmp_path / "classifier.json").write_text('{"classes": ["A", "B", "C"], "crop_px": 16, "width": 4}')
    with pytest.raises(ClassifierError, match="not a trained part classifier"):
        load_classifier(tmp_path)


def test_fewer_crops_than_a_batch_are_refused():
    with pytest.raises(ClassifierError, match="3 training crops, fewer than a batch of 8"):
        train_classifier(_crops(3, 0), _crops(3, 1), ["A", "B"], width=4, epochs=1, batch=8, lr=0.01, seed=0)

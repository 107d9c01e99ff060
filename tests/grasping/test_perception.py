"""The detector's percepts: the confidence threshold, duplicates, target-aware perception
and target recall, on a stand-in detector (no network)."""

import numpy as np

from pipeline.grasping.perception import Observation, detector_percepts, objects_in_view, target_seen
from pipeline.vision.detector import Detection

H, W = 40, 60


def _box(x0: int, y0: int, x1: int, y1: int) -> np.ndarray:
    mask = np.zeros((H, W), bool)
    mask[y0:y1, x0:x1] = True
    return mask


class FakeDetector:
    """Returns its detections at or above the asked confidence, as Detector.detect does."""

    def __init__(self, detections: list[Detection]):
        self.detections = detections
        self.asked: list[float] = []

    def detect(self, image_bgr: np.ndarray, conf: float = 0.25, depth_mm: np.ndarray | None = None,
               classes=None) -> list[Detection]:
        self.asked.append(conf)
        self.classes = classes
        return [d for d in self.detections if d.confidence >= conf and (classes is None or d.name in classes)]


def _detection(name: str, confidence: float, mask: np.ndarray) -> Detection:
    return Detection(0, name, confidence, (0.0, 0.0, 1.0, 1.0), mask)


def _observation() -> Observation:
    segmentation = np.full((H, W), -1, np.int32)
    segmentation[0:10, 0:10] = 0      # a Beaker
    segmentation[20:30, 20:30] = 1    # the Steel_Ball
    segmentation[20:30, 40:50] = 2    # a second Steel_Ball, hidden from the detector
    return Observation(np.zeros((H, W, 3), np.uint8), np.ones((H, W), np.float32), np.eye(3), np.eye(4),
                       segmentation)


DETECTIONS = [_detection("Beaker", 0.9, _box(0, 0, 10, 10)),
              _detection("Beaker", 0.5, _box(1, 1, 9, 9)),          # the same Beaker again
              _detection("Valve_Cone", 0.4, _box(20, 20, 30, 30)),   # the ball, taken for another class
              _detection("Steel_Ball", 0.08, _box(20, 20, 30, 30)),
              _detection("Steel_Ball", 0.02, _box(40, 20, 50, 30))]


def test_threshold_and_duplicates_without_a_target():
    percepts = detector_percepts(_observation(), FakeDetector(DETECTIONS), conf=0.25, min_pixels=5)
    assert [(p.label, p.truth) for p in percepts] == [("Beaker", 0), ("Valve_Cone", 1)]
    off = detector_percepts(_observation(), FakeDetector(DETECTIONS), conf=0.25, min_pixels=5, target="Steel_Ball",
                            target_conf=None)           # target-aware perception off
    assert [(p.label, p.truth) for p in off] == [("Beaker", 0), ("Valve_Cone", 1)]


def test_a_weak_target_detection_is_kept_and_replaces_the_mask_it_covers():
    detector = FakeDetector(DETECTIONS)
    percepts = detector_percepts(_observation(), detector, conf=0.25, min_pixels=5, target="Steel_Ball",
                                 target_conf=0.05)
    assert detector.asked == [0.05]
    assert [(p.name, p.truth, p.confidence) for p in percepts] == [("Beaker", 0, 0.9), ("Steel_Ball", 1, 0.08)]


def test_no_weak_detection_when_the_target_is_seen_or_below_the_floor():
    strong = [*DETECTIONS, _detection("Steel_Ball", 0.6, _box(40, 20, 50, 30))]
    percepts = detector_percepts(_observation(), FakeDetector(strong), conf=0.25, min_pixels=5,
                                 target="Steel_Ball", target_conf=0.05)
    assert [p.label for p in percepts] == ["Beaker", "Steel_Ball", "Valve_Cone"]
    percepts = detector_percepts(_observation(), FakeDetector(DETECTIONS), conf=0.25, min_pixels=5,
                                 target="Steel_Ball", target_conf=0.1)
    assert "Steel_Ball" not in [p.name for p in percepts]


def test_target_recall_counts_percepts_over_a_visible_copy():
    observation = _observation()
    plain = detector_percepts(observation, FakeDetector(DETECTIONS), conf=0.25, min_pixels=5)
    aware = detector_percepts(observation, FakeDetector(DETECTIONS), conf=0.25, min_pixels=5,
                              target="Steel_Ball", target_conf=0.05)
    assert target_seen(observation, plain, "Steel_Ball", [1, 2], min_pixels=5) == (True, False)
    assert target_seen(observation, aware, "Steel_Ball", [1, 2], min_pixels=5) == (True, True)
    # a copy with too few pixels in view is not visible: nothing to find
    assert target_seen(observation, aware, "Steel_Ball", [2], min_pixels=500) == (False, False)


def test_objects_in_view_are_those_with_enough_pixels_in_the_segmentation():
    observation = _observation()
    seg = observation.segmentation
    counts = {int(k): int((seg == k).sum()) for k in set(seg.ravel().tolist()) if k >= 0}
    assert objects_in_view(observation, min_pixels=1) == set(counts)
    assert objects_in_view(observation, min_pixels=max(counts.values()) + 1) == set()


def test_the_product_prior_reaches_the_detector():
    detector = FakeDetector(DETECTIONS)
    percepts = detector_percepts(_observation(), detector, conf=0.25, min_pixels=5, classes={"Beaker", "Steel_Ball"})
    assert detector.classes == {"Beaker", "Steel_Ball"} and [p.name for p in percepts] == ["Beaker"]

"""Hand-worked cases for the DESIGN.md metrics."""

import pytest

from pipeline.metrics import accuracy, entity_sequence, nlcs, normalise, weighted_jaccard


def test_normalise():
    assert normalise("Spring_Seat") == "spring seat"
    assert normalise("  O-Ring_12x2. ") == "o ring 12x2"
    assert normalise("Hex-Key  Wrench!") == "hex key wrench"
    assert normalise("") == ""


def test_accuracy_ignores_case_underscores_and_punctuation():
    assert accuracy("spring seat", "Spring_Seat") == 1.0
    assert accuracy("Spring_Seat.", "Spring_Seat") == 1.0
    assert accuracy("Spring", "Spring_Seat") == 0.0


def test_entity_sequence_splits_before_normalising():
    assert entity_sequence("Spring_Seat, O-Ring_12x2") == ["spring seat", "o ring 12x2"]
    assert entity_sequence("") == []
    assert entity_sequence(", ,") == []


@pytest.mark.parametrize("pred,gold,expected", [
    ("", "", 1.0),                              # both empty
    ("A, B, C", "A, B, C", 1.0),                # identical
    ("", "A, B", 0.0),                          # empty prediction
    ("C, B, A", "A, B, C", 1 / 3),              # reversed: LCS 1
    ("A, C, B", "A, B, C", 2 / 3),              # one swap: LCS 2 (A,B or A,C)
    ("A, B, C, D", "A, B, C", 3 / 4),           # one extra entity: divide by the longer
    ("A, A, B", "A, B", 2 / 3),                 # duplicated entity
    ("a_b, c-d", "A B, C D", 1.0),              # normalised per entity
])
def test_nlcs(pred, gold, expected):
    assert nlcs(pred, gold) == pytest.approx(expected)


@pytest.mark.parametrize("pred,gold,expected", [
    ("", "", 1.0),
    ("A, B, C", "C, B, A", 1.0),                # order does not matter
    ("A, B", "A, B, C", 2 / 3),                 # missing entity
    ("A, B, C, D", "A, B, C", 3 / 4),           # extra entity
    ("A, A, B", "A, B", 2 / 3),                 # min(2,1)+min(1,1) / max(2,1)+max(1,1)
    ("A, A", "A, A, A", 2 / 3),                 # counts, not sets
    ("X", "A", 0.0),
])
def test_weighted_jaccard(pred, gold, expected):
    assert weighted_jaccard(pred, gold) == pytest.approx(expected)

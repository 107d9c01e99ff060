"""The scoring section: batch size and the batch-1 latency sample."""

import pytest

from pipeline.errors import ConfigError
from pipeline.params import ScoringParams


def test_scoring_takes_a_batch_size_and_an_optional_latency_sample():
    assert ScoringParams.checked({"batch_size": 32, "timed_questions": None}, "params.yaml", "scoring").batch_size == 32


@pytest.mark.parametrize("data, message", [
    ({"batch_size": 0, "timed_questions": 10}, r"^params.yaml: scoring.batch_size: must be >= 1, got 0$"),
    ({"batch_size": 4, "timed_questions": 0}, r"^params.yaml: scoring.timed_questions: must be null or >= 1, got 0$"),
])
def test_bad_scoring_names_the_key(data, message):
    with pytest.raises(ConfigError, match=message):
        ScoringParams.checked(data, "params.yaml", "scoring")

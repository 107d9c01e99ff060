"""pipeline.params.data: ingest, split (step ranges), qa and paraphrase."""

from __future__ import annotations

import pytest

from tests.params.conftest import error_of


@pytest.mark.parametrize("mutate, message", [
    (lambda d: d["split"].update(max_steps=1), "split.max_steps: must be >= min_steps (2), got 1"),
    (lambda d: d["split"].update(random_max_steps=3), "split.random_max_steps: must be >= random_min_steps (4), got 3"),
    (lambda d: d["split"].update(min_steps=0), "split.min_steps: must be >= 1, got 0"),
    (lambda d: d["split"].update(test_products="CV06P"), "split.test_products: must be a list, got 'CV06P'"),
    (lambda d: d["qa"].update(holdout_fraction=1), "qa.holdout_fraction: must be in [0, 1), got 1"),
    (lambda d: d["qa"].update(random_questions_per_graph=0), "qa.random_questions_per_graph: must be null or >= 1"),
    (lambda d: d["qa"]["paraphrase"].update(enabled="yes"), "qa.paraphrase.enabled: must be true or false"),
    (lambda d: d["qa"]["paraphrase"].update(timeout_s=0), "qa.paraphrase.timeout_s: must be > 0, got 0"),
    (lambda d: d["ingest"].update(documents_dir=None), "ingest.documents_dir: must be a string, got None"),
])
def test_data_sections_are_checked(mutate, message):
    assert error_of(mutate).startswith(f"params.yaml: {message}")


def test_null_question_counts_mean_every_fact(raw):
    from pipeline.params import validate_params

    raw["qa"].update(test_questions_per_graph=None, random_questions_per_graph=None)
    assert validate_params(raw, "params.yaml").qa.random_questions_per_graph is None

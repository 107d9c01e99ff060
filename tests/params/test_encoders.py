"""pipeline.params.encoders: text_encoder and graph_encoder, choices from pipeline.encoders.choices."""

from __future__ import annotations

import pytest

from pipeline.encoders.choices import COMPOSITIONS, POOLINGS, SCORES, VARIANTS
from pipeline.params import GraphEncoderParams, TextEncoderParams
from tests.params.conftest import error_of


def test_the_choices_are_the_encoders_own():
    fields = GraphEncoderParams.model_fields
    assert fields["composition"].annotation.__args__ == COMPOSITIONS
    assert fields["score"].annotation.__args__ == SCORES
    assert TextEncoderParams.model_fields["pooling"].annotation.__args__ == POOLINGS
    assert VARIANTS == COMPOSITIONS + ("none",)


@pytest.mark.parametrize("mutate, message", [
    (lambda d: d["text_encoder"].update(pooling="max"), "text_encoder.pooling: must be 'mean' or 'cls', got 'max'"),
    (lambda d: d["text_encoder"].update(max_length=0), "text_encoder.max_length: must be >= 1, got 0"),
    (lambda d: d["graph_encoder"].update(compare=["mult", "conv"]),
     "graph_encoder.compare[1]: must be 'sub', 'mult', 'corr' or 'none', got 'conv'"),
    (lambda d: d["graph_encoder"].update(held_out_fraction=0), "graph_encoder.held_out_fraction: must be in (0, 1)"),
    (lambda d: d["graph_encoder"].update(lr=0), "graph_encoder.lr: must be > 0, got 0"),
    (lambda d: d["graph_encoder"].update(score="rotate"), "graph_encoder.score: must be 'distmult' or 'transe'"),
    (lambda d: d["graph_encoder"].update(device="tpu"), "graph_encoder.device: must be cpu, or cuda[:N]"),
])
def test_encoder_sections_are_checked(mutate, message):
    assert error_of(mutate).startswith(f"params.yaml: {message}")

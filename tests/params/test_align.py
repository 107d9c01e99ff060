"""pipeline.params.align: align (choices from pipeline.alignment.choices, generate needs a
causal backbone), comparison with its ablations checked at load time, and a checkpoint's
config.json read back through the same models."""

from __future__ import annotations

import json

import pytest

from pipeline.alignment.choices import ABLATIONS, ACTIVATIONS, BACKBONE_KINDS, DECODERS, MODES
from pipeline.baselines.choices import METHODS
from pipeline.errors import ConfigError
from pipeline.io import dumps_json
from pipeline.params import AlignParams, BackboneParams, TextEncoderParams, load_params, validate_params, with_overrides
from pipeline.params.align import ComparisonParams
from tests.conftest import REPO
from tests.params.conftest import error_of

OLD_CONFIG = REPO / "tests" / "params" / "data" / "qa_config.json"   # written by the dataclass params (before pydantic)


def test_the_choices_are_the_alignment_packages_own():
    fields = AlignParams.model_fields
    assert fields["mode"].annotation.__args__ == MODES and fields["decoder"].annotation.__args__ == DECODERS
    assert fields["ablation"].annotation.__args__ == ABLATIONS
    assert fields["projector_activation"].annotation.__args__ == ACTIVATIONS
    assert BackboneParams.model_fields["kind"].annotation.__args__ == BACKBONE_KINDS
    assert ComparisonParams.model_fields["baselines"].annotation.__args__[0].__args__ == METHODS


@pytest.mark.parametrize("mutate, message", [
    (lambda d: d["align"].update(context_tokens=3), "align.context_tokens: must be >= 8, got 3"),
    (lambda d: d["align"].update(mode="graph"), "align.mode: must be 'anchored' or 'paper', got 'graph'"),
    (lambda d: d["align"].update(fuzzy_cutoff=0), "align.fuzzy_cutoff: must be in (0, 1], got 0"),
    (lambda d: d["align"].update(train_pairs=0), "align.train_pairs: must be null or >= 1, got 0"),
    (lambda d: d["align"].update(decoder="generate"),
     "align.decoder: must be pointer or program with backbone.kind 'encoder' (generate needs a causal backbone), "
     "got 'generate'"),
    (lambda d: d["align"]["backbone"].update(kind="seq2seq"), "align.backbone.kind: must be 'encoder' or 'causal'"),
    (lambda d: d["align"]["gcn"].update(dropout=1), "align.gcn.dropout: must be in [0, 1), got 1"),
    (lambda d: d["comparison"].update(retrieval_tokens=8), "comparison.retrieval_tokens: must be >= 16, got 8"),
    (lambda d: d["comparison"]["lora"].update(r=0), "comparison.lora.r: must be >= 1, got 0"),
    (lambda d: d["comparison"].update(baselines=["text_tripel"]),
     "comparison.baselines[0]: must be 'text_triple', 'text_triple_lora', 'document' or 'document_lora', "
     "got 'text_tripel'"),
    (lambda d: d["comparison"].update(baselines=[]), "comparison.baselines: must have at least 1 item, got []"),
    (lambda d: d["comparison"].update(baselines=["document", "document"]),
     "comparison.baselines: names a method more than once: document"),
    (lambda d: d["comparison"].update(ablations={"x": "no_gcn"}), "comparison.ablations.x: must be a mapping"),
    (lambda d: d["comparison"]["efficiency"].update(baseline="text_triple_lora"),
     "comparison.efficiency.baseline: must be one of comparison.baselines (text_triple, document), "
     "got 'text_triple_lora'"),
    (lambda d: d["comparison"]["efficiency"].update(shares={"a": 0.25, "b": 1.0}),
     "comparison.efficiency.shares: give the same budget twice (train_pairs 600 included): 600 pairs"),
    (lambda d: d["comparison"]["efficiency"].update(shares={}),
     "comparison.efficiency.shares: must have at least 1 item, got {}"),
    (lambda d: d["comparison"]["efficiency"].update(shares={"a": 0}),
     "comparison.efficiency.shares.a: must be > 0, got 0"),
    (lambda d: d["comparison"]["ablations"].pop("full"),
     "comparison.efficiency: needs the ablation `full` (the curve's point at train_pairs)"),
    (lambda d: d["comparison"]["zero_shot"]["backbone"].update(kind="encoder"),
     "comparison.zero_shot.backbone.kind: must be causal (the zero-shot row generates), got 'encoder'"),
    (lambda d: d["comparison"]["zero_shot"].update(test_questions=0),
     "comparison.zero_shot.test_questions: must be null or >= 1, got 0"),
])
def test_align_and_comparison_are_checked(mutate, message):
    assert error_of(mutate).startswith(f"params.yaml: {message}")


@pytest.mark.parametrize("overrides, message", [
    ({"ablaton": "no_gcn"}, "comparison.ablations.odd.ablaton: unknown key (allowed: mode, backbone, "),
    ({"ablation": "no_graph"}, "comparison.ablations.odd.ablation: must be 'none', 'no_gcn', 'no_relation' or "
                               "'no_entity', got 'no_graph'"),
    ({"context_tokens": 4}, "comparison.ablations.odd.context_tokens: must be >= 8, got 4"),
    ({"decoder": "generate"},
     "comparison.ablations.odd.decoder: must be pointer or program with backbone.kind 'encoder'"),
])
def test_every_ablation_is_checked_as_align_overrides_at_load_time(overrides, message):
    assert error_of(lambda d: d["comparison"]["ablations"].update(odd=overrides)).startswith(f"params.yaml: {message}")


def test_with_overrides_validates_and_names_the_variant():
    align = load_params(REPO / "params.yaml").align
    softmax = with_overrides(align, {"projector_activation": "softmax"})
    assert softmax.projector_activation == "softmax" and softmax.model_dump() | {"projector_activation": "none"} == \
        align.model_dump()
    with pytest.raises(ConfigError, match=r"^params.yaml: comparison.ablations.full.epochs: must be >= 1, got 0$"):
        with_overrides(align, {"epochs": 0}, prefix="comparison.ablations.full")


def test_a_checkpoint_config_round_trips_byte_for_byte():
    """models/qa/config.json as the dataclass params wrote it: same keys, order and value types."""
    text = OLD_CONFIG.read_text(encoding="utf-8")
    config = json.loads(text)
    where = "models/qa/config.json"
    align = AlignParams.checked(config["align"], where, "align", check_devices=False)
    encoder = TextEncoderParams.checked(config["text_encoder"], where, "text_encoder", check_devices=False)
    assert dumps_json({**config, "align": align.model_dump(), "text_encoder": encoder.model_dump()}) == text
    params = load_params(REPO / "params.yaml")
    # today's params dump to the same layout (the values may have moved on since the fixture)
    assert list(config["align"]) == list(params.align.model_dump())
    assert list(config["text_encoder"]) == list(params.text_encoder.model_dump())


def test_a_checkpoint_made_for_cuda_loads_its_params_here():
    config = json.loads(OLD_CONFIG.read_text(encoding="utf-8"))
    config["align"]["device"] = "cuda:0"
    assert AlignParams.checked(config["align"], "x", "align", check_devices=False).device == "cuda:0"


def test_a_bad_checkpoint_config_names_the_file_and_key():
    config = json.loads(OLD_CONFIG.read_text(encoding="utf-8"))
    config["align"]["gcn"]["layers"] = -1
    with pytest.raises(ConfigError, match=r"^models/qa/config.json: align.gcn.layers: must be >= 0, got -1$"):
        AlignParams.checked(config["align"], "models/qa/config.json", "align", check_devices=False)


def test_params_validated_from_their_dump_are_equal():
    params = load_params(REPO / "params.yaml")
    assert validate_params(params.model_dump(), "dump") == params

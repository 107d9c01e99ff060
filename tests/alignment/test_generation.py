"""Answer targets and constrained decoding of the generate decoder."""

from __future__ import annotations

from pipeline.alignment.generation import ConstrainedState, EntityTrie, _split, answer_ids, entity_ids, separator_ids
from tests.alignment.conftest import _tokenizer


def test_answer_ids_join_entities_with_the_separator_and_end_with_eos():
    tok = _tokenizer()
    tok.eos_token = tok.sep_token
    ids = answer_ids(tok, ["Spring_Seat", "Hex_Key_Wrench"])
    sep = separator_ids(tok)
    assert ids == entity_ids(tok, "Spring_Seat") + sep + entity_ids(tok, "Hex_Key_Wrench") + [tok.eos_token_id]
    assert _split(ids[:-1], sep) == [entity_ids(tok, "Spring_Seat"), entity_ids(tok, "Hex_Key_Wrench")]


def test_constrained_state_only_spells_graph_entities():
    tok = _tokenizer()
    tok.eos_token = tok.sep_token
    entities = ["CV01S_Step1", "CV01S_Step10", "Spring_Seat"]
    state = ConstrainedState(EntityTrie(tok, entities), separator_ids(tok), tok.eos_token_id)
    first = set(state.allowed())
    assert first == {entity_ids(tok, e)[0] for e in entities}
    for t in entity_ids(tok, "CV01S_Step1"):
        assert t in state.allowed()
        assert state.advance(t)
    # "CV01S_Step1" is complete and also a prefix of "CV01S_Step10": continue, separate or stop
    allowed = set(state.allowed())
    assert tok.eos_token_id in allowed and separator_ids(tok)[0] in allowed
    assert state.advance(separator_ids(tok)[0])
    for t in entity_ids(tok, "Spring_Seat"):
        state.advance(t)
    assert not state.advance(tok.eos_token_id)
    assert state.entities == ["CV01S_Step1", "Spring_Seat"] and state.done

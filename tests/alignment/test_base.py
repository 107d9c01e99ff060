"""pipeline.alignment.base: promoting a model, and align starting from it (align.init: base)."""

from __future__ import annotations

import json
import logging

import pytest
import torch
from safetensors.torch import load_file

from pipeline.alignment import flows
from pipeline.alignment.base import fine_tuning_records, graph_fingerprint, promote
from pipeline.alignment.checkpoint import save_qa_model
from pipeline.alignment.flows import BaseStart, fit_qa_model
from pipeline.cli import main
from pipeline.encoders.store import save_vectors
from pipeline.encoders.vocabulary import Dictionary
from pipeline.errors import ConfigError
from pipeline.graphs.document import parse_bytes
from pipeline.graphs.store import write_graphs
from pipeline.io import directory_md5
from pipeline.params import load_params
from pipeline.qa.synthesis import sample_graph_questions
from pipeline.qa.templates import TEMPLATES, template_ids
from tests.alignment.conftest import align_params


@pytest.fixture
def workspace(tiny_doc_text, tmp_path, monkeypatch):
    """Two products on disk as the stages leave them (graphs, name vectors, QA pairs): the
    tiny sheet TX01S and its copy TX02S, the product a team adds."""
    monkeypatch.setattr(flows, "get_run_logger", lambda: logging.getLogger("test"))
    graphs = [parse_bytes(tiny_doc_text.replace("TX01S", p).encode(), f"{p}.md").to_graph() for p in ("TX01S", "TX02S")]
    write_graphs(graphs, tmp_path / "graphs")
    dictionary = Dictionary.build(graphs, seed=0)
    (tmp_path / "semantic").mkdir()
    dictionary.save(tmp_path / "semantic" / "dictionary.json")
    vectors = torch.randn(len(dictionary.names), 16, generator=torch.Generator().manual_seed(0))
    save_vectors(tmp_path / "semantic" / "vectors.safetensors", dictionary.names, vectors)
    allowed = {t for c in TEMPLATES for t in template_ids(c)}
    records = {g.product: sample_graph_questions(g, 12, allowed, allowed, seed=0, tag="train") for g in graphs}
    for name, products in (("old", ["TX01S"]), ("new", ["TX01S", "TX02S"])):
        (tmp_path / f"{name}.json").write_text(json.dumps([r for p in products for r in records[p]]))
    return tmp_path, graphs, dictionary, vectors


def fit(workspace, train: str, p, start=None):
    root = workspace[0]
    return fit_qa_model(str(root / f"{train}.json"), [str(root / "graphs")], str(root / "semantic"), "unused", p,
                        seed=0, start=start)


def trained_base(workspace, p, directory="qa"):
    """align on TX01S alone, saved as the stage saves it, then promoted: (base dir, md5)."""
    result = fit(workspace, "old", p)
    save_qa_model(workspace[0] / directory, result.model, p, load_params().text_encoder, result.dictionary,
                  result.semantic, init=result.init, trained_products=result.products)
    md5 = promote(workspace[0] / directory, workspace[0] / "base")
    return workspace[0] / "base", md5


def test_a_base_fine_tunes_on_the_new_product_plus_replay(workspace, tiny_bert_dir):
    p = align_params(tiny_bert_dir, epochs=2)
    base_dir, md5 = trained_base(workspace, p)
    assert md5 == directory_md5(base_dir) and len(md5) == 32
    tuned = align_params(tiny_bert_dir, epochs=2, init="base", base={**p.base.model_dump(), "md5": md5, "replay": 0.5})
    result = fit(workspace, "new", tuned, BaseStart(str(base_dir), load_params().text_encoder))
    assert result.init == {"from": "base", "base": str(base_dir), "base_md5": md5, "changed_products": ["TX02S"],
                           "new_pairs": 12, "replayed_pairs": 6}
    assert len(result.curve) == tuned.base.epochs == 1       # align.base.epochs, not align.epochs
    assert set(result.products) == {"TX01S", "TX02S"}        # what the next base will know


def test_the_base_is_the_starting_point(workspace, tiny_bert_dir):
    """With a learning rate too small to move anything, the fine-tuned model is the base."""
    p = align_params(tiny_bert_dir, epochs=2)
    base_dir, md5 = trained_base(workspace, p)
    still = align_params(tiny_bert_dir, init="base", base={**p.base.model_dump(), "md5": md5, "lr": 1e-30})
    tuned = fit(workspace, "new", still, BaseStart(str(base_dir), load_params().text_encoder)).model
    scratch = fit(workspace, "new", p).model
    saved = load_file(str(base_dir / "model.safetensors"))
    state = tuned.trainable_state()
    assert all(torch.allclose(state[k], saved[k]) for k in saved)
    assert not all(torch.allclose(scratch.trainable_state()[k], saved[k]) for k in saved)


def test_fine_tuning_records_pick_changed_products_and_a_seeded_replay():
    records = [{"product": p, "i": i} for p in ("A", "B", "C") for i in range(10)]
    tuning = fine_tuning_records(records, {"A": "1", "B": "2", "C": "3"}, {"A": "1", "B": "old"}, 0.5, seed=0)
    assert tuning.changed == ["B", "C"] and tuning.new_pairs == 20 and tuning.replayed_pairs == 10
    assert [r["product"] for r in tuning.records[:20]] == ["B"] * 10 + ["C"] * 10
    assert {r["product"] for r in tuning.records[20:]} == {"A"}
    again = fine_tuning_records(records, {"A": "1", "B": "2", "C": "3"}, {"A": "1", "B": "old"}, 0.5, seed=0)
    assert again.records == tuning.records
    capped = fine_tuning_records(records, {"A": "1", "B": "2", "C": "3"}, {"A": "1"}, 5.0, seed=0)
    assert capped.replayed_pairs == 10                        # no more old pairs than there are
    with pytest.raises(ConfigError, match="nothing to fine-tune on"):
        fine_tuning_records(records, {"A": "1"}, {"A": "1"}, 1.0, seed=0)


def test_a_changed_graph_has_another_fingerprint(workspace):
    graphs = workspace[1]
    assert graph_fingerprint(graphs[0]) == graph_fingerprint(graphs[0])
    assert graph_fingerprint(graphs[0]) != graph_fingerprint(graphs[1])


@pytest.mark.parametrize("change, message", [
    ({"gcn": {"init_dim": 16, "embed_dim": 8, "layers": 2, "composition": "corr", "dropout": 0.0}},
     r"the base was built with model\.gcn .*params\.yaml's .*align\.init: scratch"),
    ({"projector_activation": "softmax"}, r"the base was built with model\.projector_activation 'none', "
                                          r"params\.yaml's 'softmax'"),
])
def test_a_base_built_otherwise_is_refused_in_one_line(workspace, tiny_bert_dir, change, message):
    p = align_params(tiny_bert_dir, epochs=1)
    base_dir, md5 = trained_base(workspace, p)
    other = align_params(tiny_bert_dir, init="base", base={**p.base.model_dump(), "md5": md5}, **change)
    with pytest.raises(ConfigError, match=message):
        fit(workspace, "new", other, BaseStart(str(base_dir), load_params().text_encoder))


def test_another_text_encoder_is_refused(workspace, tiny_bert_dir):
    p = align_params(tiny_bert_dir, epochs=1)
    base_dir, md5 = trained_base(workspace, p)
    text = load_params().text_encoder.model_copy(update={"pooling": "cls"})
    tuned = align_params(tiny_bert_dir, init="base", base={**p.base.model_dump(), "md5": md5})
    with pytest.raises(ConfigError, match=r"text_encoder\.pooling 'mean', params\.yaml's 'cls'"):
        fit(workspace, "new", tuned, BaseStart(str(base_dir), text))


def test_a_missing_or_other_base_is_refused(workspace, tiny_bert_dir):
    p = align_params(tiny_bert_dir, epochs=1)
    base_dir, md5 = trained_base(workspace, p)
    text = load_params().text_encoder
    wrong = align_params(tiny_bert_dir, init="base", base={**p.base.model_dump(), "md5": "0" * 32})
    with pytest.raises(ConfigError, match=rf"its md5 is {md5}, align\.base\.md5 names 0{{32}}"):
        fit(workspace, "new", wrong, BaseStart(str(base_dir), text))
    right = align_params(tiny_bert_dir, init="base", base={**p.base.model_dump(), "md5": md5})
    with pytest.raises(ConfigError, match=r"no base model here; `dvc pull .*nowhere\.dvc`"):
        fit(workspace, "new", right, BaseStart(str(workspace[0] / "nowhere"), text))
    with pytest.raises(ConfigError, match="nothing to fine-tune on"):      # TX01S only: what the base saw
        fit(workspace, "old", right, BaseStart(str(base_dir), text))


def test_init_base_needs_the_md5(tiny_bert_dir):
    with pytest.raises(ConfigError, match=r"align\.base\.md5: must name the promoted base"):
        align_params(tiny_bert_dir, init="base")


def test_promote_command_copies_and_prints_the_md5(workspace, tiny_bert_dir, capsys):
    p = align_params(tiny_bert_dir, epochs=1)
    trained_base(workspace, p)
    root = workspace[0]
    assert main(["promote", "--model", str(root / "qa"), "--to", str(root / "promoted"), "--no-dvc"]) == 0
    out = capsys.readouterr().out
    md5 = directory_md5(root / "promoted")
    assert f"(md5 {md5})" in out and f"align.base.md5: {md5}" in out
    assert sorted(f.name for f in (root / "promoted").iterdir()) == sorted(f.name for f in (root / "qa").iterdir())
    assert main(["promote", "--model", str(root / "nothing"), "--to", str(root / "promoted2"), "--no-dvc"]) == 1
    assert "error:" in capsys.readouterr().err and not (root / "promoted2").exists()

"""The `assemmate` command: validate, profile, help texts."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from pipeline.cli import build_parser, main
from tests.conftest import REPO


def test_validate_good_corpus(capsys):
    assert main(["validate", str(REPO / "data" / "documents")]) == 0
    out = capsys.readouterr().out
    assert out.count(": ok (") == 18


def test_validate_bad_document_exits_nonzero_with_location(tmp_path, tiny_doc_text, capsys):
    bad = tmp_path / "TX01S.md"
    bad.write_text(tiny_doc_text.replace("| 2.1 | insert |", "| 2.1 | smash |"), encoding="utf-8")
    good = tmp_path / "CV01S.md"
    good.write_text((REPO / "data" / "documents" / "CV01S.md").read_text(encoding="utf-8"), encoding="utf-8")
    assert main(["validate", str(tmp_path)]) == 1
    captured = capsys.readouterr()
    line = next(i for i, text in enumerate(bad.read_text().splitlines(), 1) if "| 2.1 |" in text)
    assert f"{bad}:{line}: operation 2.1: unknown action 'smash'" in captured.err
    assert "1 of 2 documents have errors" in captured.err
    assert "Traceback" not in captured.err


def test_validate_empty_and_missing(tmp_path, capsys):
    (tmp_path / "EMPTY.md").write_bytes(b"")
    assert main(["validate", str(tmp_path / "EMPTY.md"), str(tmp_path / "MISSING.md")]) == 1
    err = capsys.readouterr().err
    assert "EMPTY.md: file is empty" in err and "MISSING.md: cannot read file" in err


def test_profile_prints_dvc_flags(capsys, monkeypatch):
    monkeypatch.chdir(REPO)
    assert main(["profile", "paper"]) == 0
    out = capsys.readouterr().out.split()
    assert out[0] == "-S" and "qa.train_pairs=22000" in out
    assert main(["profile", "nope"]) == 1
    assert "no profile 'nope'" in capsys.readouterr().err


def test_every_subcommand_has_help():
    parser = build_parser()
    sub = next(a for a in parser._actions if a.dest == "command")
    assert set(sub.choices) >= {"validate", "profile"}
    for name, p in sub.choices.items():
        assert p.description, name
        assert "--help" in p.format_help()
    assert {c.dest for c in sub._choices_actions} == set(sub.choices)
    assert all(c.help for c in sub._choices_actions)


def test_console_script_runs():
    script = Path(sys.executable).parent / "assemmate"   # installed by pyproject's [project.scripts]
    proc = subprocess.run([str(script), "validate", "--help"], capture_output=True, text=True, cwd=REPO)
    assert proc.returncode == 0 and "FILE:LINE" in proc.stdout


@pytest.mark.parametrize("argv", [[], ["bogus"]])
def test_bad_usage_exits_2(argv):
    with pytest.raises(SystemExit) as info:
        main(argv)
    assert info.value.code == 2


def test_profile_rejects_unknown_keys_and_spaced_values(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "params.yaml").write_text((REPO / "params.yaml").read_text())
    (tmp_path / "profiles").mkdir()
    (tmp_path / "profiles" / "typo.yaml").write_text("qa.train_pair: 5\n")
    (tmp_path / "profiles" / "spaced.yaml").write_text("text_encoder.model_path: /models/my bert\n")
    assert main(["profile", "typo"]) == 1
    assert "no key 'train_pair'" in capsys.readouterr().err
    assert main(["profile", "spaced"]) == 1
    assert "contains spaces" in capsys.readouterr().err


def test_handwritten_answers_questions_from_the_graphs_and_refuses_a_training_product(tmp_path, corpus_graphs,
                                                                                     monkeypatch, capsys):
    import json

    from pipeline.graphs.store import write_graphs

    monkeypatch.chdir(REPO)                           # params.yaml: the held-out products
    graphs = tmp_path / "graphs"
    write_graphs([g for g in corpus_graphs if g.graph_id in ("CV06P", "CV01S")], str(graphs))
    questions = tmp_path / "questions.json"
    questions.write_text(json.dumps([{"input": "op 1.2 on the cv06p, where does the body go?", "graph_id": "CV06P",
                                      "category": "acts_to", "anchor": "CV06P_Operation1_2", "slots": {}}]))
    assert main(["handwritten", str(questions), "--graphs", str(graphs)]) == 0
    [record] = json.loads(questions.read_text())
    assert record["output"] == "Assembly_Fixture" and record["kind"] == "single"
    questions.write_text(json.dumps([{**record, "graph_id": "CV01S", "anchor": "CV01S_Operation1_1"}]))
    assert main(["handwritten", str(questions), "--graphs", str(graphs)]) == 1
    assert "not a held-out product" in capsys.readouterr().err

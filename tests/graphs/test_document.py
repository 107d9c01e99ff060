"""The process-sheet parser on good and bad documents, plus a property-based fuzz."""

from __future__ import annotations

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from pipeline.errors import AssemMateError, DocumentErrors
from pipeline.graphs.document import parse_bytes, parse_document
from tests.conftest import REPO


def parse(text: str | bytes, name: str = "TX01S.md"):
    return parse_bytes(text.encode() if isinstance(text, str) else text, name)


def errors_of(text: str | bytes, name: str = "TX01S.md") -> list[tuple[int, str]]:
    with pytest.raises(DocumentErrors) as info:
        parse(text, name)
    for e in info.value.errors:
        assert e.path == name
    return [(e.line, e.message) for e in info.value.errors]


def test_good_document_yields_every_relation(tiny_doc_text):
    g = parse(tiny_doc_text).to_graph()
    t = set(g.triples)
    assert ("TX01S", "has_step", "TX01S_Step1") in t
    assert ("TX01S_Step1", "next", "TX01S_Step2") in t
    assert ("TX01S_Step1", "has_operation", "TX01S_Operation1_2") in t
    assert ("TX01S_Operation1_1", "next", "TX01S_Operation1_2") in t
    assert ("TX01S_Operation1_1", "hasaction", "place") in t
    assert ("TX01S_Operation1_1", "acts_on", "Valve_Body") in t
    assert ("TX01S_Operation1_1", "acts_to", "Workbench") in t
    assert ("TX01S_Operation2_1", "uses_tool", "Hex_Key_Wrench") in t
    assert ("TX01S_Operation2_1", "uses_part", "Grease") in t
    assert ("TX01S_Operation2_1", "at", "Workbench") in t
    assert ("Spring_Seat", "hastype", "graspable") in t
    assert ("Grease", "hastype", "consumable") in t
    assert ("TX01S_Step1", "hasdetail", "Prepare_the_body") in t
    assert ("TX01S_Operation1_2", "hasdetail", "Thin_film_see_step_2") in t
    assert {r for _, r, _ in g.triples} == {
        "has_step", "has_operation", "next", "hasaction", "acts_on", "acts_to", "uses_tool", "uses_part",
        "at", "hastype", "hasdetail"}
    assert g.entity_types["Workbench"] == "workspace"
    assert g.entity_types["Hex_Key_Wrench"] == "tool"
    # no operation crosses steps with `next`
    assert ("TX01S_Operation1_2", "next", "TX01S_Operation2_1") not in t


def test_every_corpus_document_parses():
    paths = sorted((REPO / "data" / "documents").glob("*.md"))
    assert len(paths) == 18
    for p in paths:
        g = parse_document(p).to_graph()
        assert 6 <= len(g.steps()) <= 12, p
        for s in g.steps():
            assert 1 <= len(g.operations(s)) <= 5, (p, s)


def replace_line(text: str, old: str, new: str) -> str:
    assert old in text
    return text.replace(old, new, 1)


def line_of(text: str, needle: str) -> int:
    return next(i for i, line in enumerate(text.splitlines(), start=1) if needle in line)


def test_missing_step_number(tiny_doc_text):
    bad = replace_line(tiny_doc_text, "## Step 2 — Fit the seat", "## Step — Fit the seat")
    errs = errors_of(bad)
    assert any(line == line_of(bad, "## Step — Fit") and "no step number" in msg for line, msg in errs)


def test_unknown_action(tiny_doc_text):
    bad = replace_line(tiny_doc_text, "| 2.1 | insert |", "| 2.1 | smash |")
    errs = errors_of(bad)
    assert (line_of(bad, "| 2.1 |"), ) == tuple({line for line, msg in errs if "unknown action 'smash'" in msg})


def test_operation_without_object(tiny_doc_text):
    bad = replace_line(tiny_doc_text, "| 2.1 | insert | Spring Seat |", "| 2.1 | insert | — |")
    errs = errors_of(bad)
    assert any(line == line_of(bad, "| 2.1 |") and "has no object" in msg for line, msg in errs)


def test_duplicate_ids(tiny_doc_text):
    bad = replace_line(tiny_doc_text, "| 1.2 | apply |", "| 1.1 | apply |")
    errs = errors_of(bad)
    assert any(line == line_of(bad, "| 1.1 | apply") and "duplicate operation 1.1" in msg for line, msg in errs)
    bad = replace_line(tiny_doc_text, "## Step 2 — Fit the seat", "## Step 1 — Fit the seat")
    assert any("duplicate step 1" in msg for _, msg in errors_of(bad))
    bad = replace_line(tiny_doc_text, "| Grease | 1 | consumable |",
                       "| Grease | 1 | consumable |\n| grease | 1 | consumable |")
    assert any("duplicate part 'grease'" in msg for _, msg in errors_of(bad))


def test_bad_encoding_names_the_line(tiny_doc_text):
    raw = tiny_doc_text.encode().replace("Chamfer down".encode(), b"Chamfer \xff down")
    errs = errors_of(raw)
    assert errs == [(line_of(tiny_doc_text, "Chamfer down"), errs[0][1])]
    assert "not valid UTF-8" in errs[0][1]


def test_empty_file():
    assert errors_of(b"") == [(0, "file is empty")]
    assert errors_of(b"  \n\n") == [(0, "file is empty")]


def test_unknown_names_and_wrong_slots(tiny_doc_text):
    bad = replace_line(tiny_doc_text, "| 2.1 | insert | Spring Seat |", "| 2.1 | insert | Spring Sea |")
    assert any("unknown part or tool 'Spring Sea'" in m for _, m in errors_of(bad))
    bad = replace_line(tiny_doc_text, "| Hex Key Wrench | Grease |", "| Valve Body | Grease |")
    assert any("unknown tool 'Valve Body' (it is declared as a part)" in m for _, m in errors_of(bad))


def test_header_and_cross_reference_errors(tiny_doc_text):
    assert any("Product" in m for _, m in errors_of(tiny_doc_text.replace("Product: TX01S\n", "")))
    assert any("does not match the file name" in m for _, m in errors_of(tiny_doc_text, "OTHER.md"))
    bad = replace_line(tiny_doc_text, "(see step 2)", "(see step 9)")
    assert (line_of(bad, "see step 9"), "reference to step 9, but the document has 2 steps") in errors_of(bad)


def test_all_errors_reported_together(tiny_doc_text):
    bad = replace_line(tiny_doc_text, "| 2.1 | insert |", "| 2.1 | smash |")
    bad = replace_line(bad, "| 1.1 | place | Valve Body |", "| 1.1 | place | — |")
    assert len(errors_of(bad)) == 2


def test_missing_file_is_a_document_error(tmp_path):
    with pytest.raises(DocumentErrors, match="cannot read file"):
        parse_document(tmp_path / "NOPE.md")


# ---- fuzz: the parser raises nothing but the project's own error type --------------------

def _parse_or_project_error(data: bytes) -> None:
    try:
        parse_bytes(data, "TX01S.md").to_graph()
    except AssemMateError:
        pass


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.binary(max_size=400))
def test_fuzz_random_bytes(data):
    _parse_or_project_error(data)


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.data())
def test_fuzz_mutated_document(data):
    lines = __import__("tests.conftest", fromlist=["TINY_DOC"]).TINY_DOC.splitlines()
    for _ in range(data.draw(st.integers(1, 4))):
        i = data.draw(st.integers(0, len(lines) - 1))
        op = data.draw(st.sampled_from(["delete", "duplicate", "replace", "insert", "cell"]))
        if op == "delete" and len(lines) > 1:
            del lines[i]
        elif op == "duplicate":
            lines.insert(i, lines[i])
        elif op == "replace":
            lines[i] = data.draw(st.text(max_size=60))
        elif op == "insert":
            lines.insert(i, data.draw(st.sampled_from(["## Step 3 — x", "## Step", "| 1.3 | hold | Grease |", "|",
                                                       "## Parts", "| Part | Type |", "Product: x", "# T"])))
        else:
            cells = lines[i].split("|")
            if len(cells) > 2:
                j = data.draw(st.integers(0, len(cells) - 1))
                cells[j] = data.draw(st.text(alphabet="ab -—;.|0123456789", max_size=12))
                lines[i] = "|".join(cells)
    _parse_or_project_error("\n".join(lines).encode("utf-8", "surrogatepass"))


def test_missing_title_is_reported_once(tiny_doc_text):
    errs = errors_of(tiny_doc_text.replace("# TX01S — Test valve\n", "Some prose first.\n"))
    assert [m for _, m in errs] == ["the document must start with a title line '# <PRODUCT> — <name>'"]


def test_corpus_level_conflicts_are_reported(tiny_doc_text, tmp_path):
    from pipeline.graphs.flows import ParseOutcome, raise_for_errors

    def outcome(text, name):
        doc = parse(text, name)
        return ParseOutcome(name, doc, doc.to_graph(), [])

    other = (tiny_doc_text.replace("TX01S", "TX02S")
             .replace("| Grease | 1 | consumable |", "| Grease | 1 | graspable |"))
    with pytest.raises(DocumentErrors, match="'Grease' is a part \\(graspable\\) here but a part \\(consumable\\)"):
        raise_for_errors([outcome(tiny_doc_text, "TX01S.md"), outcome(other, "TX02S.md")])
    with pytest.raises(DocumentErrors, match="product TX01S is also defined"):
        raise_for_errors([outcome(tiny_doc_text, "TX01S.md"), outcome(tiny_doc_text, "TX01S.md")])


def test_names_may_not_be_relation_names(tiny_doc_text):
    bad = replace_line(tiny_doc_text, "| Workbench |\n", "| Workbench |\n| at |\n")
    assert any("is a relation name" in m for _, m in errors_of(bad))

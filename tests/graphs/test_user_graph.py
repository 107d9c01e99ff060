"""Graphs made elsewhere: each quirk is repaired or ignored with exactly one warning line;
the strict loader still rejects what it rejected."""

from __future__ import annotations

import json

import pytest

from pipeline.errors import GraphError
from pipeline.graphs.graph import KnowledgeGraph
from pipeline.user_graph import load_user_graph, user_graph_from_dict

P = "TX01S"
OP11, OP12, OP21 = f"{P}_Operation1_1", f"{P}_Operation1_2", f"{P}_Operation2_1"


@pytest.fixture
def triples(tiny_graph):
    return [list(t) for t in tiny_graph.triples]


def lenient(triples, **extra):
    return user_graph_from_dict({"product": P, "triples": triples, **extra}, "g.json")


def strict(triples, **extra):
    return KnowledgeGraph.from_dict({"product": P, "triples": triples, **extra}, "g.json")


def test_a_clean_graph_loads_without_warnings_as_the_strict_loader_does(triples, tiny_graph):
    graph, warnings = lenient(triples)
    assert warnings == []
    assert graph.triples == tiny_graph.triples and graph.entity_types == strict(triples).entity_types


def test_explicit_hastype_beats_inference_and_the_place_role_is_kept(triples):
    """The auditor's graph: a graspable tool that is also another operation's `at` place."""
    triples[triples.index([OP12, "at", "Workbench"])] = [OP12, "at", "Hex_Key_Wrench"]
    with pytest.raises(GraphError, match="to a workspace"):
        strict(triples)
    graph, warnings = lenient(triples)
    assert warnings == [f'g.json: ["{OP12}", "at", "Hex_Key_Wrench"]: Hex_Key_Wrench is a tool (it has hastype '
                        f'graspable), and at expects a workspace; kept, Hex_Key_Wrench plays both roles']
    assert graph.entity_types["Hex_Key_Wrench"] == "tool"
    assert (OP12, "at", "Hex_Key_Wrench") in graph.triples and graph.tails("Hex_Key_Wrench", "hastype") == ["graspable"]


def test_a_graspable_part_only_used_as_a_place_stays_a_part(triples):
    triples.append([OP11, "at", "Valve_Body"])
    triples.insert(0, triples.pop())          # before anything else names Valve_Body
    graph, warnings = lenient(triples)
    assert graph.entity_types["Valve_Body"] == "part" and len(warnings) == 1 and "plays both roles" in warnings[0]


def test_an_operation_without_acts_on_is_accepted(triples):
    triples.remove([OP11, "acts_on", "Valve_Body"])
    with pytest.raises(GraphError, match="acts on nothing"):
        strict(triples)
    graph, warnings = lenient(triples)
    assert warnings == [f"g.json: operation {OP11} has no acts_on; accepted (nothing it acts on)"]
    assert graph.tails(OP11, "acts_on") == [] and OP11 in graph.all_operations()


def test_an_operation_without_an_action_is_accepted(triples):
    triples.remove([OP21, "hasaction", "insert"])
    graph, warnings = lenient(triples)
    assert warnings == [f"g.json: operation {OP21} has no hasaction; accepted (no action)"]


def test_an_entity_in_two_roles_is_kept(triples):
    """Workbench is a workspace (`at`) and, here, also a tool an operation uses."""
    triples.append([OP21, "uses_tool", "Workbench"])
    with pytest.raises(GraphError, match="uses_tool must join"):
        strict(triples)
    graph, warnings = lenient(triples)
    assert warnings == [f'g.json: ["{OP21}", "uses_tool", "Workbench"]: Workbench is a workspace, and uses_tool '
                        f'expects a tool; kept, Workbench plays both roles']
    assert (OP21, "uses_tool", "Workbench") in graph.triples


def test_a_clash_outside_the_object_roles_is_ignored(triples):
    triples.append([OP21, "acts_on", "insert"])        # an action as the object
    graph, warnings = lenient(triples)
    assert warnings == [f'g.json: ["{OP21}", "acts_on", "insert"]: joins a operation to a action, but acts_on '
                        f'joins operation -> part/tool; ignored']
    assert (OP21, "acts_on", "insert") not in graph.triples


def test_an_unknown_relation_is_ignored(triples):
    triples.append([OP21, "flies_to", "Moon"])
    with pytest.raises(GraphError, match="unknown relation"):
        strict(triples)
    graph, warnings = lenient(triples)
    assert warnings == [f"g.json: [\"{OP21}\", \"flies_to\", \"Moon\"]: unknown relation 'flies_to'; ignored"]
    assert "flies_to" not in graph.relations and "Moon" not in graph.entity_types


def test_a_duplicate_triple_is_ignored(triples):
    triples.append([OP21, "uses_tool", "Hex_Key_Wrench"])
    graph, warnings = lenient(triples)
    first = triples.index([OP21, "uses_tool", "Hex_Key_Wrench"])
    assert warnings == [f'g.json: ["{OP21}", "uses_tool", "Hex_Key_Wrench"]: duplicate of triples[{first}]; ignored']
    assert graph.triples.count((OP21, "uses_tool", "Hex_Key_Wrench")) == 1


def test_a_dangling_step_or_operation_is_ignored(triples):
    triples.append([f"{P}_Step2", "next", f"{P}_Step9"])
    graph, warnings = lenient(triples)
    assert warnings == [f'g.json: ["{P}_Step2", "next", "{P}_Step9"]: {P}_Step9 is not a step of {P} '
                        f'(no has_step); ignored']
    assert f"{P}_Step9" not in graph.entity_types
    triples[-1] = [f"{P}_Operation2_7", "hasaction", "place"]
    _, warnings = lenient(triples)
    assert warnings == [f'g.json: ["{P}_Operation2_7", "hasaction", "place"]: {P}_Operation2_7 is not an operation '
                        f'of any step of {P} (no has_operation); ignored']


def test_a_malformed_triple_is_ignored(triples):
    triples.append(["only", "two"])
    with pytest.raises(GraphError, match=r"triples\[30\]"):
        strict(triples)
    _, warnings = lenient(triples)
    assert warnings == ['g.json: triples[30] ["only", "two"] is not [head, relation, tail] strings; ignored']


@pytest.mark.parametrize("entities, warning", [
    ([{"id": "Workbench", "type": "fixture"}], "entity 'Workbench' has unknown type 'fixture'; ignored, its type is "
                                              "inferred"),
    ([{"id": "Sprocket", "type": "part"}], "entity 'Sprocket' (declared a part) is in no triple; ignored"),
    ([{"id": "Grease", "type": "part"}, {"id": "Grease", "type": "tool"}],
     "entity 'Grease' is declared both a part and a tool; kept as a part"),
    ([{"id": P, "type": "part"}], f"product '{P}' is declared a part; it is the product"),
    ([{"name": "Grease"}], 'entities[0] {"name": "Grease"} is not an {"id", "type"} object; ignored'),
])
def test_bad_declarations_are_ignored(triples, tiny_graph, entities, warning):
    graph, warnings = lenient(triples, entities=entities)
    assert warnings == [f"g.json: {warning}"]
    assert graph.entity_types == tiny_graph.entity_types


def test_declared_types_beat_hastype(triples):
    graph, warnings = lenient(triples, entities=[{"id": "Hex_Key_Wrench", "type": "workspace"}])
    assert graph.entity_types["Hex_Key_Wrench"] == "workspace"
    assert warnings == [f'g.json: ["{OP21}", "uses_tool", "Hex_Key_Wrench"]: Hex_Key_Wrench is a workspace, and '
                        f'uses_tool expects a tool; kept, Hex_Key_Wrench plays both roles',
                        'g.json: ["Hex_Key_Wrench", "hastype", "graspable"]: Hex_Key_Wrench is a workspace, and '
                        'hastype expects a part/tool; kept, Hex_Key_Wrench plays both roles']


@pytest.mark.parametrize("content, message", [
    ("{not json", "not a valid UTF-8 JSON"),
    ("[1, 2]", "expected a JSON object"),
    ('{"triples": [["A", "has_step", "A_Step1"]]}', "'product' must be a non-empty string"),
    ('{"product": "X", "triples": []}', "'triples' must be a non-empty list"),
    ('{"product": "X", "triples": [["X_Operation1_1", "hasaction", "place"]]}', "no steps"),
    ('{"product": "X", "triples": [["X", "flies_to", "X_Step1"]]}', "no steps"),
])
def test_what_cannot_be_repaired_is_one_error_line(tmp_path, content, message):
    path = tmp_path / "bad.json"
    path.write_text(content)
    with pytest.raises(GraphError, match=message) as e:
        load_user_graph(path)
    assert str(e.value).startswith(str(path)) and "\n" not in str(e.value)


def test_load_user_graph_names_the_file(triples, tmp_path):
    triples.remove([OP11, "acts_on", "Valve_Body"])
    path = tmp_path / "mine.json"
    path.write_text(json.dumps({"product": P, "triples": triples}))
    graph, warnings = load_user_graph(path)
    assert warnings == [f"{path}: operation {OP11} has no acts_on; accepted (nothing it acts on)"]
    with pytest.raises(GraphError, match="acts on nothing"):
        KnowledgeGraph.load(path)

"""The program decoder: the model picks (category, anchor), the graph answers with that fact."""

from __future__ import annotations

import torch

from pipeline.alignment.checkpoint import build_qa_model
from pipeline.alignment.inference import QAEngine, answer_length_group, score_records, summarise
from pipeline.alignment.pointer import IGNORE
from pipeline.alignment.program import CATEGORY_INDEX, FactIndex, choose_fact, program_targets
from pipeline.alignment.training import TrainSettings, train
from pipeline.qa.facts import CATEGORIES, Fact, graph_facts
from tests.alignment.conftest import align_params


def logp(scores: dict[str, float], default: float = -50.0) -> torch.Tensor:
    return torch.tensor([scores.get(c, default) for c in CATEGORIES])


def test_execute_takes_the_best_pair_the_graph_has_a_fact_for(tiny_graph):
    index = FactIndex(tiny_graph)
    op = tiny_graph.operations(tiny_graph.steps()[0])[0]
    step = tiny_graph.steps()[0]
    tokens = [op, step, "acts_on"]
    anchors = torch.tensor([-0.1, -2.5, float("-inf")])     # the relation token is no anchor
    # "operations_of_step" is likeliest, but an operation has no such fact: the step has
    chosen = index.execute(logp({"operations_of_step": -0.1, "acts_on": -3.0}), anchors, tokens, "?")
    assert chosen == tiny_graph.operations(step)
    # once acts_on is likely enough, the operation's own fact wins
    chosen = index.execute(logp({"operations_of_step": -0.5, "acts_on": -0.6}), anchors, tokens, "?")
    assert chosen == tiny_graph.tails(op, "acts_on")
    assert index.execute(logp({}), torch.tensor([float("-inf")]), ["acts_on"], "?") == []


def test_a_list_comes_out_whole_and_in_the_graphs_order(tiny_graph):
    index = FactIndex(tiny_graph)
    facts = {(f.category, f.anchor): f for f in graph_facts(tiny_graph)}
    step = tiny_graph.steps()[0]
    answer = index.execute(logp({"step_objects": 0.0}), torch.tensor([0.0]), [step], "?")
    assert answer == list(facts[("step_objects", step)].answer) and len(answer) > 1


def test_choose_fact_follows_the_verb_the_question_names():
    placed = Fact("destination_in_step", "S", ("A",), (("verb", "placed"),))
    pressed = Fact("destination_in_step", "S", ("B",), (("verb", "pressed"),))
    assert choose_fact([placed, pressed], "Where does the part pressed in step 2 go?") is pressed
    assert choose_fact([placed, pressed], "where do I press the part of step 2") is pressed
    assert choose_fact([placed, pressed], "where does it go?") is placed


def test_program_targets_mark_unknown_parts_ignored():
    targets = program_targets(["acts_on", None, "tool"], [3, 1, None])
    assert targets.tolist() == [[CATEGORY_INDEX["acts_on"], 3], [IGNORE, 1], [CATEGORY_INDEX["tool"], IGNORE]]


def grounded(inputs, graph, records):
    return [inputs.example(graph, r["input"], r["answer_entities"], r["category"], r["anchor"]) for r in records]


def test_untrained_answers_are_facts_of_the_graph_and_batching_changes_nothing(tiny_bert_dir, tiny_qa):
    graph, dictionary, semantic, records = tiny_qa
    torch.manual_seed(1)
    model, inputs = build_qa_model(align_params(tiny_bert_dir, decoder="program"), dictionary, semantic)
    assert model.pointer is None and any(k.startswith("program.") for k in model.trainable_state())
    engine = QAEngine(model, inputs)
    answers = {tuple(f.answer) for f in graph_facts(graph)}
    one, _ = score_records(engine, records, {graph.graph_id: graph})
    many, _ = score_records(engine, records, {graph.graph_id: graph}, batch_size=8, timed_questions=4)
    assert [p["prediction"] for p in many] == [p["prediction"] for p in one]
    for r in records:
        assert tuple(engine.answer(graph, r["input"]).entities) in answers


def test_training_loss_has_two_choices_a_question_and_falls(tiny_bert_dir, tiny_qa):
    graph, dictionary, semantic, records = tiny_qa
    p = align_params(tiny_bert_dir, decoder="program", epochs=15)
    torch.manual_seed(0)
    model, inputs = build_qa_model(p, dictionary, semantic)
    examples = grounded(inputs, graph, records)
    assert all(e.trainable("program") for e in examples)
    batch = inputs.collate(examples[:4], {graph.graph_id: graph}, "program")
    logits, targets = model(batch)
    assert logits.shape[:2] == (4, 2) and targets.shape == (4, 2)
    width = max(len(CATEGORIES), max(len(e.tokens) for e in examples[:4]))
    assert logits.shape[2] == width
    for b, e in enumerate(examples[:4]):
        assert e.tokens[int(targets[b, 1])] == records[b]["anchor"]
        assert torch.isfinite(logits[b, 1, targets[b, 1]]) and torch.isfinite(logits[b, 0, targets[b, 0]])
    curve = train(model, examples, inputs, {graph.graph_id: graph}, TrainSettings.from_params(p, seed=0))
    assert curve[-1].loss < 0.5 * curve[0].loss


def test_multi_hop_is_summarised_by_the_gold_answers_length():
    def p(output, prediction, kind="multi"):
        return {"input": "q", "prediction": prediction, "output": output, "kind": kind, "context_length": 10}
    predictions = [p("A", "A"), p("A, B", "A, B"), p("A, B, C", "A"), p("A, B, C, D", "A, B, C, D"),
                   p("A", "B", "single")]
    groups = summarise(predictions)["multi_hop_by_answer_length"]
    assert list(groups) == ["1", "2-3", "4+"]
    assert [groups[g]["multi_hop"] for g in groups] == [1, 2, 1]
    assert groups["2-3"]["multi_hop_exact"] == 0.5 and groups["4+"]["nlcs"] == 1.0
    assert answer_length_group("A, B, C") == "2-3" and answer_length_group("") == "1"

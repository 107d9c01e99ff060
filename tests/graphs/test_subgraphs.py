"""Subgraphs keep whole operations of a contiguous step run; random graphs are valid and new."""

from __future__ import annotations

import random

import pytest

from pipeline.errors import ConfigError
from pipeline.graphs.graph import KnowledgeGraph, operation_attributes
from pipeline.graphs.random_graphs import donors_by_relation, novel_share, random_graphs, recombine
from pipeline.graphs.subgraphs import sample_subgraphs, step_run


def test_step_run_keeps_whole_operations(corpus_graphs):
    g = corpus_graphs[0]
    sub = step_run(g, 2, 4)
    assert sub.graph_id == f"{g.product}__steps2-4"
    assert sub.steps() == g.steps()[1:4]
    for step in sub.steps():
        assert sub.operations(step) == g.operations(step)
        for op in sub.operations(step):
            assert operation_attributes(sub, op) == operation_attributes(g, op)
    # order relations stay inside the run; the product only links the kept steps
    assert all(h in sub.entity_types and t in sub.entity_types for h, _, t in sub.triples)
    assert not sub.tails(sub.steps()[-1], "next")
    # every part or tool used keeps its type
    for obj in sub.entities:
        if sub.entity_types[obj] in ("part", "tool"):
            assert sub.tails(obj, "hastype") == g.tails(obj, "hastype")


def test_sample_subgraphs_distinct_seeded_and_bounded(corpus_graphs):
    train = corpus_graphs[:12]
    subs = sample_subgraphs(train, 148, 2, 5, seed=3)
    assert len({s.graph_id for s in subs}) == 148
    assert all(2 <= len(s.steps()) <= 5 for s in subs)
    assert all(len(s.steps()) < len(next(g for g in train if g.product == s.product).steps()) for s in subs)
    again = sample_subgraphs(train, 148, 2, 5, seed=3)
    assert [s.to_dict() for s in subs] == [s.to_dict() for s in again]
    with pytest.raises(ConfigError, match="distinct runs"):
        sample_subgraphs(train[:1], 500, 2, 3, seed=0)


@pytest.mark.parametrize("level", ["step", "operation", "combination"])
def test_random_graphs_are_valid_and_use_new_ids(corpus_graphs, level):
    taken = {g.product for g in corpus_graphs}
    before = set(taken)
    graphs = random_graphs(corpus_graphs, level, 8, 4, 8, seed=0, taken_ids=taken)
    assert len({g.product for g in graphs}) == 8
    for g in graphs:
        assert g.product not in before
        assert 4 <= len(g.steps()) <= 8
        KnowledgeGraph.from_dict(g.to_dict())  # round trip re-validates against the schema
        for op in g.all_operations():
            assert g.tails(op, "hasaction") and g.tails(op, "acts_on")


def test_only_the_combination_level_makes_operations_never_seen(corpus_graphs):
    taken = {g.product for g in corpus_graphs}
    copies = random_graphs(corpus_graphs, "operation", 6, 4, 8, seed=0, taken_ids=taken)
    mixed = random_graphs(corpus_graphs, "combination", 6, 4, 8, seed=0, taken_ids=taken)
    assert novel_share(copies, corpus_graphs) == 0.0            # every operation a verbatim copy
    assert novel_share(mixed, corpus_graphs) > 0.9
    again = random_graphs(corpus_graphs, "combination", 6, 4, 8, seed=0, taken_ids={g.product for g in corpus_graphs})
    assert [g.to_dict()["triples"] for g in mixed] == [g.to_dict()["triples"] for g in again]


def test_a_recombined_operation_keeps_its_shape_and_note_and_names_no_tail_twice(corpus_graphs):
    g = corpus_graphs[0]
    ops = [(h, op) for h in corpus_graphs for op in h.all_operations()]
    donors = donors_by_relation(ops)
    rng = random.Random(0)
    for op in g.all_operations():
        shape = operation_attributes(g, op)
        new = recombine(shape, donors, rng)
        relations = list(dict.fromkeys(r for r, _, _ in new))
        assert set(relations) <= {r for r, _, _ in shape} and relations[:2] == ["hasaction", "acts_on"]
        assert [a for a in new if a[0] == "hasdetail"] == [a for a in shape if a[0] == "hasdetail"]
        tails = [t for _, t, _ in new]
        assert len(tails) == len(set(tails))


def test_products_too_short_for_a_run_are_skipped(corpus_graphs, tiny_graph):
    subs = sample_subgraphs([corpus_graphs[0], tiny_graph], 3, 2, 5, seed=0)   # tiny has only 2 steps
    assert len(subs) == 3 and all(s.product == corpus_graphs[0].product for s in subs)


def test_random_graphs_from_few_operations(tiny_graph):
    graphs = random_graphs([tiny_graph], "operation", 2, 1, 2, seed=0, taken_ids={"TX01S"})
    assert all(1 <= len(g.all_operations()) <= 2 * 3 for g in graphs)

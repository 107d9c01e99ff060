"""The comparison report: the paper's Table 2 layout, the ablations and the random graphs.

Every figure comes from the stages' own metrics files; this module only arranges them.
Scores are fractions in the JSON and percentages (one decimal) in the markdown, beside the
paper's numbers (DESIGN.md, "Paper numbers"), which are for reference: the paper used
LLaMA-3-8B on a GPU and its own data.

Rows of the main table (held-out products, the comparison sample of questions):

    ours                 the `align` model (align.train_pairs x align.epochs)
    ours_budget          the same model trained on the baselines' budget (ablation `full`)
    text_triple ...      the text baselines (comparison.train_pairs x comparison.epochs)
    text_triple_zero_shot  the frozen Text Triple prompt on a real pretrained LM (stage
                         zero_shot, SmolLM2-135M-Instruct), nothing trained, on a smaller
                         seeded sample (comparison.zero_shot); not counted as the best text
                         baseline, whose margin is on the whole sample
    keyword_rule         no training: keywords pick the fact category, the graph answers
                         (pipeline/baselines/keyword_rule.py); also scored on every question
                         of each set beside ours (``against_rule``)

The sample-efficiency curve (``efficiency``): ours (ablation ``full``'s overrides) and one
text baseline at each share of comparison.train_pairs (comparison.efficiency.shares) and at it,
held-out products, one seed a point.
"""

from __future__ import annotations

from typing import Any

from pipeline.graphs.random_graphs import LEVELS

SCORES = ("accuracy", "nlcs", "wjaccard")
METHOD_LABELS = {
    "ours": "AssemMate (ours)", "ours_budget": "AssemMate (ours), baselines' budget",
    "text_triple": "Text Triple", "text_triple_lora": "Text Triple + LoRA",
    "document": "Document", "document_lora": "Document + LoRA", "keyword_rule": "Keyword rule (no training)",
    "text_triple_zero_shot": "Text Triple, zero-shot on a pretrained LM",
}
SET_LABELS = {"test": "held-out products", "random": "random graphs", "handwritten": "hand-written"}
ABLATION_LABELS = {"full": "full model", "no_gcn": "w/o GCN", "no_relation": "w/o relation",
                   "no_entity": "w/o entity", "softmax": "softmax projector output",
                   "paper_mode": "paper mode (graph_encoder embeddings, no GCN trained with the QA)"}
TEXT_BASELINES = ("text_triple", "text_triple_lora", "document", "document_lora")

# DESIGN.md, "Paper numbers": context tokens, seconds a question, Acc, nLCS, wJaccard (%)
PAPER: dict[str, dict[str, float | None]] = {
    "ours": {"context_tokens": 125, "seconds_per_question": 0.48, "accuracy": 82.1, "nlcs": 66.7, "wjaccard": 65.3},
    "text_triple": {"context_tokens": 3510, "seconds_per_question": 1.50, "accuracy": 75.7, "nlcs": 45.7,
                    "wjaccard": 43.4},
    "text_triple_lora": {"context_tokens": 3510, "seconds_per_question": 1.51, "accuracy": 78.4, "nlcs": 47.0,
                         "wjaccard": 45.2},
    "document": {"context_tokens": 764, "seconds_per_question": 0.85, "accuracy": 50.0, "nlcs": 46.3,
                 "wjaccard": 43.4},
    "document_lora": {"context_tokens": 764, "seconds_per_question": 0.83, "accuracy": 75.8, "nlcs": 53.6,
                      "wjaccard": 53.8},
}
PAPER["text_triple_zero_shot"] = PAPER["text_triple"]     # the paper's Text Triple row is a frozen LLaMA
PAPER_ABLATIONS: dict[str, dict[str, float | None]] = {
    "full": PAPER["ours"],
    "paper_mode": PAPER["ours"],
    "no_gcn": {"accuracy": 78.9, "nlcs": 56.0, "wjaccard": 53.6},
    "no_relation": {"accuracy": 18.4, "nlcs": 1.8, "wjaccard": 1.3},
    "no_entity": {"accuracy": 21.1, "nlcs": None, "wjaccard": None},
}
PAPER_RANDOM = {"accuracy": 75.9, "nlcs": 56.9, "wjaccard": 55.6}     # both levels together
SMALL_MARGIN = 10.0     # points: a margin below this is marked as within what one seed can tell apart
ROW_FIELDS = ("questions", "single_hop", "multi_hop", *SCORES, "multi_hop_exact", "context_tokens",
              "seconds_per_question", "truncation_rate", "answer_in_context_rate")


def row(metrics: dict | None) -> dict | None:
    """The report's fields of one method's metrics on one question set."""
    if metrics is None:
        return None
    return {k: metrics.get(k) for k in ROW_FIELDS if metrics.get(k) is not None}


def random_levels(metrics: dict | None) -> dict[str, dict] | None:
    if metrics is None:
        return None
    return {level: {k: m.get(k) for k in (*SCORES, "questions")} for level, m in metrics.get("by_level", {}).items()}


def efficiency_curve(baseline: str, points: list[dict]) -> dict[str, Any]:
    """The sample-efficiency curve: ``points`` ``[{"pairs", "ours": metrics, baseline: metrics}]``
    (held-out products) -> ``{"baseline", "points": [{"pairs", "ours": row, "baseline": row,
    "nlcs_margin", "accuracy_margin"}]}`` by budget, margins ours minus the baseline in points."""
    rows = []
    for p in sorted(points, key=lambda p: p["pairs"]):
        a, b = row(p["ours"]), row(p[baseline])
        margins = {f"{k}_margin": (round(100 * (a[k] - b[k]), 1) if a and b and a.get(k) is not None
                                   and b.get(k) is not None else None) for k in ("accuracy", "nlcs")}
        rows.append({"pairs": p["pairs"], "ours": a, "baseline": b, **margins})
    return {"baseline": baseline, "points": rows}


def build_comparison(ours: dict, ours_training: dict, baselines: dict[str, dict], ablations: dict[str, dict],
                     provenance: dict, rule: dict | None = None, whole_sets: dict | None = None,
                     efficiency: dict | None = None, zero_shot: dict | None = None) -> dict[str, Any]:
    """The report's JSON.

    ``ours``: set name -> metrics of the align model on the comparison sample;
    ``ours_training``: its train pairs and epochs; ``baselines``/``ablations``: the
    ``baseline@*`` / ``ablate@*`` stages' JSON by method / variant name; ``rule``: set
    name -> the keyword rule's metrics on the comparison sample; ``whole_sets``: set name
    -> ``{"ours": metrics, "keyword_rule": metrics}`` on every question of the set;
    ``efficiency``: :func:`efficiency_curve`'s output; ``zero_shot``: the ``zero_shot``
    stage's JSON.
    """
    methods: dict[str, dict] = {"ours": {"training": ours_training, "test": row(ours.get("test")),
                                         "random": row(ours.get("random"))}}
    random: dict[str, Any] = {"ours": random_levels(ours.get("random"))}
    if "full" in ablations:
        a = ablations["full"]
        methods["ours_budget"] = {"training": {"pairs": a["train_pairs"], "epochs": a["epochs"]},
                                  "test": row(a.get("test")), "random": row(a.get("random"))}
        random["ours_budget"] = random_levels(a.get("random"))
    for name in TEXT_BASELINES:
        if name in baselines:
            b = baselines[name]
            methods[name] = {"training": {"pairs": b["trained_on"], "epochs": b["epochs"],
                                          "trainable_parameters": b["trainable_parameters"]},
                             "retrieval_tokens": b["retrieval_tokens"], "context_window": b["context_window"],
                             "test": row(b.get("test")), "random": row(b.get("random")),
                             "not_scored": b.get("not_scored", {})}
            random[name] = random_levels(b.get("random"))
    if zero_shot is not None:
        methods["text_triple_zero_shot"] = {"training": {"pairs": 0, "epochs": 0, "trainable_parameters": 0},
                                            "backbone": zero_shot["backbone"],
                                            "retrieval_tokens": zero_shot["retrieval_tokens"],
                                            "context_window": zero_shot["context_window"],
                                            "test": row(zero_shot.get("test")), "random": row(zero_shot.get("random"))}
        random["text_triple_zero_shot"] = random_levels(zero_shot.get("random"))
    if rule is not None:
        methods["keyword_rule"] = {"training": {"pairs": 0, "epochs": 0}, "test": row(rule.get("test")),
                                   "random": row(rule.get("random"))}
        random["keyword_rule"] = random_levels(rule.get("random"))
    ablation_rows = {name: {"overrides": a["overrides"], "test": row(a.get("test")), "random": row(a.get("random"))}
                     for name, a in ablations.items()}
    text_nlcs = {n: methods[n]["test"]["nlcs"] for n in TEXT_BASELINES
                 if n in methods and methods[n]["test"] and methods[n]["test"].get("nlcs") is not None}
    best = max(text_nlcs, key=text_nlcs.get) if text_nlcs else None
    margins = {}
    for key in ("ours", "ours_budget"):
        test = methods.get(key, {}).get("test") or {}
        if best is not None and test.get("nlcs") is not None:
            margins[key] = round(100 * (test["nlcs"] - text_nlcs[best]), 1)
    against_rule = {name: {k: row(m.get(k)) for k in ("ours", "keyword_rule")}
                    for name, m in (whole_sets or {}).items()}
    return {"provenance": provenance, "methods": methods, "ablations": ablation_rows, "random_by_level": random,
            "best_text_baseline": best, "nlcs_margin_points": margins, "against_rule": against_rule,
            "efficiency": efficiency,
            "paper": {"methods": PAPER, "ablations": PAPER_ABLATIONS, "random": PAPER_RANDOM}}


def _pct(x: float | None) -> str:
    return "–" if x is None else f"{100 * x:.1f}"


def _num(x: float | None, digits: int = 1) -> str:
    return "–" if x is None else f"{x:.{digits}f}"


def _paper(p: dict | None, key: str) -> str:
    value = (p or {}).get(key)
    return "–" if value is None else (f"{value:.2f}" if key == "seconds_per_question" else f"{value:g}")


def render_markdown(report: dict, plots: dict[str, str]) -> str:
    """The report as markdown; ``plots``: name -> path relative to the markdown file."""
    prov = report["provenance"]
    text_decoder = "; the text baselines keep the pointer" if prov["decoder"] == "program" else ""
    lines = ["# Comparison: graph tokens vs. knowledge as text", "",
             f"Backbone `{prov['backbone']}` ({prov['decoder']} decoder{text_decoder}) on {prov['hardware']}; "
             f"git `{prov['git_revision']}`, md5 of dvc.lock before this report `{prov['dvc_lock_md5']}`. "
             "All rows: one `dvc repro` of the default profile; scores on the same seeded question sample "
             f"({prov['sample']}). Paper numbers (LLaMA-3-8B, GPU, its own data) in brackets, for reference.", "",
             "## Held-out products (the paper's Table 2)", "",
             "| method | training | in-context length | s / question | Acc | nLCS | wJaccard | truncated | "
             "answer in context |",
             "|---|---|---|---|---|---|---|---|---|"]
    for key, m in report["methods"].items():
        t, p = m["test"] or {}, report["paper"]["methods"].get(key)
        training = (f"{m['training']['pairs']} pairs x {m['training']['epochs']} ep" if m["training"]["pairs"]
                    else "none")
        lines.append(
            f"| {METHOD_LABELS[key]} | {training} | {_num(t.get('context_tokens'))} [{_paper(p, 'context_tokens')}] | "
            f"{_num(t.get('seconds_per_question'), 3)} [{_paper(p, 'seconds_per_question')}] | "
            f"{_pct(t.get('accuracy'))} [{_paper(p, 'accuracy')}] | {_pct(t.get('nlcs'))} [{_paper(p, 'nlcs')}] | "
            f"{_pct(t.get('wjaccard'))} [{_paper(p, 'wjaccard')}] | {_pct(t.get('truncation_rate'))} | "
            f"{_pct(t.get('answer_in_context_rate'))} |")
    best = report["best_text_baseline"]
    if best:
        margins = ", ".join(f"{METHOD_LABELS[k]} {v:+.1f}" for k, v in report["nlcs_margin_points"].items())
        lines += ["", f"Multi-hop nLCS over the best text baseline ({METHOD_LABELS[best]}), in points: {margins}."]
    zero = report["methods"].get("text_triple_zero_shot")
    if zero:
        lines += ["", f"{METHOD_LABELS['text_triple_zero_shot']}: `{zero['backbone']}`, frozen, the retrieved "
                  "triples and the question as one chat turn, a greedy answer constrained to the graph's entities, "
                  f"on a smaller seeded sample ({(zero['test'] or {}).get('questions', 0)} held-out questions): "
                  "the paper's frozen Text Triple row on a real pretrained LM (stage `zero_shot`)."]
    not_run = [METHOD_LABELS[n] for n in TEXT_BASELINES if n not in report["methods"]]
    if not_run:
        lines += ["", f"Not run in this profile (`comparison.baselines`): {', '.join(not_run)}."]
    lines += _against_rule(report["against_rule"])
    lines += ["", "Truncated: share of questions whose retrieved knowledge left something out; answer in "
              "context: share whose every answer entity is in the prompt (the text baselines' pointer "
              "can only choose mentioned entities; our model's tokens are chosen by the graph-token budget).",
              "", f"![Acc / nLCS / wJaccard per method]({plots['scores']})", "",
              f"![Latency vs in-context length]({plots['latency']})"]
    lines += _efficiency(report.get("efficiency"), plots.get("efficiency"))
    lines += ["", "## Ablations (held-out products, baselines' budget)", "",
              "| variant | in-context length | Acc | nLCS | wJaccard |", "|---|---|---|---|---|"]
    for name, a in report["ablations"].items():
        t, p = a["test"] or {}, report["paper"]["ablations"].get(name)
        lines.append(f"| {ABLATION_LABELS.get(name, name)} | {_num(t.get('context_tokens'))} | "
                     f"{_pct(t.get('accuracy'))} [{_paper(p, 'accuracy')}] | {_pct(t.get('nlcs'))} "
                     f"[{_paper(p, 'nlcs')}] | {_pct(t.get('wjaccard'))} [{_paper(p, 'wjaccard')}] |")
    # the levels scored, in the order random_graphs makes them
    scored = {lvl for levels in report["random_by_level"].values() if levels for lvl in levels}
    level_names = [lvl for lvl in LEVELS if lvl in scored]
    header = " | ".join(f"{lvl} {score}" for lvl in level_names for score in ("Acc", "nLCS", "wJaccard"))
    lines += ["", "## Random graphs, by level", ""]
    if level_names:
        lines += [f"| method | {header} |", "|---" * (1 + 3 * len(level_names)) + "|"]
    else:
        lines.append("No random-graph questions were scored.")
    for key, levels in report["random_by_level"].items():
        if not levels:
            continue
        cells = [_pct(levels.get(lvl, {}).get(s)) for lvl in level_names for s in SCORES]
        lines.append(f"| {METHOD_LABELS[key]} | " + " | ".join(cells) + " |")
    paper = report["paper"]["random"]
    lines += ["", f"Paper, its two levels (step, operation) together: Acc {paper['accuracy']}, nLCS {paper['nlcs']}, "
              f"wJaccard {paper['wjaccard']}. The document baselines are not scored on random graphs: no "
              "process sheet exists for a recombined graph.", ""]
    return "\n".join(lines)


def _efficiency(curve: dict | None, plot: str | None) -> list[str]:
    """The sample-efficiency table, who wins at each budget, and its plot."""
    if not curve or not curve["points"]:
        return []
    name = METHOD_LABELS[curve["baseline"]]
    lines = ["", "## Sample efficiency (held-out products, equal budgets)", "",
             f"Ours (the `full` variant) and {name}, each trained on the same pairs (nested: a smaller budget's "
             "pairs are a subset of a larger one's) for the comparison's epochs, one seed a point.", "",
             f"| training pairs | Acc ours / {name} | nLCS ours / {name} | Acc margin | nLCS margin |",
             "|---|---|---|---|---|"]
    verdicts = []
    for p in curve["points"]:
        a, b = p["ours"] or {}, p["baseline"] or {}
        lines.append(f"| {p['pairs']} | {_pct(a.get('accuracy'))} / {_pct(b.get('accuracy'))} | "
                     f"{_pct(a.get('nlcs'))} / {_pct(b.get('nlcs'))} | {_margin(p['accuracy_margin'])} | "
                     f"{_margin(p['nlcs_margin'])} |")
        wins = [_verdict(label, p[f"{k}_margin"], a.get(k), name)
                for k, label in (("accuracy", "Acc"), ("nlcs", "nLCS")) if p[f"{k}_margin"] is not None]
        if wins:
            verdicts.append(f"{p['pairs']} pairs: " + ", ".join(wins))
    if verdicts:
        lines += ["", "Who wins at equal budget: " + "; ".join(verdicts) + f". Margins under {SMALL_MARGIN:g} "
                  "points are marked small: one seed a point does not tell them apart."]
    if plot:
        lines += ["", f"![Acc and nLCS against training pairs]({plot})"]
    return lines


def _margin(points: float | None) -> str:
    if points is None:
        return "–"
    return f"{points:+.1f}" + (" (small)" if abs(points) < SMALL_MARGIN else "")


def _verdict(label: str, points: float, ours: float | None, other: str) -> str:
    """'nLCS ours (+11.3)', 'Acc Document (-4.0 (small))', 'Acc a tie (0.0 each)'."""
    if points == 0:
        return f"{label} a tie ({_pct(ours)} each)"
    return f"{label} {'ours' if points > 0 else other} ({_margin(points)})"


def _against_rule(sets: dict[str, dict]) -> list[str]:
    """The whole-set table of ours beside the keyword rule, and who wins each score."""
    if not sets:
        return []
    lines = ["", "## Against the simplest rule, every question of each set", "",
             "The keyword rule (no training; `pipeline/baselines/keyword_rule.py`): keywords pick the fact "
             "category, our linker the entity, the graph the answer. Its keywords were written after reading "
             "the hand-written questions the linker missed, so its hand-written figures may flatter it.", "",
             "| set | questions | Acc ours / rule | nLCS ours / rule | wJaccard ours / rule | "
             "multi-hop exact ours / rule |", "|---|---|---|---|---|---|"]
    verdicts = []
    for name, pair in sets.items():
        ours, rule = pair["ours"] or {}, pair["keyword_rule"] or {}
        cells = [f"{_pct(ours.get(k))} / {_pct(rule.get(k))}" for k in (*SCORES, "multi_hop_exact")]
        lines.append(f"| {SET_LABELS.get(name, name)} | {ours.get('questions', '–')} | " + " | ".join(cells) + " |")
        wins = []
        for k, label in (("accuracy", "Acc"), ("nlcs", "nLCS")):
            a, b = ours.get(k), rule.get(k)
            if a is not None and b is not None:
                wins.append(f"{label} {'ours' if a > b else 'the rule' if b > a else 'a tie'} "
                            f"({100 * (a - b):+.1f} points)")
        if wins:
            verdicts.append(f"{SET_LABELS.get(name, name)}: " + ", ".join(wins))
    return lines + ["", "Who wins: " + "; ".join(verdicts) + "."] if verdicts else lines

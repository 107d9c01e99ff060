"""The run report's content as Markdown (reports/README.md): provenance first, then QA,
the comparison, vision and grasping, with images linked relative to ``reports/``.

Every section reads a stage's own report files; :func:`read_inputs` checks they exist and
parse, naming the stage to rerun when not.
"""

from __future__ import annotations

import json
import os
import re
from dataclasses import dataclass, field
from pathlib import Path

from pipeline.errors import ConfigError
from pipeline.reporting.run_record import FlowTiming, LockedStage

# name -> file under reports/, the stage that writes it
INPUTS = {
    "qa_metrics": ("qa_metrics.json", "evaluate"),
    "predictions": ("predictions/test.json", "evaluate"),
    "handwritten_predictions": ("predictions/handwritten.json", "evaluate"),
    "align": ("align.json", "align"),
    "comparison_md": ("comparison.md", "compare"),
    "scenes": ("scenes.json", "scenes"),
    "detector": ("detector.json", "detector"),
    "grasp": ("grasp_metrics.json", "grasp"),
}
EXAMPLES = 4          # right and wrong example predictions each


@dataclass
class ReportInputs:
    reports: Path
    files: dict[str, object]            # INPUTS name -> parsed JSON (or Markdown text)
    plots: list[Path]                   # rendered dvc plots (PNG under reports/)
    locked: list[LockedStage]
    timings: list[FlowTiming]
    params_changed: dict[str, dict]
    revision: str
    machine: str
    images: dict[str, list[Path]] = field(default_factory=dict)   # scenes / detector / grasp example images


def read_inputs(reports: Path, sources: dict[str, str | Path] | None = None) -> dict[str, object]:
    """Every INPUTS file parsed; ``sources`` (name -> file, params.yaml's paths) overrides where a
    file is, by default under ``reports``."""
    files = {}
    for name, (rel, stage) in INPUTS.items():
        path = Path(sources[name]) if sources and name in sources else reports / rel
        try:
            text = path.read_text(encoding="utf-8")
            files[name] = text if rel.endswith(".md") else json.loads(text)
        except (OSError, ValueError) as e:
            raise ConfigError(f"{path}: cannot read ({e}); run `dvc repro {stage}`") from None
    return files


def example_images(reports: Path, dirs: dict[str, str | Path] | None = None) -> dict[str, list[Path]]:
    """The stages' example images: enhanced and raw scenes, detections, grasp frame strips, from
    the ``scenes``, ``detector`` and ``grasp`` directories (``dirs``, by default under ``reports``)."""
    where = {name: Path((dirs or {}).get(name, reports / name)) for name in ("scenes", "detector", "grasp")}
    return {"enhanced": sorted(where["scenes"].glob("enhanced_*.png")),
            "scene": sorted(where["scenes"].glob("example_*.png")),
            "detected": sorted(where["detector"].glob("detected_*.png")),
            "confusion": sorted(where["detector"].glob("confusion_matrix.png")),
            "predicted": sorted(where["detector"].glob("test_predictions.jpg")),
            "strips": sorted(where["grasp"].glob("*.png"))}


def _table(headers: list[str], rows: list[list[object]]) -> str:
    def cell(v: object) -> str:
        if v is None:
            return "–"
        if isinstance(v, float):
            return f"{v:.4g}"
        return str(v).replace("|", "\\|").replace("\n", " ")
    lines = ["| " + " | ".join(headers) + " |", "|" + "---|" * len(headers)]
    lines += ["| " + " | ".join(cell(v) for v in r) + " |" for r in rows]
    return "\n".join(lines)


def _pct(x: float | None) -> str:
    return "–" if x is None else f"{100 * x:.1f}"


def _image(path: Path, reports: Path, alt: str) -> str:
    return f"![{alt}]({Path(os.path.relpath(path, reports)).as_posix()})"


def _duration(seconds: float) -> str:
    return f"{seconds / 60:.1f} min" if seconds >= 90 else f"{seconds:.0f} s"


NO_FLOW_RUN = "no flow run"   # a stage the Prefect history has no completed flow run of


def provenance_section(r: ReportInputs) -> str:
    by_stage = {t.stage: t for t in r.timings}
    rows = []
    for s in r.locked:
        t = by_stage.get(s.name)
        outs = ", ".join(f"`{p}` {md5[:8]}" for p, md5 in s.outs.items())
        rows.append([s.name, f"`{s.entry_md5[:12]}`", outs or "–", _duration(t.seconds) if t else NO_FLOW_RUN,
                     t.finished if t else None])
    timed = [by_stage[s.name] for s in r.locked if s.name in by_stage]
    total = sum(t.seconds for t in timed)
    changed = ([[f"`{k}`", json.dumps(v.get("old")), json.dumps(v.get("new"))]
                for k, v in r.params_changed.items()])
    parts = ["## What produced this report",
             f"- git revision: `{r.revision}`",
             f"- machine: {r.machine}",
             f"- stage wall time, summed over the last run of each stage: {_duration(total)} "
             f"({len(timed)} of {len(r.locked)} stages)",
             "",
             "Stages as `dvc.lock` records them (entry md5: the stage's command, dependencies, params and "
             "outputs together; wall time: the stage's last run, its Prefect flow runs from the first start "
             f"to the last end; {NO_FLOW_RUN}: the stage's work runs no Prefect flow (plain Python, e.g. objects and "
             "compare), or it ran in another checkout (its outputs came through DVC's cache, "
             "its flow runs are in that checkout's Prefect database), or it is the stage writing this page):",
             "",
             _table(["stage", "lock entry md5", "outputs (md5)", "wall time", "finished (UTC)"], rows),
             "",
             "Params that differ from the committed `params.yaml` (`dvc params diff`):",
             ""]
    parts.append(_table(["param", "committed", "this run"], changed) if changed
                 else "none: the default profile as committed.")
    return "\n".join(parts)


def _start(init: dict | None) -> str:
    """Where align's training started (``align.init``), for the provenance of the QA model."""
    if not init or init.get("from") != "base":
        return "It started from a fresh model (`align.init: scratch`)."
    return (f"It was fine-tuned from the promoted base `{init['base']}` (md5 `{init['base_md5']}`) on the "
            f"{init['new_pairs']} pairs of {', '.join(init['changed_products'])} (new or changed since) and "
            f"{init['replayed_pairs']} replayed pairs of the other products (`align.init: base`).")


def qa_section(r: ReportInputs) -> str:
    metrics = r.files["qa_metrics"]
    align = r.files["align"]
    processes = align.get("processes", 1)      # data-parallel ranks (parallel.align_processes)
    rows = [[name, m["questions"], m["single_hop"], m["multi_hop"], _pct(m["accuracy"]), _pct(m["nlcs"]),
             _pct(m["wjaccard"]), _pct(m.get("multi_hop_exact")), m["context_tokens"], m["seconds_per_question"]]
            for name, m in metrics.items()]
    categories = sorted({c for m in metrics.values() for c in m.get("accuracy_by_category", {})})
    by_category = [[c] + [_pct(m.get("accuracy_by_category", {}).get(c)) for m in metrics.values()]
                   for c in categories]
    levels = [[level, _pct(m["accuracy"]), _pct(m["nlcs"]), _pct(m["wjaccard"]), m["questions"]]
              for level, m in metrics.get("random", {}).get("by_level", {}).items()]
    phrasing = [[name, f"{key.removeprefix('by_')}: {group}", m["questions"], _pct(m["accuracy"]), _pct(m["nlcs"]),
                 _pct(m["wjaccard"]), _pct(m.get("multi_hop_exact"))]
                for name, set_metrics in metrics.items() for key in ("by_register", "by_template")
                for group, m in set_metrics.get(key, {}).items()]
    lengths = [[name, group, m["multi_hop"], _pct(m["nlcs"]), _pct(m["wjaccard"]), _pct(m.get("multi_hop_exact"))]
               for name, set_metrics in metrics.items()
               for group, m in set_metrics.get("multi_hop_by_answer_length", {}).items()]
    return "\n".join([
        "## Question answering",
        f"The `align` stage trained on {align['train_pairs']} pairs ({align['mode']} mode, {align['decoder']} "
        f"decoder, backbone `{align['backbone']}`, {align['trainable_parameters']} trainable parameters, "
        f"{processes} training process{'es' if processes > 1 else ''}); "
        f"final loss {align['final_loss']}. {_start(align.get('init'))} Acc: single-hop exact match; nLCS and "
        "wJaccard: multi-hop answers (definitions: DESIGN.md).",
        "", _table(["set", "questions", "single-hop", "multi-hop", "Acc", "nLCS", "wJaccard", "multi-hop exact",
                    "in-context tokens", "s / question"], rows),
        "", "### Random graphs by level", "",
        _table(["level", "Acc", "nLCS", "wJaccard", "questions"], levels) if levels else "no random-graph levels.",
        "", "### By phrasing: template register, and templates seen in training or held out", "",
        _table(["set", "questions asked", "questions", "Acc", "nLCS", "wJaccard", "multi-hop exact"], phrasing)
        if phrasing else "no set records its phrasing.",
        "", "### Multi-hop by answer length (gold entities)", "",
        _table(["set", "answer length", "questions", "nLCS", "wJaccard", "exact"], lengths)
        if lengths else "no multi-hop questions.",
        "", "### Accuracy by question category", "",
        _table(["category", *metrics], by_category)])


def predictions_section(r: ReportInputs) -> str:
    """Right and wrong example answers of each scored set that reaches the report: the
    synthesized held-out questions and the hand-written ones."""
    sets = [("held-out products, synthesized questions", r.files["predictions"]),
            ("held-out products, hand-written questions", r.files["handwritten_predictions"])]
    return "\n\n".join(_examples(title, predictions) for title, predictions in sets)


def _examples(title: str, predictions: list[dict]) -> str:
    right = [p for p in predictions if p.get("correct")]
    wrong = [p for p in predictions if not p.get("correct")]

    def pick(items: list[dict]) -> list[dict]:
        # spread over the file (its order: product by product), single- and multi-hop alike
        step = max(1, len(items) // EXAMPLES)
        return items[::step][:EXAMPLES]

    def short(text: str, limit: int = 160) -> str:
        return text if len(text) <= limit else text[:limit - 1] + "…"

    def rows(items: list[dict]) -> list[list[object]]:
        return [[p.get("kind"), p.get("category"), p["input"], short(p["output"]), short(p["prediction"])]
                for p in pick(items)]
    headers = ["kind", "category", "question", "reference", "prediction"]
    return "\n".join([
        f"## Example predictions ({title})",
        f"{len(right)} of {len(predictions)} answers match their reference exactly.", "",
        "### Right", "", _table(headers, rows(right)) if right else "none.", "",
        "### Wrong", "", _table(headers, rows(wrong)) if wrong else "none."])


def comparison_section(r: ReportInputs) -> str:
    """reports/comparison.md, its headings one level down (its images are relative to reports/ too)."""
    text = re.sub(r"^(#+) ", lambda m: "#" + m.group(1) + " ", r.files["comparison_md"], flags=re.M)
    return text.strip()


def vision_section(r: ReportInputs) -> str:
    scenes, det = r.files["scenes"], r.files["detector"]
    two_stage = det.get("design") == "two_stage"
    splits = [[name, s.get("mask_map50"), s.get("mask_map50_95"), s.get("small_mask_map50"), s.get("classes_scored"),
               s.get("yolo", {}).get("box_map50"), s.get("yolo", {}).get("mask_map50"),
               s.get("classifier_accuracy", "–")] for name, s in det.get("splits", {}).items()]
    if det.get("unseen"):
        u = det["unseen"]
        splits.append(["unseen products", u["mask_map50"], "–", u["small_mask_map50"], u["classes_scored"], "–", "–",
                       "–"])
    design = ("two-stage: class-agnostic YOLO11-seg masks, each named by the part classifier from its "
              "native-resolution RGB-D crop" if two_stage else "one-stage: YOLO11-seg names its masks")
    parts = ["## Scenes and detector",
             f"{scenes.get('scenes')} SAPIEN scenes, {scenes.get('images')} images "
             f"({', '.join(f'{k} {v}' for k, v in scenes.get('images_by_split', {}).items())}), "
             f"{scenes.get('labelled_objects')} labelled objects; "
             f"{scenes.get('images_per_second')} images a second on {scenes.get('workers_seen')} workers.",
             "",
             f"Detector {design} (`{det['model']}`, {det['epochs']} epochs at {det['imgsz']} px on {det['device']}, "
             f"{_duration(det['train_seconds'])} of YOLO training); scored split: {det['scored_split']}, masks "
             f"at the camera's resolution. Small parts: shorter than {det.get('small_part_mm', '–')} mm. "
             f"The YOLO columns are ultralytics' own val of the network at its input size"
             f"{' (one class: any object)' if two_stage else ''}.",
             "", _table(["split", "mask mAP50", "mask mAP50-95", "small-part mask mAP50", "classes", "YOLO box mAP50",
                         "YOLO mask mAP50", "classifier accuracy (true masks)"], splits)]
    if det.get("product_prior_mask_map50") is not None:
        parts += ["", f"With the product prior (a mask named only as a class of its scene's product family, what "
                      f"the grasp loop does with `grasp.product_prior`): mask mAP50 {det['product_prior_mask_map50']}, "
                      f"small parts {det.get('product_prior_small_mask_map50')}."]
    scored = det.get("splits", {}).get(det["scored_split"], {})
    small = set(scored.get("small_classes", []))
    classes = [[name, "yes" if name in small else "", c.get("instances", "–"), c["mask_map50"], c["mask_map50_95"]]
               for name, c in sorted(scored.get("per_class", {}).items(), key=lambda kv: -kv[1]["mask_map50"])]
    unseen = det.get("unseen")
    products = [[name, p.get("views"), p.get("instances"), p.get("mask_map50"), p.get("small_mask_map50"),
                 p.get("agnostic_mask_map50"), where]
                for where, source in ((det["scored_split"], scored), ("unseen", unseen or {}))
                for name, p in sorted(source.get("per_product", {}).items())]
    if products:
        parts += ["", "**Per product** (the scenes built for it; class-agnostic: every mask as one class `object`, "
                  "are the objects found at all)"
                  + (f". Unseen products ({', '.join(unseen['products'])}): no training scene shows them; their "
                     f"objects of classes the detector knows are scored ({round(100 * unseen['known_share'])} % "
                     f"of them), a known class's mask over an unknown part counts as a false alarm"
                     if unseen else "") + ":", "",
                  _table(["product", "images", "instances", "mask mAP50", "small-part mask mAP50",
                          "class-agnostic mask mAP50", "split"], products)]
    if classes:
        parts += ["", f"**Per class** ({det['scored_split']} split, best first):", "",
                  _table(["class", "small", "instances", "mask mAP50", "mask mAP50-95"], classes)]
    imgs = r.images
    for key, alt in (("enhanced", "an enhanced scene image"), ("scene", "a rendered scene (colours: instances)"),
                     ("detected", "detections on a held-out image"),
                     ("confusion", "the confusion matrix on the scored split (normalised by true class)"),
                     ("predicted", "the YOLO network's masks on a batch of the scored split")):
        if imgs.get(key):
            parts += ["", f"**{alt[0].upper() + alt[1:]}**", "", _image(imgs[key][0], r.reports, alt)]
    return "\n".join(parts)


def _ci(m: dict, name: str, percent: bool = True) -> str:
    """``54.0 (44.3-62.8)``: a figure and its 95 % interval, when the metrics have one."""
    value, ci = m.get(name), m.get(f"{name}_ci95")
    if value is None:
        return "–"
    scale, digits = (100, 1) if percent else (1, 2)
    text = f"{scale * value:.{digits}f}"
    return text + (f" ({scale * ci[0]:.{digits}f}-{scale * ci[1]:.{digits}f})" if ci else "")


def grasp_section(r: ReportInputs) -> str:
    g = r.files["grasp"]
    rows, tallies = [], []
    for setting, kinds in g["settings"].items():
        for kind in ("single", "multi", "all"):
            m = kinds.get(kind)
            if m:
                rows.append([setting, kind, m["episodes"], _ci(m, "opr"), _ci(m, "opr_decision"),
                             _ci(m, "grasp_success"), _ci(m, "clearing"), _ci(m, "target_success"),
                             _ci(m, "target_recall"), _ci(m, "relation_precision"), _ci(m, "relation_recall"),
                             _ci(m, "avg_steps", False),
                             _ci(m, "avg_steps_all", False), m.get("optimal_steps")])
        tally = (kinds.get("all") or {}).get("failure_tally")
        if tally is not None:
            tallies.append([setting, kinds["all"]["grasp_operations"], sum(tally.values()), *tally.values()])
    budget = g.get("max_grasps_per_target", "the budget")
    parts = ["## Grasping",
             f"Robot {g['robot']} in ManiSkill ({g['sim_backend']}), {g['runs_per_case']} runs a case, "
             f"{len(g['cases'])} planning cases from the QA answers; {_duration(g['seconds'])} in all. "
             "OPR: grasp operations that lie on an optimal removal plan / all grasp operations (DESIGN.md); "
             "decision OPR: the same over each spot's first pick (retries left out). Target recall: picks whose frame "
             "showed the target (the simulator's segmentation) and whose percepts named it / picks whose frame "
             "showed it. Clearing: picks of a free neighbour in the way of the chosen object's grasp, made first "
             "(not on the optimal plan). Relation precision and recall: the geometric planner's \"lies on\" rule "
             "on each pick's percepts against the simulator's relation between the objects in view, pairs summed "
             "over the picks. Steps: grasp operations a "
             f"target, over the targets reached (the paper's), and over all, one not reached counted at {budget}. "
             "`@teleport`: the perfect-grasp executor (the chosen object leaves the tray without a grasp), which "
             "scores planning and perception apart from grasping; the oracle is at 100 % there by construction. "
             "In brackets: 95 % intervals (Wilson for rates, a bootstrap over episodes for means).",
             "", _table(["setting", "case kind", "episodes", "OPR", "decision OPR", "grasp success",
                         "clearing", "target success", "target recall", "relation precision", "relation recall",
                         "avg steps (reached)", "avg steps (all)",
                         "optimal steps"], rows)]
    if tallies:
        names = list(next(k["all"]["failure_tally"] for k in g["settings"].values()
                          if (k.get("all") or {}).get("failure_tally")))
        parts += ["", "**Failed grasp operations**, by what went wrong (every failure counted once):", "",
                  _table(["setting", "operations", "failed", *names], tallies)]
    alone = g.get("isolated") or {}
    if alone.get("poses"):
        rows = [[name, c["poses"], c["picks"], _ci(c, "first_pick_success"), _ci(c, "held"),
                 ", ".join(f"{k} {v}" for k, v in c["failure_tally"].items() if v) or "–"]
                for name, c in alone["classes"].items()]
        parts += ["", f"**Each object alone in the tray** (the isolated-grasp benchmark: {alone['poses']} rest poses "
                  f"from the test scenes, geometric planner, ground truth, physical executor): first pick held "
                  f"{_ci(alone, 'first_pick_success')} %, held within the robot's attempts {_ci(alone, 'held')} %.", "",
                  _table(["object", "poses", "picks", "first pick held", "held", "failed picks"], rows)]
    crowd = g.get("clutter") or {}
    if crowd.get("poses"):
        rows = [[name, c["poses"], _ci(c, "first_pick_success"),
                 ", ".join(f"{k} {v}" for k, v in c["failure_tally"].items() if v) or "–"]
                for name, c in crowd["classes"].items()]
        parts += ["", f"**Each free object picked once in its scene** (the in-clutter grasp benchmark: "
                  f"{crowd['poses']} objects of the test scenes with nothing on them, from the scene's initial "
                  f"state, ground truth, physical executor): held {_ci(crowd, 'first_pick_success')} %. An "
                  f"object too little in view for a pick counts as not held.", "",
                  _table(["object", "objects", "held", "failed picks"], rows)]
    classes = [[name, c["operations"], _ci(c, "success")] for name, c in g.get("per_class", {}).items()]
    if classes:
        parts += ["", "**Grasp success by the object under the mask**, in clutter (physical executor, every setting):",
                  "",
                  _table(["object", "operations", "grasp success"], classes)]
    families = [[name, c["operations"], _ci(c, "success"), c["retries"], _ci(c, "retry_success"),
                 c.get("touching", "–"), _ci(c, "touching_success")] for name, c in g.get("per_family", {}).items()]
    if families:
        parts += ["", "**Grasp success by grasp family**, in clutter (physical executor, every setting; a retry at "
                  "the same spot moves to another family):", "",
                  _table(["family", "operations", "grasp success", "retries", "retry success",
                          "touching neighbours", "their success"], families)]
    if r.images.get("strips"):
        strip = r.images["strips"][0]
        parts += ["", f"**An episode** (`{strip.stem}`)", "", _image(strip, r.reports, "episode frame strip")]
    return "\n".join(parts)


def plots_section(r: ReportInputs) -> str:
    parts = ["## Plots (`dvc plots show`, rendered offline)"]
    for p in r.plots:
        parts += ["", f"**{p.stem}**", "", _image(p, r.reports, p.stem)]
    return "\n".join(parts)


def render_markdown(r: ReportInputs) -> str:
    sections = [provenance_section(r), qa_section(r), predictions_section(r), comparison_section(r),
                vision_section(r), grasp_section(r), plots_section(r)]
    return "# AssemMate run report\n\n" + "\n\n".join(sections) + "\n"

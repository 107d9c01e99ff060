"""The ``assemmate`` command.

  assemmate validate PATH...     check assembly documents (files or directories)
  assemmate profile NAME         print the `-S` overrides of a profile for `dvc exp run`
  assemmate ask --graph G ...    answer questions about an assembly graph with the trained model
  assemmate handwritten FILE     (re-)answer the hand-written test set from the graphs
  assemmate promote [detector]   make the trained QA model (or detector) the base `init: base` fine-tunes
  assemmate plots [REV...] -o D  dvc.yaml's plots as PNG files, offline (revisions: `dvc plots diff`)
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
from pathlib import Path

import yaml

from pipeline.errors import AssemMateError, ConfigError, DocumentErrors
from pipeline.params import PARAMS_FILE, apply_overrides, validate_params

PROFILES_DIR = Path("profiles")


def cmd_validate(args: argparse.Namespace) -> int:
    from pipeline.graphs.document import parse_document
    from pipeline.graphs.flows import document_paths

    paths = document_paths(args.paths)
    if not paths:
        print("error: no documents found in " + ", ".join(args.paths), file=sys.stderr)
        return 1
    bad = 0
    for path in paths:
        try:
            doc = parse_document(path)
            graph = doc.to_graph()
        except DocumentErrors as e:
            bad += 1
            for err in e.errors:
                print(err, file=sys.stderr)
            continue
        if not args.quiet:
            print(f"{path}: ok ({doc.product}: {len(graph.steps())} steps, "
                  f"{len(graph.all_operations())} operations, {len(graph.triples)} triples)")
    if bad:
        print(f"{bad} of {len(paths)} documents have errors", file=sys.stderr)
    return 1 if bad else 0


def profile_overrides(name: str, directory: Path = PROFILES_DIR) -> dict[str, object]:
    """A profile's flat ``{"section.key": value}`` overrides of params.yaml."""
    path = directory / f"{name}.yaml"
    if not path.is_file():
        known = ", ".join(sorted(p.stem for p in directory.glob("*.yaml"))) or "none"
        raise ConfigError(f"no profile {name!r} in {directory}/ (known: {known})")
    data = yaml.safe_load(path.read_text(encoding="utf-8")) or {}
    if not isinstance(data, dict):
        raise ConfigError(f"{path}: must map 'section.key' to values")
    return data


def cmd_profile(args: argparse.Namespace) -> int:
    # Compact JSON is valid YAML with no spaces, so the flags survive $(...) word splitting.
    overrides = profile_overrides(args.name)
    params = yaml.safe_load(PARAMS_FILE.read_text(encoding="utf-8")) if PARAMS_FILE.is_file() else None
    if params is not None:
        # every key must exist in params.yaml, and the result must validate like params.yaml
        # (a cuda device is for the machine the profile runs on, not necessarily this one)
        validate_params(apply_overrides(params, overrides), f"{PARAMS_FILE} with profiles/{args.name}.yaml",
                        check_devices=False)
    flags = []
    for key, value in overrides.items():
        text = json.dumps(value, separators=(",", ":"), ensure_ascii=False)
        if any(c.isspace() for c in text):
            raise ConfigError(f"profile {args.name}: the value of {key} contains spaces, which $(...) would split; "
                              f"pass it by hand: -S '{key}={text}'")
        flags.append(f"-S {key}={text}")
    print(" ".join(flags))
    return 0


def default_model_dir() -> str:
    """The align stage's model directory: params.yaml's ``paths.qa_model`` (``models/qa``)."""
    from pipeline.params import load_params

    return load_params(PARAMS_FILE).paths.qa_model


def cmd_ask(args: argparse.Namespace) -> int:
    from pipeline.alignment.checkpoint import load_qa_model
    from pipeline.io import atomic_write_json
    from pipeline.metrics import accuracy, nlcs, weighted_jaccard
    from pipeline.qa.files import read_questions
    from pipeline.user_graph import load_user_graph

    if bool(args.questions) == bool(args.question):
        raise ConfigError("give either a question or --questions QA.json (with --out PRED.json)")
    if args.questions and not args.out:
        raise ConfigError("--questions needs --out PRED.json")
    if Path(args.graph).suffix.lower() == ".md":     # a process sheet, parsed as the ingest stage does
        from pipeline.graphs.document import parse_document

        try:
            graph, warnings = parse_document(args.graph).to_graph(), []
        except DocumentErrors as e:
            for err in e.errors:
                print(err, file=sys.stderr)
            return 1
    else:
        graph, warnings = load_user_graph(args.graph)   # a graph made elsewhere: quirks repaired, one line each
    for warning in warnings:
        print(f"warning: {warning}", file=sys.stderr)
    items = read_questions(args.questions) if args.questions else [{"input": args.question, "output": None}]
    engine = load_qa_model(args.model or default_model_dir(), args.device)
    engine.prepare(graph)
    predictions = []
    for item in items:
        answer = engine.answer(graph, item["input"])
        predictions.append({"input": item["input"], "prediction": answer.prediction, "output": item["output"],
                            "seconds": round(answer.seconds, 5)})
    if args.question:
        print(predictions[0]["prediction"])
        return 0
    atomic_write_json(args.out, predictions)
    gold = [p for p in predictions if p["output"] is not None]
    print(f"{len(predictions)} answers -> {args.out}")
    if gold:
        mean = lambda f: sum(f(p["prediction"], p["output"]) for p in gold) / len(gold)  # noqa: E731
        print(f"Acc {mean(accuracy):.4f}  nLCS {mean(nlcs):.4f}  wJaccard {mean(weighted_jaccard):.4f}  "
              f"({len(gold)} with gold answers; every question counts in all three)")
    return 0


def cmd_handwritten(args: argparse.Namespace) -> int:
    from pipeline.graphs.store import read_graphs
    from pipeline.io import atomic_write_json
    from pipeline.params import load_params
    from pipeline.qa.files import read_questions
    from pipeline.qa.handwritten import answer_questions

    params = load_params(PARAMS_FILE)
    path = Path(args.file)
    questions = read_questions(path)              # a JSON list of {"input", ...}: one line on a bad file
    graphs = {g.graph_id: g for g in read_graphs(args.graphs or params.paths.graphs)}
    records = answer_questions(questions, graphs, set(params.split.test_products), source=str(path))
    atomic_write_json(args.out or path, records)
    print(f"{len(records)} questions answered from the graphs -> {args.out or path}")
    return 0


def cmd_promote(args: argparse.Namespace) -> int:
    from pipeline.params import load_params

    params = load_params(PARAMS_FILE)
    if args.what == "qa":
        from pipeline.alignment.base import promote

        model, base, key = args.model or params.paths.qa_model, args.to or params.align.base.path, "align"
    else:
        from pipeline.vision.detector_base import promote_detector as promote

        model, base, key = args.model or params.paths.detector, args.to or params.detector.base.path, "detector"
    md5 = promote(model, base)
    print(f"{model} -> {base} (md5 {md5})")
    if not args.no_dvc:
        added = subprocess.run([sys.executable, "-m", "dvc", "add", base], capture_output=True, text=True)
        if added.returncode != 0:
            print(f"error: `dvc add {base}` failed: {(added.stderr or added.stdout).strip()}", file=sys.stderr)
            return 1
        print(f"tracked by {base}.dvc: `git add {base}.dvc {Path(base).parent}/.gitignore`, then `dvc push`")
    print(f"to fine-tune from it, set in params.yaml: {key}.init: base, {key}.base.md5: {md5}")
    return 0


def cmd_plots(args: argparse.Namespace) -> int:
    from pipeline.reporting.dvc_plots import render_dvc_plots

    rendered = render_dvc_plots(args.out, revisions=args.revisions or None)
    for plot in rendered:
        print(f"{plot.source} -> {plot.image}")
    print(f"{len(rendered)} plots -> {args.out}")
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="assemmate", description=__doc__.split("\n\n")[0],
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    p = sub.add_parser("validate", help="check assembly documents; exit 1 on any error",
                       description="Parse assembly process sheets (docs/document-format.md) and report every "
                                   "problem as FILE:LINE: message. Exits non-zero if any document has an error.")
    p.add_argument("paths", nargs="+", metavar="PATH", help="document files or directories of *.md documents")
    p.add_argument("-q", "--quiet", action="store_true", help="print errors only")
    p.set_defaults(func=cmd_validate)

    p = sub.add_parser("profile", help="print a profile's overrides as `dvc exp run` flags",
                       description="Print the -S overrides of profiles/NAME.yaml, e.g. "
                                   "`dvc exp run $(assemmate profile paper)` runs the paper-scale profile.")
    p.add_argument("name", help="profile name (a file profiles/NAME.yaml)")
    p.set_defaults(func=cmd_profile)

    p = sub.add_parser("ask", help="answer questions about a graph with the trained QA model",
                       description="Answer questions about an assembly graph (interchange JSON, DESIGN.md) with "
                                   "the trained model. One question as an argument prints its answer; "
                                   "--questions QA.json answers a list of {\"input\", \"output\"?} and writes "
                                   "[{\"input\", \"prediction\", \"output\", \"seconds\"}] to --out, printing "
                                   "Acc, nLCS and wJaccard when gold answers are given.")
    p.add_argument("question", nargs="?", help="one question to answer")
    p.add_argument("--graph", required=True, metavar="GRAPH.json|SHEET.md",
                   help="the graph (may be new: embedded inductively; a graph made elsewhere may have quirks: "
                        "each repaired or ignored one is a warning line on stderr, see docs/qa-model.md), or a "
                        "process sheet (docs/document-format.md), checked and turned into its graph as the "
                        "ingest stage does")
    p.add_argument("--questions", metavar="QA.json", help="a QA file of questions")
    p.add_argument("--out", metavar="PRED.json", help="where to write the predictions (with --questions)")
    p.add_argument("--model", default=None, metavar="DIR",
                   help="trained model directory (default: params.yaml's paths.qa_model, models/qa, from the "
                        "last `dvc repro`)")
    p.add_argument("--device", default=None, help="cpu or cuda (default: the device it was trained on)")
    p.set_defaults(func=cmd_ask)

    p = sub.add_parser("handwritten", help="answer the hand-written test set from the graphs",
                       description="Fill kind, answer_entities and output of each record of a hand-written "
                                   "question file ({\"input\", \"graph_id\", \"category\", \"anchor\", \"slots\"}, "
                                   "pipeline/qa/handwritten.py) from the graphs' facts; every record must ask "
                                   "about a held-out product (split.test_products). Rewrites FILE unless --out.")
    p.add_argument("file", metavar="FILE", help="the question file (params.yaml's paths.handwritten)")
    p.add_argument("--graphs", default=None, metavar="DIR",
                   help="graph directory (default: params.yaml's paths.graphs, from the ingest stage)")
    p.add_argument("--out", default=None, metavar="FILE", help="write here instead of over FILE")
    p.set_defaults(func=cmd_handwritten)

    p = sub.add_parser("promote", help="make the trained QA model (or detector) the base the next run fine-tunes",
                       description="Copy the trained QA model (paths.qa_model) to align.base.path, or the detector "
                                   "(paths.detector) to detector.base.path, track the copy with `dvc add` and print "
                                   "its md5 for align.base.md5 / detector.base.md5 (docs/add-a-product.md).")
    p.add_argument("what", nargs="?", choices=("qa", "detector"), default="qa", help="which model (default: qa)")
    p.add_argument("--model", default=None, metavar="DIR", help="the model directory (default: its paths key)")
    p.add_argument("--to", default=None, metavar="DIR", help="where the base goes (default: its base.path)")
    p.add_argument("--no-dvc", action="store_true", help="copy only; do not run `dvc add`")
    p.set_defaults(func=cmd_promote)

    p = sub.add_parser("plots", help="render dvc.yaml's plots (or several revisions' overlaid) to PNG, offline",
                       description="`dvc plots show` (no revision) or `dvc plots diff REV...` (each revision's curve "
                                   "overlaid; experiment names work, `workspace` is the working tree) rendered to PNG "
                                   "files with vl-convert: no browser, no network (DVC's HTML loads Vega from a CDN).")
    p.add_argument("revisions", nargs="*", metavar="REV", help="git revisions or experiment names to compare")
    p.add_argument("-o", "--out", required=True, metavar="DIR", help="where the PNG files go")
    p.set_defaults(func=cmd_plots)
    return parser


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return args.func(args)
    except AssemMateError as e:
        print(f"error: {e}", file=sys.stderr)
        return 1


if __name__ == "__main__":
    sys.exit(main())

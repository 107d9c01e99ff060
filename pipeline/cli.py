"""The ``assemmate`` command.

  assemmate validate PATH...     check assembly documents (files or directories)
  assemmate profile NAME         print the `-S` overrides of a profile for `dvc exp run`
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import yaml

from pipeline.config import PARAMS_FILE, apply_overrides
from pipeline.errors import AssemMateError, ConfigError, DocumentErrors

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
        apply_overrides(params, overrides)          # every key must exist in params.yaml
    flags = []
    for key, value in overrides.items():
        text = json.dumps(value, separators=(",", ":"), ensure_ascii=False)
        if any(c.isspace() for c in text):
            raise ConfigError(f"profile {args.name}: the value of {key} contains spaces, which $(...) would split; "
                              f"pass it by hand: -S '{key}={text}'")
        flags.append(f"-S {key}={text}")
    print(" ".join(flags))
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

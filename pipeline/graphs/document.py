"""Parser of assembly process sheets (``data/documents/<PRODUCT>.md``) into graphs.

The format is specified for process engineers in ``docs/document-format.md``. In short::

    # CV01S — Inline check valve DN 6            <- title (first line)
    Product: CV01S                               <- header fields (Product, Family required)
    Family: check valve
    ## Parts       | Part | Qty | Type | Notes |  <- declared parts  (Type: graspable, ...)
    ## Tools       | Tool | Type | Notes |        <- declared tools
    ## Workspaces  | Workspace | Notes |          <- declared workspaces
    ## Step 1 — Prepare the body                 <- steps, numbered 1..n; title = step detail
    free prose, cautions, other tables ...       <- for people (and text baselines); ignored
    | Op | Action | Object | To | Tool | Aux. part | At | Instruction |
    | 1.1 | place | Valve Body | Assembly Fixture | — | — | Workbench | Ports horizontal. |

Every problem found is reported with its file and line; :func:`parse_document` raises
:class:`~pipeline.errors.DocumentErrors` holding all of them, never anything else.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from pathlib import Path

from pipeline.errors import DocumentError, DocumentErrors, GraphError
from pipeline.graphs import schema
from pipeline.graphs.graph import GraphBuilder, KnowledgeGraph

NONE_MARKERS = {"", "-", "—", "–", "n/a", "none", "/"}
LIST_SEPARATOR = ";"
NAME_PATTERN = re.compile(r"^[A-Za-z0-9][A-Za-z0-9 .\-/+()×Ø°]*$")
STEP_HEADING = re.compile(r"^##\s+Step\b\s*(?P<rest>.*)$", re.IGNORECASE)
STEP_NUMBER = re.compile(r"^(?P<num>\d+)\s*(?:[—–:\-.]\s*(?P<title>.*))?$")
OP_NUMBER = re.compile(r"^(?P<step>\d+)\.(?P<op>\d+)$")
CROSS_REFERENCE = re.compile(r"\bsee\s+steps?\s+(\d+)", re.IGNORECASE)
HEADER_FIELD = re.compile(r"^(?P<key>[A-Za-z][A-Za-z ]*):\s*(?P<value>.*)$")

# Operation-table columns: canonical name -> accepted header spellings (case-insensitive).
OP_COLUMNS = {
    "op": ("op", "op.", "no.", "#"),
    "action": ("action",),
    "object": ("object",),
    "to": ("to", "destination"),
    "tool": ("tool", "tools"),
    "aux": ("aux. part", "aux part", "auxiliary part", "aux. parts"),
    "at": ("at", "station", "workspace"),
    "instruction": ("instruction", "instructions", "detail"),
}
REQUIRED_OP_COLUMNS = ("op", "action", "object")


@dataclass
class Operation:
    step: int
    number: int
    action: str
    objects: list[str]
    to: list[str]
    tools: list[str]
    aux_parts: list[str]
    at: list[str]
    instruction: str
    line: int


@dataclass
class Step:
    number: int
    title: str
    line: int
    operations: list[Operation] = field(default_factory=list)


@dataclass
class AssemblyDocument:
    """A parsed process sheet. Names are as declared (with spaces), ids via :mod:`schema`."""

    path: str
    product: str
    title: str
    family: str
    fields: dict[str, str]
    parts: dict[str, str]       # name -> object type
    tools: dict[str, str]       # name -> object type
    workspaces: list[str]
    steps: list[Step]
    _graph: KnowledgeGraph | None = field(default=None, repr=False, compare=False)

    def to_graph(self) -> KnowledgeGraph:
        """The document as a knowledge graph (every relation of the schema); built once."""
        if self._graph is None:
            self._graph = self._build_graph()
        return self._graph

    def _build_graph(self) -> KnowledgeGraph:
        kinds = {**{n: "part" for n in self.parts}, **{n: "tool" for n in self.tools},
                 **{n: "workspace" for n in self.workspaces}}
        builder = GraphBuilder(self.product, {schema.name_to_id(n): t for n, t in {**self.parts, **self.tools}.items()})
        for step in self.steps:
            sid = builder.add_step(schema.detail_id(step.title) or None, number=step.number)
            for op in step.operations:
                attributes = [("hasaction", op.action, "action")]
                for relation, names in (("acts_on", op.objects), ("acts_to", op.to), ("uses_tool", op.tools),
                                        ("uses_part", op.aux_parts), ("at", op.at)):
                    attributes += [(relation, schema.name_to_id(n), kinds[n]) for n in names]
                if op.instruction:
                    attributes.append(("hasdetail", schema.detail_id(op.instruction), "detail"))
                builder.add_operation(sid, attributes, number=op.number)
        return builder.build()


def parse_document(path: str | Path) -> AssemblyDocument:
    """Read and parse one document; raise :class:`DocumentErrors` listing every problem."""
    path = Path(path)
    try:
        data = path.read_bytes()
    except OSError as e:
        raise DocumentErrors([DocumentError(path, 0, f"cannot read file: {e.strerror}")]) from None
    return parse_bytes(data, str(path))


def parse_bytes(data: bytes, path: str = "<document>") -> AssemblyDocument:
    if not data.strip():
        raise DocumentErrors([DocumentError(path, 0, "file is empty")])
    try:
        text = data.decode("utf-8-sig")
    except UnicodeDecodeError as e:
        line = data[: e.start].count(b"\n") + 1
        col = e.start - (data.rfind(b"\n", 0, e.start) + 1) + 1
        raise DocumentErrors([DocumentError(
            path, line, f"not valid UTF-8: byte 0x{data[e.start]:02x} at column {col} "
                        "(save the file as UTF-8)")]) from None
    return _Parser(text, path).parse()


class _Parser:
    """Line-oriented parser; collects errors instead of stopping at the first."""

    def __init__(self, text: str, path: str):
        self.lines = text.splitlines()
        self.path = path
        self.errors: list[DocumentError] = []

    def error(self, line: int, message: str) -> None:
        self.errors.append(DocumentError(self.path, line, message))

    # ---- structure ------------------------------------------------------------------
    def parse(self) -> AssemblyDocument:
        title, title_line = "", 0
        fields: dict[str, tuple[str, int]] = {}
        sections: list[tuple[str, int, list[tuple[int, str]]]] = []  # (heading, line, body)
        for no, raw in enumerate(self.lines, start=1):
            line = raw.strip()
            if "\x00" in raw:
                self.error(no, "contains a NUL character")
                continue
            if line.startswith("## "):
                sections.append((line, no, []))
            elif line.startswith("# ") and not title and not sections:
                title, title_line = line[2:].strip(), no
            elif sections:
                sections[-1][2].append((no, raw))
            elif line and not title and title_line == 0 and not HEADER_FIELD.match(line):
                self.error(no, "the document must start with a title line '# <PRODUCT> — <name>'")
                title_line = -1   # reported once; header fields below are still read
            elif (m := HEADER_FIELD.match(line)):
                key = m["key"].strip().lower()
                if key in fields:
                    self.error(no, f"header field '{m['key'].strip()}' given twice (first at line {fields[key][1]})")
                fields[key] = (m["value"].strip(), no)
        if not title and title_line == 0:
            self.error(1, "the document must start with a title line '# <PRODUCT> — <name>'")

        product = self._product(fields)
        family = fields.get("family", ("", 0))[0]
        if not family:
            self.error(fields.get("family", ("", 1))[1] or 1, "missing header field 'Family: <product family>'")

        parts: dict[str, str] = {}
        tools: dict[str, str] = {}
        workspaces: list[str] = []
        steps: list[Step] = []
        declared_at: dict[str, int] = {}
        seen_sections: dict[str, int] = {}
        for heading, line_no, body in sections:
            name = heading[3:].strip()
            key = name.lower()
            if STEP_HEADING.match(heading):
                step = self._step(heading, line_no, body, steps)
                if step:
                    steps.append(step)
                continue
            if key in ("parts", "tools", "workspaces"):
                if key in seen_sections:
                    self.error(line_no, f"section '## {name}' appears twice (first at line {seen_sections[key]})")
                seen_sections[key] = line_no
                for row_no, row in self._table(body, line_no, key):
                    self._declare(key, row, row_no, parts, tools, workspaces, declared_at)
        if not steps and not any(STEP_HEADING.match(h) for h, _, _ in sections):
            self.error(0, "the document has no '## Step <n> — <title>' sections")
        self._check_step_numbers(steps)
        resolver = _Resolver(parts, tools, workspaces)
        for step in steps:
            for op in step.operations:
                self._resolve(op, resolver)
        self._check_cross_references(steps)
        if self.errors:
            raise DocumentErrors(self.errors)
        doc = AssemblyDocument(self.path, product, title, family, {k: v for k, (v, _) in fields.items()},
                               parts, tools, workspaces, steps)
        try:
            doc.to_graph()
        except GraphError as e:  # e.g. a detail text equal to a part name
            raise DocumentErrors(
                [DocumentError(self.path, 0, f"the document does not form a valid graph: {e}")]) from None
        return doc

    def _product(self, fields: dict[str, tuple[str, int]]) -> str:
        if "product" not in fields:
            self.error(1, "missing header field 'Product: <PRODUCT ID>'")
            return "UNKNOWN"
        value, no = fields["product"]
        if not schema.PRODUCT_ID.match(value):
            self.error(no, f"product id {value!r} must be upper-case letters, digits and underscores "
                           "starting with a letter, e.g. CV01S or HTRV16M_B0A")
        stem = Path(self.path).stem
        if self.path != "<document>" and stem != value:
            self.error(no, f"product id {value!r} does not match the file name {Path(self.path).name!r}")
        return value

    # ---- tables -------------------------------------------------------------------
    def _table(self, body: list[tuple[int, str]], heading_line: int, what: str) -> list[tuple[int, dict[str, str]]]:
        """The first Markdown table in ``body`` as (line, {lower-case header: cell}) rows."""
        rows = [(no, raw.strip()) for no, raw in body if raw.strip().startswith("|")]
        if len(rows) < 2:
            self.error(heading_line, f"section '{what}' needs a table with a header row")
            return []
        header = [h.lower() for h in _cells(rows[0][1])]
        out = []
        for no, row in rows[1:]:
            cells = _cells(row)
            if all(set(c) <= set("-: ") for c in cells):
                continue  # the |---|---| separator
            if len(cells) != len(header):
                self.error(no, f"table row has {len(cells)} cells but the header has {len(header)}")
                continue
            out.append((no, dict(zip(header, cells))))
        return out

    def _declare(self, kind: str, row: dict[str, str], no: int, parts: dict[str, str], tools: dict[str, str],
                 workspaces: list[str], declared_at: dict[str, int]) -> None:
        column = {"parts": "part", "tools": "tool", "workspaces": "workspace"}[kind]
        if column not in row:
            self.error(no, f"the {kind} table needs a '{column.title()}' column")
            return
        name = " ".join(row[column].split())
        if not self._check_name(name, no, column):
            return
        key = name.casefold()
        if key in declared_at:
            self.error(no, f"duplicate {column} {name!r} (already declared at line {declared_at[key]})")
            return
        declared_at[key] = no
        if kind == "workspaces":
            workspaces.append(name)
            return
        otype = schema.name_to_id(row.get("type", "")).lower().replace("-", "_")
        if otype not in schema.OBJECT_TYPES:
            self.error(no, f"{column} {name!r} has type {row.get('type', '')!r}; "
                           f"use one of: {', '.join(schema.OBJECT_TYPES)}")
            return
        (parts if kind == "parts" else tools)[name] = otype

    def _check_name(self, name: str, no: int, what: str) -> bool:
        if not name or name.lower() in NONE_MARKERS:
            self.error(no, f"empty {what} name")
            return False
        if not NAME_PATTERN.match(name):
            self.error(no, f"{what} name {name!r} may only use letters, digits, spaces and . - / + ( ) × Ø °")
            return False
        if schema.parse_step_id(schema.name_to_id(name)) or schema.parse_operation_id(schema.name_to_id(name)):
            self.error(no, f"{what} name {name!r} looks like a step or operation id")
            return False
        if schema.name_to_id(name) in schema.RELATIONS:  # names and relations share one token dictionary
            self.error(no, f"{what} name {name!r} is a relation name; choose another")
            return False
        return True

    # ---- steps --------------------------------------------------------------------
    def _step(self, heading: str, line_no: int, body: list[tuple[int, str]], steps: list[Step]) -> Step | None:
        rest = STEP_HEADING.match(heading)["rest"].strip()
        m = STEP_NUMBER.match(rest)
        if not m:
            self.error(line_no, f"step heading {heading!r} has no step number; write '## Step <n> — <title>'")
            return None
        step = Step(int(m["num"]), (m["title"] or "").strip(), line_no)
        if not step.title:
            self.error(line_no, f"step {step.number} has no title; write '## Step {step.number} — <title>'")
        table_rows = [(no, raw.strip()) for no, raw in body if raw.strip().startswith("|")]
        # A step may hold several tables (e.g. torque values); the operation table is the one
        # whose header names Op, Action and Object.
        op_table: list[tuple[int, str]] = []
        for no, row in table_rows:
            cells = [c.lower() for c in _cells(row)]
            if not op_table and _column_map(cells) is not None:
                op_table = [(no, row)]
            elif op_table and op_table[-1][0] == no - 1:
                op_table.append((no, row))
        if not op_table:
            self.error(line_no, f"step {step.number} has no operation table "
                                "(| Op | Action | Object | To | Tool | Aux. part | At | Instruction |)")
            return step
        header = [c.lower() for c in _cells(op_table[0][1])]
        columns = _column_map(header)
        ops_seen: dict[int, int] = {}
        numbers: list[int] = []   # every well-formed op number, valid row or not (no cascades)
        for no, row in op_table[1:]:
            cells = _cells(row)
            if all(set(c) <= set("-: ") for c in cells):
                continue
            if len(cells) != len(header):
                self.error(no, f"operation row has {len(cells)} cells but the header has {len(header)}")
                continue
            values = {canon: cells[idx] for canon, idx in columns.items()}
            m = OP_NUMBER.match(values["op"].strip())
            if not m:
                self.error(no, f"operation number {values['op']!r} must be '<step>.<operation>', e.g. {step.number}.1")
                continue
            if int(m["step"]) != step.number:
                self.error(no, f"operation {values['op']} is listed under step {step.number}")
                continue
            number = int(m["op"])
            if number in ops_seen:
                self.error(no, f"duplicate operation {step.number}.{number} (first at line {ops_seen[number]})")
                continue
            ops_seen[number] = no
            numbers.append(number)
            op = self._operation(values, number, no, step)
            if op is not None:
                step.operations.append(op)
        if not numbers and not any(e.line in {no for no, _ in op_table} for e in self.errors):
            self.error(line_no, f"step {step.number} has no operations")
        if numbers and numbers != list(range(1, len(numbers) + 1)):
            self.error(ops_seen[numbers[0]],
                       f"operations of step {step.number} must be numbered {step.number}.1, {step.number}.2, ... "
                       f"in order; found {', '.join(f'{step.number}.{n}' for n in numbers)}")
        return step

    def _operation(self, values: dict[str, str], number: int, no: int, step: Step) -> Operation | None:
        action = values["action"].strip().lower()
        if not action or action in NONE_MARKERS:
            self.error(no, f"operation {values['op']} has no action")
            return None
        if action not in schema.ACTIONS:
            self.error(no, f"operation {values['op']}: unknown action {values['action'].strip()!r} "
                           f"(known actions: {', '.join(schema.ACTIONS)})")
            return None

        def names(key: str) -> list[str]:
            cell = values.get(key, "")
            return [" ".join(n.split()) for n in cell.split(LIST_SEPARATOR)
                    if n.strip() and n.strip().lower() not in NONE_MARKERS]

        op = Operation(step.number, number, action, names("object"), names("to"), names("tool"),
                       names("aux"), names("at"), values.get("instruction", "").strip(), no)
        if not op.objects:
            self.error(no, f"operation {values['op']} has no object (the Object column names what the action works on)")
            return None
        if op.instruction and not schema.detail_id(op.instruction):
            op.instruction = ""
        return op

    def _check_step_numbers(self, steps: list[Step]) -> None:
        seen: dict[int, int] = {}
        for step in steps:
            if step.number in seen:
                self.error(step.line, f"duplicate step {step.number} (first at line {seen[step.number]})")
            seen.setdefault(step.number, step.line)
        numbers = [s.number for s in steps]
        if numbers and sorted(set(numbers)) == sorted(numbers) and numbers != list(range(1, len(numbers) + 1)):
            self.error(steps[0].line, f"steps must be numbered 1, 2, 3, ... in order; found {numbers}")

    def _resolve(self, op: Operation, resolver: "_Resolver") -> None:
        label = f"operation {op.step}.{op.number}"
        slots = (("objects", ("part", "tool")), ("to", ("part", "workspace")), ("tools", ("tool",)),
                 ("aux_parts", ("part",)), ("at", ("workspace",)))
        for attr, kinds in slots:
            resolved = []
            for name in getattr(op, attr):
                canonical = resolver.find(name, kinds)
                if canonical is None:
                    other = resolver.find(name, ("part", "tool", "workspace"))
                    hint = (f"it is declared as a {resolver.kind_of(other)}" if other
                            else f"declare it under ## {kinds[0].title()}s")
                    self.error(op.line, f"{label}: unknown {' or '.join(kinds)} {name!r} ({hint})")
                else:
                    resolved.append(canonical)
            setattr(op, attr, resolved)

    def _check_cross_references(self, steps: list[Step]) -> None:
        count = max((s.number for s in steps), default=0)
        for no, raw in enumerate(self.lines, start=1):
            for ref in CROSS_REFERENCE.findall(raw):
                if not 1 <= int(ref) <= count:
                    self.error(no, f"reference to step {ref}, but the document has {count} steps")


class _Resolver:
    """Case- and space-insensitive lookup of declared names."""

    def __init__(self, parts: dict[str, str], tools: dict[str, str], workspaces: list[str]):
        self.by_key: dict[str, tuple[str, str]] = {}
        for kind, names in (("part", parts), ("tool", tools), ("workspace", workspaces)):
            for name in names:
                self.by_key[name.casefold()] = (name, kind)

    def find(self, name: str, kinds: tuple[str, ...]) -> str | None:
        hit = self.by_key.get(" ".join(name.split()).casefold())
        return hit[0] if hit and hit[1] in kinds else None

    def kind_of(self, name: str) -> str:
        return self.by_key[name.casefold()][1]


def _cells(row: str) -> list[str]:
    row = row.strip()
    if row.startswith("|"):
        row = row[1:]
    if row.endswith("|"):
        row = row[:-1]
    return [c.strip() for c in row.split("|")]


def _column_map(header: list[str]) -> dict[str, int] | None:
    """Canonical operation column -> index, or None if this is not an operation table."""
    found: dict[str, int] = {}
    for idx, h in enumerate(header):
        for canon, spellings in OP_COLUMNS.items():
            if h in spellings and canon not in found:
                found[canon] = idx
    if all(c in found for c in REQUIRED_OP_COLUMNS):
        return found
    return None

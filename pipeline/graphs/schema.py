"""The knowledge-graph schema of DESIGN.md: entity types, relations, ids, vocabularies.

Entity ids (the contract shared with the published AssemMate data):
  product    ``CV01S``
  step       ``CV01S_Step3``
  operation  ``CV01S_Operation3_2``  (2nd operation of step 3)
  others     their name with spaces as underscores: ``Spring_Seat``, ``Workbench``, ``place``
"""

from __future__ import annotations

import re
import unicodedata

ENTITY_TYPES = ("product", "step", "operation", "part", "tool", "workspace", "action", "type", "detail")

# relation -> (allowed head types, allowed tail types)
RELATIONS: dict[str, tuple[frozenset[str], frozenset[str]]] = {
    "has_step": (frozenset({"product"}), frozenset({"step"})),
    "has_operation": (frozenset({"step"}), frozenset({"operation"})),
    "next": (frozenset({"step", "operation"}), frozenset({"step", "operation"})),
    "hasaction": (frozenset({"operation"}), frozenset({"action"})),
    "acts_on": (frozenset({"operation"}), frozenset({"part", "tool"})),
    "acts_to": (frozenset({"operation"}), frozenset({"part", "workspace"})),
    "uses_tool": (frozenset({"operation"}), frozenset({"tool"})),
    "uses_part": (frozenset({"operation"}), frozenset({"part"})),
    "at": (frozenset({"operation"}), frozenset({"workspace"})),
    "hastype": (frozenset({"part", "tool"}), frozenset({"type"})),
    "hasdetail": (frozenset({"step", "operation"}), frozenset({"detail"})),
}

# The actions a work instruction may use. A document naming another action is rejected so
# that a typo ("tigthen") cannot silently become a new action entity.
ACTIONS = (
    "place", "insert", "push", "press", "tighten", "loosen", "screw", "apply", "heat", "cool",
    "fit", "align", "lubricate", "clean", "inspect", "hold", "turn", "adjust", "seal",
    "mount", "remove", "test", "mark", "pack",
)

# Object types of parts and tools (the ``hastype`` tails).
OBJECT_TYPES = ("graspable", "non_graspable", "consumable")

PRODUCT_ID = re.compile(r"^[A-Z][A-Z0-9]*(?:_[A-Z0-9]+)*$")
STEP_ID = re.compile(r"^(?P<product>.+)_Step(?P<step>\d+)$")
OPERATION_ID = re.compile(r"^(?P<product>.+)_Operation(?P<step>\d+)_(?P<op>\d+)$")


def step_id(product: str, step: int) -> str:
    return f"{product}_Step{step}"


def operation_id(product: str, step: int, op: int) -> str:
    return f"{product}_Operation{step}_{op}"


def parse_step_id(entity: str) -> tuple[str, int] | None:
    """``CV01S_Step3`` -> ("CV01S", 3); None for anything else."""
    m = STEP_ID.match(entity)
    return (m["product"], int(m["step"])) if m else None


def parse_operation_id(entity: str) -> tuple[str, int, int] | None:
    """``CV01S_Operation3_2`` -> ("CV01S", 3, 2); None for anything else."""
    m = OPERATION_ID.match(entity)
    return (m["product"], int(m["step"]), int(m["op"])) if m else None


def name_to_id(name: str) -> str:
    """A human name as an entity id: collapse white space, spaces to underscores.

    ``"Spring Seat"`` -> ``"Spring_Seat"``; ``" O-Ring  12x2 "`` -> ``"O-Ring_12x2"``.
    """
    return "_".join(unicodedata.normalize("NFC", name).split())


def id_to_name(entity: str) -> str:
    """The inverse of :func:`name_to_id` for display and text encoders."""
    return entity.replace("_", " ")


_DETAIL_DROP = re.compile(r"[^\w\s\-./°±Ø×]|\.(?!\w)", re.UNICODE)


def detail_id(text: str) -> str:
    """A free-text instruction as a ``detail`` entity id (DESIGN.md: "normalised").

    Punctuation other than ``- . / ° ± Ø ×`` (which carry meaning in specifications such as
    "M6", "Ø 6.35", "25 ± 2 N·m") is dropped, as is a full stop not followed by a letter or
    digit; white space collapses to single underscores. Case is kept.
    """
    text = unicodedata.normalize("NFC", text)
    text = _DETAIL_DROP.sub(" ", text)
    return name_to_id(text)

"""How a question names an entity: by its id, or in words.

  step        ``CV01S_Step3`` | "step 3 of the CV01S" | "the third step of CV01S" |
              "CV01S step 3" ...
  operation   ``CV01S_Operation3_2`` | "the second operation of step 3 of the CV01S" |
              "operation 3.2 of CV01S" | "op 3.2 of the CV01S" | "step 3, operation 2 of the CV01S" ...
  part/tool   ``Spring_Seat`` | "the spring seat" | "the Spring Seat" | "spring seat"
  product     ``CV01S`` | "the CV01S" | "product CV01S" | "cv01s"

Word forms are the phrasings an entity linker must understand (issue: alignment).
"""

from __future__ import annotations

import random

from pipeline.graphs import schema

STYLES = ("id", "words")

ORDINALS = ("zeroth", "first", "second", "third", "fourth", "fifth", "sixth", "seventh", "eighth",
            "ninth", "tenth", "eleventh", "twelfth", "thirteenth", "fourteenth", "fifteenth")


def ordinal(n: int) -> str:
    """``3`` -> "third"; past the words, "16th", "21st", "22nd", "23rd"."""
    if 0 <= n < len(ORDINALS):
        return ORDINALS[n]
    suffix = "th" if 10 <= n % 100 <= 20 else {1: "st", 2: "nd", 3: "rd"}.get(n % 10, "th")
    return f"{n}{suffix}"


def word_forms(entity: str, entity_type: str) -> list[str]:
    """Every word form of ``entity`` (empty for types that are only named by id)."""
    if entity_type == "step" and (parsed := schema.parse_step_id(entity)):
        p, i = parsed
        return [f"step {i} of the {p}", f"step {i} of {p}", f"the {ordinal(i)} step of {p}",
                f"the {ordinal(i)} step of the {p}", f"{p} step {i}", f"step {i} on the {p}"]
    if entity_type == "operation" and (parsed := schema.parse_operation_id(entity)):
        p, i, j = parsed
        return [f"the {ordinal(j)} operation of step {i} of the {p}", f"operation {i}.{j} of {p}",
                f"operation {j} of step {i} of the {p}", f"the {ordinal(j)} operation in step {i} of {p}",
                f"op {i}.{j} of the {p}", f"step {i}, operation {j} of the {p}", f"{p} op {i}.{j}"]
    if entity_type in ("part", "tool", "workspace"):
        name = schema.id_to_name(entity)
        return [f"the {name.lower()}", f"the {name}", name.lower()]
    if entity_type == "product":
        return [f"the {entity}", f"product {entity}", entity.lower()]
    return []


def render(entity: str, entity_type: str, style: str, rng: random.Random) -> str:
    """The mention of ``entity`` in ``style`` (falls back to the id when no word form exists)."""
    forms = word_forms(entity, entity_type) if style == "words" else []
    return rng.choice(forms) if forms else entity

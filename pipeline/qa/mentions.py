"""How a question names an entity: by its id, or in words.

  step        ``CV01S_Step3`` | "step 3 of the CV01S" | "the third step of CV01S" |
              "CV01S step 3" | "step three of the cv01s" | "the 3rd step of the CV01S" ...
  operation   ``CV01S_Operation3_2`` | "the second operation of step 3 of the CV01S" |
              "operation 3.2 of CV01S" | "op 3.2 of the CV01S" | "step 3, operation 2 of the CV01S" |
              "CV01S 3.2" | "3.2 on the CV01S" | "CV01S step 3 op 2" | "CV01S step 3, second operation" ...
  part/tool   ``Spring_Seat`` | "the spring seat" | "the Spring Seat" | "spring seat" |
              "the spring seat of the CV01S" | "the CV01S spring seat" (the product as context)
  product     ``CV01S`` | "the CV01S" | "product CV01S" | "cv01s" | "HTRV16M B0A"

A product is written as its id, in lower case, or with spaces for its underscores, the
way people type it. Word forms are the phrasings the entity linker
(:mod:`pipeline.alignment.linking`) understands; a test links every one of them.
"""

from __future__ import annotations

import random

from pipeline.graphs import schema

STYLES = ("id", "words")

ORDINALS = ("zeroth", "first", "second", "third", "fourth", "fifth", "sixth", "seventh", "eighth",
            "ninth", "tenth", "eleventh", "twelfth", "thirteenth", "fourteenth", "fifteenth")


CARDINALS = ("zero", "one", "two", "three", "four", "five", "six", "seven", "eight", "nine", "ten",
             "eleven", "twelve", "thirteen", "fourteen", "fifteen")


def numbered(n: int) -> str:
    """``3`` -> "3rd" (the digit ordinal)."""
    suffix = "th" if 10 <= n % 100 <= 20 else {1: "st", 2: "nd", 3: "rd"}.get(n % 10, "th")
    return f"{n}{suffix}"


def ordinal(n: int) -> str:
    """``3`` -> "third"; past the words, "16th", "21st", "22nd", "23rd"."""
    return ORDINALS[n] if 0 <= n < len(ORDINALS) else numbered(n)


def product_spellings(product: str) -> list[str]:
    """``HTRV16M_B0A`` -> the id, "htrv16m_b0a", "HTRV16M B0A" (distinct ones only)."""
    return list(dict.fromkeys([product, product.lower(), product.replace("_", " ")]))


def _step_forms(p: str, i: int) -> list[str]:
    forms = [f"step {i} of the {p}", f"step {i} of {p}", f"the {ordinal(i)} step of {p}",
             f"the {ordinal(i)} step of the {p}", f"{p} step {i}", f"step {i} on the {p}"]
    for q in product_spellings(p)[1:]:
        forms += [f"{q} step {i}", f"step {i} of the {q}"]
    if i < len(CARDINALS):
        forms.append(f"step {CARDINALS[i]} of the {p}")
    return forms + [f"the {numbered(i)} step of the {p}"]


def _operation_forms(p: str, i: int, j: int) -> list[str]:
    forms = [f"the {ordinal(j)} operation of step {i} of the {p}", f"operation {i}.{j} of {p}",
             f"operation {j} of step {i} of the {p}", f"the {ordinal(j)} operation in step {i} of {p}",
             f"op {i}.{j} of the {p}", f"step {i}, operation {j} of the {p}", f"{p} op {i}.{j}",
             f"{p} {i}.{j}", f"{i}.{j} on the {p}", f"{p} step {i} op {j}", f"{p} step {i}, {ordinal(j)} operation",
             f"the {ordinal(j)} op of step {i} on the {p}", f"operation {j} in step {i} on the {p}"]
    for q in product_spellings(p)[1:]:
        forms += [f"op {i}.{j} on the {q}", f"{q} step {i} op {j}"]
    return forms


def word_forms(entity: str, entity_type: str, product: str | None = None) -> list[str]:
    """Every word form of ``entity`` (empty for types that are only named by id).

    ``product`` (the graph's) adds forms that name a part, tool or workspace in its
    product's context ("the spring seat of the CV01S").
    """
    if entity_type == "step" and (parsed := schema.parse_step_id(entity)):
        return _step_forms(*parsed)
    if entity_type == "operation" and (parsed := schema.parse_operation_id(entity)):
        return _operation_forms(*parsed)
    if entity_type in ("part", "tool", "workspace"):
        name = schema.id_to_name(entity)
        forms = [f"the {name.lower()}", f"the {name}", name.lower()]
        if product is not None:
            forms += [f"the {name.lower()} of the {product}", f"the {product} {name.lower()}",
                      f"the {name.lower()} on the {product.lower()}"]
        return forms
    if entity_type == "product":
        return [f"the {entity}", f"product {entity}"] + product_spellings(entity)[1:]
    return []


def render(entity: str, entity_type: str, style: str, rng: random.Random, product: str | None = None) -> str:
    """The mention of ``entity`` in ``style`` (falls back to the id when no word form exists)."""
    forms = word_forms(entity, entity_type, product) if style == "words" else []
    return rng.choice(forms) if forms else entity

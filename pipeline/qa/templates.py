"""Question templates in two registers, at least 8 per category in each.

``{x}`` is the anchor's mention (an id or words, see :mod:`pipeline.qa.mentions`); other
fields come from :func:`pipeline.qa.synthesis.template_fields` (a fact's slots; an
operation's ``{action}`` and ``{acted}`` in everyday verbs, its ``{object}`` and ``{tool}``;
a note's ``{topic}``), and a template is only used for facts that have its fields.
Template ids are ``<category>/<index>`` over a category's formal templates (below) followed
by its shop-floor ones (:data:`pipeline.qa.shop_floor.SHOP_FLOOR`, short informal questions
as fitters type them).
A seeded share of each category's templates *in each register* is held out of training
(:func:`split_templates`), so test phrasing is partly unseen in both registers and the two
are scored apart (``register`` on every record).
"""

from __future__ import annotations

import math
import random

from pipeline.qa.facts import CATEGORIES
from pipeline.qa.shop_floor import SHOP_FLOOR

REGISTERS = ("formal", "shop_floor")

FORMAL: dict[str, tuple[str, ...]] = {
    "action": (
        "What action is performed in {x}?",
        "Which action does {x} carry out?",
        "What is the action of {x}?",
        "What does the worker do in {x}?",
        "Name the action taken in {x}.",
        "Which assembly action belongs to {x}?",
        "In {x}, what action is applied?",
        "What kind of action is {x}?",
        "Tell me what is done in {x}.",
        "What is done with {object} in {x}?",
    ),
    "acts_on": (
        "What does {x} act on?",
        "Which object is handled in {x}?",
        "What object does {x} work on?",
        "Which part or tool is moved in {x}?",
        "On what does {x} act?",
        "What is the object of {x}?",
        "Name the item that {x} acts upon.",
        "In {x}, which object is worked on?",
        "Which object is {acted} in {x}?",
        "What gets {acted} in {x}?",
        "Name the part or tool that is {acted} during {x}.",
        "In {x}, what is {acted} with {tool}?",
        "Which object does {tool} work on in {x}?",
    ),
    "acts_to": (
        "What does {x} act to?",
        "Where is the object of {x} put?",
        "What is the destination of {x}?",
        "Into or onto what does {x} bring its object?",
        "Which target receives the object in {x}?",
        "Name the destination of the object handled in {x}.",
        "In {x}, where does the object end up?",
        "What does the object of {x} go to?",
        "In {x}, onto or into which part is {object} {acted}?",
        "Which part receives {object} in {x}?",
        "To what is {object} brought in {x}?",
    ),
    "tool": (
        "What tool is used in {x}?",
        "Which tool does {x} require?",
        "Name the tool needed for {x}.",
        "Which tool is used during {x}?",
        "What tool should the worker pick up for {x}?",
        "With which tool is {x} done?",
        "For {x}, which tool is needed?",
        "What is the tool of {x}?",
        "Which tool is used to {action} in {x}?",
        "To {action} in {x}, which tool is needed?",
        "Which tool is used on {object} in {x}?",
        "With which tool is {object} {acted} in {x}?",
    ),
    "part_used": (
        "Which auxiliary part is used in {x}?",
        "What part does {x} use?",
        "Name the auxiliary part needed for {x}.",
        "What extra material or part goes into {x}?",
        "Which part is used up or used in {x}?",
        "In {x}, which auxiliary part is needed?",
        "What does {x} use besides its object?",
        "Which consumable or helper part belongs to {x}?",
    ),
    "where": (
        "Where is {x} performed?",
        "At which workspace does {x} take place?",
        "Where does {x} happen?",
        "Which station is {x} done at?",
        "Name the workspace of {x}.",
        "In which place is {x} carried out?",
        "Where should {x} be done?",
        "What is the location of {x}?",
        "At which workspace is {object} {acted} in {x}?",
    ),
    "type": (
        "What type is {x}?",
        "What is the type of {x}?",
        "Which type does {x} have?",
        "How is {x} classified?",
        "Is {x} graspable, non-graspable or consumable?",
        "Name the object type of {x}.",
        "What kind of object is {x}?",
        "Which object class does {x} belong to?",
    ),
    "detail": (
        "What is the detail of {x}?",
        "What instruction is given for {x}?",
        "Describe {x}.",
        "What does the work instruction say for {x}?",
        "Give the detailed instruction of {x}.",
        "What are the details of {x}?",
        "Which note belongs to {x}?",
        "How should {x} be done according to the sheet?",
        "Is there a note for {x}?",
        "What written instruction comes with {x}?",
        "What is {x} about?",
        "Which {topic} does the sheet specify for {x}?",
        "What {topic} is given for {x}?",
    ),
    "next_step": (
        "What is the next step after {x}?",
        "Which step follows {x}?",
        "What comes after {x}?",
        "Which step is done right after {x}?",
        "Name the step that follows {x}.",
        "After {x}, which step is next?",
        "What step succeeds {x}?",
        "Once {x} is finished, what is the next step?",
    ),
    "next_operation": (
        "What is the next operation after {x}?",
        "Which operation follows {x}?",
        "What operation comes after {x}?",
        "Which operation is done right after {x}?",
        "Name the operation that follows {x}.",
        "After {x}, which operation is next?",
        "What operation succeeds {x}?",
        "Once {x} is done, what is the next operation?",
    ),
    "operations_of_step": (
        "Which operations are included in {x}?",
        "What operations does {x} consist of?",
        "List the operations of {x}.",
        "Name all operations in {x}, in order.",
        "What are the operations of {x}?",
        "Which operations make up {x}?",
        "Give the operations carried out in {x}.",
        "In order, which operations belong to {x}?",
    ),
    "steps_of_product": (
        "What are the steps of {x}?",
        "Which steps does the assembly of {x} have?",
        "List the assembly steps of {x}.",
        "Name all steps of {x} in order.",
        "Which steps make up the assembly of {x}?",
        "Give the steps needed to assemble {x}.",
        "In order, what steps does {x} go through?",
        "What is the sequence of steps for {x}?",
    ),
    "step_objects": (
        "List the parts and tools of {x} in order.",
        "Which parts and tools are used in {x}, in order?",
        "What parts and tools does {x} need, in the order they are used?",
        "Name the parts and tools of {x} in their order of use.",
        "In order, which objects are used in {x}?",
        "Give the ordered parts and tools for {x}.",
        "What objects are picked up in {x}, in order?",
        "Which parts and tools appear in {x}, from first to last?",
    ),
    "product_parts": (
        "List the parts of {x} in assembly order.",
        "Which parts does {x} consist of, in assembly order?",
        "In the order they are assembled, what parts does {x} use?",
        "Name all parts of {x} in the order of assembly.",
        "Give the parts used to build {x}, in order.",
        "What parts are needed for {x}, in assembly order?",
        "From first to last, which parts go into {x}?",
        "In assembly order, what are the parts of {x}?",
    ),
    "product_tools": (
        "List the tools used across the steps of {x} in order.",
        "Which tools are needed to assemble {x}, in order of use?",
        "In order, what tools does the assembly of {x} use?",
        "Name the tools of {x} in the order they are first used.",
        "Give the tools required for {x}, in order.",
        "What tools are used to build {x}, from first to last?",
        "In the order of use, which tools does {x} need?",
        "Which tools appear in the assembly of {x}, in order?",
    ),
    "tool_after_operation": (
        "Which tool is used in the operation after {x}?",
        "What tool does the operation following {x} need?",
        "Name the tool of the operation that comes after {x}.",
        "After {x}, which tool is used in the next operation?",
        "What tool is required right after {x}?",
        "Which tool will the worker need in the operation that follows {x}?",
        "In the operation after {x}, what tool is used?",
        "What is the tool of the next operation after {x}?",
    ),
    "destination_in_step": (
        "Where does the part {verb} in {x} go?",
        "In {x}, where is the part that is {verb} brought to?",
        "What does the part {verb} in {x} go into or onto?",
        "Name the destination of the part {verb} in {x}.",
        "Where is the part {verb} during {x} put?",
        "During {x}, the part {verb} goes where?",
        "What receives the part {verb} in {x}?",
        "Which target does the part {verb} in {x} end up on or in?",
    ),
}

assert set(FORMAL) == set(CATEGORIES) == set(SHOP_FLOOR), "every category needs templates in both registers"
assert all(len(FORMAL[c]) >= 8 and len(SHOP_FLOOR[c]) >= 8 for c in CATEGORIES), "at least 8 templates a register"

TEMPLATES: dict[str, tuple[str, ...]] = {c: FORMAL[c] + SHOP_FLOOR[c] for c in CATEGORIES}


def template_ids(category: str, register: str | None = None) -> list[str]:
    """A category's template ids (all, or one register's)."""
    ids = [f"{category}/{i}" for i in range(len(TEMPLATES[category]))]
    return ids if register is None else [t for t in ids if template_register(t) == register]


def template_text(template_id: str) -> str:
    category, index = template_id.rsplit("/", 1)
    return TEMPLATES[category][int(index)]


def template_register(template_id: str) -> str:
    """formal | shop_floor: the register a template id belongs to."""
    category, index = template_id.rsplit("/", 1)
    return "formal" if int(index) < len(FORMAL[category]) else "shop_floor"


def split_templates(holdout_fraction: float, seed: int) -> tuple[set[str], set[str]]:
    """(seen, held_out) template ids; ceil(fraction x n) of each category's n templates of
    each register are held out (never all of them). The formal register draws from the
    seed's own stream, so its split does not depend on the shop-floor templates."""
    seen: set[str] = set()
    held: set[str] = set()
    for register in REGISTERS:
        rng = random.Random(f"{seed}/templates" if register == "formal" else f"{seed}/templates/{register}")
        for category in CATEGORIES:
            ids = template_ids(category, register)
            k = math.ceil(holdout_fraction * len(ids)) if holdout_fraction > 0 else 0
            out = set(rng.sample(ids, min(k, len(ids) - 1)))
            held |= out
            seen |= set(ids) - out
    return seen, held

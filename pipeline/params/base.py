"""The base of every params section and the one way a section is validated.

A section is a frozen pydantic model (:class:`Section`) that forbids unknown keys and
validates strictly: an int is accepted where a float is wanted (and becomes a float), but a
bool is never an int and a string is never coerced to a number. Every field is required:
params.yaml holds every value, no model repeats its defaults.

Ranges are ``Field(ge=..., gt=..., le=..., lt=...)``, choices ``Literal[...]`` of the
owning module's tuple, other single-value rules :func:`rule` validators, and rules between
fields ``model_validator(mode="after")`` methods that raise :class:`FieldError` naming the
key they concern. :meth:`Section.checked` turns pydantic's :class:`ValidationError` into
one :class:`~pipeline.errors.ConfigError` line naming the file, the dotted key and what is
allowed, e.g. ``params.yaml: align.context_tokens: must be >= 8, got 3``.
"""

from __future__ import annotations

import re
import types
import typing
from collections.abc import Callable
from typing import Annotated, Any, ClassVar

import annotated_types
from pydantic import AfterValidator, BaseModel, ConfigDict, ValidationError, ValidationInfo
from pydantic.fields import FieldInfo

from pipeline.errors import ConfigError

Path = tuple[str | int, ...]


class FieldError(ValueError):
    """A rule's failure naming its key, dotted and relative to the model that checks it
    (``mllm.endpoint`` from :class:`GraspParams`), with what the key must be."""

    def __init__(self, key: str, message: str):
        super().__init__(f"{key}: {message}")
        self.key: Path = tuple(key.split("."))
        self.message = message


class Section(BaseModel):
    """A params section: frozen, unknown keys forbidden, strict types (ints do for floats)."""

    model_config = ConfigDict(frozen=True, extra="forbid", strict=True)

    NOUN: ClassVar[str] = "key"          # what an unknown name in it is called ("unknown key")

    @classmethod
    def checked(cls, data: Any, where: str = "params.yaml", prefix: str = "", *,
                check_devices: bool = True) -> typing.Self:
        """``data`` validated as this section, or a one-line :class:`ConfigError`.

        ``where`` names the source (a file), ``prefix`` the section's dotted key in it
        (``align``, ``comparison.ablations.softmax``). ``check_devices=False`` checks a
        ``cuda`` device's spelling only, not that this machine has CUDA (a checkpoint or a
        profile made for another machine).
        """
        try:
            return cls.model_validate(data, context={"check_devices": check_devices})
        except ValidationError as e:
            raise config_error(e, cls, where, prefix) from None


# ---------------------------------------------------------------------------- value rules


def rule(test: Callable[[Any], bool], allowed: str) -> AfterValidator:
    """A single-value rule: ``Annotated[float, rule(lambda v: ..., "odd")]`` fails with
    "must be odd, got 4"."""
    def check(value: Any) -> Any:
        if not test(value):
            raise ValueError(f"must be {allowed}")
        return value
    return AfterValidator(check)


Md5 = Annotated[str, rule(lambda v: re.fullmatch(r"[0-9a-f]{32}", v) is not None, "32 lowercase hex digits")]
INITS = ("scratch", "base")          # where a stage's training starts: a fresh model | a promoted base


def low_high(minimum: float, *, above: bool = False) -> AfterValidator:
    """A ``[low, high]`` pair with ``minimum <= low <= high`` (``minimum < low`` with ``above``)."""
    sign = "<" if above else "<="
    return rule(lambda v: len(v) == 2 and (v[0] > minimum if above else v[0] >= minimum) and v[0] <= v[1],
                f"[low, high] with {minimum} {sign} low <= high")


CUDA = re.compile(r"cuda(:\d+)?")


def _device(value: str, info: ValidationInfo) -> str:
    if value == "cpu":
        return value
    if CUDA.fullmatch(value):
        if not (info.context or {}).get("check_devices", True):
            return value
        import torch  # only for a cuda device: loading params never imports torch otherwise

        if torch.cuda.is_available():
            return value
    raise ValueError("must be cpu, or cuda[:N] on a machine with CUDA")


Device = Annotated[str, AfterValidator(_device)]   # cpu | cuda[:N] (checked against this machine)


# ---------------------------------------------------------------------------- error lines


def config_error(error: ValidationError, model: type[BaseModel], where: str, prefix: str = "") -> ConfigError:
    """pydantic's errors as one :class:`ConfigError` line: ``WHERE: dotted.key: problem``,
    several joined by ``; ``."""
    base: Path = tuple(prefix.split(".")) if prefix else ()
    problems = []
    for err in error.errors(include_url=False):
        path, message = describe(err, model)
        key = dotted(base + path)
        problems.append(f"{key}: {message}" if key else message)
    return ConfigError(f"{where}: " + "; ".join(problems))


def dotted(path: Path) -> str:
    """``("grasp", "gripper", "finger_depth_mm", 0)`` -> ``grasp.gripper.finger_depth_mm[0]``."""
    out = ""
    for part in path:
        out += f"[{part}]" if isinstance(part, int) else (f".{part}" if out else str(part))
    return out


TYPES = {"int_type": "an integer", "float_type": "a number", "string_type": "a string",
         "bool_type": "true or false", "list_type": "a list", "dict_type": "a mapping",
         "model_type": "a mapping", "model_attributes_type": "a mapping", "none_required": "null"}


def describe(err: dict, model: type[BaseModel]) -> tuple[Path, str]:
    """(path of the key, what is wrong with it) of one pydantic error, ``model`` at the root."""
    loc: Path = tuple(err["loc"])
    kind, ctx, value = err["type"], err.get("ctx") or {}, err.get("input")
    got = f", got {value!r}"
    if kind == "value_error":
        cause = ctx.get("error")
        if isinstance(cause, FieldError):
            return loc + cause.key, cause.message
        return loc, f"{cause}{got}"
    if kind == "missing":
        return loc, "missing"
    if kind == "extra_forbidden":
        parent = _model_at(model, loc[:-1])
        noun = parent.NOUN if isinstance(parent, type) and issubclass(parent, Section) else "key"
        allowed = f" (allowed: {', '.join(parent.model_fields)})" if parent is not None else ""
        return loc, f"unknown {noun}{allowed}"
    if kind in TYPES:
        return loc, f"must be {TYPES[kind]}{got}"
    if kind == "literal_error":
        return loc, f"must be {ctx['expected']}{got}"
    if kind in ("greater_than", "greater_than_equal", "less_than", "less_than_equal"):
        null = "null or " if _nullable(model, loc) else ""
        return loc, f"must be {null}{_range(_metadata_at(model, loc), ctx)}{got}"
    if kind == "multiple_of":
        return loc, f"must be a multiple of {ctx['multiple_of']}{got}"
    if kind in ("too_short", "too_long"):
        return loc, f"must have {_length(_metadata_at(model, loc), ctx)}{got}"
    return loc, f"{err['msg'][:1].lower()}{err['msg'][1:]}{got}"


def _range(metadata: list, ctx: dict) -> str:
    bounds = dict(ctx)
    for m in metadata:
        for name in ("gt", "ge", "lt", "le"):
            if isinstance(m, getattr(annotated_types, name.title())):
                bounds[name] = getattr(m, name)
    low = ("(", bounds["gt"]) if "gt" in bounds else ("[", bounds["ge"]) if "ge" in bounds else None
    high = (")", bounds["lt"]) if "lt" in bounds else ("]", bounds["le"]) if "le" in bounds else None
    if low and high:
        return f"in {low[0]}{low[1]}, {high[1]}{high[0]}"
    if low:
        return f"{'>' if low[0] == '(' else '>='} {low[1]}"
    return f"{'<' if high[0] == ')' else '<='} {high[1]}"


def _length(metadata: list, ctx: dict) -> str:
    low = next((m.min_length for m in metadata if isinstance(m, annotated_types.MinLen)), ctx.get("min_length"))
    high = next((m.max_length for m in metadata if isinstance(m, annotated_types.MaxLen)), ctx.get("max_length"))
    items = lambda n: f"{n} item" if n == 1 else f"{n} items"  # noqa: E731
    if low is not None and low == high:
        return f"exactly {items(low)}"
    if low is not None and high is not None:
        return f"{low} to {items(high)}"
    return f"at least {items(low)}" if low is not None else f"at most {items(high)}"


def _unwrap(annotation: Any) -> tuple[Any, list]:
    """An annotation without ``| None`` and ``Annotated``, and the constraints it carried."""
    metadata: list = []
    while True:
        origin = typing.get_origin(annotation)
        if origin is Annotated:
            annotation, *extra = typing.get_args(annotation)
            for m in extra:
                metadata += m.metadata if isinstance(m, FieldInfo) else [m]
        elif origin in (typing.Union, types.UnionType):
            options = [a for a in typing.get_args(annotation) if a is not type(None)]
            if len(options) != 1:
                return annotation, metadata
            annotation = options[0]
        else:
            return annotation, metadata


def _walk(model: type[BaseModel], loc: Path) -> tuple[Any, list] | None:
    """The annotation and constraints at ``loc`` under ``model``, or None if unknown."""
    annotation, metadata = model, []
    for part in loc:
        annotation, _ = _unwrap(annotation)
        origin = typing.get_origin(annotation)
        if isinstance(annotation, type) and issubclass(annotation, BaseModel) and isinstance(part, str):
            field = annotation.model_fields.get(part)
            if field is None:
                return None
            annotation, metadata = _unwrap(field.annotation)
            metadata = list(field.metadata) + metadata
        elif origin is list and isinstance(part, int):
            annotation, metadata = _unwrap(typing.get_args(annotation)[0])
        elif origin is dict:
            annotation, metadata = _unwrap(typing.get_args(annotation)[1])
        else:
            return None
    return annotation, metadata


def _model_at(model: type[BaseModel], loc: Path) -> type[BaseModel] | None:
    found = _walk(model, loc)
    if found is None:
        return None
    annotation = _unwrap(found[0])[0]
    return annotation if isinstance(annotation, type) and issubclass(annotation, BaseModel) else None


def _nullable(model: type[BaseModel], loc: Path) -> bool:
    """Whether the model field at ``loc`` (not a list item) may be null."""
    parent = _model_at(model, loc[:-1]) if loc and isinstance(loc[-1], str) else None
    field = parent.model_fields.get(loc[-1]) if parent is not None else None
    return field is not None and type(None) in typing.get_args(field.annotation)


def _metadata_at(model: type[BaseModel], loc: Path) -> list:
    found = _walk(model, loc)
    return found[1] if found else []

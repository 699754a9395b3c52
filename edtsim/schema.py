"""The one schema mechanism of the input files: pydantic v2 models whose errors are FieldProblems.

Scenario files (top level, ``analysis:``, ``target:``) and sweep files (top level,
``figures:``) are each a :class:`FileModel`.  Every field is declared with its default and a
validator that states the allowed range in the words the user reads (raise
:func:`problem`); an unknown key gets "did you mean" from the declared names.  Checks that
involve several keys are ``cross_problems`` of the model, run on the raw mapping beside
pydantic's own validation, so that :func:`validate` still lists **every** problem at once.
Component parameters are not modelled here: each component validates its own
(:class:`components.contract.Component`).
"""

from __future__ import annotations

import math
import re
from collections.abc import Mapping, Sequence
from typing import Any, ClassVar, TypeVar

from pydantic import BaseModel, ConfigDict, ValidationError, model_validator
from pydantic_core import PydanticCustomError

from components.contract import FieldProblem
from edtsim.units import did_you_mean, parse_number

M = TypeVar("M", bound="FileModel")

#: error type of the problems raised by the validators
PROBLEM = "edtsim"


def problem(allowed: str, value: Any = None, *, shown: bool = False) -> PydanticCustomError:
    """The error a validator raises: ``allowed`` is the text after the value; ``value`` (with
    ``shown``) replaces the input in the report (e.g. a YAML timestamp shown as written)."""
    ctx: dict[str, Any] = {"allowed": allowed}
    if shown:
        ctx["value"] = value
    return PydanticCustomError(PROBLEM, "{allowed}", ctx)


#: a scenario or sweep name (the prefix of its run directory)
NAME_PATTERN = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_.\-]{0,63}$")


def check_name(name: Any) -> str:
    """A file's ``name``: 1–64 letters, digits, ``_``, ``-``, ``.``."""
    if not isinstance(name, str) or not NAME_PATTERN.match(name):
        raise problem("must be 1–64 characters of letters, digits, '_', '-', '.'")
    return name


def check_flag(value: Any) -> bool:
    """A YAML boolean (``true`` / ``false``, not ``yes`` or 1)."""
    if not isinstance(value, bool):
        raise problem("must be true or false")
    return value


def check_positive(value: Any, allowed: str) -> float:
    """A finite number > 0 (also ``"1e5"``); ``allowed`` is the problem's text otherwise."""
    x = parse_number(value)
    if x is None or not (math.isfinite(x) and x > 0.0):
        raise problem(allowed)
    return x


class FileModel(BaseModel):
    """A section of an input file: declared keys only, every problem collected."""

    model_config = ConfigDict(extra="forbid", frozen=True, arbitrary_types_allowed=True)

    #: text of the problem for an undeclared key (a "did you mean" hint follows)
    unknown_key: ClassVar[str] = "unknown field"
    #: hint when nothing is close (default: none)
    allowed_keys_hint: ClassVar[bool] = False
    #: problem when the section is not a mapping
    not_a_mapping: ClassVar[str] = "must be a mapping of field: value"

    @model_validator(mode="before")
    @classmethod
    def _mapping(cls, data: Any) -> Any:
        if not isinstance(data, Mapping):
            raise problem(cls.not_a_mapping)
        return data

    @classmethod
    def cross_problems(cls, raw: Mapping[str, Any], prefix: str) -> list[FieldProblem]:
        """Problems that involve several keys (run on the raw mapping; none by default)."""
        return []

    @classmethod
    def keys(cls) -> list[str]:
        return list(cls.model_fields)


def _path(prefix: str, loc: Sequence[Any], key: Any = None) -> str:
    """``prefix.a.b[2].c`` of a pydantic location (``key``: an undeclared mapping key, any type)."""
    parts = [prefix] if prefix else []
    for item in loc:
        if isinstance(item, int) and parts:
            parts[-1] = f"{parts[-1]}[{item}]"
        else:
            parts.append(str(item))
    if key is not None:
        parts.append(str(key))
    return ".".join(parts)


def _owner(model: type[FileModel], loc: Sequence[Any]) -> type[FileModel]:
    """The (nested) model that declares the last key of ``loc`` (list indexes are skipped)."""
    for item in loc[:-1]:
        if isinstance(item, int):
            continue
        field = model.model_fields.get(str(item))
        sub = _nested_model(field.annotation) if field is not None else None
        if sub is None:
            break
        model = sub
    return model


def _nested_model(annotation: Any) -> type[FileModel] | None:
    """The FileModel inside ``X``, ``X | None``, ``list[X]``, …, or None."""
    if isinstance(annotation, type) and issubclass(annotation, FileModel):
        return annotation
    for arg in getattr(annotation, "__args__", ()):
        found = _nested_model(arg)
        if found is not None:
            return found
    return None


def _value_at(raw: Any, loc: Sequence[Any]) -> Any:
    for item in loc:
        raw = raw[item]
    return raw


def _to_problem(model: type[FileModel], error: Mapping[str, Any], raw: Any, prefix: str) -> FieldProblem:
    loc = tuple(error["loc"])
    if error["type"] in ("extra_forbidden", "invalid_key"):  # an undeclared key (of any type)
        key = loc[-1] if error["type"] == "extra_forbidden" else error["input"]
        where = loc[:-1]
        owner = _owner(model, (*where, key))
        known = owner.keys()
        hint = did_you_mean(key, known)
        if not hint and owner.allowed_keys_hint:
            hint = f"; allowed: {', '.join(known)}"
        return FieldProblem(_path(prefix, where, key), _value_at(raw, (*where, key)), owner.unknown_key + hint)
    field = _path(prefix, loc)
    ctx = error.get("ctx") or {}
    if error["type"] == PROBLEM:
        return FieldProblem(field, ctx.get("value", error["input"]), ctx["allowed"])
    return FieldProblem(field, error["input"], error["msg"])  # pragma: no cover - every field is Any


def validate(model: type[M], raw: Any, prefix: str = "") -> tuple[M | None, list[FieldProblem]]:
    """``(instance, [])`` or ``(None, problems)``: pydantic's problems and the model's cross problems."""
    problems: list[FieldProblem] = []
    instance = None
    try:
        instance = model.model_validate(raw)
    except ValidationError as exc:
        problems.extend(_to_problem(model, e, raw, prefix) for e in exc.errors(include_url=False))
    if isinstance(raw, Mapping):
        problems.extend(model.cross_problems(raw, prefix))
    return (instance if not problems else None), problems

"""The schema of a scenario file's top level and ``analysis:`` section (:mod:`edtsim.schema`).

:func:`scenario_schema` generates the model of a file from the component declarations: the
top-level fields below plus one section per component (whose keys the components validate,
:mod:`edtsim.scenario.model`).  The ``target:`` section is :class:`edtsim.target.TargetSection`.
"""

from __future__ import annotations

import datetime as _dt
import functools
import math
from collections.abc import Mapping
from typing import Any, ClassVar

from pydantic import ValidationInfo, create_model, field_validator
from pydantic_core import PydanticCustomError

from components.constants import SECONDS_PER_DAY
from components.contract import NS_PER_S, FieldProblem
from edtsim.runtypes import GAUSS_SEIDEL, MASTERS
from edtsim.schema import FileModel, check_flag, check_name, problem
from edtsim.sizing import ANALYSIS_PARAMETERS
from edtsim.units import parse_number

START_MIN = _dt.datetime(1900, 1, 1, tzinfo=_dt.UTC)
#: the end of the IGRF-14 coefficient file (its secular variation runs to 2030.0)
START_MAX = _dt.datetime(2030, 1, 1, 0, 0, 0, tzinfo=_dt.UTC)
DEFAULT_START = "1980-04-15T00:00:00Z"
DEFAULT_DURATION_S = SECONDS_PER_DAY
DEFAULT_DT_S = 10.0
DT_MIN_S = 1e-3
DT_MAX_S = 3600.0
DURATION_MAX_S = 3660.0 * SECONDS_PER_DAY  # ten years
DURATION_KEYS = {"duration_s": 1.0, "duration_h": 3600.0, "duration_days": SECONDS_PER_DAY}
ANALYSIS_SECTION = "analysis"
#: keys of the ``analysis:`` section whose values are text; all others are numbers
ANALYSIS_TEXT_KEYS = frozenset({"battery_model", "anode"})


def parse_start(value: Any) -> tuple[_dt.datetime | None, str | None]:
    """An ISO 8601 time (or a YAML timestamp / date) in UTC within the IGRF span; (time, problem)."""
    if isinstance(value, _dt.datetime):
        when = value
    elif isinstance(value, _dt.date):
        when = _dt.datetime(value.year, value.month, value.day)
    elif isinstance(value, str):
        try:
            when = _dt.datetime.fromisoformat(value.strip())
        except ValueError as exc:
            why = str(exc) if "out of range" in str(exc) or "must be in" in str(exc) else ""
            return None, f"must be an ISO 8601 UTC time such as 1980-04-15T00:00:00Z{f' ({why})' if why else ''}"
    else:
        return None, "must be an ISO 8601 UTC time such as 1980-04-15T00:00:00Z"
    if when.tzinfo is None:
        when = when.replace(tzinfo=_dt.UTC)
    when = when.astimezone(_dt.UTC)
    if not START_MIN <= when <= START_MAX:
        return None, "must be between 1900-01-01T00:00:00Z and 2030-01-01T00:00:00Z (IGRF-14 coverage)"
    return when, None


def duration_of(raw: Mapping[str, Any]) -> tuple[float, list[FieldProblem]]:
    """The run length from ``duration_s`` / ``duration_h`` / ``duration_days`` (at most one; default 1 day)."""
    given = [k for k in DURATION_KEYS if k in raw]
    if len(given) > 1:
        return DEFAULT_DURATION_S, [FieldProblem(given[1], raw[given[1]], f"give only one of {list(DURATION_KEYS)}")]
    if not given:
        return DEFAULT_DURATION_S, []
    key = given[0]
    value = parse_number(raw[key])
    if value is None:
        return DEFAULT_DURATION_S, [FieldProblem(key, raw[key], "must be a number")]
    duration_s = value * DURATION_KEYS[key]
    if not (0.0 < duration_s <= DURATION_MAX_S):
        hi = DURATION_MAX_S / DURATION_KEYS[key]
        return duration_s, [FieldProblem(key, raw[key], f"must be in (0, {hi:g}]")]
    return duration_s, []


def check_dt(value: Any) -> float:
    """The macro step in s: in [1 ms, 1 h] and a whole number of nanoseconds."""
    dt_s = parse_number(value)
    if dt_s is None or not (DT_MIN_S <= dt_s <= DT_MAX_S):
        raise problem(f"must be in [{DT_MIN_S:g}, {DT_MAX_S:g}] s")
    if abs(round(dt_s * NS_PER_S) - dt_s * NS_PER_S) > 1e-3:
        raise problem("must be a whole number of nanoseconds")
    return dt_s


class AnalysisSection(FileModel):
    """``analysis:`` — overrides of the figures of the systems analysis (:data:`ANALYSIS_PARAMETERS`)."""

    unknown_key: ClassVar[str] = "unknown analysis figure"
    not_a_mapping: ClassVar[str] = "must be a mapping of figure: value"

    @field_validator("*")
    @classmethod
    def _figure(cls, value: Any, info: ValidationInfo) -> Any:
        meaning = ANALYSIS_PARAMETERS[info.field_name]
        if info.field_name in ANALYSIS_TEXT_KEYS:
            if not isinstance(value, str):
                raise problem(f"must be text ({meaning})")
            return value
        number = parse_number(value)
        if number is None or not math.isfinite(number) or number < 0.0:
            raise problem(f"must be a number ≥ 0 ({meaning})")
        return number


#: the model of the ``analysis:`` section, one optional field per figure
AnalysisFigures = create_model(
    "AnalysisFigures", __base__=AnalysisSection, **{key: (Any, None) for key in ANALYSIS_PARAMETERS}
)


class ScenarioTop(FileModel):
    """The top-level fields of a scenario file (the component sections are added by :func:`scenario_schema`)."""

    model_config = {**FileModel.model_config, "validate_default": True}

    name: Any = None
    description: Any = ""
    start: Any = DEFAULT_START
    duration_s: Any = None
    duration_h: Any = None
    duration_days: Any = None
    dt_s: Any = DEFAULT_DT_S
    master: Any = GAUSS_SEIDEL
    record: Any = True
    analysis: AnalysisFigures | None = None  # type: ignore[valid-type]
    target: Any = None  # validated by edtsim.target.TargetSection

    _name = field_validator("name")(check_name)

    @field_validator("description")
    @classmethod
    def _description(cls, text: Any) -> str:
        if text is None:
            return ""
        if not isinstance(text, str):
            raise problem("must be text")
        return text

    @field_validator("start")
    @classmethod
    def _start(cls, value: Any) -> _dt.datetime:
        when, why = parse_start(value)
        if why:
            shown = value.isoformat() if isinstance(value, (_dt.datetime, _dt.date)) else value
            raise problem(why, shown, shown=True)  # YAML parses timestamps: show what was written
        return when

    @field_validator("dt_s")
    @classmethod
    def _dt(cls, value: Any) -> float:
        return check_dt(value)

    @field_validator("master")
    @classmethod
    def _master(cls, master: Any) -> str:
        if master not in MASTERS:
            raise problem(f"must be one of {list(MASTERS)}")
        return master

    _record = field_validator("record")(check_flag)

    @classmethod
    def cross_problems(cls, raw: Mapping[str, Any], prefix: str) -> list[FieldProblem]:
        duration_s, problems = duration_of(raw)
        if not problems:
            dt_raw = raw.get("dt_s", DEFAULT_DT_S)
            try:
                dt_s = check_dt(dt_raw)
            except PydanticCustomError:
                return problems  # reported by the field itself
            if dt_s > duration_s:
                problems.append(FieldProblem("dt_s", dt_raw, f"must not exceed the duration ({duration_s:g} s)"))
        return problems


@functools.cache
def scenario_schema(sections: tuple[str, ...]) -> type[ScenarioTop]:
    """The model of a scenario file with one section per component name in ``sections``."""
    return create_model("ScenarioFile", __base__=ScenarioTop, **{name: (Any, None) for name in sections})

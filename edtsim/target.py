"""The ``target:`` section of a scenario (a design-point target): its keys and their validation.

:class:`TargetSection` is the schema (:mod:`edtsim.schema`) the scenario loader validates the
section with (shape and ranges, every problem at once); :mod:`edtsim.design_point` resolves
and solves the target.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any, ClassVar

from pydantic import field_validator

from components.contract import FieldProblem
from edtsim.schema import FileModel, check_positive, problem, validate
from edtsim.units import parse_number

TARGET_SECTION = "target"

#: shorthand target → (summary field, target value)
MEAN_THRUST = "mean_thrust_N"
HOLD_SEMIMAJOR_AXIS = "hold_semimajor_axis"
SHORTHANDS = {
    MEAN_THRUST: "thrust.mean_N",
    HOLD_SEMIMAJOR_AXIS: "semimajor_axis_rate_km_per_day",
}

DEFAULT_MAX_RUNS = 30
MAX_RUNS_LIMIT = 500


class TargetSection(FileModel):
    """``target:`` — exactly one of ``mean_thrust_N``, ``hold_semimajor_axis`` or ``field`` + ``value``."""

    unknown_key: ClassVar[str] = "unknown target key"
    allowed_keys_hint: ClassVar[bool] = True
    not_a_mapping: ClassVar[str] = "must be a mapping, e.g. {mean_thrust_N: 4} or {hold_semimajor_axis: true}"

    mean_thrust_N: Any = None
    hold_semimajor_axis: Any = None
    field: Any = None
    value: Any = None  # checked with ``field`` (cross_problems)
    parameter: Any = None
    bracket: Any = None
    tolerance: Any = None
    max_runs: Any = None

    @field_validator("mean_thrust_N")
    @classmethod
    def _thrust(cls, v: Any) -> float:
        return check_positive(v, "must be a number > 0 N")

    @field_validator("hold_semimajor_axis")
    @classmethod
    def _hold(cls, v: Any) -> bool:
        if v is not True:
            raise problem("must be true (omit target: otherwise)")
        return True

    @field_validator("field")
    @classmethod
    def _field(cls, f: Any) -> str:
        if not isinstance(f, str) or not f or any(not part for part in f.split(".")):
            raise problem("must be a dotted summary field such as thrust.mean_N")
        return f

    @field_validator("value")
    @classmethod
    def _value(cls, v: Any) -> Any:
        x = parse_number(v)
        return x if x is not None and math.isfinite(x) else v

    @field_validator("parameter")
    @classmethod
    def _parameter(cls, p: Any) -> str:
        if not isinstance(p, str) or p.count(".") != 1 or not all(p.split(".")):
            raise problem("must be component.parameter, e.g. controller.setpoint")
        return p

    @field_validator("bracket")
    @classmethod
    def _bracket(cls, b: Any) -> tuple[float, float]:
        nums = [parse_number(x) for x in b] if isinstance(b, (list, tuple)) else []
        if len(nums) != 2 or any(x is None or not math.isfinite(x) for x in nums) or not 0.0 < nums[0] < nums[1]:
            raise problem("must be [lo, hi] with 0 < lo < hi (parameter units, SI)")
        return (nums[0], nums[1])

    @field_validator("tolerance")
    @classmethod
    def _tolerance(cls, t: Any) -> float:
        return check_positive(t, "must be a number > 0")

    @field_validator("max_runs")
    @classmethod
    def _max_runs(cls, m: Any) -> int:
        if isinstance(m, bool) or not isinstance(m, int) or not 2 <= m <= MAX_RUNS_LIMIT:
            raise problem(f"must be an integer in [2, {MAX_RUNS_LIMIT}]")
        return m

    @classmethod
    def cross_problems(cls, raw: Mapping[str, Any], prefix: str) -> list[FieldProblem]:
        out = []
        forms = [k for k in (MEAN_THRUST, HOLD_SEMIMAJOR_AXIS, "field") if k in raw]
        if len(forms) != 1:
            allowed = f"give exactly one of {MEAN_THRUST}, {HOLD_SEMIMAJOR_AXIS} or field (+ value)"
            allowed += f"; got {forms or 'none'}"
            out.append(FieldProblem(prefix, dict(raw), allowed))
        if "field" in raw:
            v = parse_number(raw.get("value"))
            if v is None or not math.isfinite(v):
                out.append(FieldProblem(f"{prefix}.value", raw.get("value"), "must be a finite number (with field)"))
            elif v == 0.0 and "tolerance" not in raw:
                out.append(FieldProblem(f"{prefix}.tolerance", None, "required when value = 0 (in the field's unit)"))
        elif "value" in raw:
            out.append(FieldProblem(f"{prefix}.value", raw["value"], "only with field (the shorthands imply it)"))
        return out


def validate_target_section(section: Any) -> tuple[dict[str, Any], list[FieldProblem]]:
    """Check a ``target:`` section; (normalised mapping, problems).

    Called by :func:`edtsim.scenario.model.scenario_from_dict`.  The normalised mapping keeps the
    keys given (numbers as floats, the bracket as a tuple), so that the canonical form loads
    back to the same target.  Strategy-dependent checks (the default parameter) are made by
    :func:`edtsim.design_point.target_of`.
    """
    model, problems = validate(TargetSection, section, TARGET_SECTION)
    return (model.model_dump(exclude_unset=True) if model is not None else {}), problems

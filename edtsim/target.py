"""The ``target:`` section of a scenario (a design-point target): its keys and their validation.

Used by the scenario loader (shape and ranges, every problem at once) and by
:mod:`edtsim.design_point` (which resolves and solves the target).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

from components.contract import FieldProblem
from edtsim.units import did_you_mean, parse_number

TARGET_SECTION = "target"

#: shorthand target → (summary field, target value)
MEAN_THRUST = "mean_thrust_N"
HOLD_SEMIMAJOR_AXIS = "hold_semimajor_axis"
SHORTHANDS = {
    MEAN_THRUST: "thrust.mean_N",
    HOLD_SEMIMAJOR_AXIS: "semimajor_axis_rate_km_per_day",
}
_KEYS = (MEAN_THRUST, HOLD_SEMIMAJOR_AXIS, "field", "value", "parameter", "bracket", "tolerance", "max_runs")

DEFAULT_MAX_RUNS = 30
MAX_RUNS_LIMIT = 500


def validate_target_section(section: Any) -> tuple[dict[str, Any], list[FieldProblem]]:
    """Check the shape of a ``target:`` section; (normalised mapping, problems).

    Called by :func:`edtsim.scenario.model.scenario_from_dict`.  The normalised mapping keeps the
    keys as written (numbers as floats, the bracket as a tuple), so that the canonical form
    loads back to the same target.  Strategy-dependent checks (the default parameter) are made
    by :func:`edtsim.design_point.target_of`.
    """
    problems: list[FieldProblem] = []
    out: dict[str, Any] = {}
    s = TARGET_SECTION
    if not isinstance(section, Mapping):
        allowed = "must be a mapping, e.g. {mean_thrust_N: 4} or {hold_semimajor_axis: true}"
        return {}, [FieldProblem(s, section, allowed)]
    for key, value in section.items():
        if key not in _KEYS:
            hint = did_you_mean(key, _KEYS) or f"; allowed: {', '.join(_KEYS)}"
            problems.append(FieldProblem(f"{s}.{key}", value, "unknown target key" + hint))
    forms = [k for k in (MEAN_THRUST, HOLD_SEMIMAJOR_AXIS, "field") if k in section]
    if len(forms) != 1:
        problems.append(
            FieldProblem(
                s,
                dict(section),
                f"give exactly one of {MEAN_THRUST}, {HOLD_SEMIMAJOR_AXIS} or field (+ value); got {forms or 'none'}",
            )
        )
    if MEAN_THRUST in section:
        v = parse_number(section[MEAN_THRUST])
        if v is None or not (math.isfinite(v) and v > 0.0):
            problems.append(FieldProblem(f"{s}.{MEAN_THRUST}", section[MEAN_THRUST], "must be a number > 0 N"))
        else:
            out[MEAN_THRUST] = v
    if HOLD_SEMIMAJOR_AXIS in section:
        if section[HOLD_SEMIMAJOR_AXIS] is not True:
            problems.append(
                FieldProblem(
                    f"{s}.{HOLD_SEMIMAJOR_AXIS}", section[HOLD_SEMIMAJOR_AXIS], "must be true (omit target: otherwise)"
                )
            )
        else:
            out[HOLD_SEMIMAJOR_AXIS] = True
    if "field" in section:
        f = section["field"]
        if not isinstance(f, str) or not f or any(not part for part in f.split(".")):
            problems.append(FieldProblem(f"{s}.field", f, "must be a dotted summary field such as thrust.mean_N"))
        else:
            out["field"] = f
        v = parse_number(section.get("value"))
        if v is None or not math.isfinite(v):
            problems.append(FieldProblem(f"{s}.value", section.get("value"), "must be a finite number (with field)"))
        else:
            out["value"] = v
            if v == 0.0 and "tolerance" not in section:
                problems.append(FieldProblem(f"{s}.tolerance", None, "required when value = 0 (in the field's unit)"))
    elif "value" in section:
        problems.append(FieldProblem(f"{s}.value", section["value"], "only with field (the shorthands imply it)"))
    if "parameter" in section:
        p = section["parameter"]
        if not isinstance(p, str) or p.count(".") != 1 or not all(p.split(".")):
            problems.append(FieldProblem(f"{s}.parameter", p, "must be component.parameter, e.g. controller.setpoint"))
        else:
            out["parameter"] = p
    if "bracket" in section:
        b = section["bracket"]
        nums = [parse_number(x) for x in b] if isinstance(b, (list, tuple)) else []
        if len(nums) != 2 or any(x is None or not math.isfinite(x) for x in nums) or not 0.0 < nums[0] < nums[1]:
            problems.append(FieldProblem(f"{s}.bracket", b, "must be [lo, hi] with 0 < lo < hi (parameter units, SI)"))
        else:
            out["bracket"] = (nums[0], nums[1])
    if "tolerance" in section:
        t = parse_number(section["tolerance"])
        if t is None or not (math.isfinite(t) and t > 0.0):
            problems.append(FieldProblem(f"{s}.tolerance", section["tolerance"], "must be a number > 0"))
        else:
            out["tolerance"] = t
    if "max_runs" in section:
        m = section["max_runs"]
        if isinstance(m, bool) or not isinstance(m, int) or not 2 <= m <= MAX_RUNS_LIMIT:
            problems.append(FieldProblem(f"{s}.max_runs", m, f"must be an integer in [2, {MAX_RUNS_LIMIT}]"))
        else:
            out["max_runs"] = m
    return (out if not problems else {}), problems

"""Design-point solving: find the set point that meets a target on the run's summary.

The thesis's point designs are stated as targets, not set points: each thruster mode tuned
to a mean thrust of 4 N (§5.7), and mixed mode thrusting in sunlight at the constant supply
power that holds the semimajor axis over the run (eq. 139, model-notes §14.4).  A scenario
states such a target in a top-level ``target:`` section; ``edtsim run`` (and sweeps) then
solve for the set point by repeated full runs with a bracketing root finder on the run's
summary.

YAML (exactly one of the three target forms)::

    target:
      mean_thrust_N: 4                 # summary thrust.mean_N = 4 N
    target:
      hold_semimajor_axis: true        # summary semimajor_axis_rate_km_per_day = 0 (eq. 139)
    target:
      field: mixed.eq139_residual_J    # any numeric summary field (dotted path) ...
      value: 0                         # ... equal to this value
      tolerance: 1.0e+6                # required when value = 0 (same unit as the field)

Optional keys, with every form:

* ``parameter`` — the scenario parameter solved for, ``component.parameter`` in SI.  Default
  by ``controller.strategy``: ``controller.setpoint`` (thruster_current / voltage / power /
  thrust), ``controller.mixed_thrust_power`` (mixed), ``controller.thrust_cap``
  (bare_thruster); other strategies must name it.
* ``bracket: [lo, hi]`` — a first bracket (both ends are run first); without it the search
  starts from the scenario's own value of the parameter (which must be > 0).
* ``tolerance`` — stop when |summary field − value| ≤ tolerance.  Defaults: 1e-4 × |value|
  (mean thrust: 0.4 mN at 4 N); 1e-3 km/day for ``hold_semimajor_axis``.
* ``max_runs`` — budget of intermediate runs (default 30).

Algorithm (:func:`find_root`): from the start value x0 a second run at 1.5 x0 (or x0/1.5 if
the residual is already positive — a larger set point is assumed to give more), then secant
steps through the two best points, each clamped to a factor 4 of the best point (automatic
bracket expansion, multiplicative so the parameter stays > 0), until two runs have residuals
of opposite sign; then :func:`scipy.optimize.brentq` on that bracket.  Every run's residual is
cached; the search stops as soon as one run is within ``tolerance`` (or brentq converges in
x, relative 1e-7).  Intermediate runs write nothing and record nothing; :func:`run_design_point`
then makes the final run at the solved value with the caller's output directory and
recording, and adds to its ``summary.json``::

    design_point: {parameter, value, residual, field, target, tolerance, iterations,
                   converged, history: [[value, residual], ...]}

``iterations`` is the number of intermediate runs.  The scenario's canonical form keeps the
``target`` (so the written ``scenario.yaml`` re-solves, from the solved value, in one run).
"""

from __future__ import annotations

import math
import sys
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from components.contract import EdtsimError, Kind
from components.registry import component_classes
from edtsim.fixed_condition import CLASSES as FIXED
from edtsim.fixed_condition import is_fixed_condition_scenario
from edtsim.runner import run_scenario, write_summary
from edtsim.target import DEFAULT_MAX_RUNS, HOLD_SEMIMAJOR_AXIS, MEAN_THRUST, SHORTHANDS
from edtsim.transports.registry import DEFAULT_TRANSPORT

#: default solved parameter by controller strategy
DEFAULT_PARAMETER = {
    "thruster_current": "controller.setpoint",
    "thruster_voltage": "controller.setpoint",
    "thruster_power": "controller.setpoint",
    "thruster_thrust": "controller.setpoint",
    "mixed": "controller.mixed_thrust_power",
    "bare_thruster": "controller.thrust_cap",
}

DEFAULT_RELATIVE_TOLERANCE = 1e-4
DEFAULT_SEMIMAJOR_AXIS_TOLERANCE = 1e-3  # km/day
#: first step factor and largest factor of one expansion step
FIRST_STEP = 1.5
GROWTH = 4.0
XTOL_RELATIVE = 1e-7


class DesignPointError(EdtsimError, ValueError):
    """A target that cannot be solved: bad target, no bracket, budget exhausted, null summary field."""


@dataclass(frozen=True)
class Target:
    """A resolved design-point target: make ``summary[field]`` equal ``value`` by varying ``parameter``."""

    field: str
    value: float
    parameter: str
    tolerance: float
    max_runs: int = DEFAULT_MAX_RUNS
    bracket: tuple[float, float] | None = None

    @property
    def component(self) -> str:
        return self.parameter.split(".")[0]

    @property
    def name(self) -> str:
        return self.parameter.split(".")[1]


def has_target(scenario: Any) -> bool:
    """True if the scenario states a design-point target."""
    return bool(getattr(scenario, "target", ()))


def target_of(scenario: Any) -> Target:
    """Resolve the scenario's ``target`` (defaults by strategy); :class:`DesignPointError` if it cannot."""
    raw = dict(getattr(scenario, "target", ()) or ())
    if not raw:
        raise DesignPointError(f"scenario {scenario.name!r} states no target")
    if MEAN_THRUST in raw:
        fld, value = SHORTHANDS[MEAN_THRUST], float(raw[MEAN_THRUST])
        tol = raw.get("tolerance", DEFAULT_RELATIVE_TOLERANCE * abs(value))
    elif HOLD_SEMIMAJOR_AXIS in raw:
        fld, value = SHORTHANDS[HOLD_SEMIMAJOR_AXIS], 0.0
        tol = raw.get("tolerance", DEFAULT_SEMIMAJOR_AXIS_TOLERANCE)
    else:
        fld, value = str(raw["field"]), float(raw["value"])
        tol = raw.get("tolerance", DEFAULT_RELATIVE_TOLERANCE * abs(value))
    strategy = None
    if "controller" in scenario.components:
        strategy = scenario.params_of("controller").get("strategy")
    param = raw.get("parameter") or DEFAULT_PARAMETER.get(strategy)
    if param is None:
        raise DesignPointError(
            f"target.parameter: controller.strategy = {strategy!r} has no default set point to solve for "
            f"(defaults exist for {', '.join(DEFAULT_PARAMETER)}); give target.parameter: component.parameter"
        )
    comp, _, name = param.partition(".")
    if comp not in scenario.components:
        raise DesignPointError(f"target.parameter = {param!r}: the scenario has no component {comp!r}")
    value_now = scenario.params_of(comp).get(name)
    if name not in scenario.params_of(comp):
        raise DesignPointError(f"target.parameter = {param!r}: {comp} declares no parameter {name!r}")
    if isinstance(value_now, bool) or not isinstance(value_now, (int, float)):
        raise DesignPointError(f"target.parameter = {param!r}: must be a real-valued parameter, is {value_now!r}")
    return Target(
        field=fld,
        value=value,
        parameter=param,
        tolerance=float(tol),
        max_runs=int(raw.get("max_runs", DEFAULT_MAX_RUNS)),
        bracket=tuple(raw["bracket"]) if "bracket" in raw else None,
    )


def _parameter_limits(scenario: Any, target: Target) -> tuple[float, float]:
    """Declared (min, max) of the solved parameter, from the component classes."""

    classes = {**component_classes(), **FIXED}
    sig = classes[target.component].parameters()[target.name]
    if sig.kind is not Kind.REAL:
        raise DesignPointError(f"target.parameter = {target.parameter!r}: must be a real parameter ({sig.kind.value})")
    lo = -math.inf if sig.min is None else float(sig.min)
    hi = math.inf if sig.max is None else float(sig.max)
    return lo, hi


def get_field(summary: Mapping[str, Any], dotted: str) -> Any:
    """``summary["a"]["b"]`` for ``"a.b"``; KeyError naming the missing part."""
    node: Any = summary
    for part in dotted.split("."):
        if not isinstance(node, Mapping) or part not in node:
            raise KeyError(dotted)
        node = node[part]
    return node


# --------------------------------------------------------------------------------------
# The root finder
# --------------------------------------------------------------------------------------


class _Converged(Exception):
    def __init__(self, x: float) -> None:
        self.x = x


@dataclass
class RootResult:
    """Outcome of :func:`find_root`."""

    value: float
    residual: float
    evaluations: int
    converged: bool
    bracket: tuple[float, float] | None
    history: list[tuple[float, float]] = field(default_factory=list)


def find_root(
    fn: Callable[[float], float],
    x0: float | None,
    *,
    tolerance: float,
    lower: float = 0.0,
    upper: float = math.inf,
    bracket: tuple[float, float] | None = None,
    max_evals: int = DEFAULT_MAX_RUNS,
    xtol_relative: float = XTOL_RELATIVE,
    describe: str = "x",
) -> RootResult:
    """Root of ``fn`` (one expensive evaluation per call) by bracket expansion + brentq (module docstring).

    The search is multiplicative and stays inside (max(lower, 0), upper]; ``x0`` or
    ``bracket`` must be > 0.  Raises :class:`DesignPointError` when no sign change is found
    within ``max_evals`` evaluations or at the parameter's bounds, or ``fn`` is not finite.
    """
    if bracket is None and (x0 is None or not (math.isfinite(x0) and x0 > 0.0)):
        raise DesignPointError(
            f"{describe}: the start value {x0!r} must be > 0 (set it in the scenario) or give target.bracket"
        )
    if not (tolerance > 0.0 and math.isfinite(tolerance)):
        raise DesignPointError(f"tolerance = {tolerance!r}: must be a finite number > 0")
    lo_bound = max(lower, 0.0)
    cache: dict[float, float] = {}
    order: list[float] = []

    def table() -> str:
        return "; ".join(f"{describe} = {x:.6g} → residual {cache[x]:+.6g}" for x in order)

    def f(x: float) -> float:
        x = float(x)
        if x in cache:
            return cache[x]
        if len(order) >= max_evals:
            raise DesignPointError(f"no design point within {max_evals} runs (target.max_runs): {table()}")
        r = float(fn(x))
        if not math.isfinite(r):
            raise DesignPointError(f"{describe} = {x:.6g}: the residual is not finite ({r})")
        cache[x] = r
        order.append(x)
        if abs(r) <= tolerance:
            raise _Converged(x)
        return r

    def clamp(x: float) -> float:
        return min(max(x, lo_bound * (1.0 + 1e-12) if lo_bound > 0.0 else x), upper)

    def result(x: float, converged: bool, br: tuple[float, float] | None) -> RootResult:
        return RootResult(x, cache[x], len(order), converged, br, [(v, cache[v]) for v in order])

    found: tuple[float, float] | None = None
    try:
        if bracket is not None:
            a, b = float(bracket[0]), float(bracket[1])
            fa, fb = f(a), f(b)
        else:
            a = clamp(float(x0))
            fa = f(a)
            b = clamp(a * FIRST_STEP if fa < 0.0 else a / FIRST_STEP)
            fb = f(b)
        while (fa < 0.0) == (fb < 0.0):
            # the two best points so far (smallest |residual|), a the best
            best = sorted(order, key=lambda x: abs(cache[x]))
            a, b = best[0], best[1]
            fa, fb = cache[a], cache[b]
            if fa != fb:
                x_new = a - fa * (a - b) / (fa - fb)
            else:  # flat: assume a larger parameter gives a larger residual
                x_new = a * GROWTH if fa < 0.0 else a / GROWTH
            if not math.isfinite(x_new) or x_new <= 0.0:
                x_new = a / GROWTH
            x_new = clamp(min(max(x_new, a / GROWTH), a * GROWTH))
            if x_new in cache:
                raise DesignPointError(
                    f"no sign change of the residual within the bounds of {describe} "
                    f"[{lo_bound:g}, {upper:g}]: {table()}"
                )
            fb, b = f(x_new), x_new
            # keep the best point of the other ones as the bracket partner
            others = [x for x in order if (cache[x] < 0.0) != (fb < 0.0)]
            if others:
                a = min(others, key=lambda x: abs(x - b))
                fa = cache[a]
        lo, hi = (a, b) if a < b else (b, a)
        found = (lo, hi)
        from scipy.optimize import brentq  # lazy: scipy.optimize is 0.4 s of start-up of every `edtsim run`

        x = brentq(f, lo, hi, xtol=1e-300, rtol=max(xtol_relative, 4.5e-16), maxiter=max_evals, full_output=False)
        f(x)  # residual at the solution (cached, or one more run)
        return result(float(x), abs(cache[float(x)]) <= tolerance, found)
    except _Converged as done:
        return result(done.x, True, found)


# --------------------------------------------------------------------------------------
# Solving a scenario
# --------------------------------------------------------------------------------------


@dataclass
class DesignPoint:
    """A solved design point and the summary of its run."""

    target: Target
    value: float
    residual: float
    iterations: int
    converged: bool
    history: list[tuple[float, float]]
    summary: dict[str, Any]
    scenario: Any  #: the scenario with the solved value set

    def record(self) -> dict[str, Any]:
        """The ``design_point`` entry of ``summary.json``."""
        return {
            "parameter": self.target.parameter,
            "value": self.value,
            "residual": self.residual,
            "field": self.target.field,
            "target": self.target.value,
            "tolerance": self.target.tolerance,
            "iterations": self.iterations,
            "converged": self.converged,
            "history": [[x, r] for x, r in self.history],
        }

    def line(self) -> str:
        t = self.target
        status = "" if self.converged else " (NOT converged to the tolerance)"
        return (
            f"design point: {t.parameter} = {self.value:.8g} → {t.field} = {t.value + self.residual:.8g} "
            f"(target {t.value:g}, residual {self.residual:+.3g}, tolerance {t.tolerance:.3g}, "
            f"{self.iterations} runs){status}"
        )


def with_value(scenario: Any, parameter: str, value: float) -> Any:
    """The scenario with ``parameter`` (component.parameter, SI) set to ``value``."""

    classes = FIXED if is_fixed_condition_scenario(scenario) else None
    return scenario.with_overrides([f"{parameter}={float(value)!r}"], classes=classes)


def solve(
    scenario: Any,
    evaluate: Callable[[Any], Mapping[str, Any]],
    *,
    log: Callable[[str], None] | None = None,
) -> DesignPoint:
    """Solve the scenario's target; ``evaluate(scenario) -> summary`` makes one run."""
    target = target_of(scenario)
    lower, upper = _parameter_limits(scenario, target)
    x0 = float(scenario.params_of(target.component)[target.name])
    summaries: dict[float, dict[str, Any]] = {}

    def fn(x: float) -> float:
        summary = dict(evaluate(with_value(scenario, target.parameter, x)))
        try:
            y = get_field(summary, target.field)
        except KeyError:
            raise DesignPointError(
                f"target field {target.field!r} is not in the run's summary (see docs/analysis.md)"
            ) from None
        if isinstance(y, bool) or not isinstance(y, (int, float)):
            cat = summary.get("category")
            raise DesignPointError(
                f"target field {target.field!r} = {y!r} at {target.parameter} = {x:.6g}: not a number "
                f"(null for category {cat!r}?)"
            )
        summaries[x] = summary
        r = float(y) - target.value
        if log is not None:
            n = len(summaries)
            log(f"design point: run {n}: {target.parameter} = {x:.8g} → {target.field} = {y:.8g} ({r:+.3g})")
        return r

    root = find_root(
        fn,
        x0,
        tolerance=target.tolerance,
        lower=lower,
        upper=upper,
        bracket=target.bracket,
        max_evals=target.max_runs,
        describe=target.parameter,
    )
    return DesignPoint(
        target=target,
        value=root.value,
        residual=root.residual,
        iterations=root.evaluations,
        converged=root.converged,
        history=root.history,
        summary=summaries[root.value],
        scenario=with_value(scenario, target.parameter, root.value),
    )


def solve_scenario(
    scenario: Any,
    *,
    transport: str | None = None,
    master: str | None = None,
    transport_options: Mapping[str, Any] | None = None,
    accumulator: Callable[..., Any] | None = None,
    log: Callable[[str], None] | None = None,
) -> DesignPoint:
    """Solve the target by full runs that write and record nothing; ``summary`` is the solving run's.

    Used as is where no run files are wanted (sweep workers: no extra final run); the summary
    then lacks ``design_point`` — add :meth:`DesignPoint.record`.
    """

    common = dict(
        transport=transport or DEFAULT_TRANSPORT,
        master=master,
        transport_options=transport_options,
        accumulator=accumulator,
    )

    def evaluate(sc: Any) -> Mapping[str, Any]:
        res = run_scenario(sc, None, record=False, **common)
        if res.interrupted:
            raise KeyboardInterrupt
        return res.summary

    return solve(scenario, evaluate, log=log)


def _stderr(line: str) -> None:
    print(line, file=sys.stderr, flush=True)


def run_design_point(
    scenario: Any,
    out_dir: str | Path | None = None,
    *,
    transport: str | None = None,
    master: str | None = None,
    record: bool | None = None,
    progress: bool = False,
    observers: Iterable[Any] = (),
    transport_options: Mapping[str, Any] | None = None,
    accumulator: Callable[..., Any] | None = None,
    log: Callable[[str], None] | None = _stderr,
    overwrite: bool = False,
):
    """Solve the target by intermediate runs, then make the final run like :func:`edtsim.runner.run_scenario`.

    Same arguments and return value (:class:`~edtsim.runner.RunResult`) as ``run_scenario``;
    the summary (and ``summary.json`` in ``out_dir``) gains ``design_point``.  The solved
    value and its residual are printed with ``log`` (stderr by default).
    """

    transport = transport or DEFAULT_TRANSPORT
    common = dict(transport=transport, master=master, transport_options=transport_options, accumulator=accumulator)
    dp = solve_scenario(scenario, log=log, **common)
    result = run_scenario(
        dp.scenario, out_dir, record=record, progress=progress, observers=observers, overwrite=overwrite, **common
    )
    try:
        final_residual = float(get_field(result.summary, dp.target.field)) - dp.target.value
    except (KeyError, TypeError, ValueError):
        final_residual = dp.residual
    dp.residual = final_residual
    dp.summary = result.summary
    result.summary["design_point"] = dp.record()
    if result.out_dir is not None:
        write_summary(result.out_dir, result.summary)
    if log is not None:
        log(dp.line())
    return result

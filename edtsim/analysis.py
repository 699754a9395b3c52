"""The run accumulator: streaming systems analysis of one run (model-notes §11, §14.4, §15 step 3;
thesis §2.7, §4.3, §5.3, §5.7, §5.8).

:class:`SummaryAccumulator` is fed by the orchestrator with the recorded outputs of every step
(``"component.signal"`` keys): statistics of the power, current, voltage, efficiency, thrust
and supply power; eq. 137's leveled power and battery (FLAGs E1, E2); the component masses of
§11.2 (FLAGs E3, E4, B2, C2, P3); specific power; drag make-up fuel (eq. 138); fuel-cell
break-even (§5.3.2); orbit-element changes; the thruster figures of merit (§5.7) and the
mixed-mode balance (eq. 139).  The summary is a nested, JSON-serialisable dict with ``None``
where a field does not apply to the run's controller strategy; ``docs/analysis.md`` lists every
field.  The sizing formulas themselves (masses, gas, fuel, power systems) are in
:mod:`edtsim.sizing`.

Integration rule: the recorded samples (t_k, y_k) are integrated with the trapezoidal rule
on the recorded times, i.e. sample k carries the weight w_k = (t_{k+1} − t_{k−1})/2 (half
intervals at both ends) and the run length is T = t_N − t_0.  Phase-restricted integrals
(generating / thrusting, mixed mode's night / day) use the weights of the samples in that
phase.  Time means are ∫ y dt / ∫ dt; a run of one sample uses that sample.  With this rule
eq. 137 balances exactly: Σ w (P − <P>) = 0, so E_EXCESS = E_DEFICIT at P_D = η_reg <P>.

All values are SI unless the field name carries a unit suffix (``_km``, ``_deg``, ``_Wh``,
``_kg_per_day`` …).
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from operator import itemgetter
from typing import Any

import numpy as np

from components.constants import MU_EARTH, SECONDS_PER_DAY
from components.models.battery import AG_FE_EFFICIENCY, AG_FE_SPECIFIC_ENERGY, J_PER_WH, REGULATOR_EFFICIENCY
from components.modes import GENERATOR_MODES, THRUSTER_MODES, Mode
from components.tether import Tether
from edtsim import kernels
from edtsim.memory import SpilledColumns
from edtsim.sizing import (
    ANALYSIS_PARAMETERS,
    ARGON_MOLECULAR_WEIGHT,
    ETA_P,
    FUEL_CELL_BREAKEVEN_RATE,
    GAS_YEARS,
    ISP_DRAG_MAKEUP,
    MISC_MASS,
    SOLAR_ARRAY_SPECIFIC_POWER,
    TETHER_DENSITY,
    AnalysisError,
    anode_gas_kg_per_amp_year,
    breakeven_days,
    cathode_gas_kg_per_amp_year,
    contactor_mass,
    drag_makeup_fuel_kg_per_day,
    leveled_power,
    regulator_mass,
    solar_array_mass,
    tether_mass,
)

#: Controller strategy → category of the run.
STRATEGY_CATEGORY = {
    "max_power": "generator",
    "limited": "generator",
    "fixed_load": "generator",
    "thruster_current": "thruster",
    "thruster_voltage": "thruster",
    "thruster_power": "thruster",
    "thruster_thrust": "thruster",
    "bare_thruster": "thruster",
    "mixed": "mixed",
    "idle": "idle",
}

_PHASE_IDLE, _PHASE_GEN, _PHASE_THR = 0, 1, 2
#: the compiled per-sample kernel (:mod:`edtsim.kernels.summary`), None on the pure path
_K = kernels.load("summary")

_ALL = frozenset({"generator", "thruster", "mixed", "idle"})
_OPERATING = frozenset({"generator", "thruster", "mixed"})
_GEN_LIKE = frozenset({"generator", "mixed"})
_THR_LIKE = frozenset({"thruster", "mixed"})

#: the signals a sample is read for, in the order :meth:`SummaryAccumulator._add` unpacks them
_READ = (
    "controller.mode", "environment.in_eclipse",
    "tether.load_power", "tether.current", "tether.efficiency", "tether.thrust", "tether.supply_power",
    "orbit.speed", "orbit.along_track_force", "tether.force_along_track", "tether.induced_voltage",
    "environment.b_magnitude", "environment.n_e", "tether.ion_current", "orbit.orbital_period",
    "orbit.semimajor_axis", "power.state_of_charge", "orbit.eccentricity", "orbit.inclination", "orbit.raan",
    "orbit.arg_perigee", "power.energy_unserved", "power.energy_spilled", "power.external_energy",
)  # fmt: skip
#: the signals of :data:`_READ` whose last value the summary reports, in the kernel's order
_LAST = ("power.energy_unserved", "power.energy_spilled", "power.external_energy", "power.state_of_charge")
#: the time-weighted statistics of a sample, in the order :meth:`SummaryAccumulator._add` lists their values
_STATS = (
    "current", "current_abs", "vind", "bmag", "n_e", "ion", "at_all", "em_at", "period", "a", "speed", "soc",
    "thrust_all", "supply_all", "gen_time", "thr_time", "thrusting_time", "load_gen", "eff_gen", "at_night",
    "thrust_thr", "supply_thr", "at_day", "thrust_thrusting", "supply_thrusting", "eff_thrusting",
    "eff_thrusting_mech", "eff_all_op",
)  # fmt: skip


@dataclass(frozen=True)
class Needs:
    """Summary field ``field`` needs one of ``signals`` among the run's outputs, in ``categories``.

    Checked when the accumulator is built: a missing signal is an :class:`AnalysisError` naming
    the field and the signal, never a silent ``None``.  ``override`` names the ``analysis:`` key
    that replaces the signal.
    """

    field: str
    signals: tuple[str, ...]
    categories: frozenset[str] = _ALL
    override: str | None = None


#: every summary field that is computed from recorded signals, and the signals it needs
NEEDS: tuple[Needs, ...] = (
    Needs("run.orbital_period_s", ("orbit.orbital_period", "orbit.semimajor_axis"), override="orbital_period"),
    Needs("run.generating_time_s", ("controller.mode", "environment.in_eclipse"), frozenset({"mixed"})),
    Needs("power.mean_load_W", ("tether.load_power",), _GEN_LIKE),
    Needs("current.mean_A", ("tether.current",)),
    Needs("induced_voltage.mean_V", ("tether.induced_voltage",)),
    Needs("efficiency.mean", ("tether.efficiency",), _OPERATING),
    Needs("thrust.mean_N", ("tether.thrust",), _THR_LIKE),
    Needs("supply_power.mean_W", ("tether.supply_power",), _THR_LIKE),
    Needs("ion_current.mean_A", ("tether.ion_current",), _OPERATING),
    Needs("battery.simulated_min_state_of_charge", ("power.state_of_charge",)),
    Needs("battery.simulated_energy_unserved_J", ("power.energy_unserved",)),
    Needs("battery.simulated_energy_spilled_J", ("power.energy_spilled",)),
    Needs("drag.mean_along_track_force_N", ("orbit.along_track_force", "tether.force_along_track")),
    Needs("semimajor_axis_rate_km_per_day", ("orbit.semimajor_axis",)),
    Needs("orbit.eccentricity_change", ("orbit.eccentricity",)),
    Needs("orbit.inclination_change_deg", ("orbit.inclination",)),
    Needs("orbit.raan_change_deg", ("orbit.raan",)),
    Needs("orbit.arg_perigee_change_deg", ("orbit.arg_perigee",)),
    Needs("mixed.eq139_residual_J", ("orbit.along_track_force",), frozenset({"mixed"})),
    Needs("mixed.eq139_residual_J", ("orbit.speed",), frozenset({"mixed"})),
    Needs("thruster_energy_efficiency", ("tether.force_along_track",), frozenset({"thruster"})),
    Needs("thruster_energy_efficiency", ("orbit.speed",), frozenset({"thruster"})),
)


def missing_signals(category: str, signals: Iterable[str], analysis: Mapping[str, Any] = ()) -> list[str]:
    """One line per summary field of ``category`` whose signal is not among ``signals``."""
    have = set(signals)
    out = []
    for need in NEEDS:
        if category not in need.categories or any(sig in have for sig in need.signals):
            continue
        if need.override is not None and need.override in analysis:
            continue
        given = " or ".join(need.signals)
        instead = f" (or give analysis.{need.override})" if need.override else ""
        out.append(f"summary field {need.field} needs the signal {given}{instead}, which the run does not record")
    return out


# --------------------------------------------------------------------------------------
# Streaming statistics
# --------------------------------------------------------------------------------------


class _Stat:
    """Time-weighted mean (trapezoid weights), min, max and count of one quantity."""

    __slots__ = ("wsum", "w", "n", "total", "lo", "hi", "first", "last")

    def __init__(self) -> None:
        self.wsum = 0.0
        self.w = 0.0
        self.n = 0
        self.total = 0.0
        self.lo = math.inf
        self.hi = -math.inf
        self.first: float | None = None
        self.last: float | None = None

    def observe(self, v: float) -> None:
        self.n += 1
        self.total += v
        self.lo = min(self.lo, v)
        self.hi = max(self.hi, v)
        if self.first is None:
            self.first = v
        self.last = v

    @property
    def mean(self) -> float | None:
        if self.w > 0.0:
            return self.wsum / self.w
        return self.total / self.n if self.n else None

    @property
    def integral(self) -> float:
        return self.wsum

    @property
    def min(self) -> float | None:
        return self.lo if self.n else None

    @property
    def max(self) -> float | None:
        return self.hi if self.n else None


class _LinearFit:
    """Streaming least-squares slope of y(t)."""

    __slots__ = ("n", "st", "sy", "stt", "sty", "t0")

    def __init__(self) -> None:
        self.n = 0
        self.st = self.sy = self.stt = self.sty = 0.0
        self.t0: float | None = None

    def add(self, t: float, y: float) -> None:
        if self.t0 is None:
            self.t0 = t
        x = t - self.t0
        self.n += 1
        self.st += x
        self.sy += y
        self.stt += x * x
        self.sty += x * y

    @property
    def slope(self) -> float | None:
        if self.n < 2:
            return None
        den = self.n * self.stt - self.st * self.st
        if den <= 0.0:
            return None
        return (self.n * self.sty - self.st * self.sy) / den


class _Unwrap:
    """First/last value and unwrapped change of an angle (rad)."""

    __slots__ = ("first", "last", "change")

    def __init__(self) -> None:
        self.first: float | None = None
        self.last: float | None = None
        self.change = 0.0

    def add(self, v: float) -> None:
        if self.first is None:
            self.first = v
        else:
            d = v - self.last
            self.change += (d + math.pi) % (2.0 * math.pi) - math.pi
        self.last = v


# --------------------------------------------------------------------------------------
# Parameter look-up (tether parameters by name, with aliases; analysis overrides)
# --------------------------------------------------------------------------------------

#: quantity → accepted parameter names of the tether component (first found wins)
_TETHER_ALIASES = {
    "length": ("length", "length0", "tether_length"),
    "diameter": ("diameter", "tether_diameter", "outer_diameter"),
    "hollow_inner_diameter": ("hollow_inner_diameter", "inner_diameter", "hollow_diameter"),
    "n_tethers": ("n_tethers", "number_of_tethers", "tether_count"),
    "density": ("conductor_density", "density"),
    "molecular_weight": ("gas_molecular_weight", "molecular_weight", "ion_molecular_weight"),
    "ionization_fraction": ("ionization_fraction", "ionisation_fraction"),
    "anode": ("anode_model", "anode", "anode_type"),
    "cathode_mass_flow_model": ("cathode_mass_flow_model",),
}
#: thesis baseline used when a quantity is found nowhere (2 mm × 20 km Al tether, argon, f = 1)
_BASELINE = {
    "length": 20.0e3,
    "diameter": 2.0e-3,
    "hollow_inner_diameter": 0.0,
    "n_tethers": 1,
    "density": TETHER_DENSITY,
    "molecular_weight": ARGON_MOLECULAR_WEIGHT,
    "ionization_fraction": 1.0,
    "cathode_mass_flow_model": "thesis",
}


def _tether_declared_defaults() -> dict[str, Any]:
    """Declared default parameters of the tether component."""
    return {name: sig.start for name, sig in Tether.parameters().items()}


def _finite_or_none(v: Any) -> Any:
    if isinstance(v, float) and not math.isfinite(v):
        return None
    if isinstance(v, dict):
        return {k: _finite_or_none(x) for k, x in v.items()}
    return v


# --------------------------------------------------------------------------------------
# The accumulator
# --------------------------------------------------------------------------------------


#: below this eccentricity the argument of perigee is not defined: no perigee rate
PERIGEE_MIN_ECCENTRICITY = 1e-3


def _perigee_rate(min_eccentricity: float | None, slope_rad_per_s: float | None) -> dict[str, Any]:
    """``arg_perigee_rate_deg_per_day``: the least-squares slope of the unwrapped ω over the run, or
    ``None`` with the reason when e < 1e-3 at some sample (ω undefined) or ω was not recorded."""
    if min_eccentricity is None or slope_rad_per_s is None:
        return {"arg_perigee_rate_deg_per_day": None, "arg_perigee_rate_note": "orbit.arg_perigee not recorded"}
    if min_eccentricity < PERIGEE_MIN_ECCENTRICITY:
        note = (
            f"eccentricity {min_eccentricity:.3g} < {PERIGEE_MIN_ECCENTRICITY:g} during the run: "
            "the argument of perigee is not defined"
        )
        return {"arg_perigee_rate_deg_per_day": None, "arg_perigee_rate_note": note}
    rate = math.degrees(slope_rad_per_s) * SECONDS_PER_DAY
    return {"arg_perigee_rate_deg_per_day": rate, "arg_perigee_rate_note": None}


class SummaryAccumulator:
    """Streaming systems analysis of one run (model-notes §11, §14.4, §15 step 3).

    Parameters
    ----------
    params:
        component name → parameter dict (SI) as given to the components; an optional
        ``"analysis"`` entry overrides the figures listed in :data:`ANALYSIS_PARAMETERS`.
    dt_s:
        Macro step, s (the recorded times themselves are used for the integrals).
    t0_s:
        Start time of the run, s.
    signals:
        The ``"component.signal"`` keys the run records; every field of :data:`NEEDS` that
        applies to the run's category must find its signal there (:class:`AnalysisError`
        otherwise, naming the field and the signal).

    Call :meth:`add` once per recorded step (t0 included) with the outputs keyed
    ``"component.signal"``, or :meth:`add_row` with the values in the order of ``signals`` (the
    orchestrator's rows: the signals read are picked by position, no dict per sample).
    ``None`` in the summary means "does not apply" (the category, the anode, a run too short),
    as listed in ``docs/analysis.md``.  Memory: three per-step series (time, load power, phase)
    for eq. 137, in a temporary file but for their last block (:class:`edtsim.memory.SpilledColumns`,
    read back by :meth:`summary`), everything else streamed.  Where the compiled kernel
    :mod:`edtsim.kernels.summary` is built, it does :meth:`_add`'s work on its own state, which
    :meth:`summary` copies into the same objects first (the same bits; ``docs/performance.md``).
    """

    def __init__(
        self, params: Mapping[str, Mapping[str, Any]], dt_s: float, t0_s: float = 0.0, *, signals: Iterable[str]
    ) -> None:
        if not isinstance(params, Mapping):
            raise AnalysisError(f"params = {params!r}: must be a mapping component name → parameter dict")
        if not (isinstance(dt_s, (int, float)) and math.isfinite(dt_s) and dt_s > 0.0):
            raise AnalysisError(f"dt_s = {dt_s!r}: must be a finite number > 0 s")
        self.params = {k: dict(v) for k, v in params.items()}
        unknown = sorted(set(self.params.get("analysis", {})) - set(ANALYSIS_PARAMETERS))
        if unknown:
            raise AnalysisError(f"analysis parameters {unknown} unknown; allowed: {sorted(ANALYSIS_PARAMETERS)}")
        self.dt_s = float(dt_s)
        self.t0_s = float(t0_s)
        ctrl = self.params.get("controller", {})
        self.strategy = str(ctrl.get("strategy", "max_power"))
        if self.strategy not in STRATEGY_CATEGORY:
            raise AnalysisError(f"controller.strategy = {self.strategy!r}: must be one of {list(STRATEGY_CATEGORY)}")
        self.category = STRATEGY_CATEGORY[self.strategy]
        signals = tuple(signals)
        missing = missing_signals(self.category, signals, self.params.get("analysis", {}))
        if missing:
            raise AnalysisError(
                f"the {self.strategy} run cannot be summarised:\n" + "\n".join(f"  - {m}" for m in missing)
            )
        pw = self.params.get("power", {})
        an = self.params.get("analysis", {})
        self.eta_reg = float(pw.get("regulator_efficiency", REGULATOR_EFFICIENCY))
        self.eta_b = float(pw.get("battery_efficiency", AG_FE_EFFICIENCY))
        self.battery_specific_energy = float(pw.get("battery_specific_energy", AG_FE_SPECIFIC_ENERGY))
        self.battery_model = str(an.get("battery_model", pw.get("battery_model", "literal")))
        if self.battery_model not in ("literal", "eta_b"):
            raise AnalysisError(
                f"battery_model = {self.battery_model!r}: must be one of ['literal', 'eta_b'] (FLAG E1)"
            )

        self._series = SpilledColumns("ddb")  # time, load power, phase of every sample (eq. 137)
        self._t_first: float | None = None
        self._prev: list[tuple[_Stat, float]] | None = None
        self._t_prev: float | None = None
        names = (
            "load_gen current current_abs vind eff_gen eff_thrusting eff_all_op thrust_all thrust_thr thrust_thrusting "
            "supply_all supply_thr supply_thrusting ion at_all at_night at_day em_at work_thr_mech period a speed "
            "soc gen_time thr_time thrusting_time eff_thrusting_mech bmag n_e"
        ).split()
        self._s = {n: _Stat() for n in names}
        self._st = tuple(self._s[n] for n in _STATS)
        index = {key: i for i, key in enumerate(signals)}
        pick = itemgetter(*(index.get(key, -1) for key in _READ))  # -1: the None appended to the row
        self._pick = pick if all(key in index for key in _READ) else (lambda row: pick((*row, None)))
        self._fit_a = _LinearFit()
        self._ecc = _Stat()
        self._inc = _Unwrap()
        self._raan = _Unwrap()
        self._aop = _Unwrap()
        self._fit_aop = _LinearFit()
        self._last: dict[str, Any] = {}
        self._has_load_power = False  # tether.load_power was recorded (a number) at some sample
        # the compiled kernel, which does _add's work on its own state until summary() reads it
        # (_sync) or it declines a sample (_to_pure: the pure path goes on from its state)
        self._kernel = None
        if _K is not None:  # laid out for _READ, _STATS and _LAST in their order
            self._kernel = _K.Accumulator(
                [index.get(key, -1) for key in _READ],
                {int(m): self._phase_of(int(m), None) for m in Mode},
                -2 if self.category == "mixed" else self._phase_of(None, None),  # -2: by in_eclipse
                self._series.block,
                self._series.extend,
            )

    # ----------------------------------------------------------------------------------

    def _phase_of(self, mode: Any, in_eclipse: Any) -> int:
        if mode is not None:
            m = int(mode)
            if m in GENERATOR_MODES:
                return _PHASE_GEN
            if m in THRUSTER_MODES:
                return _PHASE_THR
            if m == Mode.IDLE:
                return _PHASE_IDLE
            raise AnalysisError(f"controller.mode = {mode!r}: must be one of {[int(x) for x in Mode]}")
        if self.category == "generator":
            return _PHASE_GEN
        if self.category == "thruster":
            return _PHASE_THR
        if self.category == "mixed":
            return _PHASE_GEN if in_eclipse else _PHASE_THR
        return _PHASE_IDLE

    def add(self, t_s: float, outputs: Mapping[str, Any]) -> None:
        """Add the outputs recorded at time ``t_s`` (s); times must increase strictly."""
        raw = [outputs.get(key) for key in _READ]
        k = self._kernel
        if k is not None:
            if k.add_values(t_s, raw):
                return
            self._to_pure()
        self._add(t_s, raw)

    def add_row(self, t_s: float, row: tuple) -> None:
        """:meth:`add` for the values of one sample in the order of the constructor's ``signals``."""
        k = self._kernel
        if k is not None:
            if k.add_row(t_s, row):
                return
            self._to_pure()
        self._add(t_s, self._pick(row))

    def _sync(self) -> None:
        """Copy the kernel's state (if it runs) into the objects :meth:`_add` updates and
        :meth:`summary` reads, and hand its buffered series to ``_series``."""
        k = self._kernel
        if k is None:
            return
        k.flush()
        state = k.state()
        for stat, values in zip((*self._st, self._ecc), (*state["stats"], state["ecc"]), strict=True):
            stat.wsum, stat.w, stat.n, stat.total, stat.lo, stat.hi, stat.first, stat.last = values
        for fit, key in ((self._fit_a, "fit_a"), (self._fit_aop, "fit_aop")):
            fit.n, fit.st, fit.sy, fit.stt, fit.sty, fit.t0 = state[key]
        for angle, key in ((self._inc, "inc"), (self._raan, "raan"), (self._aop, "aop")):
            angle.first, angle.last, angle.change = state[key]
        self._last = {key: v for key, v in zip(_LAST, state["last"], strict=True) if v is not None}
        self._has_load_power = state["has_load_power"]
        self._t_first, self._t_prev = state["t_first"], state["t_prev"]
        self._prev = None if self._t_prev is None else [(self._st[i], v) for i, v in state["prev"]]

    def _to_pure(self) -> None:
        """The kernel declined a sample: the pure path goes on from the kernel's state."""
        self._sync()
        self._kernel = None

    def _add(self, t_s: float, raw: list[Any]) -> None:
        """:meth:`add` of the values of :data:`_READ`, in that order (None: not recorded)."""
        t = float(t_s)
        if not math.isfinite(t):
            raise AnalysisError(f"t_s = {t_s!r}: must be finite")
        if self._t_prev is not None and not t > self._t_prev:
            raise AnalysisError(f"t_s = {t}: must be > the previous sample's time {self._t_prev} s")
        phase = self._phase_of(raw[0], raw[1])
        numbers = [None if v is None or isinstance(v, tuple) else float(v) for v in raw[2:]]
        p, cur, eff, thrust, supply, speed, at, em_at, vind, bmag, n_e, ion = numbers[:12]
        period, a, soc, e, inc, raan, aop, unserved, spilled, external = numbers[12:]
        if p is not None:
            self._has_load_power = True
        st = self._st
        thrusting = phase == _PHASE_THR and thrust is not None and thrust > 0.0
        operating = cur is not None and cur != 0.0
        gen, thr = phase == _PHASE_GEN, phase == _PHASE_THR
        # (statistic, value) of this sample, None where it does not apply (the order of _STATS)
        c = [
            cur,
            None if cur is None else abs(cur),
            vind,
            bmag,
            n_e,
            ion,
            at,
            em_at,
            period,
            a,
            speed,
            soc,
            thrust,
            supply,
            1.0 if gen else 0.0,
            1.0 if thr else 0.0,
            1.0 if thrusting else 0.0,
            p if gen else None,
            eff if gen else None,
            at * speed if gen and at is not None and speed is not None else None,
            thrust if thr else None,
            supply if thr else None,
            at * speed if thr and at is not None and speed is not None else None,
            thrust if thrusting else None,
            supply if thrusting else None,
            eff if thrusting else None,
            em_at * speed if thrusting and em_at is not None and speed is not None else None,
            eff if operating and (gen or thrusting) else None,
        ]
        isfinite = math.isfinite
        c = [(s, v) for s, v in zip(st, c) if v is not None and isfinite(v)]
        # trapezoid over the interval before this sample: the previous sample's half first, then
        # this one's (at the first sample h = 0 and these sums are exact no-ops: v is finite)
        h = 0.0 if self._prev is None else 0.5 * (t - self._t_prev)
        for s, v in self._prev or ():
            s.wsum += h * v
            s.w += h
        for s, v in c:
            s.wsum += h * v
            s.w += h
            s.n += 1
            s.total += v
            if v < s.lo:
                s.lo = v
            if v > s.hi:
                s.hi = v
            if s.first is None:
                s.first = v
            s.last = v
        self._prev = c
        self._t_prev = t

        if a is not None:
            self._fit_a.add(t, a)
        if e is not None:
            self._ecc.observe(e)
        if inc is not None:
            self._inc.add(inc)
        if raan is not None:
            self._raan.add(raan)
        if aop is not None:
            self._aop.add(aop)
            self._fit_aop.add(t, self._aop.first + self._aop.change)
        last = self._last
        if unserved is not None:
            last["power.energy_unserved"] = unserved
        if spilled is not None:
            last["power.energy_spilled"] = spilled
        if external is not None:
            last["power.external_energy"] = external
        if soc is not None:
            last["power.state_of_charge"] = soc

        if self._t_first is None:
            self._t_first = t
        self._series.append(t, p if p is not None and isfinite(p) else 0.0, phase)

    # ----------------------------------------------------------------------------------

    def _lookup(self, quantity: str) -> tuple[Any, str]:
        """Value and source of a tether quantity.

        Order: analysis override, tether parameter given, the Tether component's declared
        default, the thesis baseline.
        """
        an = self.params.get("analysis", {})
        if quantity in an:
            return an[quantity], f"analysis.{quantity}"
        tp = self.params.get("tether", {})
        names = _TETHER_ALIASES.get(quantity, ())
        for name in names:
            if name in tp:
                return tp[name], f"tether.{name}"
        declared = _tether_declared_defaults()
        for name in names:
            if name in declared:
                return declared[name], f"tether.{name} (declared default)"
        if quantity in _BASELINE:
            return _BASELINE[quantity], "thesis baseline (not found in the parameters)"
        return None, "not given"

    @staticmethod
    def _weights(t: np.ndarray) -> np.ndarray:
        n = t.size
        w = np.zeros(n)
        if n >= 2:
            d = np.diff(t)
            w[:-1] += 0.5 * d
            w[1:] += 0.5 * d
        return w

    def summary(self) -> dict[str, Any]:
        """The systems analysis of the samples added so far (nested, JSON-serialisable; None = not applicable)."""
        self._sync()
        s = self._s
        an = self.params.get("analysis", {})
        cat = self.category
        gen_like = cat in ("generator", "mixed")
        thr_like = cat in ("thruster", "mixed")
        n = len(self._series)
        assumptions: dict[str, Any] = {}

        # ---- run ------------------------------------------------------------------------
        duration = (self._t_prev - self._t_first) if n else 0.0
        period = an.get("orbital_period")
        if period is not None:
            assumptions["orbital_period"] = "analysis.orbital_period"
        elif s["period"].n:
            period = s["period"].mean
        elif s["a"].n:
            period = 2.0 * math.pi * math.sqrt(s["a"].mean ** 3 / MU_EARTH)
            assumptions["orbital_period"] = "2π sqrt(a³/μ) from the mean orbit.semimajor_axis"
        orbits = duration / period if period and duration > 0.0 else None
        run = {
            "duration_s": duration,
            "steps": max(n - 1, 0),
            "samples": n,
            "dt_s": self.dt_s,
            "t0_s": self._t_first if n else self.t0_s,
            "orbital_period_s": period,
            "orbits": orbits,
            "generating_time_s": s["gen_time"].integral if gen_like else None,
            "thrusting_time_s": s["thrusting_time"].integral if thr_like else None,
        }

        # ---- eq. 137: leveled power and battery (E1, E2) --------------------------------
        t_all, p_all, phase = self._series.arrays()
        w = self._weights(t_all)
        gen_mask = phase == _PHASE_GEN
        p_d = e_ex = e_def = None
        if gen_like and self._has_load_power and gen_mask.any():
            p_d, e_ex, e_def = leveled_power(p_all[gen_mask], w[gen_mask], self.eta_reg, self.battery_model, self.eta_b)
        capacity_j = e_def / orbits if (e_def is not None and orbits) else None
        battery_kg = capacity_j / self.battery_specific_energy if capacity_j is not None else None
        power = {
            "mean_load_W": s["load_gen"].mean if gen_like else None,
            "max_load_W": s["load_gen"].max if gen_like else None,
            "min_load_W": s["load_gen"].min if gen_like else None,
            "delivered_W": p_d,
            "regulator_efficiency": self.eta_reg,
            "regulator_peak_W": None,
        }
        battery = {
            "model": self.battery_model if gen_like else None,
            "energy_excess_J": e_ex,
            "energy_deficit_J": e_def,
            "deficit_per_orbit_J": capacity_j,
            "capacity_J": capacity_j,
            "capacity_Wh": capacity_j / J_PER_WH if capacity_j is not None else None,
            "simulated_min_state_of_charge": s["soc"].min,
            "simulated_max_state_of_charge": s["soc"].max,
            "simulated_final_state_of_charge": self._last.get("power.state_of_charge"),
            "simulated_energy_unserved_J": self._last.get("power.energy_unserved"),
            "simulated_energy_spilled_J": self._last.get("power.energy_spilled"),
        }

        # ---- electrical statistics --------------------------------------------------------
        current = {
            "mean_A": s["current"].mean,
            "max_A": s["current"].max,
            "min_A": s["current"].min,
            "mean_abs_A": s["current_abs"].mean,
            "max_abs_A": s["current_abs"].max,
        }
        induced_voltage = {"mean_V": s["vind"].mean, "max_V": s["vind"].max, "min_V": s["vind"].min}
        if cat == "generator":
            eff_mean = s["eff_gen"].mean
        elif cat == "thruster":
            eff_mean = s["eff_thrusting"].mean
        elif cat == "mixed":
            eff_mean = s["eff_all_op"].mean
        else:
            eff_mean = None
        efficiency = {
            "mean": eff_mean,
            "generator_mean": s["eff_gen"].mean if gen_like else None,
            "thrusting_mean": s["eff_thrusting"].mean if thr_like else None,
        }
        # thrust & supply: over the whole run (thruster) or the thrusting phase (mixed)
        if cat == "thruster":
            st_thrust, st_supply = s["thrust_all"], s["supply_all"]
        elif cat == "mixed":
            st_thrust, st_supply = s["thrust_thr"], s["supply_thr"]
        else:
            st_thrust = st_supply = None
        thr_mean = s["thr_time"].mean
        thrusting_fraction = (
            s["thrusting_time"].mean / thr_mean if (thr_like and thr_mean is not None and thr_mean > 0.0) else None
        )
        thrust = {
            "mean_N": st_thrust.mean if st_thrust else None,
            "max_N": st_thrust.max if st_thrust else None,
            "min_N": st_thrust.min if st_thrust else None,
            "mean_while_thrusting_N": s["thrust_thrusting"].mean if thr_like else None,
            "thrusting_fraction": thrusting_fraction,
        }
        supply_power = {
            "mean_W": st_supply.mean if st_supply else None,
            "max_W": st_supply.max if st_supply else None,
            "min_W": st_supply.min if st_supply else None,
            "mean_while_thrusting_W": s["supply_thrusting"].mean if thr_like else None,
        }

        # ---- contactors, gas ------------------------------------------------------------
        anode_val, anode_src = self._lookup("anode")
        if anode_val is not None:
            if str(anode_val) not in ("contactor", "bare", "bare_contactor"):
                raise AnalysisError(
                    f"anode = {anode_val!r} ({anode_src}): must be one of ['contactor', 'bare', 'bare_contactor']"
                )
            has_anode = str(anode_val) != "bare"
            assumptions["anode"] = f"{anode_val} ({anode_src})"
        elif s["ion"].n:
            has_anode = (s["ion"].max or 0.0) > 0.0
            assumptions["anode"] = "contactor present iff max tether.ion_current > 0"
        else:
            has_anode = True
            assumptions["anode"] = "contactor assumed (no anode parameter, no tether.ion_current recorded)"
        mw, mw_src = self._lookup("molecular_weight")
        f_ion, f_src = self._lookup("ionization_fraction")
        assumptions["molecular_weight"] = f"{mw} ({mw_src})"
        assumptions["ionization_fraction"] = f"{f_ion} ({f_src})"
        gas_years = float(an.get("gas_years", GAS_YEARS))
        anode_rate = anode_gas_kg_per_amp_year(float(mw), float(f_ion))
        c_model, c_src = self._lookup("cathode_mass_flow_model")
        assumptions["cathode_mass_flow_model"] = f"{c_model} ({c_src})"
        cathode_rate = cathode_gas_kg_per_amp_year(float(mw), str(c_model))
        mean_ion = s["ion"].mean if has_anode else None
        max_abs_i = s["current_abs"].max
        mean_abs_i = s["current_abs"].mean
        operating = cat != "idle"
        anode_gas = anode_rate * mean_ion * gas_years if (operating and mean_ion is not None) else None
        cathode_gas = cathode_rate * mean_abs_i * gas_years if (operating and mean_abs_i is not None) else None
        gas = {
            "anode_kg_per_A_yr": anode_rate if (operating and has_anode) else None,
            "cathode_kg_per_A_yr": cathode_rate if operating else None,
            "anode_kg": anode_gas,
            "cathode_kg": cathode_gas,
            "years": gas_years,
        }
        ion_current = {
            "mean_A": mean_ion,
            "max_A": s["ion"].max if has_anode else None,
        }

        # ---- masses (§11.2; E3, E4, B2, P3) -------------------------------------------------
        if "tether_mass" in an:
            m_tether = float(an["tether_mass"])
            assumptions["tether_mass"] = "analysis.tether_mass"
        else:
            geo = {}
            for q in ("length", "diameter", "hollow_inner_diameter", "n_tethers", "density"):
                v, src = self._lookup(q)
                geo[q] = v
                assumptions[q] = f"{v} ({src})"
            m_tether = tether_mass(
                float(geo["length"]),
                float(geo["diameter"]),
                float(geo["hollow_inner_diameter"] or 0.0),
                int(geo["n_tethers"]),
                float(geo["density"]),
            )
        misc = float(an.get("misc_mass", MISC_MASS))
        p_thr = s["supply_thr"].mean if cat == "mixed" else None
        sa_power = None
        m_sa = None
        if cat == "mixed" and p_thr is not None and p_d is not None:
            sa_power = (p_thr + p_d) / ETA_P
            m_sa = solar_array_mass(sa_power, float(an.get("solar_array_specific_power", SOLAR_ARRAY_SPECIFIC_POWER)))
        if cat == "generator":
            peak = s["load_gen"].max
        elif cat == "thruster":
            peak = s["supply_all"].max
        elif cat == "mixed":  # the tether circuit's power: thrust supply or the generator's upper limit
            upper = self.params.get("controller", {}).get("mixed_power_upper", s["load_gen"].max)
            cands = [v for v in (upper, s["supply_thr"].max) if v is not None]
            peak = max(cands) if cands else None
        else:
            peak = None
        power["regulator_peak_W"] = peak
        m_reg = regulator_mass(peak) if peak is not None else None
        m_anode = (
            contactor_mass(max_abs_i, mean_ion, anode_rate, gas_years)
            if (operating and has_anode and max_abs_i is not None and mean_ion is not None)
            else (0.0 if operating and not has_anode else None)
        )
        m_cathode = (
            contactor_mass(max_abs_i, mean_abs_i, cathode_rate, gas_years)
            if (operating and max_abs_i is not None)
            else None
        )
        m_batt = battery_kg if gen_like else None
        parts = {
            "tether_kg": m_tether,
            "regulator_kg": m_reg if operating else None,
            "battery_kg": m_batt,
            "anode_contactor_kg": m_anode,
            "cathode_kg": m_cathode,
            "misc_kg": misc if operating else None,
            "solar_array_kg": m_sa if cat == "mixed" else None,
        }
        required = ["tether_kg", "regulator_kg", "anode_contactor_kg", "cathode_kg", "misc_kg"]
        if gen_like:
            required.append("battery_kg")
        if cat == "mixed":
            required.append("solar_array_kg")
        total = sum(parts[k] for k in required) if operating and all(parts[k] is not None for k in required) else None
        mass = dict(parts, total_kg=total)

        # ---- generator figures of merit (§5.3) ----------------------------------------------
        sp = p_d / total if (gen_like and p_d is not None and total) else None
        mean_at = s["at_all"].mean
        drag_src = "orbit.along_track_force"
        if mean_at is None and s["em_at"].n:
            mean_at = s["em_at"].mean
            drag_src = "tether.force_along_track (EM only; orbit.along_track_force not recorded)"
        mean_drag = -mean_at if mean_at is not None else None
        isp = float(an.get("isp", ISP_DRAG_MAKEUP))
        fuel = drag_makeup_fuel_kg_per_day(mean_drag, isp) if (cat == "generator" and mean_drag is not None) else None
        t_be = (
            breakeven_days(total, p_d, fuel, float(an.get("fuel_cell_rate", FUEL_CELL_BREAKEVEN_RATE)))
            if (cat == "generator" and total is not None and p_d is not None and fuel is not None)
            else None
        )
        if cat == "generator":
            assumptions["drag"] = drag_src
        drag = {
            "mean_along_track_force_N": mean_at,
            "mean_drag_N": mean_drag if cat == "generator" else None,
        }

        # ---- orbit --------------------------------------------------------------------------
        slope = self._fit_a.slope
        orbit = {
            "semimajor_axis_start_km": s["a"].first / 1e3 if s["a"].n else None,
            "semimajor_axis_change_km": (s["a"].last - s["a"].first) / 1e3 if s["a"].n else None,
            "eccentricity_start": self._ecc.first,
            "eccentricity_change": (self._ecc.last - self._ecc.first) if self._ecc.n else None,
            "inclination_change_deg": math.degrees(self._inc.change) if self._inc.first is not None else None,
            "raan_change_deg": math.degrees(self._raan.change) if self._raan.first is not None else None,
            "arg_perigee_change_deg": math.degrees(self._aop.change) if self._aop.first is not None else None,
            "raan_rate_deg_per_day": (
                math.degrees(self._raan.change) / duration * SECONDS_PER_DAY
                if self._raan.first is not None and duration > 0.0
                else None
            ),
            **_perigee_rate(self._ecc.min, self._fit_aop.slope),
        }

        # ---- thruster figures of merit (§5.7, E4) -------------------------------------------
        is_thr = cat == "thruster"
        f_mean = thrust["mean_N"] if is_thr else None
        f_thr = thrust["mean_while_thrusting_N"] if is_thr else None
        ps_mean = supply_power["mean_W"] if is_thr else None
        ps_thr = supply_power["mean_while_thrusting_W"] if is_thr else None
        mech = s["eff_thrusting_mech"].integral
        sup_e = s["supply_thrusting"].integral
        energy_eff = mech / sup_e if (is_thr and s["eff_thrusting_mech"].n and sup_e > 0.0) else None

        def ratio(a: float | None, b: float | None) -> float | None:
            return a / b if (a is not None and b) else None

        # ---- mixed mode (eq. 139, P3) ---------------------------------------------------------
        mixed = None
        if cat == "mixed":
            night = -s["at_night"].integral if s["at_night"].n else None
            day = s["at_day"].integral if s["at_day"].n else None
            mixed = {
                "thrust_power_W": p_thr,
                "load_power_W": p_d,
                "solar_array_power_W": sa_power,
                "night_drag_work_J": night,
                "day_thrust_work_J": day,
                "eq139_residual_J": (day - night) if (day is not None and night is not None) else None,
                "eq139_ratio": ratio(day, night),
            }

        out = {
            "strategy": self.strategy,
            "category": cat,
            "run": run,
            "power": power,
            "current": current,
            "induced_voltage": induced_voltage,
            "environment": {
                "b_mean_T": s["bmag"].mean,
                "b_max_T": s["bmag"].max,
                "b_min_T": s["bmag"].min,
                "n_e_mean_m3": s["n_e"].mean,
                "n_e_max_m3": s["n_e"].max,
                "n_e_min_m3": s["n_e"].min,
            },
            "efficiency": efficiency,
            "thrust": thrust if thr_like else {k: None for k in thrust},
            "supply_power": supply_power if thr_like else {k: None for k in supply_power},
            "ion_current": ion_current,
            "gas": gas,
            "battery": battery,
            "mass": mass,
            "specific_power_W_per_kg": sp,
            "specific_mass_kg_per_kW": 1000.0 / sp if sp else None,
            "drag": drag,
            "drag_makeup_fuel_kg_per_day": fuel,
            "breakeven_days": t_be,
            "semimajor_axis_rate_km_per_day": slope * SECONDS_PER_DAY / 1e3 if slope is not None else None,
            "orbit": orbit,
            "mass_per_thrust_kg_per_N": ratio(total, f_mean) if is_thr else None,
            "power_per_thrust_W_per_N": ratio(ps_mean, f_mean) if is_thr else None,
            "mass_per_thrust_while_thrusting_kg_per_N": ratio(total, f_thr) if is_thr else None,
            "power_per_thrust_while_thrusting_W_per_N": ratio(ps_thr, f_thr) if is_thr else None,
            "thruster_efficiency": efficiency["thrusting_mean"] if is_thr else None,
            "thruster_energy_efficiency": energy_eff,
            "mixed": mixed,
            "assumptions": assumptions,
        }
        return _finite_or_none(out)

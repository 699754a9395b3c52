"""Systems analysis of a run and static power-system comparison (model-notes §11, §14.4, §15 step 3;
thesis §2.7, §4.3, §5.3, §5.7, §5.8).

Two parts:

* :class:`SummaryAccumulator` — streaming post-processing of one run, fed by the orchestrator
  with the recorded outputs of every step (``"component.signal"`` keys): statistics of the
  power, current, voltage, efficiency, thrust and supply power; eq. 137's leveled power and
  battery (FLAGs E1, E2); the component masses of §11.2 (FLAGs E3, E4, B2, C2, P3); specific
  power; drag make-up fuel (eq. 138); fuel-cell break-even (§5.3.2); orbit-element changes;
  the thruster figures of merit (§5.7) and the mixed-mode balance (eq. 139).  The summary is
  a nested, JSON-serialisable dict with ``None`` where a field does not apply to the run's
  controller strategy; ``docs/analysis.md`` lists every field.
* Pure helpers for the static comparison of power systems (eqs 114–118, FLAGs P1–P4):
  solar array + battery and solar array + fuel-cell/electrolyser system masses, used by
  ``edtsim analyze power-systems``.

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
from array import array
from collections.abc import Mapping
from typing import Any

import numpy as np
from scipy.optimize import brentq

from components.constants import E_CHARGE, G0, M_E, M_P, MU_EARTH, SECONDS_PER_DAY, SECONDS_PER_YEAR, SOLAR_CONSTANT
from components.contract import EdtsimError
from components.models.battery import AG_FE_EFFICIENCY, AG_FE_SPECIFIC_ENERGY, J_PER_WH, REGULATOR_EFFICIENCY
from components.modes import GENERATOR_MODES, THRUSTER_MODES, Mode

# --------------------------------------------------------------------------------------
# Constants of the systems analysis (thesis §2.3.1, §2.4, §2.7, §4.3, §5.3)
# --------------------------------------------------------------------------------------

#: Specific impulse of the LH2/LOX drag make-up rocket, s (eq. 138).
ISP_DRAG_MAKEUP = 450.0
#: Contactor (anode or cathode) hardware mass per ampere of the maximum total current, kg/A (§2.3.1, §2.4).
CONTACTOR_KG_PER_A = 5.0
#: Cathode gas coefficient of eq. 84: kg/(A·yr) per sqrt(molecular weight) (FLAG C2: as stated).
CATHODE_GAS_COEFF = 0.035
#: Miscellaneous (structure, deployer) mass, kg (§5.3.1).
MISC_MASS = 100.0
#: Regulator specific mass, kg/kW of peak power handled (§2.7.4, FLAG E3).
REGULATOR_KG_PER_KW = 6.0
#: Tether conductor density, kg/m³ (aluminium, §2.5.1).
TETHER_DENSITY = 2700.0
#: Gas reserve carried by the contactors, years (§2.3.1: "one year of gas").
GAS_YEARS = 1.0
#: Argon molecular weight μ (eq. 16b: m_i = μ m_p).
ARGON_MOLECULAR_WEIGHT = 40.0
#: Gibbs free energy of H2 + 1/2 O2 → H2O, J/mol (eq. 118).
FUEL_CELL_DELTA_G = 228_000.0
#: Molar mass of water, kg/mol (eq. 118, FLAG P2: printed "0.018 moles/s").
WATER_MOLAR_MASS = 0.018
#: Open-circuit to operating voltage ratio of the fuel cell (eq. 118).
FUEL_CELL_VOC_OVER_V = 1.0 / 0.7
#: Solar-array specific power, W/kg: 12.5 kW / 305 kg (FLAG P3; the thesis rounds it to 41.0).
SOLAR_ARRAY_SPECIFIC_POWER = 12.5e3 / 305.0
#: Shadow and sunlight durations of the sizing orbit, s (§2.7.2: 35 min and 55 min).
T_SHADOW = 35.0 * 60.0
T_SUN = 55.0 * 60.0
#: Power regulation and distribution efficiency η_P (eq. 115).
ETA_P = 0.97
#: Charge/discharge ratio η_CR of the battery (eq. 114) and of the FCE (FLAG P4).
ETA_CR_BATTERY = AG_FE_EFFICIENCY
ETA_CR_FCE = 0.69
#: Solar-cell efficiency η_s and degradation φ_D (eq. 116).
ETA_SOLAR_CELL = 0.145
SOLAR_DEGRADATION = 0.03
#: Dry fuel-cell and electrolyser specific masses, kg/kW, and tankage/stored-mass ratio (§2.7.3).
FUEL_CELL_KG_PER_KW = 10.0
ELECTROLYZER_KG_PER_KW = 9.0
TANKAGE_RATIO = 0.15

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


class AnalysisError(EdtsimError, ValueError):
    """Bad input to the systems analysis (names the field and what is allowed)."""


# --------------------------------------------------------------------------------------
# Pure helpers: mass budget, fuel, break-even (model-notes §11.1–11.2)
# --------------------------------------------------------------------------------------


def _positive(name: str, value: float, allow_zero: bool = False) -> float:
    v = float(value)
    if not math.isfinite(v) or v < 0.0 or (v == 0.0 and not allow_zero):
        raise AnalysisError(f"{name} = {value!r}: must be a finite number {'≥' if allow_zero else '>'} 0")
    return v


def tether_mass(
    length: float,
    diameter: float,
    hollow_inner_diameter: float = 0.0,
    n_tethers: int = 1,
    density: float = TETHER_DENSITY,
) -> float:
    """Tether mass ρ A L0 N, kg (§2.5.1, model-notes §7; 2 mm × 20 km aluminium → 169.6 kg)."""
    _positive("length", length)
    _positive("diameter", diameter)
    _positive("hollow_inner_diameter", hollow_inner_diameter, allow_zero=True)
    if hollow_inner_diameter >= diameter:
        raise AnalysisError(f"hollow_inner_diameter = {hollow_inner_diameter!r}: must be < diameter = {diameter} m")
    area = 0.25 * math.pi * (diameter**2 - hollow_inner_diameter**2)
    return density * area * length * int(n_tethers)


def anode_gas_kg_per_amp_year(
    molecular_weight: float = ARGON_MOLECULAR_WEIGHT, ionization_fraction: float = 1.0
) -> float:
    """Anode gas per ampere of ion current and year, m_i/(e f) × 1 yr, kg/(A·yr) (eq. 25; argon, f = 1: 13.2)."""
    _positive("molecular_weight", molecular_weight)
    f = _positive("ionization_fraction", ionization_fraction)
    if f > 1.0:
        raise AnalysisError(f"ionization_fraction = {f!r}: must be in (0, 1]")
    return molecular_weight * M_P / (E_CHARGE * f) * SECONDS_PER_YEAR


def cathode_gas_kg_per_amp_year(
    molecular_weight: float = ARGON_MOLECULAR_WEIGHT, model: str = "thesis", coeff: float = CATHODE_GAS_COEFF
) -> float:
    """Cathode gas per ampere of emitted current and year, kg/(A·yr) (eq. 84, FLAG C2).

    ``thesis``: 0.035 √M as stated (argon 0.221); ``acoustic``: m_i v_i/(e v_e) = √(m_i m_e)/e
    with ion- and electron-acoustic speeds at the same T_e (0.0077 √M, argon 0.049).
    """
    _positive("molecular_weight", molecular_weight)
    if model == "thesis":
        return coeff * math.sqrt(molecular_weight)
    if model == "acoustic":
        return math.sqrt(molecular_weight * M_P * M_E) / E_CHARGE * SECONDS_PER_YEAR
    raise AnalysisError(f"cathode_mass_flow_model = {model!r}: must be one of ['thesis', 'acoustic'] (FLAG C2)")


def contactor_mass(
    max_current: float, mean_gas_current: float, gas_kg_per_amp_year: float, years: float = GAS_YEARS
) -> float:
    """Contactor mass = 5 kg/A × max total current + gas for ``years`` at the mean gas current, kg (§11.2)."""
    return CONTACTOR_KG_PER_A * abs(max_current) + gas_kg_per_amp_year * mean_gas_current * years


def regulator_mass(peak_power: float) -> float:
    """Regulator mass 6 kg/kW × peak power handled, kg (§2.7.4, FLAG E3)."""
    return REGULATOR_KG_PER_KW * peak_power / 1000.0


def drag_makeup_fuel_kg_per_day(mean_drag: float, isp: float = ISP_DRAG_MAKEUP) -> float:
    """Drag make-up fuel ṁ_R = F̄_drag/(g0 Isp), kg/day (eq. 138)."""
    _positive("isp", isp)
    return mean_drag / (G0 * isp) * SECONDS_PER_DAY


def fuel_cell_mass_flow(
    power: float,
    delta_g: float = FUEL_CELL_DELTA_G,
    molar_mass: float = WATER_MOLAR_MASS,
    voc_over_v: float = FUEL_CELL_VOC_OVER_V,
) -> float:
    """Fuel-cell reactant consumption ṁ = (P/ΔG)(0.018 kg/mol)(V_oc/V), kg/s (eq. 118, FLAG P2)."""
    _positive("delta_g", delta_g)
    return power / delta_g * molar_mass * voc_over_v


def fuel_cell_kg_per_kw_day(
    delta_g: float = FUEL_CELL_DELTA_G, molar_mass: float = WATER_MOLAR_MASS, voc_over_v: float = FUEL_CELL_VOC_OVER_V
) -> float:
    """Fuel-cell reactant consumption per kW and day, kg/(kW·day) (eq. 118; thesis "about 9.7")."""
    return fuel_cell_mass_flow(1000.0, delta_g, molar_mass, voc_over_v) * SECONDS_PER_DAY


#: The thesis's rounded fuel-cell figure used for the break-even time, kg/(kW·day) (§2.7.3, §5.3.2).
FUEL_CELL_BREAKEVEN_RATE = 9.7


def breakeven_days(
    system_mass: float,
    delivered_power: float,
    fuel_kg_per_day: float,
    fc_kg_per_kw_day: float = FUEL_CELL_BREAKEVEN_RATE,
) -> float | None:
    """Break-even time against a fuel cell, t_BE = M_sys/(9.7 kg/(kW·day) × P_D[kW] − ṁ_R[kg/day]), days (§5.3.2).

    ``None`` when the denominator is ≤ 0 (the tether never breaks even).
    """
    denom = fc_kg_per_kw_day * delivered_power / 1000.0 - fuel_kg_per_day
    if not denom > 0.0:
        return None
    return system_mass / denom


def leveled_power(
    load_power: np.ndarray,
    weights: np.ndarray,
    regulator_efficiency: float = REGULATOR_EFFICIENCY,
    battery_model: str = "literal",
    battery_efficiency: float = AG_FE_EFFICIENCY,
) -> tuple[float, float, float]:
    """Leveled delivered power and eq. 137's excess/deficit energies (FLAG E1).

    Finds the regulator input X = P_D/η_reg with E_EXCESS(X) = E_DEFICIT(X) (``literal``:
    X = <P>) or η_b E_EXCESS(X) = E_DEFICIT(X) (``eta_b``), where E_EXCESS = Σ w (P − X)^+
    and E_DEFICIT = Σ w (X − P)^+.  Returns (P_D, E_EXCESS, E_DEFICIT) in W, J, J.
    """
    p = np.asarray(load_power, dtype=float)
    w = np.asarray(weights, dtype=float)
    if p.size == 0:
        return 0.0, 0.0, 0.0
    wt = float(w.sum())
    if battery_model == "literal":
        x = float(np.dot(w, p) / wt) if wt > 0.0 else float(p.mean())
    elif battery_model == "eta_b":
        eta_b = battery_efficiency

        def f(x: float) -> float:
            return eta_b * float(np.dot(w, np.maximum(p - x, 0.0))) - float(np.dot(w, np.maximum(x - p, 0.0)))

        lo, hi = float(p.min()), float(p.max())
        if wt <= 0.0 or hi <= lo or f(lo) <= 0.0:
            x = lo if wt > 0.0 else float(p.mean())
        else:
            x = brentq(f, lo, hi, xtol=1e-12 * max(abs(hi), 1.0), rtol=4 * np.finfo(float).eps)
    else:
        raise AnalysisError(f"battery_model = {battery_model!r}: must be one of ['literal', 'eta_b'] (FLAG E1)")
    e_ex = float(np.dot(w, np.maximum(p - x, 0.0)))
    e_def = float(np.dot(w, np.maximum(x - p, 0.0)))
    return regulator_efficiency * x, e_ex, e_def


# --------------------------------------------------------------------------------------
# Pure helpers: static power-system comparison (eqs 114–118, FLAGs P1–P4, model-notes §11.3)
# --------------------------------------------------------------------------------------


def storage_charge_energy(power: float, t_shadow: float = T_SHADOW, eta_cr: float = ETA_CR_BATTERY) -> float:
    """Energy diverted from the array to charge the storage, E = P_REQ t_SH/η_CR, J (eq. 114, FLAG P1)."""
    _positive("eta_cr", eta_cr)
    return power * t_shadow / eta_cr


def solar_array_power_eol(
    thrust_power: float, charge_energy: float, t_sun: float = T_SUN, eta_p: float = ETA_P
) -> float:
    """End-of-life array power P_SA(EOL) = [P_THR + E/t_s]/η_P, W (eq. 115)."""
    _positive("t_sun", t_sun)
    _positive("eta_p", eta_p)
    return (thrust_power + charge_energy / t_sun) / eta_p


def solar_array_power_bol(
    power_eol: float, eta_s: float = ETA_SOLAR_CELL, degradation: float = SOLAR_DEGRADATION
) -> float:
    """Sunlight power to capture at beginning of life, (P_SA(EOL)/η_s)/(1 − φ_D), W (eq. 116)."""
    _positive("eta_s", eta_s)
    if not 0.0 <= degradation < 1.0:
        raise AnalysisError(f"degradation = {degradation!r}: must be in [0, 1)")
    return power_eol / eta_s / (1.0 - degradation)


def solar_array_area(power_bol: float, solar_constant: float = SOLAR_CONSTANT) -> float:
    """Array area A_SA = P_SA(BOL)/1353 W/m², m² (eq. 117)."""
    return power_bol / solar_constant


def solar_array_mass(power_eol: float, specific_power: float = SOLAR_ARRAY_SPECIFIC_POWER) -> float:
    """Array mass = P_SA(EOL)/(40.98 W/kg), kg (FLAG P3)."""
    _positive("specific_power", specific_power)
    return power_eol / specific_power


def mixed_mode_solar_array_mass(
    thrust_power: float, load_power: float, eta_p: float = ETA_P, specific_power: float = SOLAR_ARRAY_SPECIFIC_POWER
) -> float:
    """Mixed-mode array mass (P_THR + P_load)/η_P/40.98 W/kg, kg (§14.4, FLAG P3)."""
    return solar_array_mass((thrust_power + load_power) / eta_p, specific_power)


def solar_battery_system_mass(
    power: float,
    t_shadow: float = T_SHADOW,
    t_sun: float = T_SUN,
    eta_cr: float = ETA_CR_BATTERY,
    eta_p: float = ETA_P,
    battery_specific_energy: float = AG_FE_SPECIFIC_ENERGY,
    specific_power: float = SOLAR_ARRAY_SPECIFIC_POWER,
) -> dict[str, float]:
    """Solar array + battery system delivering ``power`` W continuously (FLAG P3, eqs 114–115).

    P_SA(EOL) = [P + (P t_SH/η_CR)/t_s]/η_P; mass = P_SA/40.98 + P t_SH/(50 Wh/kg) + 6 kg/kW P_SA.
    The battery is sized at P × t_SH (no depth of discharge or efficiency), while charging
    draws P t_SH/η_CR.  Returns the breakdown (W, J, kg).
    """
    _positive("power", power)
    charge = storage_charge_energy(power, t_shadow, eta_cr)
    p_eol = solar_array_power_eol(power, charge, t_sun, eta_p)
    m_sa = solar_array_mass(p_eol, specific_power)
    m_batt = power * t_shadow / battery_specific_energy
    m_reg = regulator_mass(p_eol)
    return {
        "power_W": power,
        "charge_energy_J": charge,
        "solar_array_power_eol_W": p_eol,
        "solar_array_kg": m_sa,
        "battery_kg": m_batt,
        "regulator_kg": m_reg,
        "total_kg": m_sa + m_batt + m_reg,
    }


def solar_fuel_cell_system_mass(
    power: float,
    t_shadow: float = T_SHADOW,
    t_sun: float = T_SUN,
    eta_cr: float = ETA_CR_FCE,
    eta_p: float = ETA_P,
    specific_power: float = SOLAR_ARRAY_SPECIFIC_POWER,
) -> dict[str, float]:
    """Solar array + regenerative fuel cell (FCE) system delivering ``power`` W continuously (FLAG P4).

    SA + regulator (6 kg/kW × P_SA(EOL)) + 10 kg/kW × P (fuel cell) + 9 kg/kW × charging power
    (electrolyser) + 1.15 × reactant mass for the shadow time (eq. 118, tankage 0.15), with
    η_CR = 0.69 in eqs 114–115.  Returns the breakdown (W, J, kg).
    """
    _positive("power", power)
    charge = storage_charge_energy(power, t_shadow, eta_cr)
    charging_power = charge / t_sun
    p_eol = solar_array_power_eol(power, charge, t_sun, eta_p)
    m_sa = solar_array_mass(p_eol, specific_power)
    m_reg = regulator_mass(p_eol)
    m_fc = FUEL_CELL_KG_PER_KW * power / 1000.0
    m_el = ELECTROLYZER_KG_PER_KW * charging_power / 1000.0
    reactant = fuel_cell_mass_flow(power) * t_shadow
    m_react = (1.0 + TANKAGE_RATIO) * reactant
    return {
        "power_W": power,
        "charge_energy_J": charge,
        "charging_power_W": charging_power,
        "solar_array_power_eol_W": p_eol,
        "solar_array_kg": m_sa,
        "regulator_kg": m_reg,
        "fuel_cell_kg": m_fc,
        "electrolyzer_kg": m_el,
        "reactant_kg": reactant,
        "reactant_and_tankage_kg": m_react,
        "total_kg": m_sa + m_reg + m_fc + m_el + m_react,
    }


def power_system_comparison(power: float, **kw: Any) -> dict[str, dict[str, float]]:
    """Both static power systems for a continuous ``power`` (W), as used by ``edtsim analyze power-systems``.

    Keyword arguments ``eta_cr_battery`` / ``eta_cr_fce`` override FLAG P3/P4's η_CR.
    """
    eta_b = kw.pop("eta_cr_battery", ETA_CR_BATTERY)
    eta_f = kw.pop("eta_cr_fce", ETA_CR_FCE)
    if kw:
        raise AnalysisError(f"unknown arguments {sorted(kw)}; allowed: eta_cr_battery, eta_cr_fce")
    return {
        "solar_battery": solar_battery_system_mass(power, eta_cr=eta_b),
        "solar_fuel_cell": solar_fuel_cell_system_mass(power, eta_cr=eta_f),
    }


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

#: keys of the optional ``params["analysis"]`` block and their meaning
ANALYSIS_PARAMETERS = {
    "battery_model": "FLAG E1: literal (default) or eta_b; default: power.battery_model",
    "isp": "drag make-up rocket Isp, s (eq. 138; 450)",
    "fuel_cell_rate": "fuel-cell consumption for the break-even, kg/(kW·day) (§5.3.2; 9.7)",
    "misc_mass": "miscellaneous mass, kg (100)",
    "gas_years": "years of contactor gas carried (1)",
    "solar_array_specific_power": "W/kg (FLAG P3; 40.98)",
    "orbital_period": "orbital period for E2 and the orbit count, s (default: mean orbit.orbital_period)",
    "tether_mass": "tether mass, kg (default: ρ A L0 N from the tether parameters)",
    "anode": "contactor | bare | bare_contactor (default: tether.anode_model)",
    "length": "tether length L0, m",
    "diameter": "tether outer diameter, m",
    "hollow_inner_diameter": "hollow inner diameter, m",
    "n_tethers": "number of tethers",
    "density": "conductor density, kg/m³",
    "molecular_weight": "contactor gas molecular weight μ (argon 40)",
    "ionization_fraction": "anode ionization fraction f",
}


def _tether_declared_defaults() -> dict[str, Any]:
    """Declared default parameters of the tether component ({} if it cannot be imported)."""
    try:
        from components.tether import Tether
    except ImportError:  # pragma: no cover - the tether component is part of the package
        return {}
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

    Call :meth:`add` once per recorded step (t0 included) with the outputs keyed
    ``"component.signal"``; missing keys make the fields that need them ``None``.  Memory:
    three per-step arrays (time, load power, phase) for eq. 137, everything else streamed.
    """

    def __init__(self, params: Mapping[str, Mapping[str, Any]], dt_s: float, t0_s: float = 0.0) -> None:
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

        self._t = array("d")
        self._p = array("d")
        self._phase = array("b")
        self._prev: list[tuple[_Stat, float]] | None = None
        self._t_prev: float | None = None
        names = (
            "load_gen current current_abs vind eff_gen eff_thrusting eff_all_op thrust_all thrust_thr thrust_thrusting "
            "supply_all supply_thr supply_thrusting ion at_all at_night at_day em_at work_thr_mech period a speed "
            "soc gen_time thr_time thrusting_time eff_thrusting_mech bmag n_e"
        ).split()
        self._s = {n: _Stat() for n in names}
        self._fit_a = _LinearFit()
        self._ecc = _Stat()
        self._inc = _Unwrap()
        self._raan = _Unwrap()
        self._aop = _Unwrap()
        self._fit_aop = _LinearFit()
        self._last: dict[str, Any] = {}
        self._has: set[str] = set()

    # ----------------------------------------------------------------------------------

    def _phase_of(self, outputs: Mapping[str, Any]) -> int:
        mode = outputs.get("controller.mode")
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
            return _PHASE_GEN if outputs.get("environment.in_eclipse") else _PHASE_THR
        return _PHASE_IDLE

    def add(self, t_s: float, outputs: Mapping[str, Any]) -> None:
        """Add the outputs recorded at time ``t_s`` (s); times must increase strictly."""
        t = float(t_s)
        if not math.isfinite(t):
            raise AnalysisError(f"t_s = {t_s!r}: must be finite")
        if self._t_prev is not None and not t > self._t_prev:
            raise AnalysisError(f"t_s = {t}: must be > the previous sample's time {self._t_prev} s")
        phase = self._phase_of(outputs)
        s = self._s
        c: list[tuple[_Stat, float]] = []

        def get(key: str) -> float | None:
            v = outputs.get(key)
            if v is None or isinstance(v, tuple):
                return None
            self._has.add(key)
            return float(v)

        def put(name: str, v: float | None) -> None:
            if v is not None and math.isfinite(v):
                c.append((s[name], v))

        p = get("tether.load_power")
        cur = get("tether.current")
        eff = get("tether.efficiency")
        thrust = get("tether.thrust")
        supply = get("tether.supply_power")
        speed = get("orbit.speed")
        at = get("orbit.along_track_force")
        em_at = get("tether.force_along_track")
        thrusting = phase == _PHASE_THR and thrust is not None and thrust > 0.0
        operating = cur is not None and cur != 0.0

        put("current", cur)
        put("current_abs", None if cur is None else abs(cur))
        put("vind", get("tether.induced_voltage"))
        put("bmag", get("environment.b_magnitude"))
        put("n_e", get("environment.n_e"))
        put("ion", get("tether.ion_current"))
        put("at_all", at)
        put("em_at", em_at)
        put("period", get("orbit.orbital_period"))
        put("a", get("orbit.semimajor_axis"))
        put("speed", speed)
        put("soc", get("power.state_of_charge"))
        put("thrust_all", thrust)
        put("supply_all", supply)
        put("gen_time", 1.0 if phase == _PHASE_GEN else 0.0)
        put("thr_time", 1.0 if phase == _PHASE_THR else 0.0)
        put("thrusting_time", 1.0 if thrusting else 0.0)
        if phase == _PHASE_GEN:
            put("load_gen", p)
            put("eff_gen", eff)
            if at is not None and speed is not None:
                put("at_night", at * speed)
        if phase == _PHASE_THR:
            put("thrust_thr", thrust)
            put("supply_thr", supply)
            if at is not None and speed is not None:
                put("at_day", at * speed)
        if thrusting:
            put("thrust_thrusting", thrust)
            put("supply_thrusting", supply)
            put("eff_thrusting", eff)
            if em_at is not None and speed is not None:
                put("eff_thrusting_mech", em_at * speed)
        if operating and (phase == _PHASE_GEN or thrusting):
            put("eff_all_op", eff)

        if self._prev is not None:
            h = 0.5 * (t - self._t_prev)
            for st, v in self._prev:
                st.wsum += h * v
                st.w += h
            for st, v in c:
                st.wsum += h * v
                st.w += h
        for st, v in c:
            st.observe(v)
        self._prev = c
        self._t_prev = t

        a = get("orbit.semimajor_axis")
        if a is not None:
            self._fit_a.add(t, a)
        e = get("orbit.eccentricity")
        if e is not None:
            self._ecc.observe(e)
        for key, unwrap in (
            ("orbit.inclination", self._inc),
            ("orbit.raan", self._raan),
            ("orbit.arg_perigee", self._aop),
        ):
            v = get(key)
            if v is not None:
                unwrap.add(v)
        if self._aop.first is not None and get("orbit.arg_perigee") is not None:
            self._fit_aop.add(t, self._aop.first + self._aop.change)
        for key in ("power.energy_unserved", "power.energy_spilled", "power.external_energy", "power.state_of_charge"):
            v = get(key)
            if v is not None:
                self._last[key] = v

        self._t.append(t)
        self._p.append(p if p is not None and math.isfinite(p) else 0.0)
        self._phase.append(phase)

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

    def _weights(self) -> np.ndarray:
        t = np.frombuffer(self._t, dtype=float) if len(self._t) else np.zeros(0)
        n = t.size
        w = np.zeros(n)
        if n >= 2:
            d = np.diff(t)
            w[:-1] += 0.5 * d
            w[1:] += 0.5 * d
        return w

    def summary(self) -> dict[str, Any]:
        """The systems analysis of the samples added so far (nested, JSON-serialisable; None = not applicable)."""
        s = self._s
        an = self.params.get("analysis", {})
        cat = self.category
        gen_like = cat in ("generator", "mixed")
        thr_like = cat in ("thruster", "mixed")
        n = len(self._t)
        assumptions: dict[str, Any] = {}

        # ---- run ------------------------------------------------------------------------
        duration = (self._t[-1] - self._t[0]) if n else 0.0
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
            "t0_s": self._t[0] if n else self.t0_s,
            "orbital_period_s": period,
            "orbits": orbits,
            "generating_time_s": s["gen_time"].integral if gen_like else None,
            "thrusting_time_s": s["thrusting_time"].integral if thr_like else None,
        }

        # ---- eq. 137: leveled power and battery (E1, E2) --------------------------------
        w = self._weights()
        phase = np.frombuffer(self._phase, dtype=np.int8) if n else np.zeros(0, dtype=np.int8)
        gen_mask = phase == _PHASE_GEN
        p_all = np.frombuffer(self._p, dtype=float) if n else np.zeros(0)
        p_d = e_ex = e_def = None
        if gen_like and "tether.load_power" in self._has and gen_mask.any():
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

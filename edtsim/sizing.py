"""Static sizing of an electrodynamic tether system: mass budget, gas, fuel, break-even, power systems.

Pure functions of numbers (model-notes §11, §11.3; thesis §2.3.1, §2.4, §2.7, §5.3): tether
mass (the conductor model's ρ A L0 N), contactor gas (the contactor and cathode models'
mass flows, eqs 25, 84, FLAG C2), contactor and regulator masses (FLAG E3), drag make-up fuel
(eq. 138), fuel-cell consumption and break-even (eq. 118, §5.3.2), eq. 137's leveled power
(FLAG E1) and the static comparison of solar-array + battery / fuel-cell systems (eqs 114–118,
FLAGs P1–P4).  They are used by the run accumulator (:mod:`edtsim.analysis`) and by
``edtsim analyze power-systems``; :data:`ANALYSIS_PARAMETERS` lists the figures a scenario's
``analysis:`` section may override.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from components.constants import G0, SECONDS_PER_DAY, SOLAR_CONSTANT
from components.contract import EdtsimError
from components.models.battery import AG_FE_EFFICIENCY, AG_FE_SPECIFIC_ENERGY, REGULATOR_EFFICIENCY
from components.models.cathode import CATHODE_MASS_FLOW_MODELS, cathode_mass_flow_per_ampere_year
from components.models.conductor import ALUMINIUM_DENSITY, Conductor
from components.models.contactor import MOLECULAR_WEIGHT, anode_mass_flow_per_ampere_year

# --------------------------------------------------------------------------------------
# Constants of the systems analysis (thesis §2.3.1, §2.4, §2.7, §4.3, §5.3)
# --------------------------------------------------------------------------------------

#: Specific impulse of the LH2/LOX drag make-up rocket, s (eq. 138).
ISP_DRAG_MAKEUP = 450.0
#: Contactor (anode or cathode) hardware mass per ampere of the maximum total current, kg/A (§2.3.1, §2.4).
CONTACTOR_KG_PER_A = 5.0
#: Miscellaneous (structure, deployer) mass, kg (§5.3.1).
MISC_MASS = 100.0
#: Regulator specific mass, kg/kW of peak power handled (§2.7.4, FLAG E3).
REGULATOR_KG_PER_KW = 6.0
#: Tether conductor density, kg/m³ (aluminium, §2.5.1).
TETHER_DENSITY = ALUMINIUM_DENSITY
#: Gas reserve carried by the contactors, years (§2.3.1: "one year of gas").
GAS_YEARS = 1.0
#: Argon molecular weight μ (eq. 16b: m_i = μ m_p).
ARGON_MOLECULAR_WEIGHT = MOLECULAR_WEIGHT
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


class AnalysisError(EdtsimError, ValueError):
    """Bad input to the systems analysis (names the field and what is allowed)."""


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
    """Tether mass ρ A L0 N, kg: :attr:`components.models.conductor.Conductor.mass` (§2.5.1,
    model-notes §7; 2 mm × 20 km aluminium → 169.6 kg), with the inputs checked here."""
    _positive("length", length)
    _positive("diameter", diameter)
    _positive("hollow_inner_diameter", hollow_inner_diameter, allow_zero=True)
    if hollow_inner_diameter >= diameter:
        raise AnalysisError(f"hollow_inner_diameter = {hollow_inner_diameter!r}: must be < diameter = {diameter} m")
    conductor = Conductor(
        length0=length,
        diameter=diameter,
        hollow_inner_diameter=hollow_inner_diameter,
        n_tethers=int(n_tethers),
        density=density,
    )
    return conductor.mass


def anode_gas_kg_per_amp_year(
    molecular_weight: float = ARGON_MOLECULAR_WEIGHT, ionization_fraction: float = 1.0
) -> float:
    """Anode gas per ampere of ion current and year, m_i/(e f) × 1 yr, kg/(A·yr) (eq. 25; argon, f = 1: 13.2).

    The contactor model's :func:`~components.models.contactor.anode_mass_flow_per_ampere_year`.
    """
    _positive("molecular_weight", molecular_weight)
    f = _positive("ionization_fraction", ionization_fraction)
    if f > 1.0:
        raise AnalysisError(f"ionization_fraction = {f!r}: must be in (0, 1]")
    return anode_mass_flow_per_ampere_year(molecular_weight, f)


def cathode_gas_kg_per_amp_year(molecular_weight: float = ARGON_MOLECULAR_WEIGHT, model: str = "thesis") -> float:
    """Cathode gas per ampere of emitted current and year, kg/(A·yr) (eq. 84, FLAG C2).

    The cathode model's :func:`~components.models.cathode.cathode_mass_flow_per_ampere_year`:
    ``thesis``: 0.035 √M as stated (argon 0.221); ``acoustic``: m_i v_i/(e v_e) = √(m_i m_e)/e
    with ion- and electron-acoustic speeds at the same T_e (0.0077 √M, argon 0.049).
    """
    _positive("molecular_weight", molecular_weight)
    if model not in CATHODE_MASS_FLOW_MODELS:
        raise AnalysisError(
            f"cathode_mass_flow_model = {model!r}: must be one of {list(CATHODE_MASS_FLOW_MODELS)} (FLAG C2)"
        )
    return cathode_mass_flow_per_ampere_year(molecular_weight, model)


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
    wt = math.fsum(w.tolist())
    if battery_model == "literal":
        x = _weighted_sum(w, p) / wt if wt > 0.0 else float(p.mean())
    elif battery_model == "eta_b":
        eta_b = battery_efficiency

        def f(x: float) -> float:
            return eta_b * _weighted_sum(w, np.maximum(p - x, 0.0)) - _weighted_sum(w, np.maximum(x - p, 0.0))

        lo, hi = float(p.min()), float(p.max())
        if wt <= 0.0 or hi <= lo or f(lo) <= 0.0:
            x = lo if wt > 0.0 else float(p.mean())
        else:
            from scipy.optimize import brentq  # lazy: scipy.optimize is 0.4 s of start-up, needed only here

            x = brentq(f, lo, hi, xtol=1e-12 * max(abs(hi), 1.0), rtol=4 * np.finfo(float).eps)
    else:
        raise AnalysisError(f"battery_model = {battery_model!r}: must be one of ['literal', 'eta_b'] (FLAG E1)")
    e_ex = _weighted_sum(w, np.maximum(p - x, 0.0))
    e_def = _weighted_sum(w, np.maximum(x - p, 0.0))
    return regulator_efficiency * x, e_ex, e_def


def _weighted_sum(w: np.ndarray, v: np.ndarray) -> float:
    """Σ w v, correctly rounded (``math.fsum`` of the exact-rounded products): the same bits
    whatever adds them.  A BLAS ``dot`` chooses its summation order by its kernel (the CPU) and
    threading configuration: a 3-day sweep point run on a Dask worker (which limits the BLAS
    threads of its process) gave eq. 137's fields other last bits than the same point run here."""
    return math.fsum((w * v).tolist())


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

"""Lumped tether temperature model (model-notes §9, thesis §2.5.5, eqs 97–103).

Uniform temperature T of one tether (no internal gradients)::

    m_t C dT/dt = Q_SOLAR + Q_EARTH + Q_ALBEDO + Q_AERO + Q_OHM − ε σ_SB T⁴ A        (eq. 97a–c)
    A        = π d L                           outer (radiating) area (FLAG M2: insulation neglected)
    Q_SOLAR  = S α_s d L sin z                 only when sunlit (eq. 99; A⊥ = d L sin z)
    Q_EARTH  = ε E F A,   E = 237 W/m²,  F = (θ − sin θ cos θ)/π,  θ = asin(R_E/r)   (eq. 100a,b)
    Q_ALBEDO = 0.3 S α_s F A cos z             only when cos z > 0 (eq. 101, FLAG T4: kept
                                               although "not exactly correct" at the terminator)
    Q_AERO   = ½ ρ_atm V_rel³ d L              (eq. 102, Stanton number 1; FLAG T3: A⊥ = d L)
    Q_OHM    = I² R_T (contactor), ∫ I² dR (bare, FLAG B8)

z is the solar zenith angle of the sub-vehicle point (eq. 98).  FLAG T1: C is not stated;
aluminium, C = 900 J/(kg·K).  ε = 0.9, α_s = 0.2, S = 1353 W/m² (anodized aluminium, NASA).
FLAG T2 (shadow) is the environment's: the model takes a ``sunlit`` flag.  FLAG T5: the
sunspot number does not enter the solar heating.

Radiative equilibrium at 300 km (F = 0.3141): about 190 K with the Earth's IR only, 206 K
with noon albedo (sin z ≈ 0), 234 K with the Sun near the horizon (model-notes §9).

Integration: classical RK4 with sub-steps no longer than ``max_substep`` (10 s by default)
nor than half the linearised thermal time constant m C/(4 ε σ T³ A) (about 12 min for a
2 mm wire), so a 60 s macro step is integrated accurately and stably.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import NamedTuple

from components.constants import ALBEDO, EARTH_IR, R_EARTH, SIGMA_SB, SOLAR_CONSTANT
from components.models.lazy_scipy import brentq

#: Specific heat of aluminium, J/(kg·K) (FLAG T1).
SPECIFIC_HEAT_AL = 900.0
#: Emissivity and solar absorptivity of anodized aluminium (§2.5.5).
EMISSIVITY = 0.9
ABSORPTIVITY = 0.2
#: Default longest RK4 sub-step, s.
MAX_SUBSTEP = 10.0


def earth_view_factor(radius: float) -> float:
    """Earth view factor F = (θ − sin θ cos θ)/π, θ = asin(R_E/r) (eq. 100a); r in m."""
    theta = math.asin(min(1.0, R_EARTH / radius))
    return (theta - math.sin(theta) * math.cos(theta)) / math.pi


def solar_declination(month: float) -> float:
    """Solar declination DECL = −23.5° cos(π M/6), rad (§2.5.5; M = month number 1–12)."""
    return math.radians(-23.5 * math.cos(math.pi * month / 6.0))


def cos_zenith(latitude: float, declination: float, hour_angle: float) -> float:
    """cos z = sin LAT sin DECL + cos LAT cos DECL cos HRANG (eq. 98); angles in rad."""
    return math.sin(latitude) * math.sin(declination) + math.cos(latitude) * math.cos(declination) * math.cos(
        hour_angle
    )


@dataclass(frozen=True)
class ThermalProperties:
    """Thermal properties of one tether.

    Attributes
    ----------
    mass:
        Tether (conductor) mass m_t, kg.
    diameter:
        Outer diameter d, m (radiating and sun-projected width).
    length:
        Length L, m.
    specific_heat:
        C, J/(kg·K) (FLAG T1).
    emissivity, absorptivity:
        ε and α_s.
    solar_constant, earth_ir, albedo:
        S (W/m², eq. 99), E (W/m², eq. 100b) and the albedo fraction (eq. 101).
    aero_heating:
        Include Q_AERO (eq. 102).
    """

    mass: float
    diameter: float
    length: float
    specific_heat: float = SPECIFIC_HEAT_AL
    emissivity: float = EMISSIVITY
    absorptivity: float = ABSORPTIVITY
    solar_constant: float = SOLAR_CONSTANT
    earth_ir: float = EARTH_IR
    albedo: float = ALBEDO
    aero_heating: bool = True

    @property
    def area(self) -> float:
        """Outer area A = π d L, m² (eq. 97c)."""
        return math.pi * self.diameter * self.length

    @property
    def heat_capacity(self) -> float:
        """m_t C, J/K."""
        return self.mass * self.specific_heat


@dataclass(frozen=True)
class ThermalEnvironment:
    """Environment inputs of eqs 98–102, held over a macro step.

    Attributes
    ----------
    sunlit:
        Not in the Earth's shadow (FLAG T2).
    cos_zenith:
        cos z of the sub-vehicle point (eq. 98).
    view_factor:
        Earth view factor F (eq. 100a).
    rho_atm:
        Atmospheric density, kg/m³ (eq. 102).
    relative_speed:
        |V_rel| to the co-rotating atmosphere, m/s (eq. 102).
    """

    sunlit: bool
    cos_zenith: float
    view_factor: float
    rho_atm: float = 0.0
    relative_speed: float = 0.0


class HeatFlows(NamedTuple):
    """The terms of eq. 97, W (positive into the tether except ``radiated``)."""

    solar: float
    earth: float
    albedo: float
    aero: float
    ohmic: float
    radiated: float

    @property
    def net(self) -> float:
        """Q_IN − Q_OUT, W."""
        return self.solar + self.earth + self.albedo + self.aero + self.ohmic - self.radiated


OhmicHeat = float | Callable[[float], float]


def _ohmic(ohmic: OhmicHeat, temperature: float) -> float:
    return ohmic(temperature) if callable(ohmic) else float(ohmic)


def _absorbed(props: ThermalProperties, env: ThermalEnvironment) -> tuple[float, float, float, float, float]:
    """(Q_SOLAR, Q_EARTH, Q_ALBEDO, Q_AERO, A), W and m² (eqs 99–102, 97c)."""
    d_l = props.diameter * props.length
    area = math.pi * d_l
    cz = max(-1.0, min(1.0, env.cos_zenith))
    sin_z = math.sqrt(1.0 - cz * cz)
    s_alpha = props.solar_constant * props.absorptivity
    solar = s_alpha * d_l * sin_z if env.sunlit else 0.0  # eq. 99
    earth = props.emissivity * props.earth_ir * env.view_factor * area  # eq. 100b
    albedo = props.albedo * s_alpha * env.view_factor * area * cz if cz > 0.0 else 0.0  # eq. 101, FLAG T4
    aero = 0.5 * env.rho_atm * env.relative_speed**3 * d_l if props.aero_heating else 0.0  # eq. 102, FLAG T3
    return solar, earth, albedo, aero, area


def external_heat(props: ThermalProperties, env: ThermalEnvironment) -> float:
    """Temperature-independent absorbed heat Q_SOLAR + Q_EARTH + Q_ALBEDO + Q_AERO, W (eqs 99–102)."""
    return sum(_absorbed(props, env)[:4])


def heat_flows(
    temperature: float, props: ThermalProperties, env: ThermalEnvironment, ohmic: OhmicHeat = 0.0
) -> HeatFlows:
    """Every term of eq. 97 at temperature T (K); ``ohmic`` is Q_OHM in W or a function of T."""
    solar, earth, albedo, aero, area = _absorbed(props, env)
    radiated = props.emissivity * SIGMA_SB * temperature**4 * area  # eq. 97c
    return HeatFlows(solar, earth, albedo, aero, _ohmic(ohmic, temperature), radiated)


def temperature_rate(
    temperature: float, props: ThermalProperties, env: ThermalEnvironment, ohmic: OhmicHeat = 0.0
) -> float:
    """dT/dt = (Q_IN − Q_OUT)/(m_t C), K/s (eq. 97a)."""
    return heat_flows(temperature, props, env, ohmic).net / props.heat_capacity


def thermal_time_constant(temperature: float, props: ThermalProperties) -> float:
    """Linearised radiative time constant m_t C/(4 ε σ T³ A), s."""
    return props.heat_capacity / (4.0 * props.emissivity * SIGMA_SB * max(temperature, 1.0) ** 3 * props.area)


def integrate_temperature(
    temperature: float,
    dt: float,
    props: ThermalProperties,
    env: ThermalEnvironment,
    ohmic: OhmicHeat = 0.0,
    max_substep: float = MAX_SUBSTEP,
) -> float:
    """Advance T over ``dt`` seconds with the inputs held (RK4 sub-steps; eq. 97).

    ``ohmic`` is Q_OHM in W, or a function Q_OHM(T) (e.g. I² R_T(T) with the current held).
    Sub-steps are at most ``max_substep`` and at most half the radiative time constant.
    """
    if dt <= 0.0:
        return float(temperature)
    q_ext = external_heat(props, env)
    cap = props.heat_capacity
    k_rad = props.emissivity * SIGMA_SB * props.area
    const_ohm = None if callable(ohmic) else float(ohmic)

    def rate(t: float) -> float:
        q = const_ohm if const_ohm is not None else ohmic(t)
        return (q_ext + q - k_rad * t * t * t * t) / cap

    def rk4(t: float, h: float, k1: float) -> float:
        k2 = rate(t + 0.5 * h * k1)
        k3 = rate(t + 0.5 * h * k2)
        k4 = rate(t + h * k3)
        return t + h * (k1 + 2.0 * k2 + 2.0 * k3 + k4) / 6.0

    h_max = min(max_substep, 0.5 * thermal_time_constant(temperature, props))
    n = max(1, math.ceil(dt / h_max - 1e-12))
    h = dt / n
    t = float(temperature)
    for _ in range(n):
        k1 = rate(t)
        t_next = rk4(t, h, k1) if abs(h * k1) <= _MAX_RELATIVE_CHANGE * t else math.nan
        if not (t_next > 0.0 and math.isfinite(t_next)):
            return _integrate_adaptive(float(temperature), dt, rate, props, max_substep, rk4)
        t = t_next
    return t


#: largest relative temperature change h·dT/dt of one fixed sub-step before the step is redone adaptively
_MAX_RELATIVE_CHANGE = 0.25


def _integrate_adaptive(temperature, dt, rate, props, max_substep, rk4) -> float:  # noqa: ANN001
    """The same RK4 over ``dt`` with each sub-step re-chosen from the current temperature: at most
    ``max_substep``, half the radiative time constant at T and a tenth of T/|dT/dt| (a fast heating
    — a light tether with a large ohmic heat — no longer overshoots).  Used only when the fixed
    sub-steps of :func:`integrate_temperature` go unstable."""
    t, left = temperature, dt
    while left > 1e-12 * dt:
        k1 = rate(t)
        h = min(left, max_substep, 0.5 * thermal_time_constant(t, props), 0.1 * t / max(abs(k1), 1e-300))
        if h < min(left, 1e-9 * dt):
            raise ValueError(f"tether temperature {t} K: thermal step unstable or inputs unphysical")
        t_next = rk4(t, h, k1)
        if not t_next > 0.0 or not math.isfinite(t_next):
            raise ValueError(f"tether temperature became {t_next} K: thermal step unstable or inputs unphysical")
        t, left = t_next, left - h
    return t


def equilibrium_temperature(props: ThermalProperties, env: ThermalEnvironment, ohmic: OhmicHeat = 0.0) -> float:
    """Temperature where Q_IN = Q_OUT (eq. 97 with dT/dt = 0), K."""

    def net(t: float) -> float:
        return heat_flows(t, props, env, ohmic).net

    lo, hi = 1.0, 400.0
    while net(hi) > 0.0:
        hi *= 2.0
        if hi > 1e5:
            raise ValueError("no radiative equilibrium below 1e5 K")
    return brentq(net, lo, hi, xtol=1e-10, rtol=4.5e-15)

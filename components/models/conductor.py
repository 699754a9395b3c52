"""Tether conductor: resistivity, thermal length, resistance and mass (model-notes §7, thesis §2.5.1–2.5.3).

Aluminium conductor (density 2700 kg/m³)::

    ρ_e(T) = (−0.1497 + 3.8885e-3 T + 2.3237e-5 T²) × 1e-8  Ω·m        (eq. 85a)
    L(T)   = L0 [1 + 12.9e-6 (T − 273.15)]                              (eq. 85b, FLAG M1: CTE kept as printed)
    R_T    = ρ_e(T) L(T) / A,   A = π (r_o² − r_h²)                     (hollow tether, §2.5.2)
    N parallel tethers on one contactor: R_eff = (Σ 1/R_n)⁻¹ = R_T / N  (§2.5.3)
    mass   = 2700 kg/m³ × A × L0 × N                                    (insulation neglected, FLAG M2)

A superconducting tether (§2.5.6, Figs 32f,g) simply has R_T = 0; its cooling mass is not
modelled here.

The fit 85a is "a good fit for temperatures around 200 K"; it goes negative below 32.3 K
and is clamped at zero there (:func:`resistivity`).  Plain ``math`` floats: these run at
every macro step and inside the thermal sub-steps.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

#: Density of the aluminium conductor, kg/m³ (§2.5.1).
ALUMINIUM_DENSITY = 2700.0
#: Linear thermal-expansion coefficient of eq. 85b, 1/K (FLAG M1: about half of bulk Al, kept as printed).
THESIS_CTE = 12.9e-6
#: Reference temperature of eq. 85b, K.
T_REF_LENGTH = 273.15
#: Coefficients of eq. 85a (resistivity in units of 1e-8 Ω·m).
_RHO_C0, _RHO_C1, _RHO_C2 = -0.1497, 3.8885e-3, 2.3237e-5
#: the coefficients (c0, c1, c2) of eq. 85a, for the compiled kernel (components/kernels/tether.pyx)
RESISTIVITY_COEFFICIENTS = (_RHO_C0, _RHO_C1, _RHO_C2)
#: Temperature range in which the fit of eq. 85a is used without comment (outside: validity flag), K.
RESISTIVITY_FIT_RANGE = (100.0, 500.0)


def resistivity(temperature: float) -> float:
    """Electrical resistivity of the aluminium conductor ρ_e(T), Ω·m (eq. 85a).

    Clamped at 0 where the quadratic fit goes negative (T < 32.3 K).
    """
    t = float(temperature)
    rho = (_RHO_C0 + t * (_RHO_C1 + _RHO_C2 * t)) * 1e-8
    return rho if rho > 0.0 else 0.0


def resistivity_derivative(temperature: float) -> float:
    """dρ_e/dT, Ω·m/K (derivative of eq. 85a; 0 where the clamp is active)."""
    t = float(temperature)
    if resistivity(t) <= 0.0:
        return 0.0
    return (_RHO_C1 + 2.0 * _RHO_C2 * t) * 1e-8


def length_at_temperature(length0: float, temperature: float, cte: float = THESIS_CTE) -> float:
    """Thermal length L(T) = L0 [1 + cte (T − 273.15)], m (eq. 85b, FLAG M1)."""
    return length0 * (1.0 + cte * (temperature - T_REF_LENGTH))


def conducting_area(diameter: float, hollow_inner_diameter: float = 0.0) -> float:
    """Conducting cross-section A = π (r_o² − r_h²), m² (solid: r_h = 0; §2.5.2)."""
    return 0.25 * math.pi * (diameter * diameter - hollow_inner_diameter * hollow_inner_diameter)


@dataclass(frozen=True)
class Conductor:
    """Geometry and material of the N parallel tethers (§2.5.1–2.5.3).

    Attributes
    ----------
    length0:
        Length L0 of each tether at 273.15 K, m.
    diameter:
        Outer diameter d of each tether, m (also the thermal and OML collecting diameter).
    hollow_inner_diameter:
        Inner diameter of a hollow tether, m (0 for a solid wire).
    n_tethers:
        Number N of identical tethers in parallel on one contactor.
    superconducting:
        R_T = 0 (§2.5.6); cooling is not modelled.
    density:
        Conductor density, kg/m³.
    cte:
        Thermal-expansion coefficient of eq. 85b, 1/K (FLAG M1).
    """

    length0: float = 20e3
    diameter: float = 2e-3
    hollow_inner_diameter: float = 0.0
    n_tethers: int = 1
    superconducting: bool = False
    density: float = ALUMINIUM_DENSITY
    cte: float = THESIS_CTE

    @property
    def area(self) -> float:
        """Conducting cross-section of one tether, m²."""
        return conducting_area(self.diameter, self.hollow_inner_diameter)

    def length(self, temperature: float) -> float:
        """Tether length L(T), m (eq. 85b)."""
        return length_at_temperature(self.length0, temperature, self.cte)

    def conductivity(self, temperature: float) -> float:
        """σ = 1/ρ_e(T), S/m (eq. 85a); ``inf`` for a superconducting tether."""
        rho = resistivity(temperature)
        if self.superconducting or rho <= 0.0:
            return math.inf
        return 1.0 / rho

    def resistance_single(self, temperature: float) -> float:
        """Resistance of one tether R_T = ρ_e(T) L(T) / A, Ω (eq. 85a,b)."""
        if self.superconducting:
            return 0.0
        return resistivity(temperature) * self.length(temperature) / self.area

    def resistance(self, temperature: float) -> float:
        """Effective resistance of the N parallel tethers R_T/N, Ω (§2.5.3)."""
        return self.resistance_single(temperature) / self.n_tethers

    def resistance_function(self) -> Callable[[float], float]:
        """:meth:`resistance` as a closure of T (K) with the geometry hoisted: the same
        floating-point operations (eqs 85a,b; bit-identical, checked in the tests) for the
        temperature integration, which evaluates it at every RK4 stage."""
        n = self.n_tethers
        if self.superconducting:
            return lambda temperature: 0.0 / n
        area = self.area
        length0 = self.length0
        cte = self.cte

        def resistance(temperature: float) -> float:
            t = float(temperature)
            rho = (_RHO_C0 + t * (_RHO_C1 + _RHO_C2 * t)) * 1e-8
            rho = rho if rho > 0.0 else 0.0
            return rho * (length0 * (1.0 + cte * (t - T_REF_LENGTH))) / area / n

        return resistance

    @property
    def mass(self) -> float:
        """Total conductor mass 2700 × A × L0 × N, kg (§2.5.1; insulation neglected)."""
        return self.density * self.area * self.length0 * self.n_tethers

    @property
    def mass_single(self) -> float:
        """Mass of one tether, kg."""
        return self.density * self.area * self.length0

"""Cathodic plasma contactor (model-notes §4, thesis §2.4, eqs 81–84).

Voltage drop across the emitted cloud (eqs 82–83)::

    ΔV_C = (kT_e/e) ln(n_e0 / n_e∞),   n_e0 = I / (e v_e 4π a0²)

with the emitted electron current taken as the total current I (ion collection
neglected), a0 = 5 cm the exit radius and n_e∞ the ambient (IRI) density.

FLAG C1: T_e and v_e are not stated; Fig. 6 uses electrons "with an energy of around 5 eV",
so kT_e/e = 5 V and v_e = sqrt(2·5 eV/m_e) = 1.33e6 m/s.  The drop is tens of volts (about
40 V at 10 A, n_e∞ = 5e11 m⁻³) and insensitive to this choice.  The guard n_e0 > n_e∞ is
enforced: where the exit density would not exceed the ambient density the drop is 0 (never
negative) and :attr:`CathodeModel.guard_active` reports it.

FLAG C3: eq. 140 writes the cathode term as A ln(α/I) with A = −kT_e/e and
α = e v_e 4π a0² n_e∞; its differential resistance −A/I = +kT_e/(eI) (eq. 141b) is
:meth:`CathodeModel.differential_resistance`.

Gas flow (eq. 84): ṁ/I = m_i v_i/(e v_e), "for typical values" 0.035 √M kg/(A·yr)
(0.22 kg/(A·yr) for argon).  FLAG C2: with v_i the ion-acoustic and v_e the
electron-acoustic speed at the same T_e the ratio is √(m_i m_e)/e = 0.0077 √M kg/(A·yr);
the stated 0.035 √M is the default (``model="thesis"``), the derivable value is
``model="acoustic"``.
"""

from __future__ import annotations

import math

from components.constants import E_CHARGE, M_E, M_P, SECONDS_PER_YEAR

#: Default cathode electron temperature kT_e/e, V (FLAG C1).
ELECTRON_TEMPERATURE_V = 5.0
#: Default cathode exit radius a0, m (§2.4).
EXIT_RADIUS = 0.05
#: Thesis coefficient of eq. 84, kg/(A·yr) per √M (FLAG C2).
THESIS_MASS_FLOW_COEFF = 0.035
#: Allowed cathode gas-flow models (FLAG C2).
CATHODE_MASS_FLOW_MODELS = ("thesis", "acoustic")


def electron_velocity(energy_ev: float = ELECTRON_TEMPERATURE_V) -> float:
    """Electron exit velocity v_e = sqrt(2 E/m_e) for an energy E in eV, m/s (FLAG C1)."""
    return math.sqrt(2.0 * energy_ev * E_CHARGE / M_E)


def exit_density(current: float, velocity: float, exit_radius: float = EXIT_RADIUS) -> float:
    """Electron density at the cathode exit n_e0 = I/(e v_e 4π a0²), m⁻³ (eq. 83)."""
    return current / (E_CHARGE * velocity * 4.0 * math.pi * exit_radius * exit_radius)


class CathodeModel:
    """Eqs 82–83 for fixed ambient conditions, evaluated fast as a function of the current.

    Parameters
    ----------
    n_e:
        Ambient electron density n_e∞, m⁻³ (> 0).
    electron_temperature:
        kT_e/e, V (FLAG C1, default 5 V).
    exit_radius:
        a0, m (default 5 cm).
    electron_energy:
        Energy of the emitted electrons for v_e, eV (FLAG C1: defaults to the same value as
        ``electron_temperature``).
    """

    __slots__ = ("n_e", "electron_temperature", "exit_radius", "velocity", "reference_current")

    def __init__(
        self,
        n_e: float,
        electron_temperature: float = ELECTRON_TEMPERATURE_V,
        exit_radius: float = EXIT_RADIUS,
        electron_energy: float | None = None,
    ) -> None:
        if not n_e > 0.0:
            raise ValueError(f"n_e = {n_e!r} m-3: the cathode model needs an ambient electron density > 0")
        self.n_e = float(n_e)
        self.electron_temperature = float(electron_temperature)
        self.exit_radius = float(exit_radius)
        self.velocity = electron_velocity(electron_temperature if electron_energy is None else electron_energy)
        #: current at which n_e0 = n_e∞ (the α of eq. 140, FLAG C3), A
        self.reference_current = E_CHARGE * self.velocity * 4.0 * math.pi * exit_radius * exit_radius * self.n_e

    def drop(self, current: float) -> float:
        """ΔV_C(I) = (kT_e/e) ln(I/α) ≥ 0, V (eqs 82–83 with the n_e0 > n_e∞ guard)."""
        if current <= self.reference_current:
            return 0.0
        return self.electron_temperature * math.log(current / self.reference_current)

    __call__ = drop

    def guard_active(self, current: float) -> bool:
        """True when I > 0 but n_e0 ≤ n_e∞ (the drop is clamped to 0, FLAG C1 guard)."""
        return 0.0 < current <= self.reference_current

    def differential_resistance(self, current: float) -> float:
        """dΔV_C/dI = kT_e/(e I), Ω (the −A/I of eq. 141b, FLAG C3); 0 inside the guard."""
        if current <= self.reference_current:
            return 0.0
        return self.electron_temperature / current


class IdealCathode:
    """Ideal electron emission at the cathode end: ΔV_C = 0 at every current (no contactor model;
    the "ideal contact" of tether codes such as TEMPEST).  Same interface as :class:`CathodeModel`."""

    __slots__ = ()

    def drop(self, current: float) -> float:
        return 0.0

    __call__ = drop

    def guard_active(self, current: float) -> bool:
        return False

    def differential_resistance(self, current: float) -> float:
        return 0.0


#: Allowed cathode models: eqs 82–83, or ideal contact (ΔV_C = 0)
CATHODE_MODELS = ("contactor", "ideal")


def cathode_drop(
    current: float,
    n_e: float,
    electron_temperature: float = ELECTRON_TEMPERATURE_V,
    exit_radius: float = EXIT_RADIUS,
    electron_energy: float | None = None,
) -> float:
    """Cathode voltage drop ΔV_C, V (eqs 82–83, FLAG C1); see :class:`CathodeModel`."""
    return CathodeModel(n_e, electron_temperature, exit_radius, electron_energy).drop(current)


def cathode_mass_flow_coefficient(molecular_weight: float = 40.0, model: str = "thesis") -> float:
    """ṁ/I of the cathode, kg/(A·s) (eq. 84, FLAG C2).

    ``thesis``: 0.035 √M kg/(A·yr) (the stated value, 0.22 kg/(A·yr) for argon);
    ``acoustic``: √(m_i m_e)/e (ion-acoustic over electron-acoustic speed, 0.0077 √M kg/(A·yr)).
    """
    if model == "acoustic":
        return math.sqrt(molecular_weight * M_P * M_E) / E_CHARGE
    return cathode_mass_flow_per_ampere_year(molecular_weight, model) / SECONDS_PER_YEAR


def cathode_mass_flow_per_ampere_year(molecular_weight: float = 40.0, model: str = "thesis") -> float:
    """ṁ/I of the cathode per year, kg/(A·yr) (eq. 84, FLAG C2): the stated 0.035 √M (``thesis``)
    or √(m_i m_e)/e × 1 yr (``acoustic``)."""
    if model == "thesis":
        return THESIS_MASS_FLOW_COEFF * math.sqrt(molecular_weight)
    if model == "acoustic":
        return cathode_mass_flow_coefficient(molecular_weight, model) * SECONDS_PER_YEAR
    raise ValueError(f"cathode mass-flow model {model!r}: use one of {list(CATHODE_MASS_FLOW_MODELS)}")


def cathode_mass_flow(current: float, molecular_weight: float = 40.0, model: str = "thesis") -> float:
    """Cathode gas mass flow at total current I, kg/s (eq. 84, FLAG C2)."""
    return abs(current) * cathode_mass_flow_coefficient(molecular_weight, model)

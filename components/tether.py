"""The tether component: circuit, anode/cathode contactors, radiation impedance, conductor and
temperature (thesis §2.2–2.6, §4.3; model-notes §1–7, §9, §14).

Each macro step (docs/design.md, "Step semantics"):

1. the tether temperature T (eq. 97, the only continuous state) is integrated over the step
   with the new environment inputs held and the ohmic heat of the previous operating point
   (the current distribution is held, so Q_OHM scales with R_T(T)/R_T(T_prev); FLAG B8 for
   bare tethers); with ``thermal_model = fixed`` T stays at ``fixed_temperature`` (ODE off) and
   L(T), R_T(T) follow from it; ``fixed_resistance`` > 0 holds R_T itself (the bare wire's σ is
   then L(T)/(R_T N A));
2. the operating point is solved at the end time with L(T), R_T(T) (eq. 85) and the inputs:
   V_ind = (v × B)·L(T) û_r (eq. 2b; inertial v by default, the co-rotating-plasma velocity
   v − ω_E × r is the option ``velocity_frame = corotating``), J_e∞ = ``j_e_sat``, Z_I(n_e)
   (eq. 113), the cathode drop of eqs 82–83 (``cathode_model = ideal``: ΔV_C = 0, ideal contact),
   the OML ion collection of a bare generator's negative part when ``ion_collection`` is on
   (FLAG B9, ion mass ``ion_mass_number``; off by default as in the thesis), and the mode and
   set points of the controller:

   ===================  =========================================================================
   mode                 operating point (components.models.operating)
   ===================  =========================================================================
   IDLE                 open circuit, I = 0
   GENERATOR_MAX_POWER  maximum load power (eqs 140–141b; bare: over ϕ_A)
   GENERATOR_LIMITED    §14.2 (FLAGs K1–K3): clip to ``power_upper_cmd`` on the high-efficiency
                        side; with a contactor (contactor, bare + contactor) ramp I_ia0 by
                        ``ion_current_step`` up to ``ion_current_cap_cmd`` below ``power_lower_cmd``
                        (cap = command: fixed I_ia0); pure bare tether: the upper limit only
   GENERATOR_FIXED_LOAD eq. 4a closed through R_L = ``load_resistance_cmd`` (Ω): contactor
                        V_ind − V_loss(I) = I R_L; bare: V_load(ϕ_A) = I_L R_L (no power tracking)
   THRUSTER_CURRENT     eq. 4d at I = ``setpoint_cmd`` (A) — contactor tether only
   THRUSTER_VOLTAGE     eq. 4d at V_PS = ``setpoint_cmd`` (V); off below V_PS(I_ia0)
   THRUSTER_POWER       I V_PS(I) = ``setpoint_cmd`` (W)
   THRUSTER_THRUST      I = F/(L B sin θ_LB), F = ``setpoint_cmd`` (N, FLAG K4)
   BARE_THRUSTER        bare tether only: φ_A = 0, bare length ``bare_length``, thrust cap
                        ``thrust_cap_cmd`` (N, 0 = none) by 100 m shortening (§5.4, §5.7.2)
   ===================  =========================================================================

   A mode the anode model cannot run (a contactor-thruster mode on a bare tether, a bare
   thruster on a contactor tether; the thesis rejects bare + contactor thrusting) is a
   :class:`~components.contract.StepError`; a scenario that would command one is refused before
   its first step (:meth:`Tether.scenario_problems`).  A physically valid absence of an operating point
   (V_ind too low) is not an error: the current is 0 and ``has_operating_point`` is False.

Sign conventions: ``current`` is the magnitude of the circuit current (load/cathode current,
all tethers); it flows along the EMF in generator mode (up the tether for the baseline
prograde orbit) and against it in thruster mode.  ``f_em_eci`` = (∫I dy) û_I × B (eq. 124,
bare FLAG), ``force_along_track`` = F·v̂ (> 0 accelerates, < 0 drag).

``validity_code`` is the bitmask of :data:`components.models.operating.VALIDITY_BITS`:

====  ========================  ========================================================  ======
bit   name                      meaning                                                   severe
====  ========================  ========================================================  ======
0     alpha_bar_over_limit      ᾱ = a0/λ_n0 > ``alpha_bar_limit`` (eq. 59a invalid)       yes
1     no_operating_point        no operating point, I = 0                                 no
2     ion_current_clipped       the target needed I < I_ia0; I = I_ia0 used               no
3     impedance_clamped         Z_I fit clamped (FLAG Z3)                                 no
4     cathode_guard             n_e0 ≤ n_e∞, cathode drop clamped to 0 (FLAG C1)          no
5     thruster_off              V_sup below the minimum, or zero set point               no
6     anode_guard               eq. 59a log guard active (FLAG N5)                        no
7     ion_current_at_cap        I_ia0 at its cap and P_max still below power_lower        no
8     power_limited             generator clipped to power_upper                          no
9     ion_current_raised        I_ia0 raised above the command to reach power_lower       no
10    thrust_limited            bare thruster shortened for the thrust cap                no
11    temperature_out_of_fit    T outside [100, 500] K (eq. 85a fit range)                no
12    solver_failure            a solver did not converge                                 yes
====  ========================  ========================================================  ======

``model_valid`` = no severe bit set.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from operator import attrgetter
from typing import Any, ClassVar

from components import kernels
from components.constants import AMU, E_CHARGE, EPS0, K_B, M_E, MU_EARTH, OMEGA_EARTH_SIDEREAL, R_EARTH, SIGMA_SB
from components.contract import (
    NS_PER_S,
    Component,
    FieldProblem,
    Kind,
    ParameterError,
    StepError,
    choice,
    inp,
    out,
    par,
    vec,
)
from components.controller import Controller
from components.models import bare
from components.models import operating as op
from components.models.cathode import (
    CATHODE_MASS_FLOW_MODELS,
    CATHODE_MODELS,
    CathodeModel,
    IdealCathode,
    cathode_mass_flow,
    cathode_mass_flow_coefficient,
    electron_velocity,
)
from components.models.conductor import RESISTIVITY_COEFFICIENTS, RESISTIVITY_FIT_RANGE, T_REF_LENGTH, Conductor
from components.models.contactor import (
    BETA16,
    FULL_IONIZATION_TOLERANCE,
    NU_COEFF,
    ContactorAnode,
    anode_mass_flow,
    ion_mass,
)
from components.models.equinoctial import apsis_altitudes
from components.models.impedance import FITS, IMPEDANCE_MODELS, radiation_impedance
from components.models.thermal import ThermalEnvironment, ThermalProperties, integrate_temperature
from components.modes import GENERATOR_MODES, Mode

#: the compiled temperature integration (components/kernels/tether.pyx), or None: pure path
_K = kernels.load("tether")

ANODE_MODELS = ("contactor", "bare", "bare_contactor")
_MODE_CHOICES = tuple(int(m) for m in Mode)
_CONTACTOR_THRUSTER_MODES = frozenset(
    {Mode.THRUSTER_CURRENT, Mode.THRUSTER_VOLTAGE, Mode.THRUSTER_POWER, Mode.THRUSTER_THRUST}
)
#: modes each anode model can run
SUPPORTED_MODES = {
    "contactor": frozenset({Mode.IDLE, *GENERATOR_MODES, *_CONTACTOR_THRUSTER_MODES}),
    "bare": frozenset({Mode.IDLE, *GENERATOR_MODES, Mode.BARE_THRUSTER}),
    "bare_contactor": frozenset({Mode.IDLE, *GENERATOR_MODES}),
}

#: an upper bound of the geomagnetic field at the surface (IGRF's strongest, ≈ 6.7e-5 T near the
#: south magnetic pole, rounded up), T; scaled by (R_E/r)³ for the largest field of an orbit
B_SURFACE_MAX = 7.0e-5

_R0 = R_EARTH + 300e3
_V0 = math.sqrt(3.986004e14 / _R0)
_N_E0 = 5e11
_T_E0 = 1500.0
_J0 = E_CHARGE * _N_E0 * math.sqrt(K_B * _T_E0 / (2.0 * math.pi * M_E))

#: outputs copied unchanged from the fields of the same name of the operating point
#: (:class:`components.models.operating.OperatingPoint`)
_POINT_OUTPUTS = (
    "current",
    "anode_drop",
    "cathode_drop",
    "impedance_drop",
    "load_power",
    "load_voltage",
    "load_resistance",
    "supply_voltage",
    "supply_power",
    "efficiency",
    "cloud_radius",
    "anode_current",
    "current_integral",
    "ohmic_heat",
    "alpha_bar",
    "resistive_drop",
)
_point_outputs = attrgetter(*_POINT_OUTPUTS)


def conductor_of(params: Mapping[str, Any]) -> Conductor:
    """The conductor (eq. 85) of a tether parameter set (``Tether.params`` or a scenario's ``tether`` section)."""
    return Conductor(
        length0=params["length"],
        diameter=params["diameter"],
        hollow_inner_diameter=params["hollow_inner_diameter"],
        n_tethers=params["n_tethers"],
        superconducting=params["superconducting"],
        density=params["conductor_density"],
        cte=params["thermal_expansion"],
    )


def contactor_anode(params: Mapping[str, Any], ion_current: float, b: float, j_e_sat: float) -> ContactorAnode:
    """The anode contactor (eq. 24 / 59a) of a tether parameter set at I_ia0, |B| (T) and J_e∞ (A/m2)."""
    return ContactorAnode(
        ion_current,
        b,
        j_e_sat,
        molecular_weight=params["gas_molecular_weight"],
        ionization_fraction=params["ionization_fraction"],
        gas_velocity=params["gas_velocity"],
        exit_radius=params["exit_radius"],
        sigma_en=params["sigma_en"],
        full_ionization_tolerance=FULL_IONIZATION_TOLERANCE,
    )


class Tether(Component):
    """Electrodynamic tether: operating-point solver and lumped temperature (§2.2–2.6, §4.3)."""

    name = "tether"

    SIGNALS = (
        # --- parameters: conductor (§2.5.1–2.5.3, eq. 85) --------------------------------
        par("length", "m", "tether length L0 at 273.15 K (each tether)", 20.0e3, min=100.0, max=1.0e6),
        par(
            "diameter",
            "m",
            "outer diameter of each tether (conductor; OML and thermal width)",
            2.0e-3,
            min=1e-5,
            max=0.1,
        ),
        par(
            "hollow_inner_diameter",
            "m",
            "inner diameter of a hollow tether (0 = solid); must be < diameter (§2.5.2)",
            0.0,
            min=0.0,
            max=0.1,
        ),
        par(
            "n_tethers",
            "1",
            "number of identical tethers in parallel on one contactor (§2.5.3)",
            1,
            kind=Kind.INTEGER,
            min=1,
            max=1000,
        ),
        par(
            "superconducting",
            "",
            "R_T = 0 (§2.5.6, Figs 32f,g; cooling not modelled); contactor tether only",
            False,
            kind=Kind.BOOLEAN,
        ),
        par("conductor_density", "kg/m3", "conductor density (aluminium)", 2700.0, min=1.0, max=30000.0),
        par(
            "thermal_expansion",
            "1/K",
            "linear expansion coefficient of eq. 85b (FLAG M1: 12.9e-6 as printed)",
            12.9e-6,
            min=0.0,
            max=1e-4,
            flag="M1",
        ),
        # --- parameters: anode ------------------------------------------------------------
        choice(
            "anode_model",
            "contactor (eq. 24 / 59a), bare (OML, §2.3.3) or bare_contactor (bare + tip contactor)",
            ANODE_MODELS,
            "contactor",
        ),
        par(
            "ionization_fraction",
            "1",
            "contactor ionization fraction f: eq. 24 when f ≥ 1 − 1e-9, else eq. 59a (FLAG N8: 0.99999)",
            0.99999,
            min=1e-6,
            max=1.0,
            flag="N8",
        ),
        par(
            "gas_molecular_weight", "1", "molecular weight μ of the contactor gas (argon 40)", 40.0, min=1.0, max=300.0
        ),
        par("gas_velocity", "m/s", "exit velocity v of the emitted neutral gas (eq. 61)", 10.0, min=1e-3, max=1e5),
        par(
            "exit_radius",
            "m",
            "anode exit radius a0 (ᾱ = a0/λ_n0 and exit area π a0², FLAG N7)",
            0.05,
            min=1e-4,
            max=10.0,
            flag="N7",
        ),
        par(
            "sigma_en",
            "m2",
            "electron–neutral ionization cross-section σ_en (FLAG N1)",
            7.55e-21,
            min=1e-24,
            max=1e-17,
            flag="N1",
        ),
        par(
            "alpha_bar_limit",
            "1",
            "validity limit of ᾱ = a0/λ_n0 for eq. 59a (ᾱ ≪ 1; the thesis rejects 2.7)",
            0.3,
            min=0.0,
            max=10.0,
        ),
        par(
            "ion_current_step",
            "A",
            "I_ia0 ramp step of the limited generator below power_lower (FLAG K1)",
            0.1,
            min=1e-4,
            max=10.0,
            flag="K1",
        ),
        # --- parameters: cathode (§2.4) ---------------------------------------------------
        par(
            "cathode_electron_temperature",
            "V",
            "cathode electron temperature kT_e/e; also sets v_e = sqrt(2 e T/m_e) (FLAG C1)",
            5.0,
            min=0.01,
            max=1000.0,
            flag="C1",
        ),
        par("cathode_exit_radius", "m", "cathode exit radius a0 (eq. 83)", 0.05, min=1e-4, max=10.0),
        choice(
            "cathode_model",
            "cathode drop: contactor (eqs 82–83) or ideal (ΔV_C = 0, ideal contact at the host end)",
            CATHODE_MODELS,
            "contactor",
        ),
        choice(
            "cathode_mass_flow_model",
            "cathode gas flow: thesis (0.035 √M kg/(A·yr)) or acoustic (√(m_i m_e)/e) (FLAG C2)",
            CATHODE_MASS_FLOW_MODELS,
            "thesis",
            flag="C2",
        ),
        # --- parameters: radiation impedance (§2.6) --------------------------------------
        choice(
            "impedance_model",
            "fit_3m (113a, 3 m radius), fit_1m (113b, 1 m diameter), fit_0_5m (113c) or fixed",
            IMPEDANCE_MODELS,
            "fit_3m",
            flag="Z1",
        ),
        par("impedance_fixed", "ohm", "Z_I for impedance_model = fixed (Fig. 40e: 100–300 Ω)", 0.0, min=0.0, max=1e6),
        par(
            "impedance_x_min",
            "1",
            "lower clamp of x = n_e[cm-3]/1e6 in the fits (FLAG Z3)",
            0.05,
            min=1e-6,
            max=100.0,
            flag="Z3",
        ),
        par(
            "impedance_x_max",
            "1",
            "upper clamp of x = n_e[cm-3]/1e6 in the fits (FLAG Z3)",
            5.0,
            min=1e-6,
            max=1000.0,
            flag="Z3",
        ),
        # --- parameters: bare thruster (§2.3.3, §5.7.2) ----------------------------------
        par(
            "bare_length",
            "m",
            "bare (uninsulated) length from the tip for BARE_THRUSTER (FLAG B4); ≤ length",
            2000.0,
            min=1.0,
            max=1.0e6,
            flag="B4",
        ),
        par(
            "bare_shorten_step",
            "m",
            "bare-thruster shortening step for the thrust cap (§5.7.2)",
            100.0,
            min=1.0,
            max=1e4,
        ),
        par(
            "ion_collection",
            "",
            "bare generator: OML ion collection on the negatively biased part (off: neglected, thesis; FLAG B9)",
            False,
            kind=Kind.BOOLEAN,
            flag="B9",
        ),
        par(
            "ion_mass_number",
            "1",
            "mass number of the ion collected by ion_collection (dominant ionospheric ion O+: 16)",
            16.0,
            min=1.0,
            max=300.0,
            flag="B9",
        ),
        # --- parameters: thermal (§2.5.5, eqs 97–103) ------------------------------------
        choice(
            "thermal_model",
            "ode: lumped temperature of eq. 97 (thesis); fixed: T = fixed_temperature, the ODE off",
            ("ode", "fixed"),
            "ode",
        ),
        par("fixed_temperature", "K", "tether temperature of thermal_model = fixed", 293.15, min=20.0, max=1000.0),
        par(
            "fixed_resistance",
            "ohm",
            "effective tether resistance R_T (all tethers in parallel) held fixed; 0 = R_T(T) of eq. 85",
            0.0,
            min=0.0,
            max=1.0e9,
        ),
        par("initial_temperature", "K", "tether temperature at t0 (thermal_model = ode)", 200.0, min=20.0, max=1000.0),
        par(
            "specific_heat",
            "J/(kg.K)",
            "specific heat C of the conductor (FLAG T1: Al 900)",
            900.0,
            min=1.0,
            max=1e4,
            flag="T1",
        ),
        par("emissivity", "1", "surface emissivity ε (anodized Al)", 0.9, min=0.01, max=1.0),
        par("absorptivity", "1", "solar absorptivity α_s (anodized Al)", 0.2, min=0.0, max=1.0),
        par("solar_constant", "W/m2", "solar constant S (eq. 99)", 1353.0, min=0.0, max=5000.0),
        par("earth_ir", "W/m2", "Earth's own emission E (eq. 100b)", 237.0, min=0.0, max=1000.0),
        par("albedo", "1", "albedo fraction (eq. 101, FLAG T4)", 0.3, min=0.0, max=1.0, flag="T4"),
        par(
            "aero_heating", "", "include Q_AERO = ½ ρ V_rel³ d L (eq. 102, FLAG T3)", True, kind=Kind.BOOLEAN, flag="T3"
        ),
        par(
            "thermal_max_substep", "s", "longest RK4 sub-step of the temperature integration", 10.0, min=1e-3, max=600.0
        ),
        # --- parameters: electrodynamics --------------------------------------------------
        par(
            "velocity_frame",
            "",
            "velocity in V_ind: inertial (thesis, binding) or corotating (v − ω_E × r), model-notes §1",
            "inertial",
            kind=Kind.STRING,
            choices=op.VELOCITY_FRAMES,
        ),
        par(
            "earth_rotation_rate",
            "rad/s",
            "ω_E for the co-rotating plasma option and the aero-heating V_rel (sidereal)",
            OMEGA_EARTH_SIDEREAL,
            min=0.0,
            max=1e-3,
        ),
        # --- inputs -----------------------------------------------------------------------
        inp(
            "r_eci",
            "m",
            "position of the vehicle (tether attach point)",
            "orbit.r_eci",
            start=(_R0, 0.0, 0.0),
            size=3,
            frame="eci",
        ),
        inp(
            "v_eci",
            "m/s",
            "inertial velocity of the vehicle",
            "orbit.v_eci",
            start=(0.0, _V0, 0.0),
            size=3,
            frame="eci",
        ),
        inp(
            "b_eci",
            "T",
            "geomagnetic field at the vehicle",
            "environment.b_eci",
            start=(0.0, 0.0, 3.0e-5),
            size=3,
            frame="eci",
        ),
        inp("n_e", "m-3", "ambient electron density n_e∞", "environment.n_e", start=_N_E0, min=0.0),
        inp(
            "t_e",
            "K",
            "ambient electron temperature (recorded; J_e∞ is taken from j_e_sat)",
            "environment.t_e",
            start=_T_E0,
            min=0.0,
        ),
        inp(
            "j_e_sat",
            "A/m2",
            "ambient electron saturation current density J_e∞ (eq. 10e)",
            "environment.j_e_sat",
            start=_J0,
            min=0.0,
        ),
        inp(
            "rho_atm", "kg/m3", "atmospheric density (aero heating, eq. 102)", "environment.rho_atm", start=0.0, min=0.0
        ),
        inp(
            "in_eclipse",
            "",
            "vehicle in the Earth's shadow (FLAG T2)",
            "environment.in_eclipse",
            start=False,
            kind=Kind.BOOLEAN,
        ),
        inp(
            "cos_zenith",
            "1",
            "cosine of the solar zenith angle of the sub-vehicle point (eq. 98)",
            "environment.cos_zenith",
            start=1.0,
            min=-1.0,
            max=1.0,
        ),
        inp(
            "earth_view_factor",
            "1",
            "Earth view factor F (eq. 100a)",
            "environment.earth_view_factor",
            start=0.3141,
            min=0.0,
            max=1.0,
        ),
        inp(
            "mode",
            "",
            "operating mode (components.modes.Mode)",
            "controller.mode",
            start=int(Mode.GENERATOR_MAX_POWER),
            kind=Kind.INTEGER,
            choices=_MODE_CHOICES,
        ),
        inp(
            "setpoint_cmd",
            "",
            "thruster set point: A (current), V (voltage), W (power) or N (thrust)",
            "controller.setpoint_cmd",
            start=0.0,
            min=0.0,
        ),
        inp(
            "power_upper_cmd",
            "W",
            "generator upper limit UL on I² R_L (FLAG K3)",
            "controller.power_upper_cmd",
            start=20.0e3,
            min=0.0,
        ),
        inp(
            "power_lower_cmd",
            "W",
            "generator lower limit LL (0 = none; not for a pure bare tether)",
            "controller.power_lower_cmd",
            start=19.5e3,
            min=0.0,
        ),
        inp(
            "ion_current_cmd",
            "A",
            "commanded contactor ion current I_ia0",
            "controller.ion_current_cmd",
            start=1.0,
            min=0.0,
        ),
        inp(
            "ion_current_cap_cmd",
            "A",
            "cap of the I_ia0 ramp (FLAG K1)",
            "controller.ion_current_cap_cmd",
            start=2.0,
            min=0.0,
        ),
        inp(
            "thrust_cap_cmd",
            "N",
            "bare-thruster thrust cap (0 = none)",
            "controller.thrust_cap_cmd",
            start=0.0,
            min=0.0,
        ),
        inp(
            "load_resistance_cmd",
            "ohm",
            "fixed load resistance R_L of GENERATOR_FIXED_LOAD",
            "controller.load_resistance_cmd",
            start=0.0,
            min=0.0,
        ),
        # --- outputs (design.md) ----------------------------------------------------------
        out("current", "A", "circuit (load/cathode) current, all tethers; along the EMF (up) when generating", min=0.0),
        out("induced_voltage", "V", "V_ind = |(v × B)·L(T) û_r| (eq. 2b)", min=0.0),
        out("anode_drop", "V", "anode drop ΔV_A (contactor φ0) or bare tip potential φ_A", min=0.0),
        out("cathode_drop", "V", "cathode drop ΔV_C (eq. 82)", min=0.0),
        out("impedance", "ohm", "radiation impedance Z_I (eq. 113)", min=0.0),
        out("impedance_drop", "V", "I Z_I", min=0.0),
        out("resistance", "ohm", "effective tether resistance R_T(T)/N (eq. 85)", min=0.0),
        out("temperature", "K", "tether temperature (eq. 97)", 200.0, min=0.0),
        out(
            "length_actual",
            "m",
            "tether length L(T) at the current temperature (eq. 85b; parameter length is L0)",
            min=0.0,
        ),
        out("load_power", "W", "load power I² R_L (generator modes; 0 otherwise)", min=0.0),
        out("load_voltage", "V", "load voltage I R_L (generator modes; 0 with no current)", min=0.0),
        out("load_resistance", "ohm", "load resistance R_L (generator modes; 0 with no current)", min=0.0),
        out("supply_voltage", "V", "supply voltage V_PS (thruster modes, eq. 4d; 0 otherwise)", min=0.0),
        out("supply_power", "W", "supply power I V_PS (thruster modes; 0 otherwise)", min=0.0),
        out(
            "f_em_eci",
            "N",
            "electrodynamic force (∫I dy) û_I × B on the system (eq. 124)",
            (0.0, 0.0, 0.0),
            size=3,
            frame="eci",
        ),
        out("thrust", "N", "|f_em_eci|", min=0.0),
        out("force_along_track", "N", "f_em·v̂ (> 0 accelerates, < 0 drag)"),
        out("efficiency", "1", "generator V_load/V_ind (bare eq. 72); thruster mechanical/supply power", min=0.0),
        out("cloud_radius", "m", "anode contactor cloud radius r1 (eqs 23, 46a)", min=0.0),
        out("bare_collecting_length", "m", "bare collecting (positive) length", min=0.0),
        out("ion_current", "A", "emitted contactor ion current I_ia0 (0 when idle or without contactor)", min=0.0),
        out("gas_mass_flow", "kg/s", "anode gas flow m_i I_ia0/(e f) (eq. 25)", min=0.0),
        out("cathode_gas_mass_flow", "kg/s", "cathode gas flow (eq. 84, FLAG C2)", min=0.0),
        out("anode_current", "A", "current through the anode/tip contactor", min=0.0),
        out(
            "p_max_available", "W", "maximum load power at the commanded I_ia0 (generator modes; 0 otherwise)", min=0.0
        ),
        out("current_integral", "A.m", "∫ I dy over all tethers", min=0.0),
        out("ohmic_heat", "W", "ohmic heating I² R_T or ∫ I² dR, all tethers (FLAG B8)", min=0.0),
        out("model_valid", "", "no severe validity bit set", True, kind=Kind.BOOLEAN),
        out("validity_code", "", "validity bitmask (documented in components.tether)", 0, kind=Kind.INTEGER),
        out("has_operating_point", "", "an operating point exists (else current = 0)", True, kind=Kind.BOOLEAN),
        # --- further outputs ----------------------------------------------------------------
        out("alpha_bar", "1", "ᾱ = a0/λ_n0 of the contactor (eq. 61)", min=0.0),
        out("resistive_drop", "V", "I R_T (contactor tether)", min=0.0),
        out(
            "effective_length", "m", "electrically active length (bare thruster shortened for the thrust cap)", min=0.0
        ),
        out("b_perp", "T", "|û_r × B| = B sin θ_LB (FLAG K4)", min=0.0),
        out("tether_mass", "kg", "conductor mass 2700 A L0 N", min=0.0),
    )

    #: hidden state: temperature and the ohmic heat (with the resistance it was computed at)
    STATE_ATTRS: ClassVar[tuple[str, ...]] = ("_temperature", "_ohmic_heat", "_ohmic_resistance")

    @classmethod
    def scenario_problems(cls, params, run) -> list[FieldProblem]:  # noqa: ANN001 - see Component
        """The operating-point solver's needs (:meth:`_check_inputs`), checked on the scenario:
        every mode the controller may command is one this anode model runs (:data:`SUPPORTED_MODES`),
        a contactor has an ion current to emit, the ionosphere gives n_e > 0; and the set points keep
        the tether in its thermal operating range (:meth:`heating_problems`)."""
        tether, controller = params.get(cls.name), params.get("controller")
        if tether is None or controller is None:
            return []
        am = tether["anode_model"]
        modes = Controller.modes_of(controller)
        problems = []
        if not modes <= SUPPORTED_MODES[am]:
            allowed = ", ".join(Controller.strategies_for(SUPPORTED_MODES[am]))
            missing = ", ".join(m.name for m in sorted(modes - SUPPORTED_MODES[am]))
            problems.append(
                FieldProblem(
                    "controller.strategy",
                    controller["strategy"],
                    f"needs mode {missing}, which tether.anode_model = {am} cannot run; "
                    f"with {am} use one of: {allowed}",
                )
            )
        if modes == {Mode.IDLE}:
            return problems
        if am in ("contactor", "bare_contactor") and not controller["ion_current"] > 0.0:
            problems.append(
                FieldProblem(
                    "controller.ion_current", controller["ion_current"], f"must be > 0 A with anode_model = {am}"
                )
            )
        env = params.get("environment") or {}
        if env.get("ionosphere_model") == "constant" and not env.get("n_e_constant", 1.0) > 0.0:
            problems.append(
                FieldProblem(
                    "environment.n_e_constant", env["n_e_constant"], "must be > 0 m-3 unless controller.strategy = idle"
                )
            )
        if "orbit" in params and not tether["superconducting"]:
            problems.extend(cls.heating_problems(tether, controller, params["orbit"], env, modes))
        return problems

    @classmethod
    def em_drag_bound(cls, params):  # noqa: ANN001, ANN206 - every component's parameters; h → N or None
        """The largest electrodynamic drag (N) of a generator at altitude h (m), for the re-entry
        estimate: F = I L B with the EMF V = v B L (v the circular speed plus the co-rotation, B =
        :data:`B_SURFACE_MAX` (R_E/r)³), I at most V/2R_T (the maximum-power point; V/R_T for a bare
        anode) at the initial temperature, R_T of the N parallel tethers (eq. 85); None without a
        generator mode or a resistance (superconducting: the drag is not bounded this way)."""
        tether, controller = params.get(cls.name), params.get("controller")
        if tether is None or controller is None or tether["superconducting"]:
            return None
        if not Controller.modes_of(controller) & GENERATOR_MODES:
            return None
        cond = conductor_of(tether)
        t0 = tether["initial_temperature"]
        resistance = cond.resistance(t0) * (2.0 if tether["anode_model"] == "contactor" else 1.0)
        length = cond.length(t0)
        if not resistance > 0.0:
            return None

        def drag(h: float) -> float:
            r = R_EARTH + h
            b = B_SURFACE_MAX * (R_EARTH / r) ** 3
            speed = math.sqrt(MU_EARTH / r) + OMEGA_EARTH_SIDEREAL * r
            return speed * b * length / resistance * length * b

        return drag

    @classmethod
    def em_force_bound(cls, params) -> float | None:  # noqa: ANN001 - every component's parameters
        """The largest electrodynamic force |F| = I L B (N, eq. 124) at the initial perigee, for the
        orbit's step rule: a generator's :meth:`em_drag_bound`; thruster_current I L B_max,
        thruster_thrust F, thruster_voltage and thruster_power / mixed with I ≤ V_PS/R_T and
        I ≤ √(P/R_T) (R_T of the parallel tethers at the initial temperature), a capped bare
        thruster its cap; None when it is not bounded this way (superconducting, uncapped bare thruster)."""
        tether, controller, orbit = params.get(cls.name), params.get("controller"), params.get("orbit")
        if tether is None or controller is None or orbit is None:
            return None
        perigee = apsis_altitudes(orbit)[0]
        cond = conductor_of(tether)
        t0 = tether["initial_temperature"]
        length, resistance = cond.length(t0), cond.resistance(t0)
        b_max = B_SURFACE_MAX * (R_EARTH / (R_EARTH + perigee)) ** 3
        strategy, setpoint = controller["strategy"], controller["setpoint"]
        forces = []
        drag = cls.em_drag_bound(params)
        if drag is not None:
            forces.append(drag(perigee))
        if strategy == "thruster_current":
            forces.append(setpoint * length * b_max)
        elif strategy == "thruster_thrust":
            forces.append(setpoint)
        elif strategy == "bare_thruster" and controller["thrust_cap"] > 0.0:
            forces.append(controller["thrust_cap"])
        elif strategy in ("thruster_voltage", "thruster_power", "mixed") and resistance > 0.0:
            power = controller["mixed_thrust_power"] if strategy == "mixed" else setpoint
            current = setpoint / resistance if strategy == "thruster_voltage" else math.sqrt(power / resistance)
            forces.append(current * length * b_max)
        elif strategy not in ("max_power", "limited", "idle"):
            return None
        return max(forces, default=0.0)

    @classmethod
    def heating_problems(cls, tether, controller, orbit, env, modes) -> list[FieldProblem]:  # noqa: ANN001
        """The thermal operating range: the ohmic heat I² R_T the set points imply, per tether, must be
        radiated (eq. 97c, ε σ π d L T⁴) below the tether's highest declared temperature
        (``initial_temperature``'s maximum): else the temperature runs away (and the thermal
        integration with it).  The heat is bounded from the set points and the largest EMF
        V_max = v_p B_max L (perigee speed with the co-rotation, :data:`B_SURFACE_MAX` (R_E/r_p)³):
        thruster_current (I²R exact), thruster_thrust (I ≥ F/(L B_max): a lower bound),
        thruster_voltage (I R ≤ V_PS), thruster_power and mixed (I² R ≤ P), generators (V_max²/4R,
        the maximum-power point), a bare thruster with a constant ionosphere (OML collection
        e n_e d L_b √(2 e V_max/m_e), eq. 71 at the largest bias)."""
        t_max = cls.parameters()["initial_temperature"].max
        cond = conductor_of(tether)
        n = tether["n_tethers"]
        resistance = cond.resistance_single(t_max)
        length = cond.length(t_max)
        cooling = tether["emissivity"] * SIGMA_SB * math.pi * cond.diameter * length * t_max**4
        perigee = R_EARTH + apsis_altitudes(orbit)[0]
        e = orbit["initial_eccentricity"]
        speed = math.sqrt(MU_EARTH * (1.0 + e) / perigee) + OMEGA_EARTH_SIDEREAL * perigee
        b_max = B_SURFACE_MAX * (R_EARTH / perigee) ** 3
        emf = speed * b_max * length
        heat = {}  # strategy or mode → (heat per tether W, how)
        setpoint = controller["setpoint"]
        strategy = controller["strategy"]
        if strategy == "thruster_current":
            heat[strategy] = ((setpoint / n) ** 2 * resistance, f"a current of {setpoint:g} A")
        elif strategy == "thruster_thrust":
            current = setpoint / (length * b_max)
            heat[strategy] = ((current / n) ** 2 * resistance, f"at least {current:.3g} A for {setpoint:g} N")
        elif strategy == "thruster_voltage":
            heat[strategy] = (setpoint**2 / resistance, f"up to {setpoint / resistance:.3g} A at {setpoint:g} V")
        elif strategy in ("thruster_power", "mixed"):
            power = setpoint if strategy == "thruster_power" else controller["mixed_thrust_power"]
            heat[strategy] = (power / n, f"a supply power of {power:g} W")
        elif strategy == "bare_thruster" and env.get("ionosphere_model") == "constant":
            current = E_CHARGE * env["n_e_constant"] * cond.diameter * tether["bare_length"]
            current *= math.sqrt(2.0 * E_CHARGE * emf / M_E)
            heat[strategy] = (current**2 * resistance, f"an OML current of up to {current:.3g} A per tether")
        if modes & GENERATOR_MODES:
            heat["generator"] = (
                emf**2 / (4.0 * resistance),
                f"up to {emf / (2.0 * resistance):.3g} A from {emf:.3g} V",
            )
        problems = []
        for what, (q, how) in heat.items():
            if q > cooling:
                field, value = (
                    ("controller.setpoint", setpoint)
                    if what != "generator"
                    else ("tether.diameter", tether["diameter"])
                )
                if strategy == "mixed" and what != "generator":
                    field, value = "controller.mixed_thrust_power", controller["mixed_thrust_power"]
                if strategy == "bare_thruster":
                    field, value = "environment.n_e_constant", env["n_e_constant"]
                problems.append(
                    FieldProblem(
                        field,
                        value,
                        f"{how} heats each tether by {q:.3g} W, more than the {cooling:.3g} W it radiates at "
                        f"{t_max:g} K, the highest tether temperature: outside the tether's operating range",
                    )
                )
        return problems

    # ------------------------------------------------------------------------------------

    def _validate_parameters(self) -> list[FieldProblem]:
        p = self.params
        problems: list[FieldProblem] = []
        if not p["hollow_inner_diameter"] < p["diameter"]:
            problems.append(
                FieldProblem(
                    "hollow_inner_diameter", p["hollow_inner_diameter"], f"must be < diameter = {p['diameter']} m"
                )
            )
        if p["bare_length"] > p["length"]:
            problems.append(FieldProblem("bare_length", p["bare_length"], f"must be ≤ length = {p['length']} m"))
        if p["superconducting"] and p["fixed_resistance"] > 0.0:
            problems.append(
                FieldProblem(
                    "fixed_resistance", p["fixed_resistance"], "must be 0 for a superconducting tether (R_T = 0)"
                )
            )
        if p["superconducting"] and p["anode_model"] != "contactor":
            problems.append(
                FieldProblem("superconducting", True, "only with anode_model = contactor (a bare OML wire needs σ < ∞)")
            )
        if not p["impedance_x_min"] < p["impedance_x_max"]:
            problems.append(
                FieldProblem(
                    "impedance_x_max", p["impedance_x_max"], f"must be > impedance_x_min = {p['impedance_x_min']}"
                )
            )
        return problems

    def _setup(self) -> None:
        p = self.params
        self._conductor = conductor_of(p)
        self._has_contactor = p["anode_model"] in ("contactor", "bare_contactor")
        self._fixed_temperature = p["thermal_model"] == "fixed"
        #: μ = √(m_e/m_i) of the bare generator's ion collection (0: neglected, the thesis)
        self._ion_mass_ratio = math.sqrt(M_E / (p["ion_mass_number"] * AMU)) if p["ion_collection"] else 0.0
        fixed = p["fixed_resistance"]
        #: the effective R_T(T) of :meth:`_resistance` as a closure (evaluated at every RK4 stage)
        self._resistance_of = (lambda temperature: fixed) if fixed > 0.0 else self._conductor.resistance_function()
        self._thermal_kernel = None if _K is None else self._make_thermal_kernel()
        #: the compiled step of a contactor tether (:meth:`_solve`, :meth:`_make_contactor_step`), or None
        self._contactor_step = None if _K is None or p["anode_model"] != "contactor" else self._make_contactor_step()
        self._reset_state()

    def _make_thermal_kernel(self):  # noqa: ANN202 - a components.kernels.tether.Thermal
        """:meth:`_integrate_temperature` compiled for these parameters (the same operations)."""
        p = self.params
        cond = self._conductor
        return _K.Thermal(
            cond.mass_single,
            cond.diameter,
            cond.length0,
            cond.cte,
            p["specific_heat"],
            p["emissivity"],
            p["absorptivity"],
            p["solar_constant"],
            p["earth_ir"],
            p["albedo"],
            p["aero_heating"],
            p["thermal_max_substep"],
            p["earth_rotation_rate"],
            cond.area,
            cond.n_tethers,
            cond.superconducting,
            p["fixed_resistance"],
            SIGMA_SB,
            T_REF_LENGTH,
            *RESISTIVITY_COEFFICIENTS,
        )

    def _make_contactor_step(self):  # noqa: ANN202 - a components.kernels.tether.ContactorStep
        """:meth:`_solve_general` of a contactor tether in the modes of ``ContactorStep.KINDS``
        (every mode) compiled for these parameters: the
        run-constant factors of the conductor, Z_I (eq. 113), the cathode (eqs 82–83,
        :class:`CathodeModel`), the anode (:class:`ContactorAnode`: eqs 24, 52b, 59a, 61) and the
        mass flows (eqs 25, 84), each grouped as the pure code groups it."""
        p = self.params
        cond = self._conductor
        mw = p["gas_molecular_weight"]
        f = p["ionization_fraction"]
        a0 = p["exit_radius"]
        model = p["impedance_model"]
        fit = (0.0, 0.0, 0.0) if model == "fixed" else FITS[model]
        te = float(p["cathode_electron_temperature"])
        a0_c = p["cathode_exit_radius"]
        return _K.ContactorStep(
            tuple(int(Mode[name]) for name in _K.KINDS),  # the modes it takes
            cond.length0,
            cond.cte,
            T_REF_LENGTH,
            p["fixed_resistance"],
            *RESISTIVITY_COEFFICIENTS,
            cond.area,
            cond.n_tethers,
            cond.superconducting,
            model == "fixed",
            float(p["impedance_fixed"]),
            *fit,
            p["impedance_x_min"],
            p["impedance_x_max"],
            *RESISTIVITY_FIT_RANGE,
            p["velocity_frame"] == "corotating",
            p["earth_rotation_rate"],
            p["cathode_model"] == "ideal",
            te,
            E_CHARGE * electron_velocity(te) * 4.0 * math.pi * a0_c * a0_c,  # CathodeModel's α / n_e
            16.0 * math.pi,  # gerver_denominator
            math.sqrt(BETA16),
            mw**0.375,
            4.0 * math.pi * E_CHARGE * math.sqrt(2.0 * E_CHARGE / ion_mass(mw)),  # beta52
            NU_COEFF,
            math.sqrt(M_E / EPS0),
            f >= 1.0 - FULL_IONIZATION_TOLERANCE,  # ContactorAnode.uses_eq24
            1.0 / f - 1.0,  # exit_mean_free_path
            E_CHARGE * p["gas_velocity"] * math.pi * a0 * a0,
            p["sigma_en"],
            a0,
            E_CHARGE,
            p["alpha_bar_limit"],
            p["ion_current_step"],
            ion_mass(mw),  # anode_mass_flow
            E_CHARGE * f,
            cathode_mass_flow_coefficient(mw, p["cathode_mass_flow_model"]),
            cond.mass,
        )

    def _reset_state(self) -> None:
        p = self.params
        self._temperature = float(p["fixed_temperature"] if self._fixed_temperature else p["initial_temperature"])
        self._ohmic_heat = 0.0
        self._ohmic_resistance = 0.0

    # ------------------------------------------------------------------------------------

    def _initialize(self, t_ns: int) -> None:
        self._reset_state()
        self._solve(t_ns)

    def _step(self, t_ns: int, dt_ns: int) -> None:
        if not self._fixed_temperature:
            self._temperature = self._integrate_temperature(dt_ns / NS_PER_S)
        self._solve(t_ns + dt_ns)

    # --- conductor -----------------------------------------------------------------------

    def _resistance(self, temperature: float) -> float:
        """Effective R_T: ``fixed_resistance`` if given, else R_T(T)/N of eq. 85."""
        return self._resistance_of(temperature)

    def _conductivity(self, temperature: float) -> float:
        """σ of the bare-wire scales (eq. 65): from R_T = L/(σ A N) when R_T is fixed, else σ(T)."""
        cond = self._conductor
        fixed = self.params["fixed_resistance"]
        if fixed > 0.0:
            return cond.length(temperature) / (fixed * cond.n_tethers * cond.area)
        return cond.conductivity(temperature)

    # --- thermal -------------------------------------------------------------------------

    def _integrate_temperature(self, dt: float) -> float:
        """T after ``dt`` s (eq. 97): the compiled kernel when built (:meth:`_integrate_temperature_compiled`),
        else, or where it hands the case back, :meth:`_integrate_temperature_pure`."""
        if self._thermal_kernel is not None:
            t = self._integrate_temperature_compiled(dt)
            if t == t:  # NaN: the pure path decides (adaptive sub-steps, or its error)
                return t
        return self._integrate_temperature_pure(dt)

    def _integrate_temperature_compiled(self, dt: float) -> float:
        """components/kernels/tether.pyx ``Thermal``: the same operations as
        :meth:`_integrate_temperature_pure` (bit-identical), or NaN for the cases it hands back
        (unstable fixed sub-steps, an operation that raises in Python)."""
        x = self.inputs
        return self._thermal_kernel.integrate(
            self._temperature,
            dt,
            x["in_eclipse"],
            x["cos_zenith"],
            x["earth_view_factor"],
            x["rho_atm"],
            x["r_eci"],
            x["v_eci"],
            self._ohmic_heat,
            self._ohmic_resistance,
        )

    def _integrate_temperature_pure(self, dt: float) -> float:
        """T after ``dt`` s: eq. 97 by :func:`integrate_temperature` (the reference of the kernel)."""
        p = self.params
        cond = self._conductor
        t0 = self._temperature
        x = self.inputs
        r = x["r_eci"]
        v = x["v_eci"]
        w = p["earth_rotation_rate"]
        v_rel = (v[0] + w * r[1], v[1] - w * r[0], v[2])
        props = ThermalProperties(
            mass=cond.mass_single,
            diameter=cond.diameter,
            length=cond.length(t0),
            specific_heat=p["specific_heat"],
            emissivity=p["emissivity"],
            absorptivity=p["absorptivity"],
            solar_constant=p["solar_constant"],
            earth_ir=p["earth_ir"],
            albedo=p["albedo"],
            aero_heating=p["aero_heating"],
        )
        env = ThermalEnvironment(
            sunlit=not x["in_eclipse"],
            cos_zenith=x["cos_zenith"],
            view_factor=x["earth_view_factor"],
            rho_atm=x["rho_atm"],
            relative_speed=math.sqrt(v_rel[0] ** 2 + v_rel[1] ** 2 + v_rel[2] ** 2),
        )
        n = cond.n_tethers
        q_prev = self._ohmic_heat
        r_prev = self._ohmic_resistance
        if q_prev > 0.0 and r_prev > 0.0:
            resistance = self._resistance_of

            # the current distribution is held over the step: Q_OHM ∝ R_T(T) (per tether)
            def ohmic(t: float) -> float:
                return q_prev * resistance(t) / (r_prev * n)

        else:
            ohmic = 0.0
        return integrate_temperature(t0, dt, props, env, ohmic, max_substep=p["thermal_max_substep"])

    # --- electrical ----------------------------------------------------------------------

    def _check_inputs(self, t_ns: int, mode: Mode) -> None:
        x = self.inputs
        am = self.params["anode_model"]
        problems = []
        if mode not in SUPPORTED_MODES[am]:
            allowed = ", ".join(m.name for m in sorted(SUPPORTED_MODES[am]))
            problems.append(f"mode = {mode.name} is not available with anode_model = {am} (allowed: {allowed})")
        if mode is not Mode.IDLE:
            if not x["n_e"] > 0.0:
                problems.append(f"n_e = {x['n_e']} m-3 must be > 0")
            if self._has_contactor:
                if not x["ion_current_cmd"] > 0.0:
                    problems.append(f"ion_current_cmd = {x['ion_current_cmd']} A must be > 0 for anode_model = {am}")
                if not x["j_e_sat"] > 0.0:
                    problems.append(f"j_e_sat = {x['j_e_sat']} A/m2 must be > 0 for anode_model = {am}")
                b = x["b_eci"]
                if not (b[0] * b[0] + b[1] * b[1] + b[2] * b[2]) > 0.0:
                    problems.append("b_eci must not be the zero vector for a contactor")
        r = x["r_eci"]
        if not (r[0] * r[0] + r[1] * r[1] + r[2] * r[2]) > 0.0:
            problems.append("r_eci must not be the zero vector")
        if problems:
            raise StepError(self.name, t_ns, "bad input: " + "; ".join(problems))

    def _anode(self, ion_current: float, b: float) -> ContactorAnode:
        return contactor_anode(self.params, ion_current, b, self.inputs["j_e_sat"])

    def _solve(self, t_ns: int) -> None:
        """The operating point and every output at the present temperature: the compiled step
        (:meth:`_make_contactor_step`, the same operations as :meth:`_solve_general`) when it
        takes the case, else, or where it hands the case back, :meth:`_solve_general`."""
        step = self._contactor_step
        if step is not None:
            done = step.solve(self.inputs, self.outputs, self._temperature)
            if done is not None:
                self._ohmic_heat, self._ohmic_resistance = done
                return
        self._solve_general(t_ns)

    def _solve_general(self, t_ns: int) -> None:
        """:meth:`_solve` for every mode and anode model (the reference of the compiled step)."""
        p = self.params
        x = self.inputs
        mode = Mode(int(x["mode"]))
        self._check_inputs(t_ns, mode)
        cond = self._conductor
        temp = self._temperature
        length = cond.length(temp)
        resistance = self._resistance(temp)
        geom = op.tether_geometry(
            x["r_eci"], x["v_eci"], x["b_eci"], length, p["velocity_frame"], p["earth_rotation_rate"]
        )
        v_ind = geom.induced_voltage
        n_e = x["n_e"]
        flags = 0
        if n_e > 0.0 or p["impedance_model"] == "fixed":
            imp = radiation_impedance(
                n_e,
                p["impedance_model"],
                fixed=p["impedance_fixed"],
                x_min=p["impedance_x_min"],
                x_max=p["impedance_x_max"],
            )
            z_i = imp.value
            if imp.clamped:
                flags |= op.FLAG_IMPEDANCE_CLAMPED
        else:
            z_i = 0.0
        lo, hi = RESISTIVITY_FIT_RANGE
        if not lo <= temp <= hi and not p["fixed_resistance"] > 0.0:
            flags |= op.FLAG_TEMPERATURE_RANGE

        point = self._operating_point(t_ns, mode, geom, length, resistance, z_i)
        point.flags |= flags
        if self._has_contactor and mode is not Mode.IDLE and point.alpha_bar > p["alpha_bar_limit"]:
            point.flags |= op.FLAG_ALPHA_BAR

        force = geom.force(point.current_integral, point.generator) if point.current > 0.0 else (0.0, 0.0, 0.0)
        thrust = math.sqrt(force[0] ** 2 + force[1] ** 2 + force[2] ** 2)
        ion = point.ion_current if (self._has_contactor and mode is not Mode.IDLE) else 0.0
        gas = anode_mass_flow(ion, p["gas_molecular_weight"], p["ionization_fraction"]) if ion > 0.0 else 0.0
        o = self.outputs
        o.update(zip(_POINT_OUTPUTS, _point_outputs(point)))
        o["induced_voltage"] = v_ind
        o["impedance"] = z_i
        o["resistance"] = resistance
        o["temperature"] = temp
        o["length_actual"] = length
        o["f_em_eci"] = vec(force)
        o["thrust"] = thrust
        o["force_along_track"] = geom.along_track(force)
        o["bare_collecting_length"] = point.collecting_length
        o["ion_current"] = ion
        o["gas_mass_flow"] = gas
        o["cathode_gas_mass_flow"] = cathode_mass_flow(
            point.current, p["gas_molecular_weight"], p["cathode_mass_flow_model"]
        )
        o["p_max_available"] = point.p_max_available if mode in GENERATOR_MODES else 0.0
        o["validity_code"] = int(point.flags)
        o["model_valid"] = not (point.flags & op.SEVERE_FLAGS)
        o["has_operating_point"] = bool(point.has_operating_point)
        o["effective_length"] = point.effective_length if point.current > 0.0 else length
        o["b_perp"] = geom.b_perp
        o["tether_mass"] = cond.mass
        self._ohmic_heat = point.ohmic_heat
        self._ohmic_resistance = resistance

    def _operating_point(
        self, t_ns: int, mode: Mode, geom: op.Geometry, length: float, resistance: float, z_i: float
    ) -> op.OperatingPoint:
        p = self.params
        x = self.inputs
        am = p["anode_model"]
        if mode is Mode.IDLE:
            return op.idle_point()
        if p["cathode_model"] == "ideal":
            cathode = IdealCathode()
        else:
            cathode = CathodeModel(x["n_e"], p["cathode_electron_temperature"], p["cathode_exit_radius"])
        v_ind = geom.induced_voltage
        generator = mode in GENERATOR_MODES
        if am == "contactor":
            ion_cmd = x["ion_current_cmd"]

            def circuit_for(ion: float) -> op.ContactorCircuit:
                return op.ContactorCircuit(v_ind, resistance, z_i, self._anode(ion, geom.b_magnitude), cathode, length)

            if mode is Mode.GENERATOR_MAX_POWER:
                return op.generator_max_power(circuit_for(ion_cmd))
            if mode is Mode.GENERATOR_FIXED_LOAD:
                return op.generator_at_load(circuit_for(ion_cmd), self._load_resistance(t_ns))
            if mode is Mode.GENERATOR_LIMITED:
                return op.limited_generator(
                    circuit_for,
                    ion_cmd,
                    x["ion_current_cap_cmd"],
                    x["power_upper_cmd"],
                    x["power_lower_cmd"],
                    p["ion_current_step"],
                )
            circuit = circuit_for(ion_cmd)
            sp = x["setpoint_cmd"]
            if mode is Mode.THRUSTER_CURRENT:
                return op.thruster_at_current(circuit, sp)
            if mode is Mode.THRUSTER_VOLTAGE:
                return op.thruster_at_voltage(circuit, sp)
            if mode is Mode.THRUSTER_POWER:
                return op.thruster_at_power(circuit, sp)
            return op.thruster_at_thrust(circuit, sp, geom.b_perp)  # THRUSTER_THRUST

        # bare and bare + contactor (components.models.bare)
        if not v_ind > 0.0:
            return op.no_operating_point(generator, reason="V_ind = 0: no motional field")
        try:
            return self._bare_point(t_ns, mode, geom, length, z_i, cathode, generator)
        except ParameterError as exc:  # inputs the bare-wire model rejects: a step failure here
            raise StepError(self.name, t_ns, f"bare-tether model: {exc}") from exc

    def _load_resistance(self, t_ns: int) -> float:
        r_l = self.inputs["load_resistance_cmd"]
        if not r_l > 0.0:
            raise StepError(
                self.name, t_ns, f"bad input: load_resistance_cmd = {r_l} ohm must be > 0 in GENERATOR_FIXED_LOAD"
            )
        return r_l

    def _bare_point(
        self,
        t_ns: int,
        mode: Mode,
        geom: op.Geometry,
        length: float,
        z_i: float,
        cathode: CathodeModel | IdealCathode,
        generator: bool,
    ) -> op.OperatingPoint:
        p = self.params
        x = self.inputs
        cond = self._conductor
        scales = bare.bare_scales(
            x["n_e"], geom.motional_field, self._conductivity(self._temperature), cond.area, cond.diameter
        )
        v_ind = geom.induced_voltage
        if generator:
            contactor = (
                self._anode(x["ion_current_cmd"], geom.b_magnitude) if p["anode_model"] == "bare_contactor" else None
            )
            limited = mode is Mode.GENERATOR_LIMITED
            fixed = mode is Mode.GENERATOR_FIXED_LOAD
            return op.bare_generator_point(
                induced_voltage=v_ind,
                length=length,
                scales=scales,
                cathode=cathode,
                impedance=z_i,
                n_tethers=cond.n_tethers,
                contactor=contactor,
                power_upper=x["power_upper_cmd"] if limited else None,
                power_lower=x["power_lower_cmd"] if limited else 0.0,
                ion_current_cap=x["ion_current_cap_cmd"] if limited else None,
                ion_current_step=p["ion_current_step"],
                ion_mass_ratio=self._ion_mass_ratio,
                load_resistance=self._load_resistance(t_ns) if fixed else None,
            )
        cap = x["thrust_cap_cmd"]
        return op.bare_thruster_point(
            induced_voltage=v_ind,
            length=length,
            bare_length=min(p["bare_length"] * length / p["length"], length),
            scales=scales,
            cathode=cathode,
            impedance=z_i,
            b_perp=geom.b_perp,
            n_tethers=cond.n_tethers,
            thrust_cap=cap if cap > 0.0 else None,
            shorten_step=p["bare_shorten_step"],
        )

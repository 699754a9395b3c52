"""Active cooling of a superconducting tether (model-notes §10, thesis §2.5.6, eqs 104–110).

Geometry (Fig. 9): a wire of radius R_w inside a cooling jacket of inner radius R_i and
wall thickness t; the coolant flows in the annulus from the vehicle (x = 0, inlet
temperature T_i) to the tip (x = L) and is vented there::

    A_c  = π (R_i² − R_w²)        flow area              Π_pc = 2π (R_w + R_i)   wetted perimeter
    D_h  = 4 A_c/Π_pc = 2 (R_i − R_w)                   Π_po = 2π (R_i + t)     outer (radiating) perimeter

Energy (first order: axial conduction dropped, so FLAG S1's missing A* in eqs 104c/105
does not matter), θ = T/T_i, ξ = x/L::

    α_c dθ/dξ + β_c (θ⁴ − θ_BK⁴) = 0,   α_c = ρ U C_p A_c,  β_c = ε σ T_i³ Π_po L     (eq. 106a–c)
    T_BK⁴ = Q_IN/(ε σ Π_po L) = q_in/(ε σ)                                              (eq. 104d)
    G(θ) = (1/(4 θ_BK³)) [2 atan(θ/θ_BK) + ln|(θ_BK + θ)/(θ_BK − θ)|]
    G(θ_L) = β_c/α_c + G(1)                                                            (eq. 107a,b)

**FLAG S2**: the logs of eq. 107 need absolute values (θ_BK > 1 makes the printed
ln((1 + θ_BK)/(1 − θ_BK)) the log of a negative number).  θ_L is found by root finding on
(1, θ_BK) (on (θ_BK, 1) when the background is colder than the inlet).

Pressure (the gravity gradient pushes the coolant outward, friction resists)::

    dp/dx = 3 m_c Ω² x/A_c − ½ ρ U² C_f Π_pc/A_c,   m_c = ρ A_c                          (eq. 108c)
    C_f   = 0.046 Re_D^(−0.2) Pr^(−0.6),   Re_D = ρ U D_h/μ  (> 3000, turbulent)          (eq. 108b)
    Δp    = −3 m_c Ω² L²/(2 A_c) + ½ ρ U² C_f Π_pc L/A_c                                 (eq. 109)
    P_pump = ṁ Δp/(ρ η_pump),   ṁ = ρ U A_c,   η_pump = 0.5                              (eq. 110)
    σ_hoop = p R/t  with p = Δp (the inlet pressure; the tip is vented), R = R_i

**FLAG S3**: the coolant properties are not stated.  LN2 at 77 K with ρ = 807 kg/m³,
μ = 1.58e-4 Pa·s, Pr = 2.31 reproduces the thesis's 46.52 MPa to 0.6 %; the unconventional
Pr^(−0.6) factor of eq. 108b is needed for that (``prandtl_exponent``; 0 gives 77 MPa).
C_p = 2040 J/(kg·K) (saturated liquid nitrogen at 77 K; NIST Chemistry WebBook, Lemmon et
al. thermophysical properties, 2.04 kJ/(kg·K)).
**FLAG S4**: the thesis's hoop stress "325 MPa at 2 m/s for R = 5 mm, t = 1 mm" is
inconsistent with its own 46.52 MPa (which gives 233 MPa); this module computes p R/t.
**FLAG S5**: the capillarity remark (eq. 111) is qualitative and not modelled.

Heat input: the thesis designs for the "worst case heat flux" without stating it.
:func:`worst_case_heat_flux` takes the largest absorbed external heat of the lumped
thermal model (eqs 99–101: direct Sun at the zenith angle that maximises Sun + albedo,
Earth IR; ε = 0.9, α_s = 0.2 of the tether surface) per unit outer area: 156.8 W/m² at
300 km, i.e. T_BK = 235 K.  Callers may give the flux or T_BK directly.

Reference values (model-notes §10; LN2 as above, U = 2 m/s, L = 20 km, R_w = 1 mm,
R_i = 5 mm, Ω² = 1.3384e-6 s⁻²): Re = 8.17e4, C_f = 2.90e-3, Δp_friction = 46.8 MPa,
Δp_gravity = 0.648 MPa, ṁ = 0.122 kg/s = 10 500 kg/day, P_pump ≈ 14 kW.

Bad input raises :class:`~components.contract.ParameterError` naming every bad field.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from components.constants import R_EARTH, SECONDS_PER_DAY, SIGMA_SB
from components.contract import FieldProblem, ParameterError
from components.models.checks import finite_number
from components.models.lazy_scipy import brentq
from components.models.thermal import (
    ABSORPTIVITY,
    EMISSIVITY,
    ThermalEnvironment,
    ThermalProperties,
    earth_view_factor,
    external_heat,
)

#: Name used in :class:`ParameterError` messages.
COMPONENT = "cooling"
#: Pump efficiency η of eq. 110 (model-notes §10).
PUMP_EFFICIENCY = 0.5
#: Lowest Reynolds number for which the turbulent friction law eq. 108b is used (§2.5.6: "Re_D > 3000").
MIN_REYNOLDS = 3000.0
#: Coefficient and exponents of eq. 108b (FLAG S3: the Pr exponent −0.6 is as printed and needed for 46.52 MPa).
FRICTION_COEFF = 0.046
REYNOLDS_EXPONENT = -0.2
PRANDTL_EXPONENT = -0.6
#: Critical temperature of nitrogen, K (§2.5.6).
NITROGEN_CRITICAL_TEMPERATURE = 126.1


def _raise(problems: list[FieldProblem]) -> None:
    if problems:
        raise ParameterError(COMPONENT, problems)


@dataclass(frozen=True)
class Coolant:
    """Coolant properties, taken constant along the tube (FLAG S3).

    Attributes
    ----------
    name:
        Label.
    density:
        ρ, kg/m³.
    viscosity:
        Dynamic viscosity μ, Pa·s.
    prandtl:
        Prandtl number Pr.
    specific_heat:
        C_p, J/(kg·K).
    source:
        Where the values come from.
    """

    name: str
    density: float
    viscosity: float
    prandtl: float
    specific_heat: float
    source: str = ""

    def __post_init__(self) -> None:
        problems: list[FieldProblem] = []
        for k in ("density", "viscosity", "prandtl", "specific_heat"):
            finite_number(problems, f"coolant.{k}", getattr(self, k))
        _raise(problems)

    @property
    def kinematic_viscosity(self) -> float:
        """ν = μ/ρ, m²/s."""
        return self.viscosity / self.density


#: Liquid nitrogen at 77 K (FLAG S3).
LN2 = Coolant(
    name="LN2",
    density=807.0,
    viscosity=1.58e-4,
    prandtl=2.31,
    specific_heat=2040.0,
    source=(
        "rho, mu, Pr: model-notes §10 FLAG S3 (reproduce the thesis's 46.52 MPa); "
        "C_p: saturated liquid N2 at 77 K, NIST Chemistry WebBook (Lemmon et al.), 2.04 kJ/(kg K)"
    ),
)


@dataclass(frozen=True)
class CoolingJacket:
    """Wire, jacket and length of the cooled tether (Fig. 9; defaults: the thesis's 1 mm / 5 mm / 1 mm / 20 km).

    Attributes
    ----------
    wire_radius:
        R_w, m.
    inner_radius:
        Jacket inner radius R_i, m (> R_w).
    thickness:
        Jacket wall thickness t, m.
    length:
        L, m.
    """

    wire_radius: float = 1.0e-3
    inner_radius: float = 5.0e-3
    thickness: float = 1.0e-3
    length: float = 20.0e3

    def __post_init__(self) -> None:
        problems: list[FieldProblem] = []
        rw = finite_number(problems, "wire_radius", self.wire_radius)
        ri = finite_number(problems, "inner_radius", self.inner_radius)
        finite_number(problems, "thickness", self.thickness)
        finite_number(problems, "length", self.length)
        if math.isfinite(rw) and math.isfinite(ri) and ri <= rw:
            problems.append(FieldProblem("inner_radius", self.inner_radius, f"must be > wire_radius = {rw:g} m"))
        _raise(problems)

    @property
    def flow_area(self) -> float:
        """A_c = π (R_i² − R_w²), m²."""
        return math.pi * (self.inner_radius**2 - self.wire_radius**2)

    @property
    def wetted_perimeter(self) -> float:
        """Π_pc = 2π (R_w + R_i), m (eq. 108a)."""
        return 2.0 * math.pi * (self.wire_radius + self.inner_radius)

    @property
    def hydraulic_diameter(self) -> float:
        """D_h = 4 A_c/Π_pc = 2 (R_i − R_w), m (§2.5.6)."""
        return 2.0 * (self.inner_radius - self.wire_radius)

    @property
    def outer_radius(self) -> float:
        """R_i + t, m."""
        return self.inner_radius + self.thickness

    @property
    def outer_perimeter(self) -> float:
        """Π_po = 2π (R_i + t), m (eqs 104a, 106c)."""
        return 2.0 * math.pi * self.outer_radius


def worst_case_heat_flux(
    altitude: float = 300.0e3,
    outer_diameter: float = 12.0e-3,
    emissivity: float = EMISSIVITY,
    absorptivity: float = ABSORPTIVITY,
) -> float:
    """Largest absorbed external heat per unit outer area q_in, W/m² (eqs 99–101, thermal model §9).

    Sunlit, Earth IR, and the zenith angle z that maximises Q_SOLAR + Q_ALBEDO =
    S α_s d L sin z + 0.3 S α_s F π d L cos z (tan z = 1/(0.3 F π)); aerodynamic heating
    is left out (negligible above 250 km).  The result does not depend on the diameter
    (the heat scales with the area).  300 km, ε = 0.9, α_s = 0.2: 156.8 W/m².
    """
    problems: list[FieldProblem] = []
    h = finite_number(problems, "altitude", altitude)
    d = finite_number(problems, "outer_diameter", outer_diameter)
    eps = finite_number(problems, "emissivity", emissivity)
    a_s = finite_number(problems, "absorptivity", absorptivity, lo_open=False)
    _raise(problems)
    f_view = earth_view_factor(R_EARTH + h)
    props = ThermalProperties(mass=1.0, diameter=d, length=1.0, emissivity=eps, absorptivity=a_s, aero_heating=False)
    sun = 1.0  # coefficient of sin z per (S α_s d L)
    alb = props.albedo * f_view * math.pi  # coefficient of cos z per (S α_s d L)
    cz = alb / math.hypot(sun, alb)
    q = external_heat(props, ThermalEnvironment(sunlit=True, cos_zenith=cz, view_factor=f_view))
    return q / props.area


def background_temperature(heat_flux: float, emissivity: float = EMISSIVITY) -> float:
    """T_BK = (q_in/(ε σ))^(1/4), K (eq. 104d with q_in = Q_IN/(Π_po L))."""
    problems: list[FieldProblem] = []
    q = finite_number(problems, "heat_flux", heat_flux, lo_open=False)
    eps = finite_number(problems, "emissivity", emissivity)
    _raise(problems)
    return (q / (eps * SIGMA_SB)) ** 0.25


def g_function(theta: np.ndarray | float, theta_bk: float) -> np.ndarray | float:
    """G(θ) = (1/(4 θ_BK³)) [2 atan(θ/θ_BK) + ln|(θ_BK + θ)/(θ_BK − θ)|] (eq. 107, FLAG S2: absolute value).

    dG/dθ = 1/(θ_BK⁴ − θ⁴), so G(θ(ξ)) − G(1) = (β_c/α_c) ξ along the tube.  θ_BK > 0 (with no
    heat input, θ_BK = 0, the outlet follows θ⁻³ = 1 + 3 β_c/α_c instead).
    """
    th = np.asarray(theta, dtype=float)
    out = (2.0 * np.arctan(th / theta_bk) + np.log(np.abs((theta_bk + th) / (theta_bk - th)))) / (4.0 * theta_bk**3)
    return out if out.ndim else float(out)


def _solve_theta(target: float, theta_bk: float) -> float:
    """θ with G(θ) − G(1) = target (≥ 0), between 1 and θ_BK."""
    if target == 0.0 or theta_bk == 1.0:
        return 1.0
    if theta_bk == 0.0:  # no heat input: α dθ/dξ = −β θ⁴ → θ⁻³ = 1 + 3 (β/α) ξ
        return (1.0 + 3.0 * target) ** (-1.0 / 3.0)
    g1 = g_function(1.0, theta_bk)
    # θ moves monotonically from 1 towards θ_BK (from either side); G(θ) − G(1) grows from 0 to +∞.
    near = math.nextafter(theta_bk, 1.0)

    def h(th: float) -> float:
        return g_function(th, theta_bk) - g1 - target

    if h(near) <= 0.0:  # within one ulp of θ_BK
        return near
    lo, hi = (1.0, near) if near > 1.0 else (near, 1.0)
    return brentq(h, lo, hi, xtol=1e-15, rtol=4.0 * np.finfo(float).eps, maxiter=200)


@dataclass(frozen=True)
class CoolingResult:
    """Everything the cooling analysis computes for one flow velocity and jacket (SI).

    ``heat_absorbed`` = ṁ C_p (T_out − T_i), W.  ``pressure_drop`` is the net pump pressure
    of eq. 109 (friction minus gravity gradient; it is the inlet gauge pressure since the tip
    is vented); ``pump_power`` is eq. 110 with it (negative would mean the gravity gradient
    alone drives the flow).
    """

    velocity: float
    jacket: CoolingJacket
    coolant: Coolant
    inlet_temperature: float
    background_temperature: float
    heat_flux: float
    alpha_c: float
    beta_c: float
    outlet_temperature: float
    reynolds: float
    friction_coefficient: float
    pressure_drop_friction: float
    pressure_drop_gravity: float
    pressure_drop: float
    mass_flow: float
    pump_power: float
    hoop_stress: float
    heat_absorbed: float

    @property
    def mass_flow_per_day(self) -> float:
        """ṁ in kg/day."""
        return self.mass_flow * SECONDS_PER_DAY

    def temperature_profile(self, xi: np.ndarray | float) -> np.ndarray | float:
        """Coolant temperature T(ξ) along the tube, K, ξ = x/L in [0, 1] (eq. 107 with ξ in place of 1)."""
        xs = np.atleast_1d(np.asarray(xi, dtype=float))
        if not np.all(np.isfinite(xs)) or np.any(xs < 0.0) or np.any(xs > 1.0):
            _raise([FieldProblem("xi", xi, "must be in [0, 1]")])
        th_bk = self.background_temperature / self.inlet_temperature
        ratio = self.beta_c / self.alpha_c
        out = np.array([_solve_theta(ratio * x, th_bk) for x in xs]) * self.inlet_temperature
        return out if np.ndim(xi) else float(out[0])


def reynolds_number(velocity: float, jacket: CoolingJacket, coolant: Coolant = LN2) -> float:
    """Re_D = U D_h/ν (eq. 108b)."""
    return velocity * jacket.hydraulic_diameter / coolant.kinematic_viscosity


def friction_coefficient(
    reynolds: float,
    prandtl: float,
    coeff: float = FRICTION_COEFF,
    reynolds_exponent: float = REYNOLDS_EXPONENT,
    prandtl_exponent: float = PRANDTL_EXPONENT,
) -> float:
    """C_f = 0.046 Re_D^(−0.2) Pr^(−0.6) (eq. 108b; FLAG S3: ``prandtl_exponent``)."""
    return coeff * reynolds**reynolds_exponent * prandtl**prandtl_exponent


def cooling_analysis(
    velocity: float,
    jacket: CoolingJacket | None = None,
    coolant: Coolant = LN2,
    inlet_temperature: float = 77.0,
    omega2: float = 1.3384e-6,
    heat_flux: float | None = None,
    background_temp: float | None = None,
    emissivity: float = EMISSIVITY,
    pump_efficiency: float = PUMP_EFFICIENCY,
    prandtl_exponent: float = PRANDTL_EXPONENT,
    min_reynolds: float = MIN_REYNOLDS,
) -> CoolingResult:
    """Outlet temperature, pressure drop, pump power, mass flow and hoop stress (eqs 104d–110).

    Parameters
    ----------
    velocity:
        Mean coolant velocity U, m/s (> 0).
    jacket:
        Geometry (default :class:`CoolingJacket`: 1 mm / 5 mm / 1 mm / 20 km).
    coolant:
        Properties (default :data:`LN2`, FLAG S3).
    inlet_temperature:
        T_i, K (77 K; the thesis's Fig. 32e uses 50 K with the same properties).
    omega2:
        Ω², s⁻² (gravity-gradient term of eqs 108c, 109; 1.3384e-6 at 300 km).
    heat_flux:
        Absorbed heat per unit outer area q_in = Q_IN/(Π_po L), W/m²; default
        :func:`worst_case_heat_flux` at 300 km.  Ignored if ``background_temp`` is given.
    background_temp:
        T_BK, K (eq. 104d), instead of ``heat_flux``.
    emissivity:
        ε of the jacket surface (eqs 104d, 106c).
    pump_efficiency:
        η_pump of eq. 110.
    prandtl_exponent:
        Exponent of Pr in eq. 108b (FLAG S3; −0.6 as printed).
    min_reynolds:
        The friction law is turbulent: a Reynolds number below this raises ParameterError.
    """
    jacket = CoolingJacket() if jacket is None else jacket
    problems: list[FieldProblem] = []
    if not isinstance(jacket, CoolingJacket):
        problems.append(FieldProblem("jacket", jacket, "must be a CoolingJacket"))
    if not isinstance(coolant, Coolant):
        problems.append(FieldProblem("coolant", coolant, "must be a Coolant"))
    u = finite_number(problems, "velocity", velocity)
    t_i = finite_number(problems, "inlet_temperature", inlet_temperature)
    o2 = finite_number(problems, "omega2", omega2, lo_open=False)
    eps = finite_number(problems, "emissivity", emissivity)
    eta = finite_number(problems, "pump_efficiency", pump_efficiency)
    if math.isfinite(eta) and eta > 1.0:
        problems.append(FieldProblem("pump_efficiency", pump_efficiency, "must be in (0, 1]"))
    if background_temp is not None:
        t_bk = finite_number(problems, "background_temp", background_temp)
        q_in = eps * SIGMA_SB * t_bk**4 if math.isfinite(t_bk) and math.isfinite(eps) else math.nan
    else:
        q_in = (
            worst_case_heat_flux()
            if heat_flux is None
            else finite_number(problems, "heat_flux", heat_flux, lo_open=False)
        )
        t_bk = math.nan
    _raise(problems)
    if background_temp is None:
        t_bk = background_temperature(q_in, eps)

    rho = coolant.density
    a_c = jacket.flow_area
    re = reynolds_number(u, jacket, coolant)
    if re < min_reynolds:
        u_min = min_reynolds * coolant.kinematic_viscosity / jacket.hydraulic_diameter
        _raise(
            [
                FieldProblem(
                    "velocity",
                    velocity,
                    f"gives Re_D = {re:.4g} < {min_reynolds:g}: the turbulent friction law (eq. 108b) needs "
                    f"velocity ≥ {u_min:.4g} m/s for this jacket",
                )
            ]
        )

    # Energy (eqs 104d, 106b,c, 107; FLAG S2).
    alpha_c = rho * u * coolant.specific_heat * a_c
    beta_c = eps * SIGMA_SB * t_i**3 * jacket.outer_perimeter * jacket.length
    theta_bk = t_bk / t_i
    theta_l = _solve_theta(beta_c / alpha_c, theta_bk)
    t_out = theta_l * t_i

    # Pressure (eqs 108b, 109), pump (eq. 110), hoop stress (FLAG S4).
    cf = friction_coefficient(re, coolant.prandtl, prandtl_exponent=prandtl_exponent)
    dp_fric = 0.5 * rho * u * u * cf * jacket.wetted_perimeter * jacket.length / a_c
    dp_grav = 1.5 * rho * o2 * jacket.length**2  # 3 m_c Ω² L²/(2 A_c), m_c = ρ A_c
    dp = dp_fric - dp_grav
    mdot = rho * u * a_c
    p_pump = mdot * dp / (rho * eta)
    hoop = dp * jacket.inner_radius / jacket.thickness
    return CoolingResult(
        velocity=u,
        jacket=jacket,
        coolant=coolant,
        inlet_temperature=t_i,
        background_temperature=t_bk,
        heat_flux=q_in,
        alpha_c=alpha_c,
        beta_c=beta_c,
        outlet_temperature=t_out,
        reynolds=re,
        friction_coefficient=cf,
        pressure_drop_friction=dp_fric,
        pressure_drop_gravity=dp_grav,
        pressure_drop=dp,
        mass_flow=mdot,
        pump_power=p_pump,
        hoop_stress=hoop,
        heat_absorbed=mdot * coolant.specific_heat * (t_out - t_i),
    )

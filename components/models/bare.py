"""Bare-tether electron collection in the orbital-motion-limited (OML) regime.

model-notes §5, thesis §2.3.3, eqs 62–80 (after Sanmartín, Martínez-Sánchez and Ahedo [35]).

Physics (one tether; ``y`` is measured from the tip A, φ is the tether-minus-plasma potential)::

    dI/dy = e n d sqrt(2 e φ / m_e)      for φ > 0                       (62, OML current per length)
    dφ/dy = I/(σA) − vB                  generator, deployed upward       (63, 66b)
    dφ/dy = vB + I/(σA)                  thruster, deployed downward      (74)

Normalisation (FLAG B1, hollow tethers with outer diameter d ≠ 2 sqrt(A/π))::

    L* = [3 σ A sqrt(m_e vB) / (4 e n d sqrt(2e))]^(2/3)                  (65a for a solid wire)
    V* = vB L*,   I* = vB σ A                                             (65b, 65c)
    ξ = y/L*, ϕ = φ/V*, i = I/I*:   d²ϕ/dξ² = (3/4) ϕ^(1/2)              (66a)

The first integral of 66a is (dϕ/dξ)² = k² − ϕ_A^(3/2) + ϕ^(3/2), with k = 1 − i_A (generator,
eq 66c) or k = 1 + i_A (thruster, eq 74), so every length follows from one quadrature::

    ξ(a, c) = ∫_0^a dϕ / sqrt(c + ϕ^(3/2))                                (68, 73a, 75a)

Generator (pure bare: i_A = 0; with a tip contactor: i_A = I_A(φ_A)/I*, §5.3)::

    c = (1 − i_A)² − ϕ_A^(3/2),  ξ_B = ξ(ϕ_A, c),  i_L = 1 − sqrt(c)     (68/73a, 70/73b)
    (ξ_C − ξ_B)(1 − i_L) = ρ_L i_L + ϕ_C(i_L) + ϕ_I,  ξ_C = L/L*         (71)
    η = i_L² ρ_L / (ξ_B − ϕ_A + i_L (ξ_C − ξ_B))                          (72)

Thruster (partly insulated, bare length L_b from the tip, φ_A = 0, i_A = 0; FLAGs B3, B4)::

    ξ_b = ξ(ϕ_B, 1) → ϕ_B,   i_L = sqrt(1 + ϕ_B^(3/2)) − 1
    ε = V_BAT/V* = ϕ_C(i_L) + ϕ_B + (1 + i_L)(ξ_C − ξ_b) + ϕ_I            (79b, defines V_BAT)
    ∫_0^ξC i dξ = (ϕ_B − ξ_b) + i_L (ξ_C − ξ_b),   η = vB ∫I dy / (I_L V_BAT)   (77)

Model choices (keyword parameters, documented defaults):

* ``drops_at="total"``: with N parallel tethers each tether obeys the OML equations with its
  own current, and the cathode drop and the radiation-impedance drop are evaluated at the total
  current N·I (one cathode, one plasma circuit); ``"per_tether"`` evaluates both at the
  per-tether current (one cathode and one impedance per tether, loads in parallel).
* ``shared_contactor=True``: with a tip contactor and N tethers, one contactor serves all tips
  (model-notes §7, "N parallel tethers on one contactor"), so each tether receives I_A/N;
  ``False`` gives every tether its own tip contactor delivering ``contactor_current(φ_A)``.
* Ion collection on the negative part B–C (generator) is neglected by default (×171 smaller,
  §2.3.3); ``ion_mass_ratio`` = √(m_e/m_i) > 0 adds the OML ion current there (the current then
  falls from B to C; :meth:`BareGenerator._negative_segment`, docs/bare-tether.md).
* The electromagnetic force uses the current integral (model-notes §1, FLAG bare tether):
  F = (∫_0^L I dy) û_L × B; ohmic heat Q = ∫ I² dR (FLAG B8).

Numerics: ξ(a, c) by Gauss–Legendre quadrature on the substituted integrand ϕ = a t⁴ (the
u⁴ substitution of §5.2 step 1, which removes the ϕ^(−3/4) singularity at ϕ_A = 1), on a
composite rule graded geometrically towards the near-singularity at t ≈ (c/a^(3/2))^(1/6) so that
the relative error stays below 4e-10 for every c ≥ 0 (12 nodes × 6 panels, fixed nodes,
vectorised over ϕ_A).  The maximum-power search evaluates a vectorised grid of ϕ_A, zooms three
times and finishes with a parabolic step; the thruster inverts ξ(ϕ_B, 1) = ξ_b by Newton's method
(dξ/dϕ_B = (1 + ϕ_B^(3/2))^(−1/2) exactly) from a precomputed table.  Timings: docs/bare-tether.md.

Units: SI throughout (m, A, V, Ω, W).  Bad input raises :class:`~components.contract.ParameterError`
naming the field and the allowed range.  Points without an operating point are returned with zero
current, zero powers, ``load_resistance = 0`` (kept finite) and ``valid=False`` with the reason.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from components.constants import E_CHARGE, M_E
from components.contract import FieldProblem, ParameterError

__all__ = [
    "BareGenerator",
    "BarePoint",
    "BareScales",
    "bare_generator",
    "bare_generator_at_power",
    "bare_generator_max_power",
    "bare_scales",
    "bare_thruster",
    "generator_problem",
    "oml_current_integral",
    "oml_length",
    "solid_wire_length_scale",
    "thruster_bare_potential",
    "DROPS_AT_CHOICES",
]

#: Name used in :class:`ParameterError` messages.
COMPONENT = "bare_tether"
#: Allowed values of the ``drops_at`` model choice.
DROPS_AT_CHOICES = ("total", "per_tether")

# --------------------------------------------------------------------------------------
# Scales (eq 65, FLAG B1)
# --------------------------------------------------------------------------------------


@dataclass(frozen=True)
class BareScales:
    """OML scales of one tether (eqs 65a–c, FLAG B1).

    Attributes
    ----------
    length:
        L*, m (eq 65a; FLAG B1 general form for a hollow tether).
    current:
        I* = vB σ A, A (eq 65c): the short-circuit current of a perfectly collecting tether.
    voltage:
        V* = vB L*, V (eq 65b).
    """

    length: float
    current: float
    voltage: float

    @property
    def motional_field(self) -> float:
        """vB = V*/L*, V/m."""
        return self.voltage / self.length


def _positive(problems: list[FieldProblem], name: str, value: object, *, allow_zero: bool = False) -> None:
    ok = isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)
    if ok and (value > 0 or (allow_zero and value == 0)):
        return
    rng = "[0, inf)" if allow_zero else "(0, inf)"
    problems.append(FieldProblem(name, value, f"must be a finite number in {rng}"))


def _raise(problems: list[FieldProblem]) -> None:
    if problems:
        raise ParameterError(COMPONENT, problems)


def solid_wire_length_scale(n_e: float, motional_field: float, conductivity: float, area: float) -> float:
    """L* of eq 65a exactly as printed (solid wire, d = 2 sqrt(A/π)), m.

    L* = (π m_e vB A)^(1/3) (3σ/n)^(2/3) / (2^(7/3) e).  Kept as the reference form of FLAG B1.
    """
    problems: list[FieldProblem] = []
    for name, value in (("n_e", n_e), ("motional_field", motional_field), ("conductivity", conductivity)):
        _positive(problems, name, value)
    _positive(problems, "area", area)
    _raise(problems)
    return (
        (math.pi * M_E * motional_field * area) ** (1.0 / 3.0)
        * (3.0 * conductivity / n_e) ** (2.0 / 3.0)
        / (2.0 ** (7.0 / 3.0) * E_CHARGE)
    )


def bare_scales(n_e: float, motional_field: float, conductivity: float, area: float, diameter: float) -> BareScales:
    """OML scales L*, I*, V* of one bare tether (eqs 65a–c with FLAG B1).

    Parameters
    ----------
    n_e:
        Ambient electron density n_e∞, m⁻³ (> 0).
    motional_field:
        vB = V_ind/L, V/m (> 0).
    conductivity:
        σ = 1/ρ_e(T), S/m (> 0; eq 85a).
    area:
        Conducting cross-section A, m² (> 0; π(r_o² − r_h²) for a hollow tether).
    diameter:
        Outer (collecting) diameter d, m; at least the solid-wire diameter 2 sqrt(A/π).

    Notes
    -----
    FLAG B1: eq 64/65a use the solid-wire identity d = 2 sqrt(A/π).  For a hollow bare tether
    (constant A, larger d) d²φ/dy² = (e n d/(σA)) sqrt(2eφ/m_e) gives
    L* = [3 σ A sqrt(m_e vB) / (4 e n d sqrt(2e))]^(2/3), which equals 65a for a solid wire.
    """
    problems: list[FieldProblem] = []
    for name, value in (
        ("n_e", n_e),
        ("motional_field", motional_field),
        ("conductivity", conductivity),
        ("area", area),
        ("diameter", diameter),
    ):
        _positive(problems, name, value)
    _raise(problems)
    d_solid = 2.0 * math.sqrt(area / math.pi)
    if diameter < d_solid * (1.0 - 1e-9):
        _raise(
            [
                FieldProblem(
                    "diameter",
                    diameter,
                    f"must be >= the solid-wire diameter 2 sqrt(area/pi) = {d_solid:.6g} m for area = {area:.6g} m2",
                )
            ]
        )
    length = (
        3.0
        * conductivity
        * area
        * math.sqrt(M_E * motional_field)
        / (4.0 * E_CHARGE * n_e * diameter * math.sqrt(2.0 * E_CHARGE))
    ) ** (2.0 / 3.0)
    return BareScales(length=length, current=motional_field * conductivity * area, voltage=motional_field * length)


# --------------------------------------------------------------------------------------
# The OML quadrature: ξ(a, c) = ∫_0^a dϕ/sqrt(c + ϕ^(3/2)) and J(a, c) = ∫_0^a sqrt(c + ϕ^(3/2)) dϕ
# --------------------------------------------------------------------------------------

_GL_ORDER = 12  # Gauss–Legendre nodes per panel
_GL_GRADED = 5  # graded panels between t_c and 1 (plus the panel [0, t_c])


@functools.cache
def _rule() -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The composite rule, made on first use (not at import: a contactor run never needs it):
    the panel-edge exponents and mask — edges t_c^p · mask = 0, t_c, t_c^(4/5), ..., t_c^(1/5), 1
    (the mask zeroes the first edge) — and the maps from the edges to the nodes and weights."""
    x, w = np.polynomial.legendre.leggauss(_GL_ORDER)
    x, w = 0.5 * (x + 1.0), 0.5 * w
    exponents = np.concatenate([[1.0], np.arange(_GL_GRADED, -1, -1, dtype=float) / _GL_GRADED])
    mask = np.concatenate([[0.0], np.ones(_GL_GRADED + 1)])
    return (exponents, mask, *_panel_maps(x, w))


def _panel_maps(x: np.ndarray, w: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Fixed linear maps from the panel edges e (K + 2 values) to the nodes and the weights of the rule:
    t_(p,k) = e_p (1 − x_k) + e_(p+1) x_k and w_(p,k) = (e_(p+1) − e_p) w_k, so both are one matrix product."""
    panels = _GL_GRADED + 1
    nodes = np.zeros((panels + 1, panels * _GL_ORDER))
    weights = np.zeros((panels + 1, panels * _GL_ORDER))
    for p in range(panels):
        cols = slice(p * _GL_ORDER, (p + 1) * _GL_ORDER)
        nodes[p, cols] = 1.0 - x
        nodes[p + 1, cols] = x
        weights[p, cols] = -w
        weights[p + 1, cols] = w
    return nodes, weights


#: floor of r = c/a^(3/2): keeps t⁶ + r > 0 at every node when c = 0 (changes ξ by < 1e-40)
_R_FLOOR = 1e-280


def _oml_integrals(a: np.ndarray, c: np.ndarray, heat: bool = False) -> tuple[np.ndarray, np.ndarray | None]:
    """Vectorised ξ(a, c) = ∫_0^a dϕ/sqrt(c + ϕ^(3/2)) (eqs 68, 73a, 75a) and, if ``heat``,
    J(a, c) = ∫_0^a sqrt(c + ϕ^(3/2)) dϕ (for the ohmic heat, FLAG B8); a > 0, c ≥ 0.

    With ϕ = a t⁴ (the u⁴ substitution of §5.2 step 1, u = a^(1/4) t) and r = c/a^(3/2)::

        ξ = 4 a^(1/4) ∫_0^1 t³ (r + t⁶)^(−1/2) dt,     J = 4 a^(7/4) ∫_0^1 t³ (r + t⁶)^(1/2) dt

    The integrands are analytic on [0, 1]; their singularities sit at |t| = t_c = r^(1/6).  The
    composite Gauss–Legendre rule (12 nodes per panel) uses the panels [0, t_c], [t_c, t_c^(4/5)], ...,
    [t_c^(1/5), 1] (all but the first empty when t_c ≥ 1), which keeps the relative error of ξ below
    4e-10 and of J below 2e-12 for every r ≥ 0.
    """
    a = np.asarray(a, dtype=float).reshape(-1)
    c = np.asarray(c, dtype=float).reshape(-1)
    sa = np.sqrt(a)
    a15 = a * sa
    r = np.maximum(c / a15, _R_FLOOR)
    tc = np.minimum(np.cbrt(np.sqrt(r)), 1.0)
    exponents, mask, node_map, weight_map = _rule()
    edges = (tc[:, None] ** exponents) * mask
    t = edges @ node_map
    w = edges @ weight_map
    t3 = t * t * t
    s = np.sqrt(t3 * t3 + r[:, None])
    q = np.sqrt(sa)  # a^(1/4)
    xi = 4.0 * q * (t3 / s * w).sum(axis=1)
    if not heat:
        return xi, None
    return xi, 4.0 * a15 * q * (t3 * s * w).sum(axis=1)


def _oml_checked(a: float | np.ndarray, c: float | np.ndarray, which: int) -> float | np.ndarray:
    """Validate (a, c) and evaluate ξ (``which`` = 0) or J (``which`` = 1) of :func:`_oml_integrals` (0 at a = 0)."""
    a_arr = np.asarray(a, dtype=float)
    c_arr = np.broadcast_to(np.asarray(c, dtype=float), a_arr.shape)
    problems: list[FieldProblem] = []
    if not np.all(np.isfinite(a_arr)) or np.any(a_arr < 0):
        problems.append(FieldProblem("a", a, "must be finite and >= 0"))
    if not np.all(np.isfinite(c_arr)) or np.any(c_arr < 0):
        problems.append(FieldProblem("c", c, "must be finite and >= 0"))
    _raise(problems)
    out = np.zeros(a_arr.shape)
    pos = a_arr > 0
    if np.any(pos):
        out[pos] = _oml_integrals(a_arr[pos], c_arr[pos], heat=which == 1)[which]
    return float(out) if out.ndim == 0 else out


def oml_length(a: float | np.ndarray, c: float | np.ndarray) -> float | np.ndarray:
    """ξ(a, c) = ∫_0^a dϕ / sqrt(c + ϕ^(3/2)), dimensionless (eqs 68, 73a, 75a).

    Generator: a = ϕ_A, c = (1 − i_A)² − ϕ_A^(3/2) gives ξ_B.  Thruster (φ_A = 0, i_A = 0):
    a = ϕ_B, c = 1 gives ξ_b.  Requires a ≥ 0 and c ≥ 0 (and not both zero).
    """
    return _oml_checked(a, c, 0)


def oml_current_integral(a: float | np.ndarray, c: float | np.ndarray) -> float | np.ndarray:
    """J(a, c) = ∫_0^a sqrt(c + ϕ^(3/2)) dϕ (enters ∫ i² dξ, FLAG B8).  Same domain as :func:`oml_length`."""
    return _oml_checked(a, c, 1)


# Thruster: inverse of ξ_b = ξ(ϕ_B, 1).  Table of (ξ_k, ϕ_k) on w = ϕ^(1/4) ∈ [0, 8] with the exact slope
# dϕ/dξ = sqrt(1 + ϕ^(3/2)) for a cubic Hermite initial guess (≤ 5e-10 relative), refined by Newton's method.
_XI_SERIES = 0.02  # below: ϕ = ξ + ξ^(5/2)/5 + O(ξ⁴), from ϕ'' = (3/4) ϕ^(1/2), ϕ(0) = 0, ϕ'(0) = 1


@functools.cache
def _table() -> tuple[np.ndarray, np.ndarray, np.ndarray, float]:
    """(ϕ_k, ξ_k, slope_k, C∞), made on first use: ξ(ϕ, 1) = 4 ϕ^(1/4) − C∞ + o(1) for large ϕ,
    C∞ from the end of the table (initial guess only)."""
    w = np.linspace(0.0, 8.0, 801)
    phi = w**4
    xi = np.concatenate([[0.0], _oml_integrals(phi[1:], np.ones(w.size - 1))[0]])
    slope = np.sqrt(1.0 + phi * np.sqrt(phi))
    return phi, xi, slope, 4.0 * w[-1] - xi[-1]


def _phi_b_guess(xb: np.ndarray) -> np.ndarray:
    """Initial guess of ϕ_B(ξ_b) for ξ_b ≥ 0: series, cubic Hermite on the table, or the asymptote."""
    tab_phi, tab_xi, tab_slope, asymptote = _table()
    k = np.minimum(np.maximum(np.searchsorted(tab_xi, xb) - 1, 0), tab_xi.size - 2)
    x0 = tab_xi[k]
    h = tab_xi[k + 1] - x0
    t = (xb - x0) / h
    t2 = t * t
    t3 = t2 * t
    herm = (
        (2.0 * t3 - 3.0 * t2 + 1.0) * tab_phi[k]
        + (t3 - 2.0 * t2 + t) * h * tab_slope[k]
        + (3.0 * t2 - 2.0 * t3) * tab_phi[k + 1]
        + (t3 - t2) * h * tab_slope[k + 1]
    )
    far = (0.25 * (xb + asymptote)) ** 4
    series = xb + 0.2 * xb * xb * np.sqrt(xb)
    return np.where(xb < _XI_SERIES, series, np.where(xb <= tab_xi[-1], herm, far))


def _thruster_solve(xb: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """ϕ_B(ξ_b) and J(ϕ_B, 1) = ∫_0^ϕB sqrt(1 + ϕ^(3/2)) dϕ for ξ_b > 0 (arrays).

    Newton's method with the exact derivative dξ/dϕ_B = (1 + ϕ_B^(3/2))^(−1/2).  ξ is concave in ϕ_B,
    so the iterates approach the root monotonically from below after the first step, and the relative
    error contracts as e ← 0.4 e²: the iteration stops after the update whose size was ≤ 1e-7 ϕ_B
    (final error ≲ 1e-14 ϕ_B).  J of the last quadrature is carried to the final ϕ_B to first order
    (dJ/dϕ_B = sqrt(1 + ϕ_B^(3/2))), i.e. to ~1e-14 relative.
    """
    p = _phi_b_guess(xb)
    ones = np.ones(p.size)
    j = np.zeros(p.size)
    for _ in range(40):
        xi, j = _oml_integrals(p, ones, heat=True)
        slope = np.sqrt(1.0 + p * np.sqrt(p))
        step = (xi - xb) * slope
        p_new = np.where(p - step > 0, p - step, 0.5 * p)
        j = j + slope * (p_new - p)
        small = np.abs(p_new - p) <= 1e-7 * p
        p = p_new
        if small.all():
            break
    return p, j


def thruster_bare_potential(xi_b: float | np.ndarray) -> np.ndarray:
    """ϕ_B such that ξ(ϕ_B, 1) = ξ_b: the normalised potential at the end of the bare section of a
    thruster at φ_A = 0 without a tip contactor (§5.4, first line of the partly insulated case).

    Newton's method with the exact derivative, started from a cubic Hermite interpolation of a
    precomputed table (one or two quadratures per call); relative accuracy ~1e-14 plus the quadrature's.
    """
    xb = np.atleast_1d(np.asarray(xi_b, dtype=float)).astype(float)
    if not np.isfinite(xb).all() or np.any(xb < 0):
        _raise([FieldProblem("xi_b", xi_b, "must be finite and >= 0")])
    phi = np.zeros(xb.size)
    pos = xb > 0
    if pos.any():
        phi[pos] = _thruster_solve(xb[pos])[0]
    return phi


# --------------------------------------------------------------------------------------
# Operating points
# --------------------------------------------------------------------------------------


@dataclass(frozen=True)
class BarePoint:
    """One electrical operating point of N identical bare tethers in parallel.

    Totals are over all N tethers.  ``F_EM = current_length_integral · (û_L × B)`` (model-notes
    §1, bare-tether FLAG); thrust magnitude = current_length_integral · B⊥.  Quantities that do
    not apply (load quantities of a thruster, supply quantities of a generator) are 0; the
    defaults are the zero-current point without an operating point.
    """

    current: float = 0.0  #: I_L, A: total current through the load and the cathode (all N tethers)
    anode_current: float = 0.0  #: I_A, A: total tip-contactor current (0 without a tip contactor)
    tip_potential: float = 0.0  #: φ_A, V: tether − plasma potential at the tip (= contactor drop with a contactor)
    load_power: float = 0.0  #: W, I_L² R_L (generator; 0 for thrusters)
    load_voltage: float = 0.0  #: V, I_L R_L
    load_resistance: float = 0.0  #: Ω (0 when there is no operating point, valid=False)
    supply_voltage: float = 0.0  #: V_BAT, V (thruster; 0 for the generator)
    supply_power: float = 0.0  #: W, I_L V_BAT (thruster)
    efficiency: float = 0.0  #: eq 72 (generator: P_load / vB∫I dy) or eq 77/79 (thruster: vB∫I dy / (I_L V_BAT))
    collecting_length: float = 0.0  #: m: ξ_B L* (generator) or the bare length used (thruster)
    current_length_integral: float = 0.0  #: A·m: ∫_0^L I(y) dy summed over all tethers
    ohmic_heat: float = 0.0  #: W: ∫ I(y)² dR summed over all tethers (FLAG B8)
    effective_length: float = 0.0  #: m: tether length used in the equations (after thrust-cap shortening)
    cathode_drop: float = 0.0  #: ΔV_C, V
    impedance_drop: float = 0.0  #: I Z_I, V
    valid: bool = False  #: a physical operating point was found
    reason: str = ""  #: "" when valid, otherwise why not


def _zero_point(reason: str, *, tip_potential: float = 0.0, effective_length: float = 0.0) -> BarePoint:
    return BarePoint(tip_potential=tip_potential, effective_length=effective_length, reason=reason)


def _check_common(
    problems: list[FieldProblem],
    *,
    induced_voltage: float,
    length: float,
    scales: BareScales,
    cathode_drop: object,
    impedance: float,
    n_tethers: object,
    drops_at: str,
    motional_field_rtol: float,
) -> None:
    _positive(problems, "induced_voltage", induced_voltage)
    _positive(problems, "length", length)
    _positive(problems, "impedance", impedance, allow_zero=True)
    if not isinstance(scales, BareScales):
        problems.append(FieldProblem("scales", scales, "must be a BareScales (see bare_scales)"))
    else:
        for name in ("length", "current", "voltage"):
            _positive(problems, f"scales.{name}", getattr(scales, name))
    if not callable(cathode_drop):
        problems.append(FieldProblem("cathode_drop", cathode_drop, "must be a callable I_total [A] -> ΔV_C [V]"))
    if isinstance(n_tethers, bool) or not isinstance(n_tethers, int) or n_tethers < 1:
        problems.append(FieldProblem("n_tethers", n_tethers, "must be an integer >= 1"))
    if drops_at not in DROPS_AT_CHOICES:
        problems.append(FieldProblem("drops_at", drops_at, f"must be one of {list(DROPS_AT_CHOICES)}"))
    _positive(problems, "motional_field_rtol", motional_field_rtol)
    if not problems:
        vb_in = induced_voltage / length
        vb_sc = scales.voltage / scales.length
        if abs(vb_in - vb_sc) > motional_field_rtol * vb_sc:
            problems.append(
                FieldProblem(
                    "induced_voltage",
                    induced_voltage,
                    f"induced_voltage/length = {vb_in:.9g} V/m must equal the scales' motional field "
                    f"scales.voltage/scales.length = {vb_sc:.9g} V/m (relative tolerance {motional_field_rtol:g})",
                )
            )


def _call_each(fn: Callable[[float], float], values: np.ndarray, name: str) -> np.ndarray:
    out = np.fromiter(map(fn, values.tolist()), dtype=float, count=values.size)
    if not np.isfinite(out).all():
        bad = int(np.flatnonzero(~np.isfinite(out))[0])
        _raise([FieldProblem(name, float(out[bad]), f"must return a finite value (argument {values[bad]!r})")])
    return out


@dataclass(frozen=True)
class BareGenerator:
    """The validated bare-tether generator problem (build it with :func:`generator_problem`).

    One evaluation context: the curve at a tip potential (:meth:`point_at`), the maximum-power
    point (:meth:`max_power`), the point at a load power on the high-efficiency side
    (:meth:`at_power`), or both of the last two from one search (:meth:`limited`).
    """

    scales: BareScales
    length: float
    xi_c: float
    n: int
    impedance: float
    cathode_drop: Callable[[float], float]
    contactor_current: Callable[[float], float] | None
    shared_contactor: bool
    per_tether_drops: bool
    #: μ = √(m_e/m_i) of the OML ion collection on the negative part B–C; 0 = neglected (thesis)
    ion_mass_ratio: float = 0.0

    def evaluate(self, a: np.ndarray) -> dict[str, np.ndarray]:
        """Vectorised eqs 68–72 (73a,b with a tip contactor) at normalised tip potentials ``a`` ≥ 0.

        Returns the arrays needed for :class:`BarePoint` plus ``power`` (−inf where invalid) and
        ``code`` (0 valid; 1 ϕ_A = 0; 2 i_A ≥ 1; 3 (1 − i_A)² < ϕ_A^(3/2); 4 ξ_B ≥ ξ_C; 5 V_load ≤ 0).
        """
        sc = self.scales
        a = np.asarray(a, dtype=float).reshape(-1)
        m = a.size
        code = np.where(a > 0, 0, 1)
        a15 = a * np.sqrt(np.maximum(a, 0.0))
        if self.contactor_current is None:
            i_a = np.zeros(m)
            c = 1.0 - a15
        else:
            i_a = np.zeros(m)
            live = code == 0
            if np.any(live):
                ia_amp = _call_each(self.contactor_current, a[live] * sc.voltage, "contactor_current")
                if np.any(ia_amp < 0):
                    _raise([FieldProblem("contactor_current", float(ia_amp.min()), "must return a current >= 0 A")])
                i_a[live] = ia_amp / ((self.n if self.shared_contactor else 1) * sc.current)
            code[(code == 0) & (i_a >= 1.0)] = 2
            c = (1.0 - i_a) ** 2 - a15
        code[(code == 0) & (c < 0)] = 3
        live = code == 0
        if live.all():
            xi_b, j = _oml_integrals(a, c, heat=True)
        else:
            xi_b = np.zeros(m)
            j = np.zeros(m)
            if np.any(live):
                xi_b[live], j[live] = _oml_integrals(a[live], c[live], heat=True)
        code[(code == 0) & (xi_b >= self.xi_c)] = 4
        live = code == 0
        i_l = np.where(live, 1.0 - np.sqrt(np.maximum(c, 0.0)), 0.0)
        ions = self.ion_mass_ratio > 0.0
        if ions:
            i_l, psi_c, w2 = self._negative_segment(live, c, xi_b)
            code[(code == 0) & (i_l <= 0.0)] = 6
            live = code == 0
        current = (self.n * sc.current) * i_l
        drop_current = current / self.n if self.per_tether_drops else current
        if live.all():
            dv_c = _call_each(self.cathode_drop, drop_current, "cathode_drop")
        else:
            dv_c = np.zeros(m)
            if np.any(live):
                dv_c[live] = _call_each(self.cathode_drop, drop_current[live], "cathode_drop")
        dv_i = drop_current * self.impedance
        if ions:  # the cathode end sits at −ψ_C V* (ion collection on B–C)
            v_load = sc.voltage * psi_c - dv_c - dv_i
        else:
            v_load = sc.voltage * (self.xi_c - xi_b) * (1.0 - i_l) - dv_c - dv_i
        code[(code == 0) & (v_load <= 0)] = 5
        power = np.where(code == 0, current * v_load, -np.inf)
        extra = {"psi_c": psi_c, "w2": w2} if ions else {}
        return {
            **extra,
            "a": a,
            "i_a": i_a,
            "xi_b": xi_b,
            "j": j,
            "i_l": i_l,
            "current": current,
            "dv_c": dv_c,
            "dv_i": dv_i,
            "v_load": v_load,
            "power": power,
            "code": code,
        }

    def point(self, ev: dict[str, np.ndarray], k: int) -> BarePoint:
        """The :class:`BarePoint` of evaluation ``k`` (eqs 70–72; ∫I dy and FLAG B8 heat)."""
        sc = self.scales
        a = float(ev["a"][k])
        code = int(ev["code"][k])
        if code != 0:
            return _zero_point(
                _GENERATOR_REASONS[code], tip_potential=max(a, 0.0) * sc.voltage, effective_length=self.length
            )
        xi_b = float(ev["xi_b"][k])
        i_l = float(ev["i_l"][k])
        current = float(ev["current"][k])
        v_load = float(ev["v_load"][k])
        power = current * v_load
        if "psi_c" in ev:  # ion collection on B–C: i = 1 − w, w = dψ/dξ (see _negative_segment)
            psi_c = float(ev["psi_c"][k])
            ell = self.xi_c - xi_b
            bc_integral = ell - psi_c
            bc_heat = ell - 2.0 * psi_c + float(ev["w2"][k])
        else:  # constant current i_L on B–C
            bc_integral = i_l * (self.xi_c - xi_b)
            bc_heat = i_l * i_l * (self.xi_c - xi_b)
        # ∫_0^ξC i dξ = (ξ_B − ϕ_A) + ∫_B^C i dξ       (denominator of eq 72)
        integral = self.n * sc.current * sc.length * ((xi_b - a) + bc_integral)
        # ∫ i² dξ = ξ_B − 2ϕ_A + J + ∫_B^C i² dξ, Q = N I* V* ∫ i² dξ   (FLAG B8; I*² L*/(σA) = I* V*)
        heat = self.n * sc.current * sc.voltage * (xi_b - 2.0 * a + float(ev["j"][k]) + bc_heat)
        mech = sc.motional_field * integral
        i_a_total = self.n * float(ev["i_a"][k]) * sc.current  # per-tether i_A (I_A/N when shared) × N
        return BarePoint(
            current=current,
            anode_current=i_a_total,
            tip_potential=a * sc.voltage,
            load_power=power,
            load_voltage=v_load,
            load_resistance=v_load / current,
            efficiency=power / mech,
            collecting_length=xi_b * sc.length,
            current_length_integral=integral,
            ohmic_heat=max(heat, 0.0),
            effective_length=self.length,
            cathode_drop=float(ev["dv_c"][k]),
            impedance_drop=float(ev["dv_i"][k]),
            valid=True,
        )

    def _negative_segment(
        self, live: np.ndarray, c: np.ndarray, xi_b: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """OML ion collection on the negatively biased part B–C (ψ = −ϕ ≥ 0, μ = √(m_e/m_i)).

        dI/dy = −e n d √(2 e |φ|/m_i) (the ion OML current per length, the electron law of eq 62
        with m_i for m_e: the collected ions lower the current towards the cathode), i.e.
        di/dξ = −(3/4) μ ψ^(1/2), with dψ/dξ = w = 1 − i.  The first integral is
        w² = k² + μ ψ^(3/2), k = 1 − i_B = √c, so that, with ψ = μ^(−2/3) k^(4/3) s::

            ℓ = ξ_C − ξ_B = μ^(−2/3) k^(1/3) ξ(s_C, 1)   →   s_C by the thruster inverse of ξ(·, 1)
            ψ_C = μ^(−2/3) k^(4/3) s_C,   i_C = 1 − k √(1 + s_C^(3/2))
            ∫_B^C w² dξ = ∫ w dψ = μ^(−2/3) k^(7/3) J(s_C, 1)

        Returns (i_C, ψ_C, ∫_B^C w² dξ) for every evaluation (0 where not ``live``).  μ → 0
        gives ψ_C → k ℓ and i_C → i_B (the thesis's constant current on B–C).
        """
        mu23 = self.ion_mass_ratio ** (2.0 / 3.0)
        m = c.size
        k = np.sqrt(np.maximum(c, 0.0))
        i_c = np.where(live, 1.0 - k, 0.0)
        psi_c = np.zeros(m)
        w2 = np.zeros(m)
        go = live & (k > 0.0) & (self.xi_c > xi_b)
        if np.any(go):
            kg = k[go]
            s_c, j = _thruster_solve((self.xi_c - xi_b[go]) * mu23 / np.cbrt(kg))
            scale = np.cbrt(kg) ** 4 / mu23
            psi_c[go] = scale * s_c
            i_c[go] = 1.0 - kg * np.sqrt(1.0 + s_c * np.sqrt(s_c))
            w2[go] = scale * kg * j
        return i_c, psi_c, w2

    def at_load_resistance(self, load_resistance: float) -> BarePoint:
        """The generator point closed through a fixed load R_L: V_load(ϕ_A) = R_L I_L(ϕ_A) (eq 71, ρ_L given).

        f(ϕ_A) = R_L I_L − V_load rises from −V_load(0) < 0 to > 0 where the load voltage vanishes;
        its root is bracketed on the 24-point grid of the maximum search and refined by the
        Illinois iteration (|f| ≤ 1e-12 V_ind).  Zero-current point if no ϕ_A > 0 closes the circuit.
        """
        problems: list[FieldProblem] = []
        _positive(problems, "load_resistance", load_resistance)
        _raise(problems)
        r_l = float(load_resistance)
        v_ind = self.scales.voltage * self.xi_c

        def mismatch(ev: dict[str, np.ndarray]) -> np.ndarray:
            f = r_l * ev["current"] - ev["v_load"]
            # no net current (ϕ_A = 0, or the ions cancel it: codes 1, 6): f < 0; beyond the valid range
            # (codes 2–4) the load voltage is gone: f > 0
            code = ev["code"]
            return np.where((code == 0) | (code == 5), f, np.where((code == 1) | (code == 6), -v_ind, v_ind))

        a_hi = self.a_max()
        if a_hi > 0.0:
            grid = a_hi * np.arange(1, _GRID0 + 1) / _GRID0
            f_grid = mismatch(self.evaluate(grid))
            up = np.flatnonzero(f_grid >= 0.0)
            if up.size:
                j = int(up[0])
                lo, f_lo = (float(grid[j - 1]), float(f_grid[j - 1])) if j > 0 else (0.0, -v_ind)
                a_root = _bracketed_root(
                    lambda x: float(mismatch(self.evaluate(np.array([x])))[0]),
                    lo,
                    float(grid[j]),
                    f_lo,
                    float(f_grid[j]),
                    ftol=1e-12 * v_ind,
                    xtol=1e-15,
                )
                pt = self.point(self.evaluate(np.array([a_root])), 0)
                if pt.valid:
                    return pt
        return _zero_point(
            f"no tip potential closes the circuit through R_L = {r_l:g} ohm", effective_length=self.length
        )

    def power(self, a: float) -> float:
        """Load power at one ϕ_A (−inf where invalid, 0 at ϕ_A ≤ 0)."""
        if a <= 0.0:
            return 0.0
        return float(self.evaluate(np.array([a]))["power"][0])

    def _contactor_ok(self, a: float) -> bool:
        """i_A(ϕ_A) < 1 and (1 − i_A)² ≥ ϕ_A^(3/2) (the conditions of eqs 73a,b)."""
        fn = self.contactor_current
        if fn is None:
            return a <= 1.0
        i_a = float(fn(a * self.scales.voltage)) / (self.n if self.shared_contactor else 1)
        i_a /= self.scales.current
        return i_a < 1.0 and (1.0 - i_a) ** 2 >= a * math.sqrt(a)

    def a_max(self) -> float:
        """Upper end of the ϕ_A search range.

        ϕ_A < ξ_C (ξ_B ≥ ϕ_A/(1 − i_A) ≥ ϕ_A) and, with a tip contactor, (1 − i_A(ϕ_A))² ≥ ϕ_A^(3/2)
        (bisection on the caller's contactor characteristic, assumed non-decreasing); 1 for a pure bare tether.
        """
        hi = min(1.0, self.xi_c)
        if self.contactor_current is None or self._contactor_ok(hi):
            return hi
        lo = 0.0
        for _ in range(60):
            mid = 0.5 * (lo + hi)
            if self._contactor_ok(mid):
                lo = mid
            else:
                hi = mid
            if hi - lo <= 1e-12 * hi:
                break
        return lo

    # --- the operating points -------------------------------------------------------------

    def point_at(self, tip_potential_norm: float) -> BarePoint:
        """The generator point at ϕ_A = ``tip_potential_norm`` (≥ 0; 0 gives a zero-current point)."""
        problems: list[FieldProblem] = []
        _positive(problems, "tip_potential_norm", tip_potential_norm, allow_zero=True)
        _raise(problems)
        return self.point(self.evaluate(np.array([float(tip_potential_norm)])), 0)

    def max_power(self) -> BarePoint:
        """The maximum-load-power point (§5.2 step 4, §5.3); see :func:`bare_generator_max_power`."""
        return self.limited(None)[0]

    def at_power(self, power: float) -> BarePoint:
        """The point with load power ``power`` on the high-efficiency side; see :func:`bare_generator_at_power`."""
        _check_power(power)
        if power == 0.0:
            return self._open_circuit()
        return self.limited(power)[1]

    def limited(self, power_upper: float | None) -> tuple[BarePoint, BarePoint]:
        """(maximum-power point, the point clipped to ``power_upper``) from one maximum search (§14.2).

        The second point is the maximum itself when P_max ≤ ``power_upper`` (or ``power_upper``
        is None), else the root of P(ϕ_A) = ``power_upper`` below the optimum (higher
        efficiency); ``power_upper`` = 0 gives the zero-current point.  Without a maximum
        (no ϕ_A gives positive power) both are the zero-current point.
        """
        if power_upper is not None:
            _check_power(power_upper)
        ev, k, grid, p_grid = _search_max(self)
        p_max = float(ev["power"][k])
        if not np.isfinite(p_max):
            none = _no_maximum(self, ev, k)
            return none, none
        best = self.point(ev, k)
        if power_upper is None or p_max <= power_upper:
            return best, best
        if power_upper == 0.0:
            return best, self._open_circuit()
        return best, self._root_below_optimum(power_upper, float(ev["a"][k]), p_max, grid, p_grid)

    def _open_circuit(self) -> BarePoint:
        return _zero_point("zero load power requested: open circuit, no current", effective_length=self.length)

    def _root_below_optimum(
        self, power: float, a_opt: float, p_max: float, grid: np.ndarray, p_grid: np.ndarray
    ) -> BarePoint:
        """The point with P(ϕ_A) = ``power`` < P_max and ϕ_A < ``a_opt`` (Illinois iteration in a grid bracket)."""
        # bracket: the last grid point below the optimum with P < power (0 at ϕ_A = 0), and the next one up
        below = np.flatnonzero((grid < a_opt) & (p_grid < power))
        if below.size:
            j = int(below[-1])
            lo, f_lo = float(grid[j]), float(p_grid[j]) - power
            if j + 1 < grid.size and grid[j + 1] < a_opt and np.isfinite(p_grid[j + 1]):
                hi, f_hi = float(grid[j + 1]), float(p_grid[j + 1]) - power
            else:
                hi, f_hi = a_opt, p_max - power
        else:
            lo, f_lo = 0.0, -power
            first = grid[0] if grid[0] < a_opt else a_opt
            hi = float(first)
            f_hi = (float(p_grid[0]) if grid[0] < a_opt else p_max) - power
        if not np.isfinite(f_lo):  # invalid (−inf) grid point below the optimum: treat it as zero power
            f_lo = -power
        a_root = _bracketed_root(
            lambda x: max(self.power(x), -1e300) - power, lo, hi, f_lo, f_hi, ftol=1e-12 * power, xtol=1e-15
        )
        return self.point(self.evaluate(np.array([a_root])), 0)


_GENERATOR_REASONS = {
    1: "tip potential phi_A = 0: no current is collected",
    2: "tip-contactor current i_A >= 1 (I_A >= I*): the potential never falls to zero along the tether (eq 66c)",
    3: "(1 - i_A)^2 < phi_A^(3/2): no zero-potential point B for this tip potential (eqs 73a,b)",
    4: "xi_B >= xi_C: the zero-potential point B lies beyond the cathode end of the tether (eq 68)",
    5: "no operating point: load voltage <= 0 (rho_L <= 0 in eq 71), the drops exceed the EMF of the insulated part",
    6: "the ions collected on the negative part B-C cancel the whole current before the cathode",
}


def generator_problem(
    *,
    induced_voltage: float,
    length: float,
    scales: BareScales,
    cathode_drop: Callable[[float], float],
    impedance: float,
    n_tethers: int = 1,
    contactor_current: Callable[[float], float] | None = None,
    shared_contactor: bool = True,
    drops_at: str = "total",
    motional_field_rtol: float = 1e-6,
    ion_mass_ratio: float = 0.0,
) -> BareGenerator:
    """Validate the bare-tether generator problem (eqs 68–72; §5.3 eqs 73a,b) once.

    The tether is deployed upward and fully bare; the negative part B–C collects no ions unless
    ``ion_mass_ratio`` > 0 (:meth:`BareGenerator._negative_segment`).
    These keywords (the "problem") are also those of :func:`bare_generator`,
    :func:`bare_generator_max_power` and :func:`bare_generator_at_power`.

    Parameters
    ----------
    induced_voltage:
        V_ind = vB L, V (> 0); must agree with ``scales`` (vB = V*/L*) to ``motional_field_rtol``.
    length:
        Tether length L (L(T), eq 85b), m (> 0); ξ_C = L/L*.
    scales:
        :func:`bare_scales` of one tether.
    cathode_drop:
        ΔV_C(I) in V for the current I through the cathode (the TOTAL current with the default
        ``drops_at="total"``), e.g. eqs 82–83.
    impedance:
        Radiation impedance Z_I, Ω (≥ 0; eq 113a for the bare tether); drop = I Z_I.
    n_tethers:
        N identical tethers in parallel on one load.
    contactor_current:
        Tip-contactor characteristic I_A(φ_A) in A for the anode drop φ_A in V (the inverse of
        eq 24 or 59a, e.g. I_A = I_ia0 + D φ_A^(1/8)), non-decreasing; ``None`` for a pure bare tether.
        FLAG B2: I_A is part of I_L, so it enters the cathode and impedance drops.
    shared_contactor:
        With N > 1: one contactor for all tips (default, model-notes §7), each tether gets I_A/N;
        ``False``: one contactor per tether.
    drops_at:
        ``"total"`` (default): ΔV_C and I Z_I at the total current N·I; ``"per_tether"``: at the
        per-tether current.
    motional_field_rtol:
        Allowed relative mismatch between induced_voltage/length and scales.voltage/scales.length.
    ion_mass_ratio:
        μ = √(m_e/m_i) ∈ [0, 1) of the ion collected on B–C (O⁺: 1/171); 0 (default) neglects it.

    Raises :class:`~components.contract.ParameterError` naming every bad field.
    """
    problems: list[FieldProblem] = []
    _check_common(
        problems,
        induced_voltage=induced_voltage,
        length=length,
        scales=scales,
        cathode_drop=cathode_drop,
        impedance=impedance,
        n_tethers=n_tethers,
        drops_at=drops_at,
        motional_field_rtol=motional_field_rtol,
    )
    if contactor_current is not None and not callable(contactor_current):
        problems.append(
            FieldProblem("contactor_current", contactor_current, "must be None or a callable φ_A [V] -> I_A [A]")
        )
    if not isinstance(shared_contactor, bool):
        problems.append(FieldProblem("shared_contactor", shared_contactor, "must be true or false"))
    _positive(problems, "ion_mass_ratio", ion_mass_ratio, allow_zero=True)
    if not problems and not ion_mass_ratio < 1.0:
        problems.append(FieldProblem("ion_mass_ratio", ion_mass_ratio, "must be in [0, 1): sqrt(m_e/m_i)"))
    _raise(problems)
    return BareGenerator(
        scales=scales,
        length=float(length),
        xi_c=float(length) / scales.length,
        n=int(n_tethers),
        impedance=float(impedance),
        cathode_drop=cathode_drop,
        contactor_current=contactor_current,
        shared_contactor=shared_contactor,
        per_tether_drops=drops_at == "per_tether",
        ion_mass_ratio=float(ion_mass_ratio),
    )


def _check_power(power: float) -> None:
    problems: list[FieldProblem] = []
    _positive(problems, "power", power, allow_zero=True)
    _raise(problems)


def bare_generator(tip_potential_norm: float, **problem: Any) -> BarePoint:
    """One point of the bare-tether generator curve at ϕ_A = φ_A/V* (eqs 68–72; §5.3 eqs 73a,b).

    Parameters
    ----------
    tip_potential_norm:
        ϕ_A = φ_A/V* ≥ 0 (dimensionless).  ϕ_A = 0 returns a zero-current point (valid=False).
    problem:
        The keywords of :func:`generator_problem` (``induced_voltage``, ``length``, ``scales``,
        ``cathode_drop``, ``impedance`` and the optional ``n_tethers``, ``contactor_current``,
        ``shared_contactor``, ``drops_at``, ``motional_field_rtol``).

    Returns
    -------
    BarePoint
        The operating point; ``valid=False`` (zero current) if ϕ_A gives none: ξ_B ≥ ξ_C, ρ_L ≤ 0,
        (1 − i_A)² < ϕ_A^(3/2) or i_A ≥ 1.
    """
    return generator_problem(**problem).point_at(tip_potential_norm)


_GRID0 = 24  # first, uniform grid over (0, a_max]
_TINY_PHI = 1e-12  # probe ϕ_A when no ϕ_A > 0 satisfies the contactor conditions
_ZOOM = 9  # points per zoom level (ends included)
_ZOOM_LEVELS = 3


def _search_max(gen: BareGenerator) -> tuple[dict[str, np.ndarray], int, np.ndarray, np.ndarray]:
    """Maximise the load power over ϕ_A (§5.2 step 4, §5.3).

    A vectorised grid of 24 ϕ_A over (0, a_max], three zooms of 9 points around the best point and
    a final parabolic (vertex) step.  Returns the evaluation holding the optimum, its index, and the
    first grid (ϕ_A, P) for the at-power root.
    """
    a_hi = gen.a_max()
    if a_hi <= 0.0:  # the contactor alone reaches I* (or (1 − i_A)² < ϕ_A^(3/2)) at every ϕ_A > 0
        ev = gen.evaluate(np.array([_TINY_PHI]))
        return ev, 0, np.array([_TINY_PHI]), ev["power"]
    grid = a_hi * np.arange(1, _GRID0 + 1) / _GRID0
    ev = gen.evaluate(grid)
    p = ev["power"]
    k = int(np.argmax(p))
    grid0, p0 = grid, p
    if not np.isfinite(p[k]):
        return ev, k, grid0, p0
    best_a, best_p, best_ev, best_k = grid[k], p[k], ev, k
    lo = grid[k - 1] if k > 0 else 0.0
    hi = grid[k + 1] if k + 1 < grid.size else grid[k]
    pts = None
    for _ in range(_ZOOM_LEVELS):
        pts = np.linspace(lo, hi, _ZOOM)
        pts = pts[pts > 0]
        ev = gen.evaluate(pts)
        p = ev["power"]
        k = int(np.argmax(p))
        if p[k] >= best_p:
            best_a, best_p, best_ev, best_k = pts[k], p[k], ev, k
        lo = pts[max(k - 1, 0)]
        hi = pts[min(k + 1, pts.size - 1)]
        if hi <= lo:
            break
    # parabolic step through the best point and its neighbours of the last level
    if pts is not None and 0 < k < pts.size - 1 and np.all(np.isfinite(p[k - 1 : k + 2])):
        x0, x1, x2 = pts[k - 1], pts[k], pts[k + 1]
        y0, y1, y2 = p[k - 1], p[k], p[k + 1]
        den = (x1 - x0) * (y1 - y2) - (x1 - x2) * (y1 - y0)
        if den != 0.0:
            xv = x1 - 0.5 * ((x1 - x0) ** 2 * (y1 - y2) - (x1 - x2) ** 2 * (y1 - y0)) / den
            if x0 < xv < x2:
                ev_v = gen.evaluate(np.array([xv]))
                if ev_v["power"][0] > best_p:
                    best_a, best_p, best_ev, best_k = xv, ev_v["power"][0], ev_v, 0
    del best_a, best_p
    return best_ev, best_k, grid0, p0


def _no_maximum(gen: BareGenerator, ev: dict[str, np.ndarray], k: int) -> BarePoint:
    """Zero-current point when no ϕ_A of the search gives positive load power; names the cause."""
    codes = sorted({int(x) for x in ev["code"]} - {0, 1})
    why = "; ".join(_GENERATOR_REASONS[x] for x in codes) or _GENERATOR_REASONS[5]
    return _zero_point(f"no tip potential gives positive load power: {why}", effective_length=gen.length)


def bare_generator_max_power(**problem: Any) -> BarePoint:
    """The maximum-load-power point of the bare-tether generator (§5.2 step 4; with a tip contactor §5.3).

    Maximises P = I_L V_load over ϕ_A ∈ (0, a_max], a_max = min(1, ξ_C) (pure bare) or the
    contactor limit (1 − i_A)² = ϕ_A^(3/2).  The optimum's ϕ_A is located to ~3e-7 (power to ~1e-12
    relative).  ``problem``: the keywords of :func:`generator_problem`.  ``valid=False`` (zero
    current) if no ϕ_A gives positive load power.
    """
    return generator_problem(**problem).max_power()


def _bracketed_root(
    f: Callable[[float], float], lo: float, hi: float, f_lo: float, f_hi: float, ftol: float, xtol: float
) -> float:
    """Root of f on [lo, hi] with f(lo) < 0 <= f(hi): Illinois (modified regula falsi) iteration.

    Keeps the bracket at every step (superlinear, order ~1.44); stops when |f| <= ftol or the bracket
    is narrower than xtol.  The endpoint values are passed in, so no evaluation is repeated.
    """
    if f_hi == 0.0:
        return hi
    side = 0
    x = hi
    for _ in range(200):
        x = (lo * f_hi - hi * f_lo) / (f_hi - f_lo)
        if not lo < x < hi:
            x = 0.5 * (lo + hi)
        fx = f(x)
        if abs(fx) <= ftol or hi - lo <= xtol:
            return x
        if fx > 0.0:
            hi, f_hi = x, fx
            if side == -1:
                f_lo *= 0.5
            side = -1
        else:
            lo, f_lo = x, fx
            if side == 1:
                f_hi *= 0.5
            side = 1
    return x


def bare_generator_at_power(power: float, **problem: Any) -> BarePoint:
    """The generator point with load power ``power`` on the high-efficiency side (§5.2 step 4, §14.2).

    The root of P(ϕ_A) = power with ϕ_A below the maximum-power optimum (smaller current, higher
    efficiency), found by the Illinois (modified regula falsi) method inside the bracket of the
    search grid closest to the optimum; the power is met to ~1e-12 relative.  If P_max ≤ ``power``
    the maximum-power point is returned.  ``power`` = 0 gives the zero-current point (valid=False).
    ``problem``: the keywords of :func:`generator_problem`.
    """
    return generator_problem(**problem).at_power(power)


def bare_thruster(
    *,
    induced_voltage: float,
    length: float,
    bare_length: float,
    scales: BareScales,
    cathode_drop: Callable[[float], float],
    impedance: float,
    magnetic_field_perp: float,
    n_tethers: int = 1,
    thrust_cap: float | None = None,
    shorten_step: float = 100.0,
    drops_at: str = "total",
    motional_field_rtol: float = 1e-6,
) -> BarePoint:
    """Partly insulated bare-tether thruster at φ_A = 0 (§5.4, eqs 74–79; FLAGs B3, B4).

    The tether is deployed downward; the bare length ``bare_length`` is measured from the tip
    (FLAG B4: Tables 3a/3b "Lb" = bare length), the rest is insulated.  The operating point is
    φ_A = 0 without a tip contactor (i_A = 0): the maximum-efficiency, minimum-battery point::

        ξ_b = ∫_0^ϕB dϕ/sqrt(1 + ϕ^(3/2)),  i_L = sqrt(1 + ϕ_B^(3/2)) − 1
        V_BAT/V* = ϕ_C(i_L) + ϕ_B + (1 + i_L)(ξ_C − ξ_b) + ϕ_I          (79b defines V_BAT, FLAG B3)
        ∫I dy = N I* L* [(ϕ_B − ξ_b) + i_L (ξ_C − ξ_b)],  F = B⊥ ∫I dy,  η = vB ∫I dy/(I_L V_BAT)

    For a fully bare tether (bare_length = length) 79b reduces to eq 76.

    Thrust control (§5.7.2): if F > ``thrust_cap`` the tether is shortened in the equations from the
    tip in steps of ``shorten_step``: L and L_b both decrease by k·step (the insulated length stays),
    V_ind = vB L_eff, until F ≤ cap with the smallest k.  F decreases monotonically with k.  If the
    bare length is used up, a zero-current point (valid=False) is returned.

    Parameters
    ----------
    induced_voltage, length, scales, cathode_drop, impedance, n_tethers, drops_at, motional_field_rtol:
        As :func:`bare_generator` (cathode_drop and impedance at the total current by default).
    bare_length:
        L_b, m, in (0, length].
    magnetic_field_perp:
        B⊥ = |û_L × B|, T (≥ 0): thrust magnitude F = B⊥ ∫I dy.  It does not enter the efficiency,
        which uses the motional field vB (the along-track mechanical power vB ∫I dy).
    thrust_cap:
        F_max, N (> 0), or None for no cap.
    shorten_step:
        Shortening step, m (> 0; thesis 100 m).
    """
    problems: list[FieldProblem] = []
    _check_common(
        problems,
        induced_voltage=induced_voltage,
        length=length,
        scales=scales,
        cathode_drop=cathode_drop,
        impedance=impedance,
        n_tethers=n_tethers,
        drops_at=drops_at,
        motional_field_rtol=motional_field_rtol,
    )
    _positive(problems, "bare_length", bare_length)
    _positive(problems, "magnetic_field_perp", magnetic_field_perp, allow_zero=True)
    _positive(problems, "shorten_step", shorten_step)
    if thrust_cap is not None:
        _positive(problems, "thrust_cap", thrust_cap)
    if not problems and bare_length > length:
        problems.append(FieldProblem("bare_length", bare_length, f"must be in (0, length = {length:g}] m"))
    _raise(problems)

    sc = scales
    n = int(n_tethers)
    xi_ins = (length - bare_length) / sc.length  # insulated part, unchanged by shortening

    def profile(xb: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """∫I dy (all tethers), ϕ_B, i_L and J(ϕ_B, 1) for bare lengths ξ_b ≥ 0 (vectorised)."""
        phi_b = np.zeros(xb.size)
        j = np.zeros(xb.size)
        pos = xb > 0
        if pos.any():
            phi_b[pos], j[pos] = _thruster_solve(xb[pos])
        i_l = np.sqrt(1.0 + phi_b * np.sqrt(phi_b)) - 1.0
        return n * sc.current * sc.length * ((phi_b - xb) + i_l * xi_ins), phi_b, i_l, j

    def thrust_estimate(xb: np.ndarray) -> np.ndarray:
        """F from the table guess of ϕ_B (no quadrature; ~1e-9 relative), to locate the shortening."""
        phi = _phi_b_guess(xb)
        i_l = np.sqrt(1.0 + phi * np.sqrt(phi)) - 1.0
        return magnetic_field_perp * n * sc.current * sc.length * ((phi - xb) + i_l * xi_ins)

    def bare_xi(ks: np.ndarray) -> np.ndarray:
        return np.maximum(bare_length - ks * shorten_step, 0.0) / sc.length

    k = 0
    res = None
    if thrust_cap is not None and float(thrust_estimate(bare_xi(np.array([0])))[0]) > thrust_cap * (1.0 - 1e-6):
        # F decreases monotonically with k.  Locate the first k with F <= cap on the table estimate,
        # then confirm it with the converged solution: F(k) <= cap < F(k - 1) (F(0) > cap checked too).
        k_end = max(math.ceil(bare_length / shorten_step - 1e-12), 1)  # the bare length is used up at k_end
        f_est = thrust_estimate(bare_xi(np.arange(k_end + 1)))
        below = np.flatnonzero(f_est <= thrust_cap)
        k = min(max(int(below[0]) if below.size else k_end, 1), k_end)
        for _ in range(k_end + 2):
            res = profile(bare_xi(np.array([k - 1, k])))
            f_pair = magnetic_field_perp * res[0]
            if f_pair[1] > thrust_cap and k < k_end:
                k += 1
            elif f_pair[0] <= thrust_cap and k > 0:
                k -= 1
                if k == 0:
                    res = None
                    break
            else:
                break
        if res is not None:
            res = tuple(x[1:] for x in res)
    if res is None:
        res = profile(bare_xi(np.array([k])))
    shortening = k * shorten_step
    l_eff = length - shortening
    lb_eff = bare_length - shortening
    if lb_eff <= 0.0:
        return _zero_point(
            f"thrust cap {thrust_cap:g} N is reached only when the bare length is used up "
            f"(shortened by {shortening:g} m): no electron collection",
            effective_length=l_eff,
        )
    xi_b = lb_eff / sc.length
    integral, phi_b, i_l, j = (float(x[0]) for x in res)
    current = n * i_l * sc.current
    drop_current = current / n if drops_at == "per_tether" else current
    dv_c = float(_call_each(cathode_drop, np.array([drop_current]), "cathode_drop")[0])
    dv_i = drop_current * impedance
    v_bat = sc.voltage * (phi_b + (1.0 + i_l) * xi_ins) + dv_c + dv_i  # eq 79b (FLAG B3)
    p_sup = current * v_bat
    # ∫_0^ξb i² dξ = J(ϕ_B, 1) − 2ϕ_B + ξ_b  (i = sqrt(1 + ϕ^(3/2)) − 1), plus i_L² over the insulated part
    heat = n * sc.current * sc.voltage * (j - 2.0 * phi_b + xi_b + i_l * i_l * xi_ins)
    return BarePoint(
        current=current,
        supply_voltage=v_bat,
        supply_power=p_sup,
        efficiency=sc.motional_field * integral / p_sup,
        collecting_length=lb_eff,
        current_length_integral=integral,
        ohmic_heat=max(heat, 0.0),
        effective_length=l_eff,
        cathode_drop=dv_c,
        impedance_drop=dv_i,
        valid=True,
    )

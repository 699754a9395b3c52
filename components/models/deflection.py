"""Static deflection of a tether under its electrodynamic load (model-notes §8, thesis §2.5.4, eqs 86–96).

Coordinates: y = 0 at the vehicle attach point, y = L at the end mass m_E; w(y) is the
sideways (along-track) deflection, positive in the direction of the electrodynamic force.
The analysis is static, linear and small-angle.  The tether has a uniform mass per length
m = M_t/L and feels the gravity-gradient force 3 m Ω² z (eq. 86b), Ω the orbital rate::

    d²w/dy² = −f(y)/T(y)                                                         (eq. 88b)
    T(y)    = −(3/2) m Ω² (y² − L²) + 3 m_E Ω² L  =  β_d − α_d y²                (eq. 90)
    α_d = (3/2) m Ω²,   β_d = 3 m_E Ω² L + (3/2) m Ω² L²,   γ = sqrt(β_d/α_d) > L  (eq. 91b)
    w(0) = 0,  w'(L) = 0

Load f(y) (force per length, N/m), for an insulated length L_B measured from the vehicle
(FLAG B4: here L_B is the *insulated* length; the bare length is L − L_B)::

    f = A_f = I B⊥                     0 ≤ y ≤ L_B                                (eq. 93a)
    f = B_f ((L − y)/L)²,  B_f = A_f L²/(L − L_B)²      L_B ≤ y ≤ L               (eq. 93b)

L_B = L is the fully insulated (contactor) tether with a uniform load; L_B = 0 the fully
bare tether whose current (and load) falls quadratically to zero at the tip.

Closed forms, with F(x) = x ln|x| − x:

* uniform load (eqs 91a, 92 corrected by FLAGs D1, D2)::

      w(y)  = (f/(2 α_d γ)) [F(y − γ) − F(y + γ)] + C1 y + (f/α_d)(ln γ − 1)
      C1    = w'(0) = −(f/(2 α_d γ)) ln|(L − γ)/(L + γ)|   (> 0, rad)

* partially bare (eqs 94–96 with FLAGs D3, D4, D5)::

      w1(y) = (A_f/(2 α_d γ)) [F(y−γ) − F(y+γ)] + C1 y + (A_f/α_d)(ln γ − 1)         0 ≤ y ≤ L_B   (eq. 94)
      w2(y) = (B_f/(α_d L²)) [y²/2 − L y + λ1 (F(y−γ) − ln|L−γ| y) + λ2 (F(y+γ) − ln(L+γ) y)] + C2    (eq. 95a)
      λ1 = (L − γ)²/(2γ),   λ2 = −(L + γ)²/(2γ)                                               (eq. 95b)
      C1 = (B_f/(α_d L²)) [(L_B − L) + λ1 ln|(L_B−γ)/(L−γ)| + λ2 ln|(L_B+γ)/(L+γ)|]
           − (A_f/(2 α_d γ)) ln|(L_B − γ)/(L_B + γ)|                                          (eq. 96a)
      C2 = w1(L_B) − [w2(L_B) − C2]                                                          (eq. 96b)

  The base angle is w'(0) = C1 and the tip deflection w2(L).

  Evaluation: the terms of eq. 95a cancel on the bare segment (the slope there is
  ~(L − y)³ while each term is ~(L − y)), losing ~(L/(L − L_B))³ × 2 m_E/M_t ulps.  With
  u = L − y, eq. 95a is the same function as w2(y) = w2(L) − K2 W(u), w2'(y) = K2 S(u),
  K2 = B_f/(α_d L²), S(u) = −u + λ1 ln(1 + u/(γ−L)) + λ2 ln(1 − u/(γ+L)) (whose value at
  u = L − L_B is eq. 96a's bracket) and W = ∫_0^u S; S and W are evaluated with their
  linear and quadratic terms cancelled analytically (series for small u), so the closed
  form keeps full precision.  :meth:`Deflection.w_literal` evaluates eqs 95a/96b as printed.

**FLAG D1** — the printed prefactor f/(2α sqrt(α/β)) of eqs 91a/92 is dimensionally wrong;
f/(2αγ) is used (``d1_prefactor="corrected"``; ``"printed"`` reproduces the misprint).
**FLAG D2** — eq. 92's printed sign makes the base angle negative for a positive load; the
magnitude is used (``d2_sign="magnitude"``; ``"printed"`` reports −C1 as the base angle).
**FLAG D3** — eq. 95a's OCR "ln|L − γy|" and "ln(L+γ)y" are ln|L−γ|·y and ln(L+γ)·y.
**FLAG D4** — the last log of eq. 96a must be ln|(L_B − γ)/(L_B + γ)| (slope continuity at
L_B; only this reduces to eq. 92 at L_B = L) (``d4_log="corrected"``; ``"printed"`` uses
the printed ln|(L_B − γ)/(L − γ)|, which breaks the slope continuity).
**FLAG D5** — at L_B = L the printed "B must be zero" is wrong (B_f → ∞ on a vanishing
segment): L_B = L is evaluated as the uniform case.
**FLAG D6** — the thesis's magnitudes (I/50 rad, "slightly less than 4 km") do not follow
from eq. 87 with f = I × 3e-5 N/m at LEO Ω; the shape ratios do.  The force per ampere
(B⊥) is therefore a parameter of the callers (3e-5 N/(m·A) by default).

The numerical route (:func:`numerical_deflection`) integrates w'(y) = ∫_y^L f/T ds and
w(y) = ∫_0^y w' ds for any load f(y) with adaptive quadrature; for the loads of eq. 93 it
agrees with the closed forms to ~1e-12 relative.

Rigid estimate (eq. 87): f L²/2 = 3 m_E Ω² L² θ, θ = f/(6 m_E Ω²) (massless rigid tether).

Reference values (model-notes §8; Ω² = 1.3384e-6 s⁻², L = 20 km, M_t = 175 kg, f = 3e-4 N/m):
m_E = 100 kg → tip 5.368 km, base angle 27.91°; m_E = 500 kg → 1.377 km, 7.68°; fully bare
quadratic load, m_E = 300 kg → tip/base angle = 89.4 m/deg, independent of f and Ω.

Bad input raises :class:`~components.contract.ParameterError` naming every bad field.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from components.constants import MU_EARTH, R_EARTH
from components.contract import FieldProblem, ParameterError
from components.models.checks import finite_number
from components.models.lazy_scipy import quad

#: Name used in :class:`ParameterError` messages.
COMPONENT = "deflection"
#: Electrodynamic force per unit length and ampere, N/(m·A) (= B⊥ in T; §2.5.4 "typically 3e-5").
F_EM_PER_AMP = 3.0e-5
#: Choices of the FLAGged closed-form variants (first = default = the model-notes resolution).
D1_CHOICES = ("corrected", "printed")
D2_CHOICES = ("magnitude", "printed")
D4_CHOICES = ("corrected", "printed")


def _choice(problems: list[FieldProblem], name: str, value: str, choices: tuple[str, ...], flag: str) -> None:
    if value not in choices:
        problems.append(FieldProblem(name, value, f"must be one of {list(choices)} (FLAG {flag})"))


def orbital_rate_squared(altitude: float, mu: float = MU_EARTH, r_earth: float = R_EARTH) -> float:
    """Ω² = μ/r³ of a circular orbit at ``altitude`` m above the equatorial radius, s⁻² (300 km → 1.3384e-6)."""
    problems: list[FieldProblem] = []
    h = finite_number(problems, "altitude", altitude, lo=-r_earth, lo_open=True)
    finite_number(problems, "mu", mu, lo=0.0, lo_open=True)
    if problems:
        raise ParameterError(COMPONENT, problems)
    return mu / (r_earth + h) ** 3


def _F(x: np.ndarray | float) -> np.ndarray | float:
    """F(x) = x ln|x| − x (antiderivative of ln|x|); F(0) = 0."""
    x = np.asarray(x, dtype=float)
    ax = np.abs(x)
    out = np.where(ax > 0.0, x * np.log(np.where(ax > 0.0, ax, 1.0)) - x, 0.0)
    return out if out.ndim else float(out)


_SERIES_LIMIT = 0.5
_SERIES_TERMS = 64


def _tail1(t: np.ndarray) -> np.ndarray:
    """log1p(t) − t + t²/2 = Σ_{k≥3} (−1)^(k+1) t^k/k, without cancellation for small |t| (t > −1)."""
    t = np.asarray(t, dtype=float)
    direct = np.log1p(t) - t + 0.5 * t * t
    small = np.abs(t) < _SERIES_LIMIT
    if np.any(small):
        ts = np.where(small, t, 0.0)
        series = np.zeros_like(ts)
        for k in range(_SERIES_TERMS, 2, -1):  # smallest terms first
            series += (-1.0) ** (k + 1) * ts**k / k
        direct = np.where(small, series, direct)
    return direct


def _tail2(t: np.ndarray) -> np.ndarray:
    """∫_0^t tail1 = (1 + t) log1p(t) − t − t²/2 + t³/6 = Σ_{k≥3} (−1)^(k+1) t^(k+1)/(k(k+1))."""
    t = np.asarray(t, dtype=float)
    direct = (1.0 + t) * np.log1p(t) - t - 0.5 * t * t + t**3 / 6.0
    small = np.abs(t) < _SERIES_LIMIT
    if np.any(small):
        ts = np.where(small, t, 0.0)
        series = np.zeros_like(ts)
        for k in range(_SERIES_TERMS, 2, -1):
            series += (-1.0) ** (k + 1) * ts ** (k + 1) / (k * (k + 1))
        direct = np.where(small, series, direct)
    return direct


@dataclass(frozen=True)
class StaticTether:
    """Tether, end mass and orbit of the static deflection analysis (eqs 90–91b).

    Attributes
    ----------
    length:
        L, m (> 0).
    tether_mass:
        Total tether mass M_t, kg (> 0); m = M_t/L.  (The thesis's Fig. 30a uses 175 kg.)
    end_mass:
        m_E, kg (> 0; the end-mass tension keeps T(L) > 0).
    omega2:
        Ω², s⁻² (> 0); :func:`orbital_rate_squared` gives it from the altitude.
    """

    length: float
    tether_mass: float
    end_mass: float
    omega2: float

    def __post_init__(self) -> None:
        problems: list[FieldProblem] = []
        finite_number(problems, "length", self.length, lo=0.0, lo_open=True)
        finite_number(problems, "tether_mass", self.tether_mass, lo=0.0, lo_open=True)
        finite_number(problems, "end_mass", self.end_mass, lo=0.0, lo_open=True)
        finite_number(problems, "omega2", self.omega2, lo=0.0, lo_open=True)
        if problems:
            raise ParameterError(COMPONENT, problems)

    @property
    def mass_per_length(self) -> float:
        """m = M_t/L, kg/m."""
        return self.tether_mass / self.length

    @property
    def alpha(self) -> float:
        """α_d = (3/2) m Ω², N/m³ (eq. 91b)."""
        return 1.5 * self.mass_per_length * self.omega2

    @property
    def beta(self) -> float:
        """β_d = 3 m_E Ω² L + (3/2) m Ω² L², N (eq. 91b) (= T(0), the tension at the attach point)."""
        return 3.0 * self.end_mass * self.omega2 * self.length + self.alpha * self.length**2

    @property
    def gamma(self) -> float:
        """γ = sqrt(β_d/α_d), m (eq. 91b); always > L."""
        return math.sqrt(self.beta / self.alpha)

    def tension(self, y: np.ndarray | float) -> np.ndarray | float:
        """T(y) = −(3/2) m Ω² (y² − L²) + 3 m_E Ω² L, N (eq. 90)."""
        y = np.asarray(y, dtype=float)
        t = self.beta - self.alpha * y * y
        return t if t.ndim else float(t)


def rigid_angle(force_per_length: float, end_mass: float, omega2: float) -> float:
    """Rigid, massless-tether deflection θ = f/(6 m_E Ω²), rad (eq. 87: f L²/2 = 3 m_E Ω² L² θ).

    With f = I × 3e-5 N/m, m_E = 500 kg and Ω² = 1.3384e-6 s⁻² this is I/134 rad (FLAG D6:
    the thesis's "I/50" does not follow).
    """
    problems: list[FieldProblem] = []
    f = finite_number(problems, "force_per_length", force_per_length, lo=-math.inf, lo_open=False)
    m_e = finite_number(problems, "end_mass", end_mass, lo=0.0, lo_open=True)
    o2 = finite_number(problems, "omega2", omega2, lo=0.0, lo_open=True)
    if problems:
        raise ParameterError(COMPONENT, problems)
    return f / (6.0 * m_e * o2)


class Deflection:
    """Closed-form static deflection for the load of eq. 93 (uniform or partially bare).

    Parameters
    ----------
    tether:
        The :class:`StaticTether`.
    force_per_length:
        A_f = I B⊥, N/m, the load on the insulated segment (eq. 93a); for a fully bare
        tether the load at the attach point.  Any sign (the deflection follows it).
    insulated_length:
        L_B, m, in [0, L] (FLAG B4: insulated, measured from the vehicle); ``None`` = L,
        the fully insulated tether with a uniform load.  L_B = L is the uniform case (FLAG D5).
    d1_prefactor, d2_sign, d4_log:
        FLAGs D1, D2, D4 (see the module docstring); the defaults are the resolutions.
    """

    def __init__(
        self,
        tether: StaticTether,
        force_per_length: float,
        insulated_length: float | None = None,
        *,
        d1_prefactor: str = "corrected",
        d2_sign: str = "magnitude",
        d4_log: str = "corrected",
    ) -> None:
        problems: list[FieldProblem] = []
        if not isinstance(tether, StaticTether):
            problems.append(FieldProblem("tether", tether, "must be a StaticTether"))
        self.force = finite_number(problems, "force_per_length", force_per_length, lo=-math.inf, lo_open=False)
        _choice(problems, "d1_prefactor", d1_prefactor, D1_CHOICES, "D1")
        _choice(problems, "d2_sign", d2_sign, D2_CHOICES, "D2")
        _choice(problems, "d4_log", d4_log, D4_CHOICES, "D4")
        if problems:
            raise ParameterError(COMPONENT, problems)
        length = tether.length
        if insulated_length is None:
            lb = length
        else:
            lb = finite_number(problems, "insulated_length", insulated_length, lo=0.0, lo_open=False)
            if math.isfinite(lb) and lb > length:
                problems.append(FieldProblem("insulated_length", insulated_length, f"must be in [0, L = {length:g}] m"))
        if problems:
            raise ParameterError(COMPONENT, problems)
        self.tether = tether
        self.insulated_length = lb
        self.d1_prefactor = d1_prefactor
        self.d2_sign = d2_sign
        self.d4_log = d4_log
        self.uniform = lb >= length  # FLAG D5
        a, g, L = tether.alpha, tether.gamma, length
        # FLAG D1: f/(2 α γ) (printed: f/(2 α sqrt(α/β)) = f γ/(2 α)).
        self._k1 = self.force / (2.0 * a * g) if d1_prefactor == "corrected" else self.force * g / (2.0 * a)
        self._c0 = self.force / a * (math.log(g) - 1.0)
        if self.uniform:
            self._c1 = -self._k1 * math.log(abs((L - g) / (L + g)))  # eqs 91a/92, FLAG D2 (positive)
            self._k2 = 0.0
            self._c2 = 0.0
            return
        self._lam1 = (L - g) ** 2 / (2.0 * g)  # eq. 95b
        self._lam2 = -((L + g) ** 2) / (2.0 * g)
        self._log_lmg = math.log(abs(L - g))
        self._log_lpg = math.log(L + g)
        self._inv_a = g - L  # 1/a, a = 1/(γ − L)
        self._inv_b = g + L  # 1/b, b = 1/(γ + L)
        b_f = self.force * L * L / (L - lb) ** 2  # eq. 93b
        self._b_f = b_f
        self._k2 = b_f / (a * L * L)
        last = (lb - g) / (lb + g) if d4_log == "corrected" else (lb - g) / (L - g)  # FLAG D4
        # eq. 96a: the bracket (L_B − L) + λ1 ln|(L_B−γ)/(L−γ)| + λ2 ln|(L_B+γ)/(L+γ)| is S(L − L_B).
        self._c1 = self._k2 * float(self._s_kernel(L - lb)) - self._k1 * math.log(abs(last))
        self._tip = float(self._w1(lb)) + self._k2 * float(self._w_kernel(L - lb))  # = w2(L), continuity (96b)
        self._c2 = self._w1(lb) - self._w2_bracket(lb)  # eq. 96b (for the literal form)

    # ---- load ---------------------------------------------------------------------------

    def load(self, y: np.ndarray | float) -> np.ndarray | float:
        """f(y), N/m (eq. 93a,b)."""
        y = np.asarray(y, dtype=float)
        if self.uniform:
            out = np.full_like(y, self.force)
        else:
            L = self.tether.length
            out = np.where(y <= self.insulated_length, self.force, self._b_f * ((L - y) / L) ** 2)
        return out if out.ndim else float(out)

    # ---- closed form --------------------------------------------------------------------

    def _w1(self, y: np.ndarray | float) -> np.ndarray | float:
        g = self.tether.gamma
        return self._k1 * (_F(y - g) - _F(y + g)) + self._c1 * y + self._c0  # eqs 91a / 94

    def _w1p(self, y: np.ndarray | float) -> np.ndarray | float:
        g = self.tether.gamma
        return self._k1 * np.log(np.abs((y - g) / (y + g))) + self._c1

    def _w2_bracket(self, y: np.ndarray | float) -> np.ndarray | float:
        L, g = self.tether.length, self.tether.gamma
        return self._k2 * (
            0.5 * y * y
            - L * y
            + self._lam1 * (_F(y - g) - self._log_lmg * y)  # FLAG D3
            + self._lam2 * (_F(y + g) - self._log_lpg * y)
        )  # eq. 95a without C2

    def _s_kernel(self, u: np.ndarray | float) -> np.ndarray:
        """S(u) = −u + λ1 ln(1 + u/(γ−L)) + λ2 ln(1 − u/(γ+L)) = w2'(L − u)/K2, u = L − y ≥ 0.

        Written as λ1 tail1(u/(γ−L)) + λ2 tail1(−u/(γ+L)): the linear and quadratic terms
        cancel exactly (S ~ u³/(3(γ² − L²))), so the series form keeps full precision.
        """
        u = np.asarray(u, dtype=float)
        return self._lam1 * _tail1(u / self._inv_a) + self._lam2 * _tail1(-u / self._inv_b)

    def _w_kernel(self, u: np.ndarray | float) -> np.ndarray:
        """W(u) = ∫_0^u S(v) dv, so that w2(y) = w2(L) − K2 W(L − y)."""
        u = np.asarray(u, dtype=float)
        return self._lam1 * self._inv_a * _tail2(u / self._inv_a) - self._lam2 * self._inv_b * _tail2(-u / self._inv_b)

    def _w2(self, y: np.ndarray | float) -> np.ndarray:
        return self._tip - self._k2 * self._w_kernel(self.tether.length - np.asarray(y, dtype=float))

    def _w2p(self, y: np.ndarray | float) -> np.ndarray:
        return self._k2 * self._s_kernel(self.tether.length - np.asarray(y, dtype=float))

    def w_literal(self, y: np.ndarray | float) -> np.ndarray | float:
        """w(y) from eqs 94, 95a and 96b exactly as printed (with FLAG D3's reading), for comparison.

        The same function as :meth:`w`, but eq. 95a's terms cancel on the bare segment, so it
        loses about (L/(L − L_B))³ × 2 m_E/M_t ulps; :meth:`w` uses the cancellation-free form.
        """
        arr = self._check_y(y)
        if self.uniform:
            out = np.asarray(self._w1(arr), dtype=float)
        else:
            out = np.where(arr <= self.insulated_length, self._w1(arr), self._w2_bracket(arr) + self._c2)
        return out if out.ndim else float(out)

    def _check_y(self, y: np.ndarray | float) -> np.ndarray:
        arr = np.asarray(y, dtype=float)
        L = self.tether.length
        if not np.all(np.isfinite(arr)) or np.any(arr < 0.0) or np.any(arr > L * (1.0 + 1e-12)):
            raise ParameterError(COMPONENT, [FieldProblem("y", y, f"must be in [0, L = {L:g}] m")])
        return arr

    def w(self, y: np.ndarray | float) -> np.ndarray | float:
        """Deflection w(y), m (eqs 91a / 94–96); y in [0, L] m, scalar or array."""
        arr = self._check_y(y)
        if self.uniform:
            out = np.asarray(self._w1(arr), dtype=float)
        else:
            out = np.where(arr <= self.insulated_length, self._w1(arr), self._w2(arr))
        return out if out.ndim else float(out)

    def slope(self, y: np.ndarray | float) -> np.ndarray | float:
        """w'(y), rad (derivative of the closed form)."""
        arr = self._check_y(y)
        if self.uniform:
            out = np.asarray(self._w1p(arr), dtype=float)
        else:
            out = np.where(arr <= self.insulated_length, self._w1p(arr), self._w2p(arr))
        return out if out.ndim else float(out)

    @property
    def base_angle(self) -> float:
        """w'(0) = C1, rad (eqs 92 / 96a; FLAG D2: positive for a positive load unless ``d2_sign="printed"``)."""
        return self._c1 if self.d2_sign == "magnitude" else -self._c1

    @property
    def tip_deflection(self) -> float:
        """w(L), m."""
        return float(self._w1(self.tether.length)) if self.uniform else self._tip

    @property
    def tip_over_base_angle(self) -> float:
        """w(L)/w'(0) in m per degree (independent of the load magnitude and, for fixed M_t/m_E, of Ω)."""
        return self.tip_deflection / math.degrees(self.base_angle)

    def numerical(self, y: Sequence[float] | np.ndarray | float | None = None) -> NumericalDeflection:
        """The same load through :func:`numerical_deflection` (cross-check of the closed form)."""
        bps = () if self.uniform else (self.insulated_length,)
        return numerical_deflection(self.tether, self.load, y=y, breakpoints=bps)


@dataclass(frozen=True)
class NumericalDeflection:
    """Result of :func:`numerical_deflection` (SI: m, rad)."""

    y: np.ndarray
    w: np.ndarray
    slope: np.ndarray
    base_angle: float
    tip_deflection: float


def numerical_deflection(
    tether: StaticTether,
    load: Callable[[float], float],
    y: Sequence[float] | np.ndarray | float | None = None,
    breakpoints: Sequence[float] = (),
    epsrel: float = 1e-13,
) -> NumericalDeflection:
    """Integrate eq. 88b for any load f(y) N/m: w'(y) = ∫_y^L f/T ds, w(y) = ∫_0^y w'(s) ds.

    Uses adaptive Gauss–Kronrod quadrature (``scipy.integrate.quad``) nested twice, split at
    ``breakpoints`` (where f has a kink, e.g. the insulated length of eq. 93).  ``y`` are
    the stations (default: 0 and L); the base angle w'(0) and tip deflection w(L) are
    always computed.
    """
    L = tether.length
    bps = sorted(float(b) for b in breakpoints if 0.0 < float(b) < L)
    if not callable(load):
        raise ParameterError(COMPONENT, [FieldProblem("load", load, "must be a callable y [m] -> f [N/m]")])

    def integrand(s: float) -> float:
        return float(load(s)) / float(tether.beta - tether.alpha * s * s)

    # Absolute-tolerance floors: epsrel × 1e-3 of an upper bound of |w'| (max|f| L/T(L)) and of |w|.
    samples = np.linspace(0.0, L, 65).tolist() + bps
    f_max = max(abs(float(load(s))) for s in samples)
    slope_scale = f_max * L / float(tether.tension(L))
    abs_slope = epsrel * 1e-3 * slope_scale
    abs_w = abs_slope * L

    def _quad(fun: Callable[[float], float], a: float, b: float, epsabs: float) -> float:
        if b <= a:
            return 0.0
        edges = [a] + [p for p in bps if a < p < b] + [b]
        total = 0.0
        for lo, hi in zip(edges[:-1], edges[1:]):
            val, _err = quad(fun, lo, hi, epsabs=epsabs, epsrel=epsrel, limit=200)
            total += val
        return total

    def slope_at(s: float) -> float:
        return _quad(integrand, s, L, abs_slope)

    def w_at(s: float) -> float:
        return _quad(slope_at, 0.0, s, abs_w)

    stations = np.atleast_1d(np.asarray([0.0, L] if y is None else y, dtype=float))
    if not np.all(np.isfinite(stations)) or np.any(stations < 0.0) or np.any(stations > L):
        raise ParameterError(COMPONENT, [FieldProblem("y", y, f"must be in [0, L = {L:g}] m")])
    slopes = np.array([slope_at(s) for s in stations])
    ws = np.array([w_at(s) for s in stations])
    return NumericalDeflection(y=stations, w=ws, slope=slopes, base_angle=slope_at(0.0), tip_deflection=w_at(L))

"""Equinoctial orbital elements and the thesis's perturbation equations (model-notes §13).

Elements (eq. 129, Battin; thesis §4.2.3)::

    a,  P1 = e sin ϖ,  P2 = e cos ϖ,  Q1 = tan(i/2) sin Ω,  Q2 = tan(i/2) cos Ω,  l = ϖ + M

with ϖ = Ω + ω the longitude of perigee, M the mean anomaly, L = ϖ + f the true longitude.
They are non-singular for e = 0 and i = 0 (direct set, retrograde factor +1: singular only at
i = 180°).  Derived quantities: e² = P1² + P2², tan²(i/2) = Q1² + Q2² (eq. 130),
p = a(1 − e²) (eq. 134, FLAG O5: the printed "P" is the parameter p), b = a√(1 − e²),
h = √(μp), n = √(μ/a³), r = p / (1 + P1 sin L + P2 cos L).

Perturbation equations (eq. 131a–f) with FLAG O4 α_e = a/(a + b) (the printed
"α = a/a+b"): :func:`element_rates`.  The disturbing acceleration is decomposed in the
local frame î_r = r/|r|, î_h = (r × v)/|r × v|, î_θ = î_h × î_r (:func:`local_frame`).

Kepler's equation (eq. 136, M = E − e sin E) and the true anomaly (eq. 135, written with
atan2 so that it holds for every E and for e = 0): :func:`solve_kepler`,
:func:`true_from_eccentric`, :func:`eccentric_from_true`.  The propagation solves the same
equation written for the eccentric longitude F = E + ϖ,
``l = F + P1 cos F − P2 sin F`` (:func:`solve_kepler_equinoctial`), which needs no ϖ and
is therefore regular at e = 0; it gives sin L, cos L and r directly (Broucke & Cefola 1972).

State vector from the elements: Walker et al. (1985) formulas, FLAG O6
(:func:`rv_from_equinoctial`); the thesis's eq. 133 in classical elements is kept
(:func:`rv_from_classical`) and agrees for every non-singular orbit.

Everything here is plain ``math`` on Python floats (it runs in the RK4 inner loop).
"""

from __future__ import annotations

import math

from components.constants import MU_EARTH
from components.constants import R_EARTH as _R_EARTH

TWO_PI = 2.0 * math.pi

#: Below these values the node line (tan(i/2)) or the apse line (e) is treated as undefined
#: when classical elements are reported (see :func:`classical_from_equinoctial`).
SINGULAR_TOLERANCE = 1e-11

_KEPLER_TOL = 1e-14
_KEPLER_MAX_ITER = 60


def wrap_2pi(x: float) -> float:
    """Angle wrapped to [0, 2π)."""
    w = math.fmod(x, TWO_PI)
    if w < 0.0:
        w += TWO_PI
    return 0.0 if w >= TWO_PI else w


def wrap_pi(x: float) -> float:
    """Angle wrapped to (−π, π]."""
    return math.pi - wrap_2pi(math.pi - x)


# --------------------------------------------------------------------------------------
# Kepler's equation (eq. 136) and the true anomaly (eq. 135)
# --------------------------------------------------------------------------------------


def solve_kepler(mean_anomaly: float, e: float) -> float:
    """Eccentric anomaly E from M = E − e sin E (eq. 136), 0 ≤ e < 1; E = M for e = 0.

    Newton's method from E0 = M (e < 0.8) or E0 = π (higher e), converged to 1e-14 rad.
    The result has the same number of whole turns as ``mean_anomaly``.
    """
    if not 0.0 <= e < 1.0:
        raise ValueError(f"solve_kepler: eccentricity e = {e!r} must be in [0, 1)")
    if e == 0.0:
        return mean_anomaly
    m = wrap_pi(mean_anomaly)
    E = m if e < 0.8 else math.copysign(math.pi, m) if m != 0.0 else 0.0
    for _ in range(_KEPLER_MAX_ITER):
        dE = (E - e * math.sin(E) - m) / (1.0 - e * math.cos(E))
        E -= dE
        if abs(dE) < _KEPLER_TOL:
            break
    else:
        raise ValueError(f"solve_kepler: no convergence for M = {mean_anomaly!r}, e = {e!r}")
    return E + (mean_anomaly - m)


def true_from_eccentric(E: float, e: float) -> float:
    """True anomaly f from the eccentric anomaly (eq. 135, tan(f/2) = √((1+e)/(1−e)) tan(E/2)).

    Written as f = E + 2 atan2(β sin E, 1 − β cos E), β = e/(1 + √(1 − e²)), which is the
    same relation without the tan(π/2) singularity at E = π; f = E for e = 0 and f keeps the
    number of whole turns of E.
    """
    beta = e / (1.0 + math.sqrt(1.0 - e * e))
    return E + 2.0 * math.atan2(beta * math.sin(E), 1.0 - beta * math.cos(E))


def eccentric_from_true(f: float, e: float) -> float:
    """Eccentric anomaly from the true anomaly (inverse of eq. 135; E = f for e = 0)."""
    beta = e / (1.0 + math.sqrt(1.0 - e * e))
    return f - 2.0 * math.atan2(beta * math.sin(f), 1.0 + beta * math.cos(f))


def mean_from_true(f: float, e: float) -> float:
    """Mean anomaly from the true anomaly (eq. 135 then eq. 136)."""
    E = eccentric_from_true(f, e)
    return E - e * math.sin(E)


def true_from_mean(M: float, e: float) -> float:
    """True anomaly from the mean anomaly (eq. 136 solved for E, then eq. 135)."""
    return true_from_eccentric(solve_kepler(M, e), e)


def solve_kepler_equinoctial(l: float, P1: float, P2: float) -> tuple[float, float, float]:
    """Kepler's equation in equinoctial form: F from l = F + P1 cos F − P2 sin F.

    F = E + ϖ is the eccentric longitude; this is eq. 136 with M = l − ϖ and needs no ϖ,
    so it is regular at e = 0 (then F = l).  Returns (F, sin F, cos F).
    """
    F = l
    if P1 != 0.0 or P2 != 0.0:
        # F(l + 2πk) = F(l) + 2πk: solve for the reduced l so that the Newton tolerance stays
        # above the rounding of |F| (l grows without bound over a long run)
        turns = math.floor(l / TWO_PI + 0.5) * TWO_PI
        l -= turns
        F = l
        if P1 * P1 + P2 * P2 >= 0.64:  # high e: start at E0 = ±π (monotone Newton convergence)
            m = wrap_pi(l - math.atan2(P1, P2))  # mean anomaly in (−π, π]
            F = l - m + (math.copysign(math.pi, m) if m != 0.0 else 0.0)
        sin = math.sin
        cos = math.cos
        for _ in range(_KEPLER_MAX_ITER):
            sF = sin(F)
            cF = cos(F)
            dF = (F + P1 * cF - P2 * sF - l) / (1.0 - P1 * sF - P2 * cF)
            F -= dF
            if -_KEPLER_TOL < dF < _KEPLER_TOL:
                break
        else:
            raise ValueError(f"Kepler's equation: no convergence for l = {l + turns!r}, P1 = {P1!r}, P2 = {P2!r}")
        return F + turns, math.sin(F), math.cos(F)
    return F, math.sin(F), math.cos(F)


def true_longitude_terms(a: float, P1: float, P2: float, l: float) -> tuple[float, float, float]:
    """(sin L, cos L, r) from (a, P1, P2, l) through the eccentric longitude (Broucke–Cefola).

    X1 = a[(1 − P1²β) cos F + P1P2β sin F − P2], Y1 = a[(1 − P2²β) sin F + P1P2β cos F − P1],
    r = a(1 − P2 cos F − P1 sin F), cos L = X1/r, sin L = Y1/r, β = 1/(1 + √(1 − e²)).
    """
    _, sF, cF = solve_kepler_equinoctial(l, P1, P2)
    beta = 1.0 / (1.0 + math.sqrt(1.0 - P1 * P1 - P2 * P2))
    r = a * (1.0 - P2 * cF - P1 * sF)
    pb = P1 * P2 * beta
    cL = ((1.0 - P1 * P1 * beta) * cF + pb * sF - P2) * a / r
    sL = ((1.0 - P2 * P2 * beta) * sF + pb * cF - P1) * a / r
    return sL, cL, r


def true_longitude(a: float, P1: float, P2: float, l: float) -> float:
    """True longitude L (rad, [0, 2π)) from the mean longitude."""
    sL, cL, _ = true_longitude_terms(a, P1, P2, l)
    return wrap_2pi(math.atan2(sL, cL))


def mean_longitude_from_true(P1: float, P2: float, L: float) -> float:
    """Mean longitude l from the true longitude L (eqs. 135–136 with ϖ = atan2(P1, P2)).

    At e = 0, ϖ is undefined but M = f, so l = L whatever ϖ is taken to be (atan2 gives 0).
    """
    e = math.sqrt(P1 * P1 + P2 * P2)
    varpi = math.atan2(P1, P2)
    return varpi + mean_from_true(L - varpi, e)


# --------------------------------------------------------------------------------------
# Conversions
# --------------------------------------------------------------------------------------


def equinoctial_from_classical(
    a: float, e: float, i: float, raan: float, argp: float, f: float
) -> tuple[float, float, float, float, float, float]:
    """(a, P1, P2, Q1, Q2, l) from classical elements (eq. 129; l = ϖ + M via eqs. 135–136)."""
    if not 0.0 <= e < 1.0:
        raise ValueError(f"eccentricity e = {e!r} must be in [0, 1)")
    if not 0.0 <= i < math.pi:
        raise ValueError(f"inclination i = {i!r} must be in [0, π) (direct equinoctial set)")
    varpi = raan + argp
    t = math.tan(0.5 * i)
    M = mean_from_true(f, e)
    return (a, e * math.sin(varpi), e * math.cos(varpi), t * math.sin(raan), t * math.cos(raan), varpi + M)


def classical_from_equinoctial(
    a: float, P1: float, P2: float, Q1: float, Q2: float, l: float, tol: float = SINGULAR_TOLERANCE
) -> dict[str, float]:
    """Classical elements from equinoctial ones (eq. 130), with defined fall-backs.

    Returns a dict with ``a, e, i, raan, arg_perigee, true_anomaly, mean_anomaly,
    longitude_of_perigee, true_longitude, mean_longitude, argument_of_latitude``; angles in
    [0, 2π) (i in [0, π)).

    Fall-backs (the element is undefined, a conventional value is reported instead):

    * tan(i/2) ≤ ``tol`` (equatorial): Ω := 0, so ω = ϖ (longitude of perigee) and the
      argument of latitude u = L (true longitude);
    * e ≤ ``tol`` (circular): ω := 0, so f = u = L − Ω (argument of latitude) and M = l − Ω;
    * both: Ω := 0, ω := 0, f = L.
    """
    e = math.sqrt(P1 * P1 + P2 * P2)
    t = math.sqrt(Q1 * Q1 + Q2 * Q2)
    i = 2.0 * math.atan(t)
    raan = math.atan2(Q1, Q2) if t > tol else 0.0
    varpi = math.atan2(P1, P2) if e > tol else raan
    L = true_longitude(a, P1, P2, l)
    return {
        "a": a,
        "e": e,
        "i": i,
        "raan": wrap_2pi(raan),
        "arg_perigee": wrap_2pi(varpi - raan),
        "true_anomaly": wrap_2pi(L - varpi),
        "mean_anomaly": wrap_2pi(l - varpi),
        "longitude_of_perigee": wrap_2pi(varpi),
        "true_longitude": L,
        "mean_longitude": wrap_2pi(l),
        "argument_of_latitude": wrap_2pi(L - raan),
    }


def equinoctial_basis(Q1: float, Q2: float) -> tuple[float, ...]:
    """Unit vectors f̂, ĝ, ŵ of the equinoctial frame in eci (Walker et al., FLAG O6).

    s² = 1 + Q1² + Q2², α² = Q2² − Q1²::

        f̂ = (1 + α², 2Q1Q2, −2Q1)/s²,  ĝ = (2Q1Q2, 1 − α², 2Q2)/s²,  ŵ = (2Q1, −2Q2, 1 − Q1² − Q2²)/s²

    f̂ is the in-plane direction from which the true longitude L is measured (f̂ = X for
    i = 0), ĝ = ŵ × f̂, and ŵ = î_h is the orbit normal.  Returned flat: (fx, fy, fz, gx, gy, gz, wx, wy, wz).
    """
    q11 = Q1 * Q1
    q22 = Q2 * Q2
    q12 = 2.0 * Q1 * Q2
    s2 = 1.0 / (1.0 + q11 + q22)
    al2 = q22 - q11
    return (
        (1.0 + al2) * s2,
        q12 * s2,
        -2.0 * Q1 * s2,
        q12 * s2,
        (1.0 - al2) * s2,
        2.0 * Q2 * s2,
        2.0 * Q1 * s2,
        -2.0 * Q2 * s2,
        (1.0 - q11 - q22) * s2,
    )


def rv_from_equinoctial(
    a: float, P1: float, P2: float, Q1: float, Q2: float, l: float, mu: float = MU_EARTH
) -> tuple[tuple[float, float, float], tuple[float, float, float]]:
    """Position (m) and velocity (m/s) in eci from equinoctial elements (Walker et al., FLAG O6)::

        r = (r/s²)[cos L (1 + α²) + 2Q1Q2 sin L,  sin L (1 − α²) + 2Q1Q2 cos L,  2(Q2 sin L − Q1 cos L)]
        v = −(1/s²)√(μ/p)[sin L + α² sin L − 2Q1Q2 cos L + P1 − 2P2Q1Q2 + α²P1,
                          −cos L + α² cos L + 2Q1Q2 sin L − P2 + 2P1Q1Q2 + α²P2,
                          −2(Q2 cos L + Q1 sin L + P2Q2 + P1Q1)]

    i.e. r = r(cos L f̂ + sin L ĝ), v = √(μ/p)[−(P1 + sin L) f̂ + (P2 + cos L) ĝ].  Exact at
    e = 0 and i = 0.
    """
    sL, cL, r = true_longitude_terms(a, P1, P2, l)
    fx, fy, fz, gx, gy, gz, _, _, _ = equinoctial_basis(Q1, Q2)
    p = a * (1.0 - P1 * P1 - P2 * P2)
    k = math.sqrt(mu / p)
    cr = -(P1 + sL) * k
    cg = (P2 + cL) * k
    return (
        (r * (cL * fx + sL * gx), r * (cL * fy + sL * gy), r * (cL * fz + sL * gz)),
        (cr * fx + cg * gx, cr * fy + cg * gy, cr * fz + cg * gz),
    )


def rv_from_classical(
    a: float, e: float, i: float, raan: float, argp: float, f: float, mu: float = MU_EARTH
) -> tuple[tuple[float, float, float], tuple[float, float, float]]:
    """Eq. 133a,b of the thesis: r, v from classical elements, θ = ω + f, h = √(μp), p = a(1 − e²)."""
    p = a * (1.0 - e * e)
    r = p / (1.0 + e * math.cos(f))
    h = math.sqrt(mu * p)
    th = argp + f
    cO, sO = math.cos(raan), math.sin(raan)
    ct, st = math.cos(th), math.sin(th)
    ci, si = math.cos(i), math.sin(i)
    cw, sw = math.cos(argp), math.sin(argp)
    k = mu / h
    rv = (r * (cO * ct - sO * st * ci), r * (sO * ct + cO * st * ci), r * st * si)
    vv = (
        -k * (cO * (st + e * sw) + sO * (ct + e * cw) * ci),
        -k * (sO * (st + e * sw) - cO * (ct + e * cw) * ci),
        k * (ct + e * cw) * si,
    )
    return rv, vv


def equinoctial_from_rv(
    r: tuple[float, float, float], v: tuple[float, float, float], mu: float = MU_EARTH
) -> tuple[float, float, float, float, float, float]:
    """(a, P1, P2, Q1, Q2, l) from an eci state vector (regular at e = 0 and i = 0).

    ŵ = (r × v)/|r × v| gives Q1 = ŵx/(1 + ŵz), Q2 = −ŵy/(1 + ŵz); the eccentricity vector
    e = (v × h)/μ − r̂ gives P2 = e·f̂, P1 = e·ĝ; the true longitude from cos L = r̂·f̂,
    sin L = r̂·ĝ; a from the vis-viva law; l from L by eqs. 135–136.  Requires a bound,
    direct (i < 180°) orbit.
    """
    x, y, z = r
    vx, vy, vz = v
    rn = math.sqrt(x * x + y * y + z * z)
    v2 = vx * vx + vy * vy + vz * vz
    inv_a = 2.0 / rn - v2 / mu
    if inv_a <= 0.0:
        raise ValueError(f"state vector is not a bound orbit (v² = {v2!r} ≥ 2μ/r)")
    hx, hy, hz = y * vz - z * vy, z * vx - x * vz, x * vy - y * vx
    hn = math.sqrt(hx * hx + hy * hy + hz * hz)
    wx, wy, wz = hx / hn, hy / hn, hz / hn
    if wz <= -1.0 + 1e-12:
        raise ValueError("retrograde equatorial orbit (i = 180°) is singular for the direct equinoctial set")
    Q1 = wx / (1.0 + wz)
    Q2 = -wy / (1.0 + wz)
    fx, fy, fz, gx, gy, gz, _, _, _ = equinoctial_basis(Q1, Q2)
    ex = (vy * hz - vz * hy) / mu - x / rn
    ey = (vz * hx - vx * hz) / mu - y / rn
    ez = (vx * hy - vy * hx) / mu - z / rn
    P2 = ex * fx + ey * fy + ez * fz
    P1 = ex * gx + ey * gy + ez * gz
    L = math.atan2((x * gx + y * gy + z * gz) / rn, (x * fx + y * fy + z * fz) / rn)
    return (1.0 / inv_a, P1, P2, Q1, Q2, wrap_2pi(mean_longitude_from_true(P1, P2, L)))


def classical_from_rv(
    r: tuple[float, float, float], v: tuple[float, float, float], mu: float = MU_EARTH, tol: float = SINGULAR_TOLERANCE
) -> dict[str, float]:
    """Classical elements of an eci state vector (fall-backs of :func:`classical_from_equinoctial`)."""
    return classical_from_equinoctial(*equinoctial_from_rv(r, v, mu), tol=tol)


# --------------------------------------------------------------------------------------
# Local frame and the perturbation equations (eq. 131)
# --------------------------------------------------------------------------------------


def local_frame(
    r: tuple[float, float, float], v: tuple[float, float, float]
) -> tuple[tuple[float, float, float], tuple[float, float, float], tuple[float, float, float]]:
    """(î_r, î_θ, î_h): î_r = r/|r|, î_h = (r × v)/|r × v|, î_θ = î_h × î_r (model-notes §13)."""
    x, y, z = r
    vx, vy, vz = v
    rn = math.sqrt(x * x + y * y + z * z)
    ir = (x / rn, y / rn, z / rn)
    hx, hy, hz = y * vz - z * vy, z * vx - x * vz, x * vy - y * vx
    hn = math.sqrt(hx * hx + hy * hy + hz * hz)
    ih = (hx / hn, hy / hn, hz / hn)
    it = (ih[1] * ir[2] - ih[2] * ir[1], ih[2] * ir[0] - ih[0] * ir[2], ih[0] * ir[1] - ih[1] * ir[0])
    return ir, it, ih


def decompose(
    acc: tuple[float, float, float], r: tuple[float, float, float], v: tuple[float, float, float]
) -> tuple[float, float, float]:
    """(a_dr, a_dθ, a_dh): projections of a disturbing acceleration on î_r, î_θ, î_h."""
    ir, it, ih = local_frame(r, v)
    ax, ay, az = acc
    return (
        ax * ir[0] + ay * ir[1] + az * ir[2],
        ax * it[0] + ay * it[1] + az * it[2],
        ax * ih[0] + ay * ih[1] + az * ih[2],
    )


def element_rates(
    a: float,
    P1: float,
    P2: float,
    Q1: float,
    Q2: float,
    sL: float,
    cL: float,
    adr: float,
    adt: float,
    adh: float,
    mu: float = MU_EARTH,
) -> tuple[float, float, float, float, float, float]:
    """Time derivatives of (a, P1, P2, Q1, Q2, l), eq. 131a–f, with FLAG O4 α_e = a/(a + b).

    ``sL, cL`` are sin and cos of the true longitude L; ``adr, adt, adh`` the disturbing
    acceleration along î_r, î_θ, î_h (m/s²).  With zero acceleration only dl/dt = n ≠ 0.
    """
    e2 = P1 * P1 + P2 * P2
    w = math.sqrt(1.0 - e2)
    p = a * (1.0 - e2)
    h = math.sqrt(mu * p)
    n = math.sqrt(mu / (a * a * a))
    por = 1.0 + P1 * sL + P2 * cL  # p/r
    roh = p / (por * h)  # r/h
    alpha = 1.0 / (1.0 + w)  # α_e = a/(a + b), b = a√(1 − e²)  (FLAG O4)
    kq = Q1 * cL - Q2 * sL
    s2h = 0.5 * roh * (1.0 + Q1 * Q1 + Q2 * Q2) * adh
    opr = 1.0 + por
    return (
        2.0 * a * a / h * ((P2 * sL - P1 * cL) * adr + por * adt),  # 131a
        roh * (-por * cL * adr + (P1 + opr * sL) * adt - P2 * kq * adh),  # 131b
        roh * (por * sL * adr + (P2 + opr * cL) * adt + P1 * kq * adh),  # 131c
        s2h * sL,  # 131d
        s2h * cL,  # 131e
        n
        - roh
        * (
            (alpha * por * (P1 * sL + P2 * cL) + 2.0 * w) * adr  # 2b/a = 2√(1 − e²)
            + alpha * opr * (P1 * cL - P2 * sL) * adt
            + kq * adh
        ),  # 131f
    )


def apsis_altitudes(params) -> tuple[float, float]:  # noqa: ANN001 - the orbit's parameters (SI)
    """(perigee, apogee) altitude (m, above the R_E sphere) of the initial osculating orbit of an
    orbit parameter set: p = r0 (1 + e cos f0) (eq. 132), a = p/(1 − e²) (eq. 134)."""
    e, f0 = params["initial_eccentricity"], params["initial_true_anomaly"]
    semi_latus = (_R_EARTH + params["initial_altitude"]) * (1.0 + e * math.cos(f0))
    a = semi_latus / (1.0 - e * e)
    return a * (1.0 - e) - _R_EARTH, a * (1.0 + e) - _R_EARTH

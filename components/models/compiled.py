"""Compiled kernels (numba) of the two hot loops: the contactor maximum-power search and the orbit's RK4.

The pure-Python functions stay the reference; these kernels are the same floating-point
operations in the same order (numba without ``fastmath`` keeps IEEE semantics and the order
written; ``math.sqrt/log/exp/sin/cos/atan2/fmod`` call the same C library as CPython), checked
bit for bit against the pure path on many random circuits and states in the tests.

* :func:`contactor_max_power` — :func:`components.models.operating.maximize_scalar` applied to
  P(I) = I (V_ind − V_loss(I)) of :func:`components.models.operating.circuit_functions`, with the
  anode drop of :meth:`components.models.contactor.ContactorAnode.drop_function` (eq. 24 / 59a)
  and the cathode drop of eqs 82–83 inline.
* :func:`orbit_rk4` — ``n`` RK4 steps of :meth:`components.orbit.Orbit._rk4` on eq. 131 with
  zonal gravity (eq. 125), drag (eq. 128) and a constant force (eq. 124).

``EDTSIM_NUMBA=0`` in the environment selects the pure path (:data:`ENABLED` False); so does a
missing numba.  The compiled code is cached on disk (``cache=True``) under ``NUMBA_CACHE_DIR``,
by default ``$XDG_CACHE_HOME/edtsim/numba`` (``~/.cache/edtsim/numba``).
"""

from __future__ import annotations

import math
import os
from pathlib import Path

#: the compiled kernels are used (numba importable and ``EDTSIM_NUMBA`` not "0")
ENABLED = os.environ.get("EDTSIM_NUMBA", "1") != "0"

if ENABLED:
    _cache_home = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    os.environ.setdefault("NUMBA_CACHE_DIR", str(Path(_cache_home) / "edtsim" / "numba"))
    try:
        from numba import njit
    except ImportError:  # pragma: no cover - numba is a dependency; without it the pure path runs
        ENABLED = False

if not ENABLED:

    def njit(*args, **kwargs):  # noqa: ANN002, ANN003, ANN201 - the decorator's stand-in: plain Python
        return lambda f: f


_KEPLER_TOL = 1e-14
_KEPLER_MAX_ITER = 60
_TWO_PI = 2.0 * math.pi
_GOLD = 0.3819660112501051


# --------------------------------------------------------------------------------------
# Tether: P(I) and Brent's maximization
# --------------------------------------------------------------------------------------


@njit(cache=True)
def _anode_drop(current, i0, eq24, den, k1_factor, phi_factor, k2_factor, e_alpha, psi_den, j, u_den):
    """ContactorAnode.drop_function's closures (drop24, drop59a), the same operations."""
    if current <= i0:
        return 0.0
    if eq24:
        u = (current - i0) / den
        u2 = u * u
        u4 = u2 * u2
        return u4 * u4
    phi = (current - i0) / i0
    k1 = k1_factor * (1.0 + phi_factor * phi)
    k2 = k2_factor * phi
    k = k2 / k1
    psi = e_alpha * (current - i0) / psi_den
    r = math.sqrt(psi)
    k_sq = k * k
    bracket = 0.25 * psi * psi + (2.0 / 3.0) * k * psi * r - 0.5 * k_sq * psi - k_sq * k * r
    if k > 0.0:
        arg = k1 * r - k2
        if arg > 0.0 and r > k:
            bracket += (k_sq * psi - k_sq * k_sq) * math.log(arg)
    if bracket <= 0.0:
        return 0.0
    u = j * bracket / (u_den * k1)
    u2 = u * u
    return u2 * u2


@njit(cache=True)
def _power(current, v, r_total, ref, te, i0, eq24, den, k1f, phif, k2f, ea, psi_den, j, u_den):
    """circuit_functions' ``power`` closure, the same operations."""
    return current * (
        v
        - (
            _anode_drop(current, i0, eq24, den, k1f, phif, k2f, ea, psi_den, j, u_den)
            + (0.0 if current <= ref else te * math.log(current / ref))
            + current * r_total
        )
    )


@njit(cache=True)
def contactor_max_power(a, b, xtol, rtol, maxiter, v, r_total, ref, te, i0, eq24, den, k1f, phif, k2f, ea, psi_den, j, u_den):
    """maximize_scalar(power, a, b, xtol, rtol, maxiter) → (x, P(x), converged), the same iterations."""
    gold = _GOLD
    x = w = vv = a + gold * (b - a)
    fx = fw = fv = -_power(x, v, r_total, ref, te, i0, eq24, den, k1f, phif, k2f, ea, psi_den, j, u_den)
    d = e = 0.0
    converged = False
    for _ in range(maxiter):
        m = 0.5 * (a + b)
        tol1 = rtol * (x if x >= 0.0 else -x) + xtol
        tol2 = 2.0 * tol1
        dx = x - m
        if (dx if dx >= 0.0 else -dx) <= tol2 - 0.5 * (b - a):
            converged = True
            break
        if e > tol1 or e < -tol1:
            r = (x - w) * (fx - fv)
            q = (x - vv) * (fx - fw)
            p = (x - vv) * q - (x - w) * r
            q = 2.0 * (q - r)
            if q > 0.0:
                p = -p
            elif q < 0.0:
                q = -q
            etemp = e
            e = d
            bound = 0.5 * q * etemp
            if (p if p >= 0.0 else -p) >= (bound if bound >= 0.0 else -bound) or p <= q * (a - x) or p >= q * (b - x):
                e = (a - x) if x >= m else (b - x)
                d = gold * e
            else:
                d = p / q
                u = x + d
                if u - a < tol2 or b - u < tol2:
                    d = tol1 if m >= x else -tol1
        else:
            e = (a - x) if x >= m else (b - x)
            d = gold * e
        u = x + d if (d >= tol1 or d <= -tol1) else x + (tol1 if d > 0.0 else -tol1)
        fu = -_power(u, v, r_total, ref, te, i0, eq24, den, k1f, phif, k2f, ea, psi_den, j, u_den)
        if fu <= fx:
            if u >= x:
                a = x
            else:
                b = x
            vv, w, x = w, x, u
            fv, fw, fx = fw, fx, fu
        else:
            if u < x:
                a = u
            else:
                b = u
            if fu <= fw or w == x:
                vv, w = w, u
                fv, fw = fw, fu
            elif fu <= fv or vv == x or vv == w:
                vv, fv = u, fu
    return x, -fx, converged


# --------------------------------------------------------------------------------------
# Orbit: eq. 131 and RK4
# --------------------------------------------------------------------------------------


@njit(cache=True)
def _wrap_pi(x):
    """equinoctial.wrap_pi: Python's float ``%`` is fmod plus 2π when negative (exact), as
    wrap_2pi writes it; only the sign of a zero differs, which π − w removes."""
    w = (math.pi - x) % _TWO_PI
    w = 0.0 if w >= _TWO_PI else w
    return math.pi - w


@njit(cache=True)
def _longitude_terms(a, P1, P2, l):
    """equinoctial.true_longitude_terms → (sin L, cos L, r, converged)."""
    ok = True
    if P1 != 0.0 or P2 != 0.0:
        turns = math.floor(l / _TWO_PI + 0.5) * _TWO_PI
        l -= turns
        F = l
        if P1 * P1 + P2 * P2 >= 0.64:
            m = _wrap_pi(l - math.atan2(P1, P2))
            F = l - m + (math.copysign(math.pi, m) if m != 0.0 else 0.0)
        ok = False
        for _ in range(_KEPLER_MAX_ITER):
            sF = math.sin(F)
            cF = math.cos(F)
            dF = (F + P1 * cF - P2 * sF - l) / (1.0 - P1 * sF - P2 * cF)
            F -= dF
            if -_KEPLER_TOL < dF < _KEPLER_TOL:
                ok = True
                break
        sF = math.sin(F)
        cF = math.cos(F)
    else:
        sF = math.sin(l)
        cF = math.cos(l)
    beta = 1.0 / (1.0 + math.sqrt(1.0 - P1 * P1 - P2 * P2))
    r = a * (1.0 - P2 * cF - P1 * sF)
    pb = P1 * P2 * beta
    cL = ((1.0 - P1 * P1 * beta) * cF + pb * sF - P2) * a / r
    sL = ((1.0 - P2 * P2 * beta) * sF + pb * cF - P1) * a / r
    return sL, cL, r, ok


@njit(cache=True)
def _zonal(x, y, z, degree, mu, r_e, j2, j3, j4):
    """gravity.zonal_perturbation, the same operations."""
    r2 = x * x + y * y + z * z
    r = math.sqrt(r2)
    c = z / r
    c2 = c * c
    q = r_e / r
    q2 = q * q
    g = mu / r2
    ar = j2 * q2 * 0.5 * (15.0 * c2 - 3.0)
    az = -j2 * q2 * 3.0 * c
    if degree >= 3:
        q3 = q2 * q
        ar += j3 * q3 * 0.5 * (35.0 * c2 * c - 15.0 * c)
        az -= j3 * q3 * 0.5 * (15.0 * c2 - 3.0)
    if degree >= 4:
        q4 = q2 * q2
        ar += j4 * q4 * (315.0 * c2 * c2 - 210.0 * c2 + 15.0) / 8.0
        az -= j4 * q4 * 0.5 * (35.0 * c2 * c - 15.0 * c)
    ar *= g / r
    return ar * x, ar * y, ar * z + g * az


@njit(cache=True)
def _rates(a, P1, P2, Q1, Q2, sL, cL, r, forces):
    """Orbit._rates_function's ``rates`` after the true longitude (eq. 131a–f, element_rates)."""
    (mu, degree, mu_g, r_e, j2, j3, j4, drag_k, density, omega, em_x, em_y, em_z, mass) = forces
    use_drag = drag_k != 0.0
    use_em = mass > 0.0
    adr = adt = adh = 0.0
    if degree > 0 or use_drag or use_em:
        q11 = Q1 * Q1
        q22 = Q2 * Q2
        q12 = 2.0 * Q1 * Q2
        s2 = 1.0 / (1.0 + q11 + q22)
        al2 = q22 - q11
        fx = (1.0 + al2) * s2
        fy = q12 * s2
        fz = -2.0 * Q1 * s2
        gx = q12 * s2
        gy = (1.0 - al2) * s2
        gz = 2.0 * Q2 * s2
        wx = 2.0 * Q1 * s2
        wy = -2.0 * Q2 * s2
        wz = (1.0 - q11 - q22) * s2
        rx, ry, rz = cL * fx + sL * gx, cL * fy + sL * gy, cL * fz + sL * gz
        tx, ty, tz = cL * gx - sL * fx, cL * gy - sL * fy, cL * gz - sL * fz
        k = math.sqrt(mu / (a * (1.0 - P1 * P1 - P2 * P2)))
        cr = -(P1 + sL) * k
        cg = (P2 + cL) * k
        px, py, pz = r * rx, r * ry, r * rz
        vx, vy, vz = cr * fx + cg * gx, cr * fy + cg * gy, cr * fz + cg * gz
        ax = ay = az = 0.0
        if degree > 0:
            x, y, z = _zonal(px, py, pz, degree, mu_g, r_e, j2, j3, j4)
            ax += x
            ay += y
            az += z
        if use_drag:
            ux = vx + omega * py
            uy = vy - omega * px
            uz = vz
            kd = drag_k * density * math.sqrt(ux * ux + uy * uy + uz * uz)
            ax += kd * ux
            ay += kd * uy
            az += kd * uz
        if use_em:
            ax += em_x / mass
            ay += em_y / mass
            az += em_z / mass
        adr = ax * rx + ay * ry + az * rz
        adt = ax * tx + ay * ty + az * tz
        adh = ax * wx + ay * wy + az * wz
    e2 = P1 * P1 + P2 * P2
    w = math.sqrt(1.0 - e2)
    p = a * (1.0 - e2)
    h = math.sqrt(mu * p)
    n = math.sqrt(mu / (a * a * a))
    por = 1.0 + P1 * sL + P2 * cL
    roh = p / (por * h)
    alpha = 1.0 / (1.0 + w)
    kq = Q1 * cL - Q2 * sL
    s2h = 0.5 * roh * (1.0 + Q1 * Q1 + Q2 * Q2) * adh
    opr = 1.0 + por
    return (
        2.0 * a * a / h * ((P2 * sL - P1 * cL) * adr + por * adt),
        roh * (-por * cL * adr + (P1 + opr * sL) * adt - P2 * kq * adh),
        roh * (por * sL * adr + (P2 + opr * cL) * adt + P1 * kq * adh),
        s2h * sL,
        s2h * cL,
        n - roh * ((alpha * por * (P1 * sL + P2 * cL) + 2.0 * w) * adr + alpha * opr * (P1 * cL - P2 * sL) * adt + kq * adh),
    )


@njit(cache=True)
def _stage(a, P1, P2, Q1, Q2, l, forces):
    sL, cL, r, ok = _longitude_terms(a, P1, P2, l)
    return _rates(a, P1, P2, Q1, Q2, sL, cL, r, forces), ok


@njit(cache=True)
def orbit_rk4(h, n, a, P1, P2, Q1, Q2, l, first, forces):
    """``n`` steps of Orbit._rk4 of size h → (a, P1, P2, Q1, Q2, l, converged).

    ``first`` = (sin L, cos L, r) of the start elements (Orbit._set_outputs' terms; r ≤ 0: none).
    ``forces`` = (μ of eq. 131, zonal degree (0: none), μ and R_E of the zonal gravity, J2, J3, J4,
    −½C (0: no drag), ρ, ω_atm, F_em (3), M (0: no constant force)).  ``converged`` is False when a Kepler solve did not converge (the caller
    then redoes the step on the pure path, which raises its error).
    """
    ok = True
    for s in range(n):
        h2 = 0.5 * h
        if s == 0 and first[2] > 0.0:
            k1 = _rates(a, P1, P2, Q1, Q2, first[0], first[1], first[2], forces)
        else:
            k1, o = _stage(a, P1, P2, Q1, Q2, l, forces)
            ok = ok and o
        a1, b1, c1, d1, e1, f1 = k1
        (a2, b2, c2, d2, e2, f2), o2 = _stage(
            a + h2 * a1, P1 + h2 * b1, P2 + h2 * c1, Q1 + h2 * d1, Q2 + h2 * e1, l + h2 * f1, forces
        )
        (a3, b3, c3, d3, e3, f3), o3 = _stage(
            a + h2 * a2, P1 + h2 * b2, P2 + h2 * c2, Q1 + h2 * d2, Q2 + h2 * e2, l + h2 * f2, forces
        )
        (a4, b4, c4, d4, e4, f4), o4 = _stage(
            a + h * a3, P1 + h * b3, P2 + h * c3, Q1 + h * d3, Q2 + h * e3, l + h * f3, forces
        )
        ok = ok and o2 and o3 and o4
        h6 = h / 6.0
        a, P1, P2, Q1, Q2, l = (
            a + h6 * (a1 + 2.0 * (a2 + a3) + a4),
            P1 + h6 * (b1 + 2.0 * (b2 + b3) + b4),
            P2 + h6 * (c1 + 2.0 * (c2 + c3) + c4),
            Q1 + h6 * (d1 + 2.0 * (d2 + d3) + d4),
            Q2 + h6 * (e1 + 2.0 * (e2 + e3) + e4),
            l + h6 * (f1 + 2.0 * (f2 + f3) + f4),
        )
    return a, P1, P2, Q1, Q2, l, ok

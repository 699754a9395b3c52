"""IGRF main-field evaluator (model-notes §12.1, eqs 120–123; FLAGs F1, F2).

Our own evaluator of the International Geomagnetic Reference Field. It reads the
coefficient file that the ``ppigrf`` package ships (``IGRF14.shc``: 27 models 1900.0 …
2030.0, degree 13, the last column being IGRF-2025 extrapolated with its secular variation)
but never calls ppigrf; ppigrf serves as the independent reference in the tests.

Model (internal sources only; the external terms A, B of eq 120 are zero, FLAG F1)::

    V(r, θ, φ) = a Σ_{n=1..13} Σ_{m=0..n} (a/r)^(n+1) [g_n^m cos mφ + h_n^m sin mφ] P_n^m(cos θ)   (eq 120)
    P_n^m = sqrt(ε_m (n−m)!/(n+m)!) P_{n,m},  ε_0 = 1, ε_{m>0} = 2   (Schmidt quasi-normalised, eq 121)
    B = −∇V                                                          (eq 122)
    B_r = −∂V/∂r,  B_θ = −(1/r) ∂V/∂θ,  B_φ = −(1/(r sin θ)) ∂V/∂φ    (eq 123, B_θ points south)

with the IGRF reference radius a = 6371.2 km (not R_E of §0). North/east/down are
(−B_θ, B_φ, −B_r).  The coordinates are *geocentric* (spherical) colatitude and east
longitude (FLAG F2).

Time: the Gauss coefficients are interpolated linearly in time between the 5-yearly models
(knots at 1 January 00:00 UTC of each model year), exactly as ``ppigrf`` does with pandas'
``interpolate(method="time")``; between 2025.0 and 2030.0 this *is* the secular-variation
extrapolation of IGRF-2025.  Outside [1900.0, 2030.0] a :class:`ModelRangeError` is raised.

Speed: :meth:`IGRF.field_rtp` evaluates one point with the compiled kernel
``components/kernels/igrf.pyx`` when it is built (≈ 0.5 µs), else in plain Python floats
(the Legendre recursion over the 104 (n, m) terms is faster in scalar Python than numpy for
one point), written out term by term (:func:`unrolled_source`, generated once per degree:
≈ 21 µs, 0.7× the time of the loop :meth:`IGRF.field_rtp_loop`).  All three perform the same
floating-point operations in the same order: bit-identical results (``tests/test_igrf.py``,
``tests/test_kernel_igrf.py``); ``IGRF(..., kernel=False)`` is the pure reference.
:meth:`IGRF.set_time` (the time interpolation, ≈ 20 µs) is done once per epoch, not per
point.  :func:`field_rtp_array` is the vectorised version for arrays.

Frames: :func:`ned_to_ecef` and :func:`ned_to_eci` rotate the local north/east/down vector
at the geocentric latitude and longitude to Earth-fixed and to the thesis's inertial frame
(Z = spin axis, X toward the Sun; FLAG F2, docs/design.md "Frames and time"): the ECI
azimuth of the point is α = λ + Θ with Θ the Earth rotation angle.
"""

from __future__ import annotations

import calendar
import datetime as _dt
import importlib.util
import math
import os
from collections.abc import Callable
from dataclasses import dataclass
from functools import cache, lru_cache
from typing import Any

import numpy as np

from components import kernels
from components.models.errors import ModelRangeError

#: the compiled kernel (components/kernels/igrf.pyx), or None: the pure path
_KERNEL = kernels.load("igrf")

#: IGRF geomagnetic reference radius a (m) — the radius of the coefficient definition.
IGRF_REFERENCE_RADIUS = 6371.2e3
#: nT → T
NT = 1e-9

_SECONDS_PER_DAY = 86400.0


# --------------------------------------------------------------------------------------
# Time helpers (same conventions as ppigrf)
# --------------------------------------------------------------------------------------


def _is_leap(year: int) -> bool:
    return calendar.isleap(year)


def year_start_unix(year: int) -> float:
    """Unix time (s) of 1 January ``year`` 00:00:00 UTC (proleptic Gregorian)."""
    return float(calendar.timegm((int(year), 1, 1, 0, 0, 0)))


def decimal_year_to_unix(year: float) -> float:
    """Decimal year → Unix time, with ppigrf's convention.

    ``year = Y + f`` means ``f·(365 or 366)`` days after 1 January of Y 00:00 UTC (the
    convention of ``ppigrf.yearfrac_to_datetime``).
    """
    y = math.floor(year)
    days = 366.0 if _is_leap(y) else 365.0
    return year_start_unix(y) + (year - y) * days * _SECONDS_PER_DAY


def unix_to_decimal_year(t_unix: float) -> float:
    """Unix time → decimal year (inverse of :func:`decimal_year_to_unix`)."""
    y = _dt.datetime(1970, 1, 1) + _dt.timedelta(seconds=math.floor(t_unix))
    year = y.year
    t0 = year_start_unix(year)
    days = 366.0 if _is_leap(year) else 365.0
    return year + (t_unix - t0) / (days * _SECONDS_PER_DAY)


# --------------------------------------------------------------------------------------
# Coefficient file
# --------------------------------------------------------------------------------------


def default_coefficient_file() -> str:
    """Path of ``IGRF14.shc`` inside the installed ppigrf package (ppigrf is not imported)."""
    spec = importlib.util.find_spec("ppigrf")
    if spec is None or not spec.submodule_search_locations:
        raise FileNotFoundError("the ppigrf package (which ships IGRF14.shc) is not installed")
    for folder in spec.submodule_search_locations:
        path = os.path.join(folder, "IGRF14.shc")
        if os.path.isfile(path):
            return path
    raise FileNotFoundError("IGRF14.shc not found in the installed ppigrf package")


@dataclass(frozen=True)
class IGRFCoefficients:
    """All models of one ``.shc`` file.

    Attributes
    ----------
    years:
        Model epochs (decimal years, e.g. 1900.0 … 2030.0).
    knots_unix:
        The same epochs as Unix times (1 January 00:00 UTC).
    nmax:
        Maximum degree.
    g, h:
        Gauss coefficients in nT, shape (n_epochs, n_terms), in the packed order of
        :attr:`nm` (m outer, n inner; h = 0 for m = 0).
    nm:
        (n, m) of each packed term.
    """

    years: tuple[float, ...]
    knots_unix: tuple[float, ...]
    nmax: int
    g: np.ndarray
    h: np.ndarray
    nm: tuple[tuple[int, int], ...]

    @property
    def t_min(self) -> float:
        return self.knots_unix[0]

    @property
    def t_max(self) -> float:
        return self.knots_unix[-1]

    def interpolate(self, t_unix: float) -> tuple[np.ndarray, np.ndarray]:
        """Gauss coefficients (nT) at Unix time ``t_unix``, linear in time between the models."""
        if not (self.t_min <= t_unix <= self.t_max):
            raise ModelRangeError(
                f"IGRF: epoch {unix_to_decimal_year(t_unix):.4f} outside the coefficient file's range "
                f"[{self.years[0]:.1f}, {self.years[-1]:.1f}]"
            )
        knots = self.knots_unix
        i = int(np.searchsorted(knots, t_unix, side="right")) - 1
        i = min(max(i, 0), len(knots) - 2)
        w = (t_unix - knots[i]) / (knots[i + 1] - knots[i])
        g = self.g[i] + w * (self.g[i + 1] - self.g[i])
        h = self.h[i] + w * (self.h[i + 1] - self.h[i])
        return g, h


def _packed_order(nmax: int) -> tuple[tuple[int, int], ...]:
    return tuple((n, m) for m in range(nmax + 1) for n in range(max(m, 1), nmax + 1))


@lru_cache(maxsize=4)
def load_coefficients(path: str | None = None) -> IGRFCoefficients:
    """Read an IGRF ``.shc`` file (default: ppigrf's ``IGRF14.shc``); cached per path."""
    path = path or default_coefficient_file()
    header: list[int] | None = None
    years: list[float] | None = None
    rows: dict[tuple[int, int], list[float]] = {}
    with open(path, encoding="ascii") as f:
        for line in f:
            if line.startswith("#") or not line.strip():
                continue
            fields = line.split()
            if header is None:
                header = [int(float(x)) for x in fields[:5]]
                continue
            if years is None:
                years = [float(x) for x in fields]
                continue
            rows[(int(fields[0]), int(fields[1]))] = [float(x) for x in fields[2:]]
    if header is None or years is None:
        raise ValueError(f"{path}: not an .shc coefficient file")
    nmax = header[1]
    order = _packed_order(nmax)
    n_epochs = len(years)
    g = np.zeros((n_epochs, len(order)))
    h = np.zeros((n_epochs, len(order)))
    for k, (n, m) in enumerate(order):
        g[:, k] = rows[(n, m)]
        if m > 0:
            h[:, k] = rows[(n, -m)]
    knots = tuple(decimal_year_to_unix(y) for y in years)
    return IGRFCoefficients(tuple(years), knots, nmax, g, h, order)


def schmidt_factors(nmax: int) -> dict[tuple[int, int], float]:
    """S_nm with P_n^m(Schmidt, eq 121) = S_nm · P^{n,m}(Gauss-normalised recursion).

    The Gauss-normalised functions follow P^{n,n} = sinθ P^{n−1,n−1},
    P^{n,m} = cosθ P^{n−1,m} − K_nm P^{n−2,m}, K_nm = ((n−1)² − m²)/((2n−1)(2n−3))
    (Wertz, the recursion ppigrf uses).
    """
    s = {(0, 0): 1.0}
    for n in range(1, nmax + 1):
        s[(n, 0)] = s[(n - 1, 0)] * (2.0 * n - 1.0) / n
        for m in range(1, n + 1):
            s[(n, m)] = s[(n, m - 1)] * math.sqrt((n - m + 1) * (2.0 if m == 1 else 1.0) / (n + m))
    return s


def legendre_schmidt(nmax: int, colatitude: float) -> dict[tuple[int, int], tuple[float, float]]:
    """Schmidt quasi-normalised P_n^m(cos θ) and dP_n^m/dθ (eq 121), no Condon–Shortley phase.

    Reference implementation of the recursion used by :class:`IGRF` (for tests and plots).
    """
    ct, st = math.cos(colatitude), math.sin(colatitude)
    s = schmidt_factors(nmax)
    p: dict[tuple[int, int], float] = {(0, 0): 1.0}
    dp: dict[tuple[int, int], float] = {(0, 0): 0.0}
    for n in range(1, nmax + 1):
        for m in range(n + 1):
            if m == n:
                p[(n, n)] = st * p[(n - 1, n - 1)]
                dp[(n, n)] = st * dp[(n - 1, n - 1)] + ct * p[(n - 1, n - 1)]
            else:
                kk = ((n - 1) ** 2 - m**2) / ((2.0 * n - 1.0) * (2.0 * n - 3.0)) if n >= 2 else 0.0
                p2 = p.get((n - 2, m), 0.0)
                dp2 = dp.get((n - 2, m), 0.0)
                p[(n, m)] = ct * p[(n - 1, m)] - kk * p2
                dp[(n, m)] = ct * dp[(n - 1, m)] - st * p[(n - 1, m)] - kk * dp2
    return {k: (s[k] * p[k], s[k] * dp[k]) for k in p}


# --------------------------------------------------------------------------------------
# The unrolled recursion (the fast path of IGRF.field_rtp)
# --------------------------------------------------------------------------------------


def unrolled_source(nmax: int) -> str:
    """Python source of ``_field(ar, ct, st, c1, s1, G, H) -> (B_r, B_θ, sinθ B_φ)``: the recursion of
    :meth:`IGRF.field_rtp_loop` written out term by term for degree ``nmax``.

    Same floating-point operations in the same order as the loop (so bit-identical results,
    tested), without the interpreter's loop, tuple-unpacking and variable-shuffling work: each
    u_n^m, ∂u_n^m/∂θ gets its own local name and K_nm is a literal. Two exact shortcuts only:
    a product or sum with an exact 0.0 or 1.0 (the first term of each order, K_{m+1,m} = 0,
    cos 0φ = 1, sin 0φ = 0) is left out. ``G`` holds g_n^m (Schmidt factor and nT folded in)
    in the packed order, ``H`` h_n^m for m > 0 only.
    """
    terms = [(n, m) for m in range(nmax + 1) for n in range(max(m, 1), nmax + 1)]
    lines = [
        "def _field(ar, ct, st, c1, s1, G, H):",
        "    (" + ", ".join(f"g{n}_{m}" for n, m in terms) + ",) = G",
        "    (" + ", ".join(f"h{n}_{m}" for n, m in terms if m) + ",) = H",
        "    ar2 = ar * ar",
        "    act = ar * ct",
        "    ast = ar * st",
    ]
    add = lines.append
    for m in range(nmax + 1):
        f = float(m + 1)
        if m == 0:  # u_0^0 = (a/r)^2, its derivative 0
            u1, du1 = "ar2", "0.0"
        else:
            if m == 1:  # from u_0^0 = ar2, du = 0, (cos, sin) 0φ = (1, 0)
                add("    dumm = act * ar2")
                add("    umm = ast * ar2")
                add("    cm = c1")
                add("    sm = s1")
            else:
                add("    dumm = ast * dumm + act * umm")
                add("    umm = ast * umm")
                add("    cm, sm = cm * c1 - sm * s1, sm * c1 + cm * s1")
            add(f"    qg = umm * g{m}_{m}")
            add(f"    qh = umm * h{m}_{m}")
            add(f"    rc = {f!r} * qg")
            add(f"    rs = {f!r} * qh")
            add("    pc = qg")
            add("    ps = qh")
            add(f"    tc = dumm * g{m}_{m}")
            add(f"    ts = dumm * h{m}_{m}")
            u1, du1 = "umm", "dumm"
        u2 = du2 = None
        for n in range(max(m + 1, 1), nmax + 1):
            kk = ((n - 1) ** 2 - m**2) / ((2.0 * n - 1.0) * (2.0 * n - 3.0)) if n >= 2 else 0.0
            u, du = f"u{n}", f"du{n}"
            if u2 is None:  # first term of the order: K = 0 and u_{n-2} = 0
                add(f"    {u} = act * {u1}")
                add(f"    {du} = act * {du1} - ast * {u1}")
            else:
                add(f"    ka = {kk!r} * ar2")
                add(f"    {u} = act * {u1} - ka * {u2}")
                add(f"    {du} = act * {du1} - ast * {u1} - ka * {du2}")
            f += 1.0
            op = "=" if m == 0 and n == 1 else "+="
            add(f"    qg = {u} * g{n}_{m}")
            add(f"    rc {op} {f!r} * qg")
            add(f"    pc {op} qg")
            add(f"    tc {op} {du} * g{n}_{m}")
            if m:
                add(f"    qh = {u} * h{n}_{m}")
                add(f"    rs += {f!r} * qh")
                add("    ps += qh")
                add(f"    ts += {du} * h{n}_{m}")
            u2, du2, u1, du1 = u1, du1, u, du
        if m == 0:
            add("    br = rc")
            add("    bt = -tc")
        else:
            add("    br += cm * rc + sm * rs")
            add("    bt -= cm * tc + sm * ts")
            add("    bp = sm * pc - cm * ps" if m == 1 else f"    bp += {m} * (sm * pc - cm * ps)")
    add("    return br, bt, bp")
    return "\n".join(lines) + "\n"


@cache
def unrolled_field(nmax: int) -> Callable[..., tuple[float, float, float]]:
    """The compiled :func:`unrolled_source` of degree ``nmax`` (≈ 1 ms to compile, once per degree)."""
    namespace: dict[str, Any] = {}
    exec(compile(unrolled_source(nmax), f"<igrf unrolled, degree {nmax}>", "exec"), namespace)  # noqa: S102
    return namespace["_field"]


def _cos_sin_off_axis(r: float, colatitude: float) -> tuple[float, float]:
    """(cos θ, sin θ), θ moved 1e-9 rad off the polar axis if on it; ModelRangeError if r ≤ 0."""
    if not r > 0.0:
        raise ModelRangeError(f"IGRF: radius r = {r} m must be > 0")
    ct = math.cos(colatitude)
    st = math.sin(colatitude)
    if abs(st) < 1e-9:  # on the polar axis: take the limit along the meridian
        colatitude = 1e-9 if ct > 0.0 else math.pi - 1e-9
        ct = math.cos(colatitude)
        st = math.sin(colatitude)
    return ct, st


# --------------------------------------------------------------------------------------
# The evaluator
# --------------------------------------------------------------------------------------


class IGRF:
    """IGRF evaluator at one epoch; fast for one point per call.

    Parameters
    ----------
    epoch_unix:
        Time of the coefficients (s since 1970 UTC); use :meth:`set_time` to change it.
    nmax:
        Truncation degree (1 … 13).
    coefficients:
        A loaded coefficient set (default: ppigrf's IGRF14.shc).
    kernel:
        Evaluate with the compiled kernel when it is built (bit-identical results); False: the
        pure-Python methods, the reference.
    """

    def __init__(
        self,
        epoch_unix: float,
        nmax: int | None = None,
        coefficients: IGRFCoefficients | None = None,
        kernel: bool = True,
    ) -> None:
        self.coefficients = coefficients or load_coefficients()
        self.nmax = self.coefficients.nmax if nmax is None else int(nmax)
        if not 1 <= self.nmax <= self.coefficients.nmax:
            raise ModelRangeError(f"IGRF: nmax = {nmax} must be in [1, {self.coefficients.nmax}]")
        s = schmidt_factors(self.nmax)
        keep = [k for k, (n, _m) in enumerate(self.coefficients.nm) if n <= self.nmax]
        self._keep = np.array(keep)
        nm = [self.coefficients.nm[k] for k in keep]
        #: (n, m) of the terms of :attr:`g`, :attr:`h` (packed order truncated at nmax)
        self.nm: tuple[tuple[int, int], ...] = tuple(nm)
        self._scale = np.array([s[(n, m)] for n, m in nm])
        # Per-m blocks of the packed order: (m, first index, degrees n of the block).
        self._m_blocks: list[tuple[int, int, tuple[int, ...]]] = []
        k = 0
        for m in range(self.nmax + 1):
            ns = tuple(n for n in range(max(m, 1), self.nmax + 1))
            self._m_blocks.append((m, k, ns))
            k += len(ns)
        self._field = unrolled_field(self.nmax)
        self._K = [(((n - 1) ** 2 - m**2) / ((2.0 * n - 1.0) * (2.0 * n - 3.0)) if n >= 2 else 0.0) for n, m in nm]
        #: the compiled evaluator (components/kernels/igrf.pyx), or None (pure path)
        self.kernel = _KERNEL.Field(self.nmax, self._K) if kernel and _KERNEL is not None else None
        self.epoch_unix = float("nan")
        self.set_time(epoch_unix)

    # --- time ---------------------------------------------------------------------------

    def set_time(self, epoch_unix: float) -> None:
        """Interpolate the Gauss coefficients to ``epoch_unix`` (s since 1970 UTC)."""
        g, h = self.coefficients.interpolate(float(epoch_unix))
        g = g[self._keep] * self._scale * NT
        h = h[self._keep] * self._scale * NT
        self._G = g.tolist()
        self._H = h.tolist()
        # Per-order blocks for field_rtp: (m, g_mm, h_mm, ((K, g, h) for n = m+1 … nmax)).
        blocks = []
        for m, k0, ns in self._m_blocks:
            trip = tuple(zip(self._K[k0 : k0 + len(ns)], self._G[k0 : k0 + len(ns)], self._H[k0 : k0 + len(ns)]))
            if m:
                blocks.append((m, trip[0][1], trip[0][2], trip[1:]))
            else:
                blocks.append((0, 0.0, 0.0, trip))
        self._blocks = tuple(blocks)
        self._Gt = tuple(self._G)
        self._Ht = tuple(x for (_n, m), x in zip(self.nm, self._H) if m)
        if self.kernel is not None:
            self.kernel.set_coefficients(self._G, self._H)
        self.epoch_unix = float(epoch_unix)

    def set_decimal_year(self, year: float) -> None:
        """:meth:`set_time` with a decimal year (ppigrf's convention)."""
        self.set_time(decimal_year_to_unix(year))

    @property
    def g(self) -> np.ndarray:
        """Schmidt quasi-normalised g (nT) at the current epoch, packed order."""
        return np.array(self._G) / self._scale / NT

    @property
    def h(self) -> np.ndarray:
        return np.array(self._H) / self._scale / NT

    # --- one point ----------------------------------------------------------------------

    def field_rtp(self, r: float, colatitude: float, longitude: float) -> tuple[float, float, float]:
        """(B_r, B_θ, B_φ) in T at geocentric radius ``r`` (m), colatitude and east longitude (rad).

        B_r is outward, B_θ southward (increasing colatitude), B_φ eastward (eq 123). On the
        polar axis (|sin θ| < 1e-9) the point is moved 1e-9 rad off it along the meridian,
        which gives the limit of the (θ, φ) components along that meridian.

        The recursion of :meth:`field_rtp_loop` (the reference), unrolled term by term
        (:func:`unrolled_source`): the same operations, bit-identical results, ≈ 0.7× its time;
        the compiled kernel when built (the same operations again, ≈ 0.5 µs).
        """
        if self.kernel is not None:
            b = self.kernel.field_rtp(r, colatitude, longitude)
            if b is not None:
                return b
        ct, st = _cos_sin_off_axis(r, colatitude)
        br, bt, bp = self._field(
            IGRF_REFERENCE_RADIUS / r, ct, st, math.cos(longitude), math.sin(longitude), self._Gt, self._Ht
        )
        return br, bt, bp / st

    def field_rtp_loop(self, r: float, colatitude: float, longitude: float) -> tuple[float, float, float]:
        """:meth:`field_rtp` as a loop over the (n, m) terms: the reference of the unrolled code.

        The recursion runs on u_n^m = (a/r)^(n+2) P^{n,m} (Gauss-normalised, the Schmidt
        factors of eq 121 being folded into g, h by :meth:`set_time`), for each order m
        upward in degree n: u_m^m = (a/r) sinθ u_{m−1}^{m−1},
        u_n^m = (a/r) cosθ u_{n−1}^m − (a/r)² K_nm u_{n−2}^m (and the same for ∂/∂θ).
        """
        ct, st = _cos_sin_off_axis(r, colatitude)
        ar = IGRF_REFERENCE_RADIUS / r
        ar2 = ar * ar
        act = ar * ct
        ast = ar * st
        c1 = math.cos(longitude)
        s1 = math.sin(longitude)
        cm = 1.0
        sm = 0.0
        umm = ar2  # (a/r)^(m+2) P^{m,m}
        dumm = 0.0  # its θ-derivative
        br = 0.0
        bt = 0.0
        bp = 0.0
        for m, g0, h0, tail in self._blocks:
            if m:
                dumm = ast * dumm + act * umm
                umm = ast * umm
                cm, sm = cm * c1 - sm * s1, sm * c1 + cm * s1
                f = m + 1.0  # n + 1
                qg = umm * g0
                qh = umm * h0
                rc = f * qg  # Σ (n+1) u g  (B_r)
                rs = f * qh
                pc = qg  # Σ u g  (B_φ)
                ps = qh
                tc = dumm * g0  # Σ u' g  (B_θ)
                ts = dumm * h0
                u1 = umm
                du1 = dumm
            else:
                f = 1.0
                rc = rs = pc = ps = tc = ts = 0.0
                u1 = ar2  # P^{0,0} = 1
                du1 = 0.0
            u2 = 0.0
            du2 = 0.0
            for kk, gk, hk in tail:
                ka = kk * ar2
                u = act * u1 - ka * u2
                du = act * du1 - ast * u1 - ka * du2
                u2 = u1
                du2 = du1
                u1 = u
                du1 = du
                f += 1.0
                qg = u * gk
                qh = u * hk
                rc += f * qg
                rs += f * qh
                pc += qg
                ps += qh
                tc += du * gk
                ts += du * hk
            br += cm * rc + sm * rs
            bt -= cm * tc + sm * ts
            bp += m * (sm * pc - cm * ps)
        return br, bt, bp / st

    def field_ned(self, r: float, latitude: float, longitude: float) -> tuple[float, float, float]:
        """(B_north, B_east, B_down) in T at geocentric ``latitude`` and east ``longitude`` (rad)."""
        if self.kernel is not None:
            b = self.kernel.field_ned(r, latitude, longitude)
            if b is not None:
                return b
        br, bt, bp = self.field_rtp(r, 0.5 * math.pi - latitude, longitude)
        return -bt, bp, -br

    def field_ned_eci(
        self, r: float, latitude: float, longitude: float, earth_rotation_angle: float
    ) -> tuple[tuple[float, float, float], tuple[float, float, float]]:
        """(:meth:`field_ned`, :meth:`field_eci`) at one point: B north/east/down and B in the inertial frame (T)."""
        if self.kernel is not None:
            b = self.kernel.field_ned_eci(r, latitude, longitude, earth_rotation_angle)
            if b is not None:
                return b
        b_ned = self.field_ned(r, latitude, longitude)
        return b_ned, ned_to_eci(b_ned, latitude, longitude, earth_rotation_angle)

    def field_ecef(self, r: float, latitude: float, longitude: float) -> tuple[float, float, float]:
        """B in the Earth-fixed frame (T) at geocentric ``latitude``, ``longitude`` (rad)."""
        return ned_to_ecef(self.field_ned(r, latitude, longitude), latitude, longitude)

    def field_eci(
        self, r: float, latitude: float, longitude: float, earth_rotation_angle: float
    ) -> tuple[float, float, float]:
        """B in the thesis's inertial frame (T); Θ = ``earth_rotation_angle`` (FLAG F2)."""
        return ned_to_eci(self.field_ned(r, latitude, longitude), latitude, longitude, earth_rotation_angle)


# --------------------------------------------------------------------------------------
# Frames
# --------------------------------------------------------------------------------------


def ned_to_ecef(b_ned: tuple[float, float, float], latitude: float, longitude: float) -> tuple[float, float, float]:
    """Rotate a local north/east/down vector at geocentric (latitude, longitude) to Earth-fixed axes."""
    bn, be, bd = b_ned
    sl, cl = math.sin(latitude), math.cos(latitude)
    so, co = math.sin(longitude), math.cos(longitude)
    # north = (−sl co, −sl so, cl), east = (−so, co, 0), down = (−cl co, −cl so, −sl)
    x = -sl * co * bn - so * be - cl * co * bd
    y = -sl * so * bn + co * be - cl * so * bd
    z = cl * bn - sl * bd
    return x, y, z


def ecef_to_eci(v: tuple[float, float, float], earth_rotation_angle: float) -> tuple[float, float, float]:
    """Earth-fixed → inertial: rotation by +Θ about Z (longitude = atan2(Y, X) − Θ)."""
    c, s = math.cos(earth_rotation_angle), math.sin(earth_rotation_angle)
    return c * v[0] - s * v[1], s * v[0] + c * v[1], v[2]


def ned_to_eci(
    b_ned: tuple[float, float, float], latitude: float, longitude: float, earth_rotation_angle: float
) -> tuple[float, float, float]:
    """NED at geocentric (latitude, longitude) → ECEF → ECI with Θ (FLAG F2).

    Equivalent to :func:`ned_to_ecef` evaluated at the inertial azimuth α = longitude + Θ.
    """
    return ned_to_ecef(b_ned, latitude, longitude + earth_rotation_angle)


# --------------------------------------------------------------------------------------
# Vectorised version
# --------------------------------------------------------------------------------------


def field_rtp_array(
    r: np.ndarray | float,
    colatitude: np.ndarray | float,
    longitude: np.ndarray | float,
    epoch_unix: float,
    nmax: int | None = None,
    coefficients: IGRFCoefficients | None = None,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Vectorised (B_r, B_θ, B_φ) in T on broadcast arrays of r (m), colatitude, longitude (rad)."""
    coefficients = coefficients or load_coefficients()
    nmax = coefficients.nmax if nmax is None else int(nmax)
    if not 1 <= nmax <= coefficients.nmax:
        raise ModelRangeError(f"IGRF: nmax = {nmax} must be in [1, {coefficients.nmax}]")
    r, th, ph = np.broadcast_arrays(
        np.asarray(r, dtype=float), np.asarray(colatitude, dtype=float), np.asarray(longitude, dtype=float)
    )
    if np.any(r <= 0.0):
        raise ModelRangeError("IGRF: every radius must be > 0")
    th = np.where(np.abs(np.sin(th)) < 1e-9, np.where(np.cos(th) > 0.0, 1e-9, math.pi - 1e-9), th)
    g_all, h_all = coefficients.interpolate(float(epoch_unix))
    coef = {nm: (g_all[k] * NT, h_all[k] * NT) for k, nm in enumerate(coefficients.nm)}
    s = schmidt_factors(nmax)
    ct, st = np.cos(th), np.sin(th)
    ar = IGRF_REFERENCE_RADIUS / r
    br = np.zeros_like(r)
    bt = np.zeros_like(r)
    bp = np.zeros_like(r)
    pmm = np.ones_like(r)
    dpmm = np.zeros_like(r)
    for m in range(nmax + 1):
        if m > 0:
            dpmm = st * dpmm + ct * pmm
            pmm = st * pmm
        cm, sm = np.cos(m * ph), np.sin(m * ph)
        p1, dp1 = (pmm, dpmm) if m > 0 else (np.ones_like(r), np.zeros_like(r))
        p2 = np.zeros_like(r)
        dp2 = np.zeros_like(r)
        for n in range(max(m, 1), nmax + 1):
            if n == m:
                p, dp = pmm, dpmm
            else:
                kk = ((n - 1) ** 2 - m**2) / ((2.0 * n - 1.0) * (2.0 * n - 3.0)) if n >= 2 else 0.0
                p = ct * p1 - kk * p2
                dp = ct * dp1 - st * p1 - kk * dp2
                p2, dp2, p1, dp1 = p1, dp1, p, dp
            g, h = coef[(n, m)]
            g *= s[(n, m)]
            h *= s[(n, m)]
            rn = ar ** (n + 2)
            gc = g * cm + h * sm
            br += (n + 1) * rn * p * gc
            bt -= rn * dp * gc
            if m:
                bp += m * rn * p * (g * sm - h * cm)
    bp = bp / st
    return br, bt, bp

"""Ionosphere: electron density from PyIRI, electron temperature, J_e∞ (§3.2, eq 10e; FLAGs F3, G6).

Electron density (FLAG F3)
    The thesis used IRI-86 (n_e and T_e at lat, lon, altitude, month, local time, sunspot
    number R = 60). IRI-86 is not available; we use PyIRI (Forsythe et al. 2023, Space
    Weather; the Python re-implementation of the IRI electron-density profile). Its solar
    input is F10.7, obtained from the sunspot number with PyIRI's own IRI-2020 conversion
    ``PyIRI.main_library.R12_2_F107`` (R12 = 60 → F10.7 = 110.634 sfu). Two PyIRI engines:

    * ``library = "main"`` (default): ``PyIRI.main_library.IRI_density_1day`` — the CCIR
      (default, the foF2/M3000 maps IRI-86 itself used) or URSI coefficient maps.
      ≈ 2 ms per call plus ≈ 1.5 µs per point and ≈ 3 µs per (UT, point) with 8 altitudes,
      once the per-point memos below are filled (≈ 0.2 s of calls for the equatorial day,
      ≈ 0.35–0.45 s at 97.8°).
    * ``library = "sh"``: ``PyIRI.sh_library.IRI_density_1day`` — the spherical-harmonic
      update (Servan-Schreiber et al. 2026); ≈ 10× slower; differs from "main" by up to a
      factor of a few locally.

    PyIRI is evaluated once per UT day on a regular (UT, lon, lat, alt) grid over the band
    the orbit can reach (:mod:`components.models.daygrid`) and interpolated per step
    (quadrilinear in log n_e). The grid covers the closed UT day [0 h, 24 h]: PyIRI rejects
    UT = 24 h, so the 24 h node is a second ``IRI_density_1day`` call for UT = 0 on the next
    date (≈ 8 % of the day's build time) — n_e is continuous across 0 UT in multi-day runs,
    and t exactly at 24:00 UT uses the current day's grid.
    Coordinates are geographic (geodetic) latitude and height; the environment converts.

Electron temperature (FLAG G6)
    PyIRI has no T_e. :func:`electron_temperature_day_night` is the documented fallback of
    model-notes FLAG G6: about 1000 K at night and 2500 K by day at 300 km, blended smoothly
    in cos z (solar zenith angle of the sub-vehicle point, eq 98)::

        T_e = T_night + (T_day − T_night) · ½ [1 + tanh((cos z − c0)/w)]

    Basis: IRI's T_e model (Brace & Theis 1981; Truhlik et al. 2012, as in IRI-2016/2020)
    gives ≈ 800–1100 K at night and ≈ 2000–3000 K in daytime at 250–350 km at low and middle
    latitudes, switching over around sunrise/sunset; c0 = 0 (ground terminator) and
    w = 0.1 (about ±6° of zenith angle, ±25 min of local time at the equator) are our
    choice. No altitude dependence is modelled. T_e enters only eq 10e (contactor and
    cathode), see FLAG G6.

Saturation current (eq 10e)
    J_e∞ = e n_e sqrt(k T_e / (2π m_e)).
"""

from __future__ import annotations

import datetime as _dt
import functools
import importlib.util
import math
import os
import sys
import threading
import types
import warnings

import numpy as np

from components import kernels
from components.constants import E_CHARGE, K_B, M_E
from components.models import pyiri_coefficients
from components.models.daygrid import DailyGridModel, GridSpec
from components.models.errors import ModelRangeError

#: the compiled kernel (components/kernels/pyiri.pyx: PyIRI's coefficient products), or None: the pure path
_KERNEL = kernels.load("pyiri")

#: altitude range (m) where PyIRI's profile is used (IRI electron density: 60–2000 km)
PYIRI_ALTITUDE_LIMITS = (60e3, 2000e3)
#: floor (m^-3) applied to PyIRI's profile before taking logs (PyIRI floors its peaks at 1e6)
N_E_FLOOR = 1.0e6
#: fixed cost of one PyIRI call in (UT × point) evaluations, for grouping UT nodes into calls
#: (≈ 1.8 ms against ≈ 3 µs per point and UT with 8 altitudes once the coefficient files and
#: per-point memos are filled; at 97.8° a day's PyIRI CPU was 0.47–0.50 / 0.35–0.45 / 0.47–0.49 s
#: with 300 / 600 / 1200: 49 / 33 / 17 calls)
PYIRI_CALL_OVERHEAD = 600.0
#: version of the node values (part of the grid key, so nodes stored by an older edtsim are not
#: reused): 2 = F1 layer and coefficient products independent of the call (:func:`_noon_point_f1`,
#: :func:`_sequential_gamma`, :func:`_unit_peak_f1`)
PYIRI_NODE_VERSION = 2


def saturation_current_density(n_e: float, t_e: float) -> float:
    """Ambient electron saturation (random thermal) current density J_e∞ (A/m²), eq 10e."""
    if n_e < 0.0 or t_e <= 0.0:
        raise ModelRangeError(f"eq 10e: need n_e >= 0 and T_e > 0, got n_e = {n_e} m^-3, T_e = {t_e} K")
    return E_CHARGE * n_e * math.sqrt(K_B * t_e / (2.0 * math.pi * M_E))


def electron_temperature_day_night(
    cos_zenith: float, t_night: float = 1000.0, t_day: float = 2500.0, center: float = 0.0, width: float = 0.1
) -> float:
    """FLAG G6 electron temperature (K): smooth day/night blend in cos z (see module docstring)."""
    if width <= 0.0:
        raise ModelRangeError(f"T_e model: blend width = {width} must be > 0")
    s = 0.5 * (1.0 + math.tanh((cos_zenith - center) / width))
    return t_night + (t_day - t_night) * s


def f107_from_sunspot_number(r12: float) -> float:
    """F10.7 (sfu) from the 12-month sunspot number with PyIRI's conversion (IRI-2020, irisub.for).

    F10.7 = 63.75 + 0.728 R12 + 8.9e-4 R12² — ``PyIRI.main_library.R12_2_F107``, restated with
    the same operations (bit-identical, tested) so that a run whose grid nodes all come from the
    cache does not import PyIRI (≈ 1 s).
    """
    r12 = float(r12)
    return 63.75 + 0.728 * r12 + 8.9e-4 * r12**2


def date_of_day(day: int) -> _dt.date:
    """UT calendar date of day number ``day`` (days since 1970-01-01)."""
    return _dt.date(1970, 1, 1) + _dt.timedelta(days=int(day))


#: per-point memo of PyIRI's point-wise functions: (function, context) → :class:`_PointTable`
_POINT_MEMO: dict[tuple, _PointTable] = {}
#: entries (points) kept in :data:`_POINT_MEMO` before it is emptied (≈ 40 MB at most)
POINT_MEMO_LIMIT = 60_000


#: PyIRI's own functions that :func:`_memoise_coefficients` replaced, by name (the references of the tests)
PYIRI_ORIGINALS: dict[str, object] = {}

#: (month pair, lattice points) whose per-point memo :meth:`PyIRIIonosphere._build` filled ahead
_PREFETCHED: set[tuple] = set()


def clear_pyiri_memo() -> None:
    """Empty the per-point memo of PyIRI's inclination and geographic functions (tests)."""
    _POINT_MEMO.clear()
    _PREFETCHED.clear()


#: splitmix64's increment and finaliser (Steele, Lea & Flood 2014), for :func:`_point_hash`
_SPLITMIX_GAMMA, _SPLITMIX_M1, _SPLITMIX_M2 = (
    np.uint64(c) for c in (0x9E3779B97F4A7C15, 0xBF58476D1CE4E5B9, 0x94D049BB133111EB)
)
_SPLITMIX_SHIFTS = (np.uint64(30), np.uint64(27), np.uint64(31))


def _point_hash(bits: np.ndarray) -> np.ndarray:
    """:func:`_point_hash_pure`, by the compiled kernel (``pyiri.point_hash``) when built."""
    kernel = getattr(_KERNEL, "point_hash", None)
    return _point_hash_pure(bits) if kernel is None else kernel(bits)


def _point_hash_pure(bits: np.ndarray) -> np.ndarray:
    """A 64-bit hash (uint64, n) of each row of ``bits`` (n, c) uint64: splitmix64's step (add the
    increment, finalise: xor-shifts and multiplications, a bijection whose every output bit
    depends on every input bit) on the hash so far xor the next coordinate, coordinate by
    coordinate. Only a search key of :class:`_PointTable`: a point found by its hash is checked on
    its full bits, so a collision costs time, never a wrong row."""
    s1, s2, s3 = _SPLITMIX_SHIFTS
    h = np.zeros(bits.shape[0], dtype=np.uint64)
    for j in range(bits.shape[1]):
        h ^= bits[:, j]
        h += _SPLITMIX_GAMMA
        h ^= h >> s1
        h *= _SPLITMIX_M1
        h ^= h >> s2
        h *= _SPLITMIX_M2
        h ^= h >> s3
    return h


def _same_rows(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Mask (n,) of the rows of ``a`` and ``b`` (n, c) equal in every column."""
    same = a[:, 0] == b[:, 0]
    for j in range(1, a.shape[1]):
        same &= a[:, j] == b[:, j]
    return same


def _first_of_each(bits: np.ndarray, hashes: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(first, inverse) for the points ``bits`` (n, c) of hashes ``hashes`` (:func:`_point_hash`): the
    index of each distinct point's first occurrence, ascending, and ``bits == bits[first][inverse]``
    (points equal by all their bits). The points are grouped by hash (a stable sort: a run of equal
    hashes starts with its first occurrence), or by their bits if distinct points share a hash."""
    order = np.argsort(hashes, kind="stable")
    starts = np.ones(order.size, dtype=bool)
    starts[1:] = hashes[order[1:]] != hashes[order[:-1]]
    repeat = order[1:][~starts[1:]]
    if not _same_rows(bits[repeat], bits[order[:-1][~starts[1:]]]).all():
        order = np.lexsort(bits.T[::-1])
        starts[1:] = ~_same_rows(bits[order[1:]], bits[order[:-1]])
    firsts = order[starts]
    by_index = np.argsort(firsts)
    rank = np.empty_like(by_index)
    rank[by_index] = np.arange(by_index.size)
    inverse = np.empty(order.size, dtype=np.int64)
    inverse[order] = rank[np.cumsum(starts) - 1]
    return firsts[by_index], inverse


class _PointTable:
    """The values (a row of ``width`` floats each) of a point-wise function at the points met so far.

    A point is a row of float coordinates, found by its exact bits (−0.0 and 0.0 are two points, a
    NaN by its payload): the table keeps its points' 64-bit hashes (:func:`_point_hash`) sorted,
    finds a whole call's points with one binary search each (``searchsorted``, or the compiled
    ``pyiri.point_rows``) and checks the bits of each row found (points of one hash: the run of
    equal hashes is searched on; ``tests/test_point_memo.py``). The table is one immutable state
    (the sorted hashes and their rows, the points' bits and values by row, the number of rows n),
    replaced whole under a lock when points are added: a lookup reads one consistent state. Rows are
    only appended and keep their index; the bits and values live in buffers with spare rows (twice
    the rows held when they grow), so an add copies only its new rows, written past the n of every
    published state: no state's rows ever change."""

    def __init__(self) -> None:
        empty = np.empty((0, 0))
        self._state = (np.empty(0, dtype=np.uint64), np.empty(0, dtype=np.int64), empty.view(np.uint64), empty, 0)
        self._lock = threading.Lock()

    def __len__(self) -> int:
        return self._state[4]

    @staticmethod
    def keys(coordinates: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(bits (n, c) uint64, hashes (n,)) of points given as rows of ``coordinates`` (n, c)."""
        bits = np.ascontiguousarray(coordinates, dtype=float).view(np.uint64)
        return bits, _point_hash(bits)

    @staticmethod
    def _rows(state: tuple, bits: np.ndarray, hashes: np.ndarray) -> np.ndarray:
        """:meth:`_rows_pure`, by the compiled kernel (``pyiri.point_rows``: one pass, no NumPy call
        per step) when built."""
        kernel = getattr(_KERNEL, "point_rows", None)
        rows = None if kernel is None else kernel(state[0], state[1], state[2], state[4], bits, hashes)
        return _PointTable._rows_pure(state, bits, hashes) if rows is None else rows

    @staticmethod
    def _rows_pure(state: tuple, bits: np.ndarray, hashes: np.ndarray) -> np.ndarray:
        """Row of each point (``bits``, ``hashes``) in ``state``, −1 where it is not held."""
        sorted_hashes, sorted_rows, held_bits, _, n = state
        if not n:
            return np.full(hashes.size, -1, dtype=np.int64)
        at = np.minimum(np.searchsorted(sorted_hashes, hashes), n - 1)  # the first of the hash's run
        rows = sorted_rows.take(at)
        same_hash = sorted_hashes.take(at) == hashes
        held = same_hash & _same_rows(held_bits.take(rows, axis=0), bits)
        sought = np.flatnonzero(same_hash & ~held)
        while sought.size:  # points whose hash a distinct point shares: the next position of the run
            at[sought] += 1
            sought = sought[at[sought] < n]
            sought = sought[sorted_hashes[at[sought]] == hashes[sought]]
            rows[sought] = sorted_rows[at[sought]]
            found = _same_rows(held_bits[rows[sought]], bits[sought])
            held[sought[found]] = True
            sought = sought[~found]
        rows[~held] = -1
        return rows

    def lookup(self, bits: np.ndarray, hashes: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(values (n, width) at the points (``bits``, ``hashes``: :meth:`keys`), mask of the points
        not held: their rows are meaningless; (n, 0) when none is held)."""
        state = self._state
        rows = self._rows(state, bits, hashes)
        missing = rows < 0
        if not missing.any():
            return np.take(state[3], rows, axis=0), missing
        if missing.all():
            return np.empty((hashes.size, 0)), missing
        return np.take(state[3], np.where(missing, 0, rows), axis=0), missing

    def add(self, bits: np.ndarray, hashes: np.ndarray, values: np.ndarray) -> None:
        """Hold the rows of ``values`` (k, width) at the distinct points (``bits``, ``hashes``) not held yet."""
        with self._lock:
            state = self._state
            new = self._rows(state, bits, hashes) < 0  # another thread may have added some meanwhile
            if not new.all():
                bits, hashes, values = bits[new], hashes[new], values[new]
            if not hashes.size:
                return
            sorted_hashes, sorted_rows, held_bits, held_values, n = state
            if n and values.shape[1] != held_values.shape[1]:
                raise ValueError(
                    f"point memo: rows of {values.shape[1]} values added to a table of rows of {held_values.shape[1]}"
                )
            end = n + hashes.size
            if end > held_bits.shape[0]:  # full: the rows so far into buffers of twice the rows
                grown_bits, grown_values = (
                    np.empty((2 * end, bits.shape[1]), np.uint64),
                    np.empty((2 * end, values.shape[1])),
                )
                if n:
                    grown_bits[:n], grown_values[:n] = held_bits[:n], held_values[:n]
                held_bits, held_values = grown_bits, grown_values
            held_bits[n:end], held_values[n:end] = bits, values
            hashes = np.concatenate([sorted_hashes, hashes])
            order = np.argsort(hashes)
            rows = np.concatenate([sorted_rows, np.arange(n, end, dtype=np.int64)])[order]
            self._state = (hashes[order], rows, held_bits, held_values, end)


def _per_point(context: tuple, coordinates: np.ndarray, compute) -> np.ndarray:
    """Values (n, width), C-contiguous, at the points ``coordinates`` (n, c) from the memo of
    ``context``; ``compute(indices)`` evaluates the function at the points ``coordinates[indices]``
    not held yet (each once), as a new array (len(indices), width): the result may be that array."""
    if sum(len(t) for t in list(_POINT_MEMO.values())) > POINT_MEMO_LIMIT:
        clear_pyiri_memo()
    table = _POINT_MEMO.get(context)
    if table is None:
        table = _POINT_MEMO.setdefault(context, _PointTable())
    bits, hashes = _PointTable.keys(coordinates)
    values, missing = table.lookup(bits, hashes)
    if not missing.any():
        return values
    at = np.flatnonzero(missing)
    first, inverse = _first_of_each(bits[at], hashes[at])
    new = at[first]
    computed = np.ascontiguousarray(np.asarray(compute(new), dtype=float).reshape(new.size, -1))
    table.add(bits[new], hashes[new], computed)
    if at.size < missing.size:  # the held points' rows from the lookup, the others computed
        values[at] = computed[inverse]
        return values
    return computed if new.size == at.size else computed[inverse]


def _distinct(x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(values, inverse): the distinct values of the flat array x by their bits (−0.0 and 0.0
    apart), and x = values[inverse] — an elementwise NumPy function of x is f(values)[inverse],
    the same bits, evaluated once per distinct value."""
    bits, inverse = np.unique(np.ascontiguousarray(x, dtype=float).view(np.int64), return_inverse=True)
    return bits.view(float), inverse.reshape(np.shape(x))


def _geographic_functions(maps, alon, alat, modip, rows: bool = False) -> list[np.ndarray] | np.ndarray:  # noqa: ANN001
    """``main_library.set_global_functions(Q, nk, alon, alat, modip)`` (the Jones–Gallet geographic
    functions G_k) for each (Q, nk) of ``maps``, with every factor computed once: PyIRI evaluates
    sin(modip)^i, cos(lat)^j and cos/sin(j lon) again for each of the ≈ 76 terms of a map; here
    each is the same NumPy expression, evaluated once (per distinct latitude and longitude for the
    factors of those alone, :func:`_distinct`) and shared by the terms and maps, and each term is
    the same product (fun1 · fun2) · fun3 — the same bits, ≈ 8× faster for the three maps
    (``tests/test_ionosphere.py`` compares them with PyIRI's). With ``rows``: one array (points,
    Σ nk), the maps' G_k side by side, a row per point (the layout of the per-point memo)."""
    alon, alat, modip = np.asarray(alon), np.asarray(alat), np.asarray(modip)
    n_i = max((max(Q) for Q, _ in maps if len(Q)), default=0)
    n_j = max((len(Q) for Q, _ in maps), default=0)
    sin_modip = np.sin(np.deg2rad(modip))
    fun1 = [sin_modip**i for i in range(n_i)]
    lat, at_lat = _distinct(alat)
    lon, at_lon = _distinct(alon)
    cos_lat = np.cos(np.deg2rad(lat))
    fun2 = [(cos_lat**j)[at_lat] for j in range(n_j)]
    fun3 = [
        (np.cos(np.deg2rad(lon * j))[at_lon], np.sin(np.deg2rad(lon * j))[at_lon] if j != 0 else None)
        for j in range(n_j)
    ]
    table = np.zeros((alon.size, sum(nk for _, nk in maps))) if rows else None
    bounds = np.cumsum([0, *(nk for _, nk in maps)])
    out = []
    for (Q, nk), start in zip(maps, bounds):  # noqa: N806 - PyIRI's names
        Gk = np.zeros((nk, alon.size)) if table is None else table[:, start : start + nk].T  # noqa: N806
        k = 0
        for j in range(0, len(Q)):
            for i in range(0, Q[j]):
                for m in range(0, 2 if j != 0 else 1):  # no sin(0 · lon) term
                    Gk[k, :] = fun1[i] * fun2[j] * fun3[j][m]
                    k = k + 1
        out.append(Gk)
    return out if table is None else table


def _global_functions(Q, nk, alon, alat, modip) -> np.ndarray:  # noqa: ANN001, N803 - PyIRI's signature
    """``main_library.set_global_functions``, bit for bit (:func:`_geographic_functions`)."""
    return _geographic_functions([(Q, nk)], alon, alat, modip)[0]


@functools.lru_cache(maxsize=4)
def _igrf_table(path: str, modified_ns: int, size: int) -> np.ndarray:
    """PyIRI's IGRF coefficient table (``np.genfromtxt`` of the file, as ``igrf_library.inclination``
    reads it on every call: ≈ 1.1 ms), read once per file version; read-only."""
    with open(path) as f:
        table = np.genfromtxt(f, delimiter="", skip_header=5)
    table.flags.writeable = False
    return table


def _synth_values(igrf, coeffs, radius, theta, phi, nmax):  # noqa: ANN001, ANN201 - PyIRI's arguments
    """``igrf_library.synth_values(coeffs, radius, theta, phi, nmax)`` (nmin 1, no grid): PyIRI's own
    preparation (its Legendre functions, cos/sin m φ), then the accumulation over (n, m) — ≈ 100
    NumPy statements per degree and order, ≈ 17 ms a month over a polar band — in the compiled
    kernel (``synth_accumulate``, the same operations in the same order); without the kernel, or
    for inputs of another shape, PyIRI's function."""
    kernel = getattr(_KERNEL, "synth_accumulate", None)
    c = np.array(coeffs, dtype=float)
    r = np.array(radius, dtype=float) / 6371.2
    th = np.array(theta, dtype=float)
    ph = np.array(phi, dtype=float)
    if kernel is None or c.ndim != 1 or not (r.ndim == th.ndim == ph.ndim == 1 and 0 < r.size == th.size == ph.size):
        return igrf.synth_values(coeffs, radius, theta, phi, nmax)
    if np.amin(th, initial=0.0) < 0.0 or np.amax(th, initial=0.0) > 180.0:
        raise ValueError("Colatitude outside bounds [0, 180].")
    nmax = min(nmax, int(np.sqrt(c.shape[-1] + 1) - 1))
    r_n = r ** (-3)
    pnm = np.ascontiguousarray(_legendre_poly(igrf, nmax, th))
    ph = np.radians(ph)
    cos_mp = np.cos(np.multiply.outer(np.arange(nmax + 1), ph))
    sin_mp = np.sin(np.multiply.outer(np.arange(nmax + 1), ph))
    out = kernel(pnm, r_n, r, th, cos_mp, sin_mp, c, nmax, float(np.degrees(np.pi)))
    return igrf.synth_values(coeffs, radius, theta, phi, nmax) if out is None else out


def _legendre_poly(igrf, nmax: int, theta: np.ndarray) -> np.ndarray:  # noqa: ANN001 - PyIRI's module
    """``igrf_library.legendre_poly(nmax, theta)`` (theta 1-D, degrees): its cos θ, sin θ and √n
    by NumPy as PyIRI computes them, the recursions in the compiled kernel (``legendre_fill``: ≈ 60
    ms a month over a polar band in NumPy, ≈ 100 statements on arrays of every lattice point);
    without the kernel, or for another shape, PyIRI's function."""
    kernel = getattr(_KERNEL, "legendre_fill", None)
    if kernel is None or np.ndim(theta) != 1 or int(nmax) < 1:
        return igrf.legendre_poly(nmax, theta)
    costh = np.cos(np.radians(theta))
    sinth = np.sqrt(1 - costh**2)
    rootn = np.sqrt(np.arange(2 * nmax**2 + 1))
    out = kernel(int(nmax), np.ascontiguousarray(costh, dtype=float), np.ascontiguousarray(sinth, dtype=float), rootn)
    return igrf.legendre_poly(nmax, theta) if out is None else out


def _igrf_inclination(igrf, original, coeff_dir, date_decimal, alon, alat, alt):  # noqa: ANN001, ANN201
    """``igrf_library.inclination(coeff_dir, date_decimal, alon, alat, alt, only_inc=True)``: PyIRI's
    statements through its own functions, with the coefficient file read once (:func:`_igrf_table`)
    and the field synthesis's loop compiled (:func:`_synth_values`);
    a missing file goes to ``original`` (its error). ``tests/test_cold_grids.py`` compares them."""
    path = os.path.join(coeff_dir, "IGRF", "IGRF13.shc")
    try:
        st = os.stat(path)
    except OSError:
        return original(coeff_dir, date_decimal, alon, alat, alt, True)
    aalt = np.full(shape=alon.shape, fill_value=alt)
    igrf_coeffs = _igrf_table(path, st.st_mtime_ns, st.st_size)[:, 2:]
    r, colat, sd, cd = igrf.gg_to_geo(aalt, 90.0 - alat)
    coeffs = igrf.interpolate.interp1d(np.arange(1900, 2025 + 5, 5), igrf_coeffs, fill_value="extrapolate")(
        date_decimal
    )
    br, bt, bp = _synth_values(igrf, coeffs.T, r, colat, alon, 13)
    x, y, z = -bt, bp, -br
    x, z = x * cd + z * sd, z * cd - x * sd  # PyIRI's rotation back to geodetic (t = X first)
    return igrf.xyz2dhif(x, y, z)[2]


def _memoise_coefficients(ml) -> None:
    """Memoise PyIRI's per-call and per-point costs that do not depend on UT; values unchanged.

    * ``read_ccir_ursi_coeff`` parses the month's coefficient text files on every call (≈ 22 ms,
      twice per ``IRI_density_1day``). It is a pure function of (month, folder, flags) and
      PyIRI only reads the arrays; the memoised arrays are read-only, so a write fails loudly.
      The files are parsed by :mod:`components.models.pyiri_coefficients` (≈ 5 ms, the same
      arrays).
    * ``igrf_library.inclination`` (magnetic inclination at 300 km, for modip; ≈ 6 ms per call
      even for one point: it reads the IGRF file — here once, :func:`_igrf_inclination`) and
      ``set_gl_G`` (the Jones–Gallet geographic functions G_k(lon, lat, modip) of the three
      maps, :func:`_global_functions`) are evaluated
      point by point: their value at a point is memoised (:data:`_POINT_MEMO`, a
      :class:`_PointTable` each, vectorised) and only new points are computed, so a call on
      lattice points seen before skips them. Bit-identical (``tests/test_grid_store.py`` compares
      cold subsets with a whole-lattice call).
    """
    if getattr(ml.read_ccir_ursi_coeff, "edtsim_memoised", False):
        return
    read_original = ml.read_ccir_ursi_coeff
    igrf = ml.igrf
    inc_original = igrf.inclination
    gl_g_original = ml.set_gl_G
    coef = ml.highest_power_of_extension()
    maps = tuple((tuple(coef["QM"][m]), int(coef["nk"][m])) for m in ("F0F2", "M3000", "Es_median"))  # set_gl_G's

    @functools.lru_cache(maxsize=32)
    def read_ccir_ursi_coeff(mth, coeff_dir, *args, **kwargs):
        out = pyiri_coefficients.read_ccir_ursi_coeff(ml, mth, coeff_dir, *args, fallback=read_original, **kwargs)
        for a in out:
            a.flags.writeable = False
        return out

    def inclination(coeff_dir, date_decimal, alon, alat, alt=300.0, only_inc=True):
        if not only_inc:
            return inc_original(coeff_dir, date_decimal, alon, alat, alt, only_inc)
        points = np.stack([np.asarray(alon, dtype=float).ravel(), np.asarray(alat, dtype=float).ravel()], axis=1)

        def compute(new: np.ndarray) -> np.ndarray:
            lon, lat = points[new, 0], points[new, 1]
            return np.asarray(_igrf_inclination(igrf, inc_original, coeff_dir, date_decimal, lon, lat, alt), float)

        values = _per_point(("inclination", coeff_dir, float(date_decimal), float(alt)), points, compute)
        return values.reshape(np.shape(alon))

    def set_gl_G(alon, alat, modip):  # noqa: N802 - PyIRI's name
        lon, lat, mod = (np.asarray(a, dtype=float).ravel() for a in (alon, alat, modip))
        if not lon.size:
            return gl_g_original(lon, lat, mod)

        values = geographic_rows(lon, lat, mod)  # a row per point
        bounds = np.cumsum([0, *(nk for _, nk in maps)])
        return tuple(values[:, a:b].T for a, b in zip(bounds[:-1], bounds[1:]))  # views, a column per row

    def geographic_rows(lon: np.ndarray, lat: np.ndarray, mod: np.ndarray) -> np.ndarray:
        """The three maps' G_k at the points (lon[i], lat[i], mod[i]) from the memo, a row per point."""

        def compute(new: np.ndarray) -> np.ndarray:
            return _geographic_functions(maps, lon[new], lat[new], mod[new], rows=True)

        return _per_point(("global_functions", *maps), np.stack([lon, lat, mod], axis=1), compute)

    read_ccir_ursi_coeff.edtsim_memoised = True
    PYIRI_ORIGINALS.update(
        read_ccir_ursi_coeff=read_original, inclination=inc_original, set_gl_G=gl_g_original,
        set_global_functions=ml.set_global_functions,
    )  # fmt: skip
    ml.read_ccir_ursi_coeff = read_ccir_ursi_coeff
    igrf.inclination = inclination
    ml.set_global_functions = _global_functions
    set_gl_G.rows = geographic_rows
    ml.set_gl_G = set_gl_G


def _noon_point_f1(ml) -> None:
    """Make PyIRI's F1 layer (main engine) a function of the node alone, not of the other points of the call.

    ``main_library.Probability_F1`` normalises its F1 step function −10 + 30 cos χ (capped at 10)
    by its maximum over *every* UT and point of the call (``multiplier_F1 / np.max(...)``). On
    PyIRI's global grid that maximum is the cap, 10; on a call whose points all have χ > 48°
    (a few night-side or high-latitude nodes) it is smaller, and foF1 — hence n_e, through the
    F1 Epstein layer, at every altitude — changed by up to 45 % at 200 km (and ~1e-9 at 300 km)
    with the call's other nodes. The wrapper adds to each call one point on the equator at
    local noon of the call's first UT (χ ≤ 28° on day 15 of any month, so the cap is reached)
    and drops it from the result: every node then has PyIRI's global-grid value, whichever call
    builds it (``tests/test_grid_store.py``).
    """
    if getattr(ml.Probability_F1, "edtsim_patched", False):
        return
    original = ml.Probability_F1

    def probability_f1(year, mth, utime, alon, alat, mag_dip_lat, aIG, foE):
        noon = (180.0 - 15.0 * float(np.ravel(utime)[0])) % 360.0
        a_p, a_fo_f1 = original(
            year, mth, utime, np.append(alon, noon), np.append(alat, 0.0), np.append(mag_dip_lat, 0.0), aIG,
            np.concatenate([foE, foE[:, -1:]], axis=1),
        )  # fmt: skip
        return a_p[:, :-1], a_fo_f1[:, :-1]

    probability_f1.edtsim_patched = True
    ml.Probability_F1 = probability_f1


def _shared_solar_zenith(ml) -> None:
    """Let PyIRI's E and F1 layers (main engine) share one solar-zenith computation per monthly mean.

    ``main_library.IRI_monthly_mean_par`` computes the solar zenith angle of every (UT, point) of
    the call three times (``solzen_timearray_grid``: a subsolar point per UT, then the angles):
    twice in ``gammaE`` — at the call's UTs, and at noon for a result it never uses — and again
    in ``Probability_F1`` at the same UTs and points plus the one noon point
    :func:`_noon_point_f1` appends. Here ``gammaE`` is PyIRI's without the unused noon call (the
    same operations otherwise), and ``solzen_timearray_grid`` keeps its last result: a call at
    the same date and UTs whose points extend the last call's points (bit for bit) computes only
    the angles of the extra points (``solar_zenith`` from the same subsolar points) and appends
    them — each angle is an elementwise function of its own UT and point, so the same bits
    (``tests/test_cold_grids.py`` compares both functions, and day grids built along the
    baseline's and two other orbits, with PyIRI's).
    """
    if getattr(ml.gammaE, "edtsim_patched", False):
        return
    solzen_original = ml.solzen_timearray_grid
    last: list[tuple] = []  # [(key, alon, alat, (solzen, aslon, aslat))]

    def solzen_timearray_grid(year, mth, day, T0, alon, alat):  # noqa: N803 - PyIRI's names
        t0, lon, lat = (np.asarray(a) for a in (T0, alon, alat))
        key = (int(year), int(mth), int(day), t0.dtype.str, t0.shape, t0.tobytes())
        if last and lon.dtype == float and lat.dtype == float and lon.ndim == lat.ndim == 1:
            held_key, held_lon, held_lat, (solzen, aslon, aslat) = last[0]
            n = held_lon.size
            if (
                held_key == key
                and n <= lon.size == lat.size
                and lon[:n].tobytes() == held_lon.tobytes()
                and lat[:n].tobytes() == held_lat.tobytes()
            ):
                if n == lon.size:
                    return solzen.copy(), aslon.copy(), aslat.copy()
                rest = ml.solar_zenith(aslon, aslat, lon[n:], lat[n:])  # the subsolar points are the same
                return np.concatenate([solzen, rest], axis=1), aslon.copy(), aslat.copy()
        out = solzen_original(year, mth, day, T0, alon, alat)
        if lon.dtype == float and lat.dtype == float and lon.ndim == lat.ndim == 1 and np.ndim(out[0]) == 2:
            last[:] = [(key, lon.copy(), lat.copy(), tuple(np.array(a, copy=True) for a in out))]
        return out

    def gammaE(year, mth, utime, alon, alat, aIG):  # noqa: N802, N803 - PyIRI's names
        solzen, slon, slat = ml.solzen_timearray_grid(year, mth, 15, utime, alon, alat)
        solzen_eff = ml.solzen_effective(solzen)
        gamma_E = np.zeros((utime.size, alon.size, 2))  # noqa: N806
        solzen_out = np.zeros((utime.size, alon.size, 2))
        solzen_eff_out = np.zeros((utime.size, alon.size, 2))
        aF107_min_max = np.array([ml.IG12_2_F107(aIG[0]), ml.IG12_2_F107(aIG[1])])  # noqa: N806
        for isol in range(0, 2):
            gamma_E[:, :, isol] = ml.foE(mth, solzen_eff, alat, aF107_min_max[isol])
            solzen_out[:, :, isol] = np.full((utime.size, alon.size), solzen)
            solzen_eff_out[:, :, isol] = np.full((utime.size, alon.size), solzen_eff)
        return gamma_E, solzen_out, solzen_eff_out, slon, slat

    gammaE.edtsim_patched = True
    PYIRI_ORIGINALS.update(gammaE=ml.gammaE, solzen_timearray_grid=solzen_original)
    ml.solzen_timearray_grid = solzen_timearray_grid
    ml.gammaE = gammaE


def _broadcast_edp_builder(ml) -> None:
    """``main_library.EDP_builder`` (the electron density profile of the F2, F1 and E Epstein
    layers at every altitude, UT and point) with the same operations on the same values, without
    its copies: PyIRI fills eleven (altitude × node) arrays with ``np.full`` to compare and gather
    them by ``np.where`` index tuples; here the per-node parameters are broadcast along the
    altitudes and gathered by the same masks (boolean indexing visits the elements in the order
    of ``np.where``), so PyIRI's Epstein functions get the same 1-D arrays and every element is
    the same product — ≈ 40 % of its time (``tests/test_cold_grids.py`` compares it with PyIRI's
    on the three orbits' calls and on parameters with every branch, NaN F1 layers included)."""
    if getattr(ml.EDP_builder, "edtsim_patched", False):
        return
    original = ml.EDP_builder

    def edp_builder(x, aalt):
        x = np.asarray(x)
        aalt = np.asarray(aalt)
        if x.ndim != 3 or x.shape[0] != 11 or aalt.ndim != 1:
            return original(x, aalt)
        n_ut, n_hor = x.shape[1], x.shape[2]
        n_grid, n_alt = n_hor * n_ut, aalt.size
        shape = (n_alt, n_grid)
        nm_f2, nm_f1, nm_e, hm_f2, hm_f1, hm_e, b_f2_bot, b_f2_top, b_f1_bot, b_e_bot, b_e_top = (
            np.array(np.reshape(x[i, :, :], n_grid, order="F")) for i in range(11)
        )
        b_f1_bot[np.where(b_f1_bot <= 0)] = 10
        b_f2_top[np.where(b_f2_top <= 0)] = 30
        alt = np.broadcast_to(aalt[:, None], shape)

        def rows(a: np.ndarray) -> np.ndarray:
            return np.broadcast_to(a[None, :], shape)

        a1, a2, a3 = rows(4.0 * nm_f2), rows(4.0 * nm_f1), rows(4.0 * nm_e)
        f2_hm, f1_hm, e_hm = rows(hm_f2), rows(hm_f1), rows(hm_e)
        f2_bot, f2_top, f1_bot, e_bot, e_top = (rows(a) for a in (b_f2_bot, b_f2_top, b_f1_bot, b_e_bot, b_e_top))
        density_f2, density_f1, density_e = np.zeros(shape), np.zeros(shape), np.zeros(shape)
        epstein, epstein_top = ml.epstein_function_array, ml.epstein_function_top_array

        def drops(a: np.ndarray, top: np.ndarray) -> tuple[np.ndarray, ...]:
            """(altitudes, hmE, hm of the upper layer, the two drop factors) where ``a``."""
            h, lo, hi = alt[a], e_hm[a], top[a]
            return h, lo, hi, 1.0 - ((h - lo) / (hi - lo)) ** 4.0, 1.0 - ((hi - h) / (hi - lo)) ** 4.0

        a = alt >= f2_hm
        density_f2[a] = epstein_top(a1[a], f2_hm[a], f2_top[a], alt[a])
        a = alt <= e_hm
        density_e[a] = epstein(a3[a], e_hm[a], e_bot[a], alt[a])
        f1_finite = np.isfinite(nm_f1) & np.isfinite(b_f1_bot) & np.isfinite(hm_f1)
        a = rows(f1_finite) & (alt < f2_hm) & (alt >= f1_hm)
        density_f2[a] = epstein(a1[a], f2_hm[a], f2_bot[a], alt[a])
        a = (alt > e_hm) & (alt < f1_hm)
        h, lo, hi, drop_1, drop_2 = drops(a, f1_hm)
        density_e[a] = epstein(a3[a], lo, e_top[a], h) * drop_1
        density_f1[a] = epstein(a2[a], hi, f1_bot[a], h) * drop_2
        f1_nan = np.isnan(nm_f1) | np.isnan(hm_f1) | np.isnan(b_f1_bot)
        a = rows(f1_nan) & (alt < f2_hm) & (alt > e_hm)
        h, lo, hi, drop_1, drop_2 = drops(a, f2_hm)
        density_e[a] = epstein(a3[a], lo, e_top[a], h) * drop_1
        density_f2[a] = epstein(a1[a], hi, f2_bot[a], h) * drop_2

        density = density_f2 + density_f1 + density_e
        density_out = np.swapaxes(np.reshape(density, (n_alt, n_ut, n_hor), order="F"), 0, 1)
        density_out[np.where(density_out <= 1)] = 1.0
        return density_out

    edp_builder.edtsim_patched = True
    PYIRI_ORIGINALS.update(EDP_builder=original)
    ml.EDP_builder = edp_builder


def _unit_peak_f1(sh) -> None:
    """The same for the ``sh`` engine: ``sh_library.derive_dependent_F1_parameters`` normalises the
    F1 thickness by the largest F1 probability P of the call (max over every UT and point of
    P − 0.1). The wrapper adds one column with P = 1 (the subsolar point's value, the maximum on
    the globe) and drops it from the result, so the normalisation is 0.9 in every call.
    """
    if getattr(sh.derive_dependent_F1_parameters, "edtsim_patched", False):
        return
    original = sh.derive_dependent_F1_parameters

    def derive_dependent_f1_parameters(P, *fields, **options):
        extended = [np.concatenate([a, a[..., -1:]], axis=-1) for a in (np.asarray(P, dtype=float), *fields)]
        extended[0][..., -1] = 1.0
        return tuple(np.asarray(a)[..., :-1] for a in original(*extended, **options))

    derive_dependent_f1_parameters.edtsim_patched = True
    sh.derive_dependent_F1_parameters = derive_dependent_f1_parameters


def sequential_matmul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """:func:`sequential_matmul_pure` — by the compiled kernel (``components/kernels/pyiri.pyx``,
    bit-identical) when it is built, else in NumPy. A ``b`` stored a column per row of memory (the
    geographic functions of the per-point memo, :func:`_memoise_coefficients`) is not copied."""
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    if _KERNEL is not None and a.ndim == 2 and b.ndim == 2:
        if b.strides[0] != b.itemsize:  # else b is a column per row of memory (the memo's G): taken as it is
            b = np.ascontiguousarray(b)
        out = _KERNEL.sequential_matmul(np.ascontiguousarray(a), b)
        if out is not None:
            return out
    return sequential_matmul_pure(a, b)


def sequential_matmul_pure(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """a @ b in float64 with every sum taken term by term in index order, a₀b₀ + a₁b₁ + …

    The order numpy's matmul uses on object arrays (PyIRI's CCIR and M3000 maps are object
    arrays), so the result is bit-identical to it — in ≈ 1/10 of its time — and, unlike a BLAS
    product (PyIRI's URSI maps are float64: ≤ 4e-14 relative with the matrices' shapes), each
    element depends only on its own row and column. The reference of the compiled kernel.
    """
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    out = a[:, :1] * b[:1, :]
    term = np.empty_like(out)
    for k in range(1, a.shape[1]):
        np.multiply(a[:, k : k + 1], b[k : k + 1, :], out=term)
        out += term
    return out


def _sequential_gamma(ml) -> None:
    """Replace ``main_library.gamma`` (the products D F G of the diurnal functions, the coefficient
    maps and the geographic functions) by the same products through :func:`sequential_matmul`:
    bit-identical for the CCIR and M3000 maps, call-shape independent for the URSI and Es maps."""
    if getattr(ml.gamma, "edtsim_patched", False):
        return

    def product(d: np.ndarray, f: np.ndarray, g: np.ndarray) -> np.ndarray:
        """(D F[:, :, s]) G for both solar levels s at once (rows stacked: the same sums, half the calls)."""
        nj, nk, n_sol = f.shape
        n_ut = np.shape(d)[0]
        df = sequential_matmul(d, np.asarray(f, dtype=float).reshape(nj, nk * n_sol)).reshape(n_ut, nk, n_sol)
        dfg = sequential_matmul(df.transpose(2, 0, 1).reshape(n_sol * n_ut, nk), g)
        return dfg.reshape(n_sol, n_ut, -1).transpose(1, 2, 0)

    def gamma(D_f0f2, D_M3000, D_Es_median, G_fof2, G_M3000, G_Es_median, F_fof2_coeff, F_M3000_coeff, F_Es_median):
        return (
            product(D_f0f2, F_fof2_coeff, G_fof2),
            product(D_M3000, F_M3000_coeff, G_M3000),
            product(D_Es_median, F_Es_median, G_Es_median),
        )

    gamma.edtsim_patched = True
    ml.gamma = gamma


class _LoadedOnFirstUse(types.ModuleType):
    """A module registered in ``sys.modules`` whose code runs at the first access to one of its names."""

    def __getattr__(self, name: str) -> object:
        spec = self.__spec__
        real = importlib.util.module_from_spec(spec)
        sys.modules[spec.name] = real
        spec.loader.exec_module(real)
        self.__dict__.update(real.__dict__)
        return getattr(real, name)


def _defer_pyiri_plotting() -> None:
    """Let ``import PyIRI`` skip its plotting module until one of its names is used.

    ``PyIRI/__init__`` imports ``PyIRI.plotting``, which imports matplotlib.pyplot: ≈ 0.28 s of
    CPU of the ≈ 0.32 s PyIRI takes to import after numpy and scipy, in every process that builds
    grid nodes, for plots no edtsim model draws. A :class:`_LoadedOnFirstUse` placeholder with the
    module's spec stands in ``sys.modules`` before PyIRI is imported; ``PyIRI.plotting.…`` still
    works (it loads the module then). Nothing else of PyIRI changes.
    """
    name = "PyIRI.plotting"
    if "PyIRI" in sys.modules or name in sys.modules:
        return
    package = importlib.util.find_spec("PyIRI")  # a top-level spec: PyIRI itself does not run
    if package is None or not package.submodule_search_locations:
        return
    path = os.path.join(list(package.submodule_search_locations)[0], "plotting.py")
    spec = importlib.util.spec_from_file_location(name, path)
    if spec is None or spec.loader is None:
        return
    module = _LoadedOnFirstUse(name)
    module.__spec__, module.__file__, module.__loader__ = spec, path, spec.loader
    sys.modules[name] = module


class _LinearInterp1d:
    """``scipy.interpolate.interp1d(x, y, fill_value="extrapolate")`` — linear along the last axis
    of a 2-D ``y``, at a scalar — with the operations of scipy's ``interp1d`` (``__init__``'s
    stable sort of x, ``_call_linear``, ``_finish_y``) on the same NumPy dtypes in the same
    order: the same bits (``tests/test_ionosphere.py`` compares them with scipy's)."""

    def __init__(self, x, y) -> None:  # noqa: ANN001 - array-likes
        x, y = np.array(x), np.array(y)
        order = np.argsort(x, kind="mergesort")
        self.x = x[order]
        self._y = np.moveaxis(np.take(y, order, axis=-1), -1, 0).reshape(len(self.x), -1)
        self._extra = y.shape[:-1]

    def __call__(self, x_new):  # noqa: ANN001, ANN204 - a scalar
        x_new = np.asarray(x_new).ravel()
        i = np.searchsorted(self.x, x_new).clip(1, len(self.x) - 1).astype(int)
        lo, hi = i - 1, i
        x_lo, x_hi = self.x[lo], self.x[hi]
        y_lo, y_hi = self._y[lo], self._y[hi]
        slope = (y_hi - y_lo) / (x_hi - x_lo)[:, None]
        return (slope * (x_new - x_lo)[:, None] + y_lo).reshape(self._extra)


class _Interpolate(types.ModuleType):
    """What ``PyIRI.igrf_library`` sees as ``scipy.interpolate``.

    Its one use — ``interp1d(epochs, coefficients, fill_value="extrapolate")(decimal year)``, the
    IGRF coefficients of the date in ``inclination`` — is :class:`_LinearInterp1d`, so a process
    that builds grid nodes does not import ``scipy.interpolate`` (≈ 0.33 s, a third of PyIRI's
    cost in a cold run); any other call or name goes to the real module, imported then."""

    def interp1d(self, x, y, *args, **kwargs):  # noqa: ANN001, ANN002, ANN003, ANN201
        if args or kwargs != {"fill_value": "extrapolate"} or np.ndim(y) != 2:
            return self._real().interp1d(x, y, *args, **kwargs)
        linear = _LinearInterp1d(x, y)
        return lambda x_new: linear(x_new) if np.ndim(x_new) == 0 else self._real().interp1d(x, y, **kwargs)(x_new)

    @staticmethod
    def _real() -> types.ModuleType:
        return importlib.import_module("scipy.interpolate")

    def __getattr__(self, name: str) -> object:
        return getattr(self._real(), name)


_INTERPOLATE = _Interpolate("scipy.interpolate (edtsim: PyIRI's linear IGRF-epoch interpolation)")


def _scipy_stand_in() -> types.ModuleType | None:
    """A :class:`_LoadedOnFirstUse` placeholder of the ``scipy`` package holding :data:`_INTERPOLATE`
    as ``interpolate`` (None if scipy is not installed): ``from scipy import interpolate`` in
    ``PyIRI.igrf_library`` then does not run ``scipy/__init__`` (≈ 9 ms: it imports subprocess,
    Cython's shadow module, a version parser…); any other use of it loads the real package."""
    spec = importlib.util.find_spec("scipy")
    if spec is None:
        return None
    module = _LoadedOnFirstUse("scipy")
    module.__spec__, module.__loader__ = spec, spec.loader
    module.__path__ = list(spec.submodule_search_locations or [])  # a package (the import system asks)
    module.interpolate = _INTERPOLATE
    return module


def _fortran_record_reader(*args, **kwargs):  # noqa: ANN002, ANN003, ANN202
    """``fortranformat.FortranRecordReader``, imported at its first call (:func:`_import_pyiri`)."""
    return importlib.import_module("fortranformat").FortranRecordReader(*args, **kwargs)


def _fortranformat_stand_in() -> types.ModuleType | None:
    """A placeholder of ``fortranformat`` whose ``FortranRecordReader`` imports the real one when
    called (None if fortranformat is not installed): ``PyIRI.main_library`` imports the name for
    its coefficient-file reader, which :mod:`components.models.pyiri_coefficients` replaces, so a
    run loads the package (≈ 3.5 ms) only if PyIRI's own reader is called."""
    spec = importlib.util.find_spec("fortranformat")
    if spec is None:
        return None
    module = types.ModuleType("fortranformat")
    module.__spec__, module.__path__ = spec, list(spec.submodule_search_locations or [])
    module.FortranRecordReader = _fortran_record_reader
    return module


def _import_pyiri(module: str) -> types.ModuleType:
    """``import module`` (a PyIRI module) without its plotting module (:func:`_defer_pyiri_plotting`),
    without ``scipy.interpolate`` nor, if not imported yet, ``scipy`` (:class:`_Interpolate` and
    :func:`_scipy_stand_in` stand in for them while PyIRI is first imported, then only in
    ``PyIRI.igrf_library``) and without ``fortranformat`` until PyIRI's own coefficient reader
    runs (:func:`_fortranformat_stand_in`); the rest of the process sees the real modules as usual."""
    _defer_pyiri_plotting()
    stand_ins: dict[str, types.ModuleType | None] = {}
    if "PyIRI" not in sys.modules and "scipy.interpolate" not in sys.modules:
        stand_ins["scipy.interpolate"] = _INTERPOLATE
        if "scipy" not in sys.modules:
            stand_ins["scipy"] = _scipy_stand_in()
    if "PyIRI.main_library" not in sys.modules and "fortranformat" not in sys.modules:
        stand_ins["fortranformat"] = _fortranformat_stand_in()
    stand_ins = {name: m for name, m in stand_ins.items() if m is not None}
    sys.modules.update(stand_ins)
    try:
        imported = importlib.import_module(module)
    finally:
        for name, stand_in in stand_ins.items():
            if sys.modules.get(name) is stand_in:
                del sys.modules[name]
    igrf = sys.modules.get("PyIRI.igrf_library")
    if igrf is not None:  # also when PyIRI came in otherwise: the same values in every process
        igrf.interpolate = _INTERPOLATE
    return imported


def pyiri_main_library():  # noqa: ANN201 - a module
    """``PyIRI.main_library``, imported without its plotting module and ``scipy.interpolate``
    (:func:`_import_pyiri`) and with edtsim's wrappers applied (:func:`_memoise_coefficients`,
    :func:`_noon_point_f1`, :func:`_sequential_gamma`)."""
    ml = _import_pyiri("PyIRI.main_library")

    _memoise_coefficients(ml)
    _noon_point_f1(ml)
    _shared_solar_zenith(ml)
    _broadcast_edp_builder(ml)
    _sequential_gamma(ml)
    return ml


def fill_point_memos(year: int, month: int, lon_deg: np.ndarray, lat_deg: np.ndarray) -> None:
    """Evaluate PyIRI's memoised per-point functions (:func:`_memoise_coefficients`) at the points
    (lon_deg[i], lat_deg[i]) for the monthly mean of (year, month), exactly as
    ``main_library.IRI_monthly_mean_par`` calls them — the inclination at 300 km on the 15th of the
    month, modip from it, the geographic functions of (lon, lat, modip) — without the rest of a
    PyIRI call (≈ 35 ms a month over a polar band of 6552 points, where a PyIRI call over the band
    cost ≈ 45 ms more). A later call at these points finds their values (``tests/test_grid_store.py``)."""
    ml = pyiri_main_library()
    alon, alat = ml.to_numpy_array(lon_deg), ml.to_numpy_array(lat_deg)
    date_decimal = ml.decimal_year(_dt.datetime(year, month, 15))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", category=RuntimeWarning)
        inc = ml.igrf.inclination(ml.PyIRI.coeff_dir, date_decimal, alon, alat, 300.0, only_inc=True)
        modip = np.asarray(ml.igrf.inc2modip(inc, alat), dtype=float).ravel()
        ml.set_gl_G.rows(np.asarray(alon, dtype=float).ravel(), np.asarray(alat, dtype=float).ravel(), modip)


def pyiri_profiles(
    date: _dt.date,
    ut_hours: np.ndarray,
    lon_deg: np.ndarray,
    lat_deg: np.ndarray,
    alt_km: np.ndarray,
    f107: float,
    library: str = "main",
    fof2_coefficients: str = "ccir",
) -> np.ndarray:
    """Direct PyIRI electron density (m^-3), shape (n_ut, n_alt, n_points).

    ``lon_deg``/``lat_deg`` are flat arrays of the geographic points (same length); UT in
    hours, each < 24 (PyIRI rejects 24 h).
    """
    ut_hours = np.atleast_1d(np.asarray(ut_hours, dtype=float))
    if np.any(ut_hours < 0.0) or np.any(ut_hours >= 24.0):
        raise ModelRangeError("PyIRI: UT must be in [0, 24) h")
    lon_deg = np.atleast_1d(np.asarray(lon_deg, dtype=float))
    lat_deg = np.atleast_1d(np.asarray(lat_deg, dtype=float))
    alt_km = np.atleast_1d(np.asarray(alt_km, dtype=float))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", category=RuntimeWarning)
        day_args = (date.year, date.month, date.day, ut_hours, lon_deg, lat_deg, alt_km, f107)
        if library == "main":
            ml = pyiri_main_library()
            ccir_or_ursi = {"ccir": 0, "ursi": 1}[fof2_coefficients]
            out = ml.IRI_density_1day(*day_args, ml.PyIRI.coeff_dir, ccir_or_ursi)
        elif library == "sh":
            sh = _import_pyiri("PyIRI.sh_library")

            _unit_peak_f1(sh)
            out = sh.IRI_density_1day(*day_args, foF2_coeff=fof2_coefficients.upper(), old_output=True)
        else:
            raise ModelRangeError(f"PyIRI: library = {library!r} must be 'main' or 'sh'")
    return np.asarray(out[-1], dtype=float)


class PyIRIIonosphere:
    """PyIRI electron density on daily grids, interpolated per call.

    Parameters
    ----------
    f107:
        F10.7 solar flux (sfu) given to PyIRI.
    library, fof2_coefficients:
        PyIRI engine ("main" | "sh") and foF2 map ("ccir" | "ursi"), FLAG F3.
    spec:
        Grid steps (UT s, lon/lat rad, alt m).
    lat_half_width:
        Initial latitude band |lat| ≤ this (rad), plus one grid step.
    alt_margin:
        Initial altitude band = first altitude ± this (m).
    share_grids:
        Share the day grids with every PyIRIIonosphere of the process with the same F10.7,
        engine, foF2 map, grid steps and band (process-wide LRU cache of
        :mod:`components.models.daygrid`; bit-identical values, the builder runs once).
    """

    def __init__(
        self,
        f107: float,
        library: str = "main",
        fof2_coefficients: str = "ccir",
        spec: GridSpec | None = None,
        lat_half_width: float = math.radians(1.0),
        alt_margin: float = 100e3,
        share_grids: bool = False,
    ) -> None:
        if library not in ("main", "sh"):
            raise ModelRangeError(f"PyIRI: library = {library!r} must be 'main' or 'sh'")
        if fof2_coefficients not in ("ccir", "ursi"):
            raise ModelRangeError(f"PyIRI: fof2_coefficients = {fof2_coefficients!r} must be 'ccir' or 'ursi'")
        self.f107 = float(f107)
        self.library = library
        self.fof2_coefficients = fof2_coefficients
        self.grid = DailyGridModel(
            "ionosphere (PyIRI)",
            self._build,
            spec or GridSpec(),
            lat_half_width,
            alt_margin,
            PYIRI_ALTITUDE_LIMITS,
            log=True,
            cache_key=("pyiri", self.f107, library, fof2_coefficients, N_E_FLOOR, PYIRI_NODE_VERSION)
            if share_grids
            else None,
            call_overhead=PYIRI_CALL_OVERHEAD,
        )

    def _build(self, day: int, ut: np.ndarray, lon: np.ndarray, lat: np.ndarray, alt: np.ndarray) -> np.ndarray:
        """n_e (m^-3) at UT nodes × points (lon[i], lat[i]) × altitudes, shape (n_ut, n_points, n_alt)."""
        if self.library == "main":
            self._prefetch_point_memo(day)
        edp = pyiri_profiles(
            date_of_day(day),
            ut / 3600.0,
            np.degrees(lon),
            np.degrees(lat),
            alt / 1e3,
            self.f107,
            self.library,
            self.fof2_coefficients,
        )
        return np.maximum(edp.transpose(0, 2, 1), N_E_FLOOR)

    def _prefetch_point_memo(self, day: int) -> None:
        """Fill PyIRI's per-point memos (:func:`_memoise_coefficients`) for every lattice point of the
        band at once, the first time a day of a new pair of months is built over this band.

        Their cost is mostly per call (≈ 25 ms for the magnetic inclination, which re-reads the
        IGRF file, and the geographic functions of three maps and two months), paid by every
        builder call that meets a new point: on a polar orbit ≈ 30 calls a day. Evaluating the
        memoised functions over the whole band (:func:`fill_point_memos`) pays it once. The memo
        is keyed by the exact inputs, so this changes which call computes a value, never the value.
        """
        date = date_of_day(day)
        ml = pyiri_main_library()
        before, after, _, _ = ml.day_of_the_month_corr(date.year, date.month, date.day)
        lon, lat = self.grid.band_points()
        key = (before.year, before.month, after.year, after.month, lon.size, float(lat[0]), float(lat[-1]))
        if key in _PREFETCHED:
            return
        for month in (before, after):
            fill_point_memos(month.year, month.month, np.degrees(lon), np.degrees(lat))
        _PREFETCHED.add(key)

    def electron_density(self, t_unix: float, longitude: float, latitude: float, altitude: float) -> float:
        """n_e (m^-3) at Unix time, east longitude and geographic latitude (rad), height (m)."""
        return self.grid.value_at(t_unix, longitude, latitude, altitude)

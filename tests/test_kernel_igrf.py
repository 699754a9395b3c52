"""The environment's compiled kernel (components/kernels/igrf.pyx) against the pure-Python functions
it stands behind, bit for bit: the IGRF field (IGRF(kernel=False), field_rtp_loop), the geodetic
conversion (geocentric_to_geodetic_pure), the day-grid interpolation (DayGrid.evaluate_pure) and
the Sun geometry (sun.geometry_pure)."""

from __future__ import annotations

import copy
import dataclasses
import math
import os
import pickle
import struct

import numpy as np
import pytest

from components import kernels
from components.constants import R_EARTH
from components.models import daygrid, geodesy, sun
from components.models import igrf as ig
from components.models.errors import ModelRangeError

KERNEL = kernels.load("igrf")

if os.environ.get("CI"):

    def test_kernel_is_compiled_in_ci() -> None:
        """In CI the kernel must be built: a missing build would silently test the pure path only."""
        assert KERNEL is not None, kernels.status()["igrf"]


needs_kernel = pytest.mark.skipif(KERNEL is None, reason=f"IGRF kernel: {kernels.status()['igrf']}")


def _bits(values) -> list[int]:  # noqa: ANN001 - nested tuples of floats
    """The IEEE-754 bit patterns of a (nested) tuple of floats (tells −0.0 from 0.0, NaN payloads apart)."""
    flat: list[float] = []
    stack = [values]
    while stack:
        v = stack.pop()
        if isinstance(v, tuple):
            stack.extend(reversed(v))
        else:
            flat.append(v)
    return [struct.unpack("<Q", struct.pack("<d", x))[0] for x in flat]


def _points(rng: np.random.Generator, n: int) -> list[tuple[float, float, float, float]]:
    """(r, geocentric latitude, longitude, Θ): altitudes 100–2000 km above R_E, latitudes uniform over
    [−90°, 90°] plus a third within 1e-3 … 1e-16 rad of a pole (and on it), longitudes and Θ
    over several turns either way."""
    r = R_EARTH + rng.uniform(100e3, 2000e3, n)
    lat = rng.uniform(-0.5 * math.pi, 0.5 * math.pi, n)
    near = rng.random(n) < 1.0 / 3.0
    gap = 10.0 ** rng.uniform(-16.0, -3.0, n)
    lat = np.where(near, np.sign(lat) * (0.5 * math.pi - gap), lat)
    lat[:6] = (0.5 * math.pi, -0.5 * math.pi, 0.0, -0.0, 0.5 * math.pi - 1e-9, -0.5 * math.pi + 2e-9)
    lon = rng.uniform(-4.0 * math.pi, 4.0 * math.pi, n)
    theta = rng.uniform(-4.0 * math.pi, 4.0 * math.pi, n)
    return list(zip(r.tolist(), lat.tolist(), lon.tolist(), theta.tolist()))


@needs_kernel
@pytest.mark.parametrize("year", [1900.0, 1945.3, 1980.29, 2003.77, 2025.0, 2029.99])
def test_kernel_equals_pure_bit_for_bit(year: float) -> None:
    """field_rtp, field_ned and field_ned_eci with the kernel == the pure path (the generated
    straight-line code and ned_to_eci) exactly, at 3000 random points per epoch."""
    t = ig.decimal_year_to_unix(year)
    fast, pure = ig.IGRF(t), ig.IGRF(t, kernel=False)
    assert fast.kernel is not None and pure.kernel is None
    for r, lat, lon, theta in _points(np.random.default_rng(int(year * 100)), 3000):
        colat = 0.5 * math.pi - lat
        assert _bits(fast.field_rtp(r, colat, lon)) == _bits(pure.field_rtp(r, colat, lon)), (r, colat, lon)
        assert _bits(fast.field_ned(r, lat, lon)) == _bits(pure.field_ned(r, lat, lon)), (r, lat, lon)
        got = fast.field_ned_eci(r, lat, lon, theta)
        assert _bits(got) == _bits(pure.field_ned_eci(r, lat, lon, theta)), (r, lat, lon, theta)
        assert _bits(got[1]) == _bits(pure.field_eci(r, lat, lon, theta))


@needs_kernel
@pytest.mark.parametrize("nmax", [1, 2, 3, 8, 13])
def test_kernel_equals_the_loop_at_every_degree(nmax: int) -> None:
    """Every truncation degree: the kernel == field_rtp_loop (the loop reference) exactly, also at
    colatitudes beyond [0, π] and on the polar axis, after set_time moves the epoch."""
    rng = np.random.default_rng(100 + nmax)
    model = ig.IGRF(ig.decimal_year_to_unix(1970.0), nmax=nmax)
    model.set_decimal_year(1991.6 + nmax)
    r = (R_EARTH + rng.uniform(100e3, 2000e3, 1000)).tolist()
    colat = rng.uniform(-0.5, math.pi + 0.5, 1000).tolist()
    colat[:6] = (0.0, math.pi, 1e-10, -1e-10, math.pi - 1e-12, 2.0 * math.pi)
    lon = rng.uniform(-10.0, 10.0, 1000).tolist()
    for a, b, c in zip(r, colat, lon):
        assert _bits(model.kernel.field_rtp(a, b, c)) == _bits(model.field_rtp_loop(a, b, c)), (a, b, c)


@needs_kernel
def test_kernel_signed_zeros_and_tiny_coefficients() -> None:
    """Coefficients of ±0.0 and subnormals: the sums of signed zeros (where "=" and "+=" on the
    first term could differ) and underflow come out bit for bit as in the generated code."""
    base = ig.load_coefficients()
    rng = np.random.default_rng(17)
    pick = np.array([0.0, -0.0, 5e-324, -5e-324, 1e-300, 1.0])
    g = pick[rng.integers(0, pick.size, base.g.shape)]
    h = pick[rng.integers(0, pick.size, base.h.shape)]
    g[:, 3:] = -0.0  # most terms a negative zero
    coeffs = dataclasses.replace(base, g=g, h=h)
    t = base.knots_unix[4]  # on a knot: the coefficients as given
    fast, pure = ig.IGRF(t, coefficients=coeffs), ig.IGRF(t, coefficients=coeffs, kernel=False)
    for r, lat, lon, theta in _points(rng, 1000):
        assert _bits(fast.field_ned_eci(r, lat, lon, theta)) == _bits(pure.field_ned_eci(r, lat, lon, theta))
        assert _bits(fast.field_rtp(r, lat, lon)) == _bits(pure.field_rtp(r, lat, lon))


@needs_kernel
def test_kernel_follows_set_time() -> None:
    """A kernel model moved to another epoch gives what a pure model made at that epoch gives."""
    model = ig.IGRF(ig.decimal_year_to_unix(1980.0))
    t = ig.decimal_year_to_unix(2011.4)
    model.set_time(t)
    pure = ig.IGRF(t, kernel=False)
    for r, lat, lon, theta in _points(np.random.default_rng(7), 200):
        assert _bits(model.field_ned_eci(r, lat, lon, theta)) == _bits(pure.field_ned_eci(r, lat, lon, theta))


@needs_kernel
@pytest.mark.parametrize("r", [0.0, -1.0, math.nan])
def test_bad_radius_gives_the_pure_error(r: float) -> None:
    """r ≤ 0 or NaN: the kernel declines (None) and every method raises the pure path's ModelRangeError."""
    model = ig.IGRF(ig.decimal_year_to_unix(1980.0))
    assert model.kernel.field_rtp(r, 1.0, 0.5) is None
    assert model.kernel.field_ned_eci(r, 0.3, 0.5, 0.1) is None
    for call in (
        lambda: model.field_rtp(r, 1.0, 0.5),
        lambda: model.field_ned(r, 0.3, 0.5),
        lambda: model.field_ned_eci(r, 0.3, 0.5, 0.1),
    ):
        with pytest.raises(ModelRangeError, match="radius r = .* must be > 0"):
            call()


@needs_kernel
def test_kernel_rejects_mismatched_arrays() -> None:
    """The kernel's coefficient arrays must match the degree: a clear error, not a silent misread."""
    with pytest.raises(ValueError, match="expected 104 for nmax = 13"):
        KERNEL.Field(13, [0.0] * 103)
    field = KERNEL.Field(2, [0.0] * 5)
    with pytest.raises(ValueError, match="need 5 terms"):
        field.set_coefficients([0.0] * 5, [0.0] * 4)


def test_pure_model_has_no_kernel() -> None:
    """kernel=False gives the pure reference whether or not the kernel is built."""
    assert ig.IGRF(ig.decimal_year_to_unix(1980.0), kernel=False).kernel is None


# --- geocentric → geodetic ------------------------------------------------------------------------


def _outcome(fn, *args):  # noqa: ANN001, ANN202 - a function and its arguments
    """The bit patterns of fn(*args), or the type and text of the exception it raises."""
    try:
        return _bits(fn(*args))
    except (ArithmeticError, ValueError, TypeError) as exc:  # TypeError: a complex from a negative ** (1/3)
        return type(exc), str(exc)


@needs_kernel
def test_kernel_wgs84_constants_are_geodesys() -> None:
    assert KERNEL.wgs84_constants() == (
        geodesy.WGS84_A,
        geodesy.WGS84_F,
        geodesy.WGS84_E2,
        geodesy.WGS84_B,
        geodesy._A2,
        geodesy._B2,
        geodesy._EP2,
        geodesy._E4,
    )


@needs_kernel
def test_geodetic_kernel_equals_pure_bit_for_bit() -> None:
    """geocentric_to_geodetic (kernel) == geocentric_to_geodetic_pure exactly: 6000 random points at
    100–2000 km (a third near or on a pole), and from the centre to the Moon, where the pure path
    meets a zero divisor or a negative square root (the same error) or gives NaN."""
    rng = np.random.default_rng(11)
    points = [(lat, r) for r, lat, _, _ in _points(rng, 6000)]
    points += zip(rng.uniform(-2.0, 2.0, 3000).tolist(), (10.0 ** rng.uniform(-3.0, 8.6, 3000)).tolist())
    points += [(0.0, 0.0), (0.3, 0.0), (0.0, 42697.67), (0.2, -7e6), (math.nan, 7e6), (0.1, math.nan)]
    points += [(math.inf, 7e6), (0.1, math.inf), (-0.0, 6.7e6), (0.5 * math.pi, 6.7e6), (1e-12, 1e-12)]
    kinds = set()
    for lat, r in points:
        got = _outcome(geodesy.geocentric_to_geodetic, lat, r)
        assert got == _outcome(geodesy.geocentric_to_geodetic_pure, lat, r), (lat, r)
        kinds.add(got[0] if isinstance(got[0], type) else "value")
    assert kinds >= {"value", ValueError}  # the error branch was reached


# --- day-grid interpolation -----------------------------------------------------------------------


def _grid_outcome(fn, *args):  # noqa: ANN001, ANN202
    """fn(*args) as bits (None stays None), or the exception type and text."""
    try:
        value = fn(*args)
    except (ArithmeticError, ValueError) as exc:
        return type(exc), str(exc)
    return None if value is None else _bits(value)


def _grid_points(rng: np.random.Generator, grid: daygrid.DayGrid, n: int) -> list[tuple[float, float, float, float]]:
    """UT over the day and a little beyond (the range error), longitudes over several turns, latitudes
    and altitudes inside the band and beyond it (clamped cells), and a few NaN/inf."""
    ut = rng.uniform(-0.01 * grid.ut_max, 1.01 * grid.ut_max, n)
    ut[:4] = (0.0, grid.ut_max, -1e-12, grid.ut_max * (1.0 + 1e-12))
    lon = rng.uniform(-20.0, 20.0, n)
    lon[4:8] = (0.0, -0.0, 2.0 * math.pi, -1e-300)
    lat = rng.uniform(grid.lat0 - 0.1, grid.lat_max + 0.1, n)
    alt = rng.uniform(grid.alt0 - 20e3, grid.alt_max + 20e3, n)
    odd = [(1e3, math.nan, 0.0, 300e3), (1e3, math.inf, 0.0, 300e3), (math.nan, 0.1, 0.0, 300e3)]
    odd += [(1e3, 0.1, math.nan, 300e3), (1e3, 0.1, math.inf, 300e3), (1e3, 0.1, 0.0, -math.inf)]
    odd += [(1e3, 0.1, 1e300, 1e300), (1e3, 0.1, -1e300, -1e300)]
    return list(zip(ut.tolist(), lon.tolist(), lat.tolist(), alt.tolist())) + odd


@needs_kernel
@pytest.mark.parametrize("levels", [None, (5, 8), (0, 2), (19, 2)])
@pytest.mark.parametrize("log", [True, False])
def test_grid_kernel_equals_pure_bit_for_bit(log: bool, levels: tuple[int, int] | None) -> None:
    """DayGrid.evaluate (kernel) == evaluate_pure exactly (value, None for a missing corner, or the
    same error) on a half-filled grid growing in steps (the buffers reallocated), and after a pickle;
    with every level of the band stored, and with only some (``levels``: the first stored level and
    their number, the altitudes outside them refused)."""
    rng = np.random.default_rng(5 if log else 6)
    n_ut, n_lon, n_lat, n_alt = 97, 72, 11, 21
    grid = daygrid.DayGrid(
        900.0, n_ut, math.radians(5.0), n_lon, -0.17, math.radians(2.0), n_lat, 2e5, 1e4, n_alt, log, levels=levels
    )
    n_stored = n_alt if levels is None else levels[1]
    keys = rng.permutation(n_ut * n_lon * n_lat)[: n_ut * n_lon * n_lat // 2]
    values = rng.uniform(1e9, 1e12, (keys.size, n_stored)) if log else rng.normal(0.0, 1e3, (keys.size, n_stored))
    kinds = set()
    for part in range(4):
        chunk = slice(part * keys.size // 4, (part + 1) * keys.size // 4)
        grid.add(keys[chunk], values[chunk])
        for point in _grid_points(rng, grid, 1500):
            got = _grid_outcome(grid.evaluate, *point)
            assert got == _grid_outcome(grid.evaluate_pure, *point), point
            kinds.add("none" if got is None else got[0] if isinstance(got[0], type) else "value")
    if levels is None:
        assert kinds >= {"none", "value", ModelRangeError, ValueError, OverflowError}  # every branch met
    else:  # every node stored: the values, and the altitudes outside the stored levels refused
        rest = np.setdiff1d(np.arange(n_ut * n_lon * n_lat), keys)
        grid.add(rest, rng.uniform(1e9, 1e12, (rest.size, n_stored)))
        refused = 0
        for point in _grid_points(rng, grid, 1500):
            got = _grid_outcome(grid.evaluate, *point)
            assert got == _grid_outcome(grid.evaluate_pure, *point), point
            refused += got is not None and got[0] is ModelRangeError and "stored levels" in got[1]
        assert refused > 0
    copy = pickle.loads(pickle.dumps(grid))
    for point in _grid_points(rng, copy, 500):
        assert _grid_outcome(copy.evaluate, *point) == _grid_outcome(grid.evaluate_pure, *point), point


@needs_kernel
def test_grid_kernel_overflow_gives_the_pure_error() -> None:
    """A log grid whose blend exceeds exp's range: math.exp's OverflowError, as in the pure path."""
    grid = daygrid.DayGrid.from_values(np.full((2, 4, 2, 2), 1e300), 900.0, 0.5 * math.pi, 0.0, 0.1, 0.0, 1e3)
    grid._values[1:] = 800.0  # stored as log: e^800
    with pytest.raises(OverflowError):
        grid.evaluate(100.0, 0.3, 0.05, 500.0)
    assert grid._kernel.evaluate(100.0, 0.3, 0.05, 500.0) is None


@needs_kernel
def test_kernel_pickles_and_deep_copies() -> None:
    """The kernel pickles, and an IGRF with it deep-copies (an Environment is deep-copied whole),
    with the coefficients of its current epoch."""
    model = ig.IGRF(ig.decimal_year_to_unix(1950.0), nmax=9)
    model.set_decimal_year(1999.5)
    clone = copy.deepcopy(model)
    kernel = pickle.loads(pickle.dumps(model.kernel))
    assert clone.kernel is not model.kernel and kernel is not model.kernel
    for r, lat, lon, theta in _points(np.random.default_rng(3), 100):
        want = model.field_ned_eci(r, lat, lon, theta)
        assert _bits(clone.field_ned_eci(r, lat, lon, theta)) == _bits(want)
        assert _bits(kernel.field_ned_eci(r, lat, lon, theta)) == _bits(want)


# --- Sun geometry ---------------------------------------------------------------------------------


@needs_kernel
def test_sun_geometry_kernel_equals_pure_bit_for_bit() -> None:
    """sun.geometry (kernel) == sun.geometry_pure exactly at 5000 random positions at 100–2000 km (the
    thesis Sun and Suns anywhere on the sphere, so both sides of the shadow), hour angles over and on
    the wrap points (±π, 0), and r ≤ R_E (the pure path's error)."""
    rng = np.random.default_rng(21)
    kinds = set()
    for r, lat, lon, theta in _points(rng, 5000):
        pos = (r * math.cos(lat) * math.cos(lon), r * math.cos(lat) * math.sin(lon), r * math.sin(lat))
        dec = rng.uniform(-0.41, 0.41)
        v = rng.normal(size=3)
        sun_dir = sun.sun_direction(dec) if rng.random() < 0.5 else tuple((v / np.linalg.norm(v)).tolist())
        hrang = math.atan2(pos[1], pos[0]) if rng.random() < 0.5 else theta
        got = sun.geometry(pos, r, lat, dec, sun_dir, hrang)
        assert _bits(got) == _bits(sun.geometry_pure(pos, r, lat, dec, sun_dir, hrang)), (pos, dec, sun_dir, hrang)
        assert type(got[1]) is bool
        kinds.add(got[1])
    assert kinds == {True, False}
    for hrang in (math.pi, -math.pi, 0.0, -0.0, -1e-17, 3.0 * math.pi):
        args = ((7e6, 0.0, 0.0), 7e6, 0.1, 0.2, (1.0, 0.0, 0.0), hrang)
        assert _bits(sun.geometry(*args)) == _bits(sun.geometry_pure(*args))
    with pytest.raises(ModelRangeError, match="earth view factor needs r > R_E"):
        sun.geometry((6e6, 0.0, 0.0), 6e6, 0.0, 0.2, (1.0, 0.0, 0.0), 0.0)
    assert KERNEL.sun_geometry(6e6, 0.0, 0.0, 6e6, 0.0, 0.2, 1.0, 0.0, 0.0, 0.0, 6378137.0) is None


@needs_kernel
def test_grid_kernel_reads_a_wide_index() -> None:
    """A grid of ≥ 2**31 values indexes its nodes with int64 ("q"): the kernel reads that index too."""
    rng = np.random.default_rng(8)
    grid = daygrid.DayGrid.from_values(rng.uniform(1.0, 2.0, (5, 8, 4, 6)), 900.0, math.pi / 4, -0.1, 0.05, 2e5, 1e4)
    wide = memoryview(bytearray(8 * grid.n_nodes)).cast("q")
    for k in range(grid.n_nodes):
        wide[k] = grid._index[k]
    grid._index = wide
    grid._last = (-1, ())
    grid._kernel = KERNEL.GridCell(grid)
    grid._kernel.set_buffers(grid._index, grid._data)
    for point in _grid_points(rng, grid, 300):
        assert _grid_outcome(grid.evaluate, *point) == _grid_outcome(grid.evaluate_pure, *point), point
    assert any(grid._kernel.evaluate(*p) is not None for p in _grid_points(rng, grid, 50))

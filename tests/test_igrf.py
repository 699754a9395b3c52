"""IGRF evaluator (components/models/igrf.py) against ppigrf, analytic dipoles and scipy's Legendre functions."""

from __future__ import annotations

import datetime as dt
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.special import factorial, lpmv

from components.models import igrf as ig
from components.models.errors import ModelRangeError

ppigrf = pytest.importorskip("ppigrf")


def _datetime(t_unix: float) -> dt.datetime:
    return dt.datetime(1970, 1, 1) + dt.timedelta(seconds=t_unix)


def _random_points(rng: np.random.Generator, n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    r = rng.uniform(6371.2e3, 9000e3, n)
    colat = rng.uniform(1e-3, math.pi - 1e-3, n)
    lon = rng.uniform(-math.pi, 2.0 * math.pi, n)
    return r, colat, lon


@pytest.mark.parametrize("year", [1900.0, 1912.61, 1980.0, 1980.3, 1999.99, 2016.5, 2025.0, 2029.0, 2030.0])
def test_agrees_with_ppigrf(year: float) -> None:
    """Scalar and vectorised evaluators vs ppigrf.igrf_gc: ≤ 1e-10 of |B| (achieved ≈ 2e-15)."""
    rng = np.random.default_rng(int(year * 100))
    t = ig.decimal_year_to_unix(year)
    model, pure = ig.IGRF(t), ig.IGRF(t, kernel=False)  # the compiled kernel when built; the unrolled Python
    r, colat, lon = _random_points(rng, 200)
    br, bt, bp = ppigrf.igrf_gc(r / 1e3, np.degrees(colat), np.degrees(lon), _datetime(t))
    ref = np.stack([br[0], bt[0], bp[0]], axis=1) * 1e-9
    scalar = np.array([model.field_rtp(a, b, c) for a, b, c in zip(r, colat, lon)])
    unrolled = np.array([pure.field_rtp(a, b, c) for a, b, c in zip(r, colat, lon)])
    loop = np.array([model.field_rtp_loop(a, b, c) for a, b, c in zip(r, colat, lon)])
    vector = np.stack(ig.field_rtp_array(r, colat, lon, t), axis=1)
    mag = np.linalg.norm(ref, axis=1)
    for ours in (scalar, unrolled, loop, vector):
        assert np.max(np.abs(ours - ref).max(axis=1) / mag) < 1e-10


@pytest.mark.parametrize("nmax", [1, 2, 3, 7, 10, 13])
def test_unrolled_recursion_equals_the_loop_bit_for_bit(nmax: int) -> None:
    """field_rtp (generated straight-line code) == field_rtp_loop (the reference) exactly, at random
    points from the surface to 40 000 km, colatitudes beyond [0, π], on and near the poles."""
    rng = np.random.default_rng(nmax)
    model = ig.IGRF(ig.decimal_year_to_unix(1965.0 + 4.7 * nmax), nmax=nmax, kernel=False)
    r = rng.uniform(6371.2e3, 4e7, 2000)
    colat = np.concatenate([rng.uniform(-0.5, math.pi + 0.5, 1990), [0.0, math.pi, 1e-10, -1e-10, 0.5 * math.pi]])
    colat = np.concatenate([colat, [math.pi - 1e-12, 1e-9, 2e-9, 1.0, 2.0]])
    lon = rng.uniform(-10.0, 10.0, 2000)
    lon[:3] = (0.0, math.pi, -0.0)
    for a, b, c in zip(r.tolist(), colat.tolist(), lon.tolist()):
        assert model.field_rtp(a, b, c) == model.field_rtp_loop(a, b, c), (a, b, c)
    model.set_time(ig.decimal_year_to_unix(2029.9))  # a new epoch: new coefficients, same code
    assert model.field_rtp(7e6, 1.0, 2.0) == model.field_rtp_loop(7e6, 1.0, 2.0)


def test_unrolled_source_is_one_function_per_degree() -> None:
    assert ig.unrolled_field(13) is ig.unrolled_field(13)
    src = ig.unrolled_source(13)
    # straight-line code: one K_nm product per term beyond the first two of each order
    assert src.startswith("def _field(") and "for " not in src
    assert src.count("ka = ") == 12 + sum(max(0, 12 - m) for m in range(1, 14))


def test_time_interpolation_matches_ppigrf_between_knots() -> None:
    """Linear in time between the 1 January knots (pandas 'time' interpolation in ppigrf)."""
    point = (6778e3, 1.2, 4.0)
    for when in (dt.datetime(1983, 7, 1, 6), dt.datetime(2004, 2, 29, 23, 59), dt.datetime(2027, 11, 3)):
        t = (when - dt.datetime(1970, 1, 1)).total_seconds()
        ours = ig.IGRF(t).field_rtp(*point)
        ref = ppigrf.igrf_gc(point[0] / 1e3, math.degrees(point[1]), math.degrees(point[2]), when)
        ref = np.array([c[0] for c in ref]) * 1e-9
        assert np.max(np.abs(np.array(ours) - ref)) / np.linalg.norm(ref) < 1e-10


def test_coefficients_at_knots_are_the_file_values() -> None:
    model = ig.IGRF(ig.decimal_year_to_unix(1980.0))
    k = model.nm.index((1, 0))
    assert model.g[k] == pytest.approx(-29992.0, rel=1e-12)
    k11 = model.nm.index((1, 1))
    assert model.g[k11] == pytest.approx(-1956.0, rel=1e-12)
    assert model.h[k11] == pytest.approx(5604.0, rel=1e-12)
    assert model.coefficients.years[0] == 1900.0 and model.coefficients.years[-1] == 2030.0
    assert model.coefficients.nmax == 13


@pytest.mark.parametrize("year", [1899.99, 2030.01, 1850.0])
def test_outside_1900_2030_is_an_error(year: float) -> None:
    with pytest.raises(ModelRangeError, match="outside"):
        ig.IGRF(ig.decimal_year_to_unix(year))


def test_invalid_degree_and_radius() -> None:
    with pytest.raises(ModelRangeError):
        ig.IGRF(0.0, nmax=14)
    with pytest.raises(ModelRangeError):
        ig.IGRF(0.0).field_rtp(0.0, 1.0, 1.0)


def test_decimal_year_round_trip() -> None:
    for y in (1900.0, 1980.3, 2000.999, 2024.5, 2029.0):
        assert ig.unix_to_decimal_year(ig.decimal_year_to_unix(y)) == pytest.approx(y, abs=1e-9)
    # ppigrf convention: fraction of 366 days in a leap year
    assert ig.decimal_year_to_unix(1980.5) - ig.year_start_unix(1980) == pytest.approx(183 * 86400.0)


def test_schmidt_functions_match_scipy() -> None:
    """eq 121: P_n^m = sqrt(ε_m (n−m)!/(n+m)!) P_{n,m}, without the Condon–Shortley phase."""
    for colat in (0.3, 1.1, 2.5):
        x = math.cos(colat)
        leg = ig.legendre_schmidt(13, colat)
        for (n, m), (p, dp) in leg.items():
            eps = 1.0 if m == 0 else 2.0
            ref = (-1) ** m * lpmv(m, n, x) * math.sqrt(eps * factorial(n - m) / factorial(n + m))
            assert p == pytest.approx(ref, rel=1e-10, abs=1e-14)
            h = 1e-6
            num = (lpmv(m, n, math.cos(colat + h)) - lpmv(m, n, math.cos(colat - h))) / (2 * h)
            num *= (-1) ** m * math.sqrt(eps * factorial(n - m) / factorial(n + m))
            assert dp == pytest.approx(num, rel=1e-6, abs=1e-8)


def _dipole_vector(model: ig.IGRF) -> np.ndarray:
    k10 = model.nm.index((1, 0))
    k11 = model.nm.index((1, 1))
    return np.array([model.g[k11], model.h[k11], model.g[k10]]) * 1e-9


@given(
    r=st.floats(6.4e6, 4e7),
    lat=st.floats(-1.5, 1.5),
    lon=st.floats(-math.pi, math.pi),
    theta=st.floats(0.0, 2 * math.pi),
)
@settings(max_examples=60, deadline=None)
def test_degree_one_is_the_cartesian_dipole(r: float, lat: float, lon: float, theta: float) -> None:
    """nmax = 1 in ECEF and ECI equals B = a³ [3(g·r̂)r̂ − g]/r³ (V = a³ g·r/r³), g = (g11, h11, g10)."""
    model = ig.IGRF(ig.decimal_year_to_unix(1990.0), nmax=1)
    g = _dipole_vector(model)
    a = ig.IGRF_REFERENCE_RADIUS
    rhat = np.array([math.cos(lat) * math.cos(lon), math.cos(lat) * math.sin(lon), math.sin(lat)])
    ref = a**3 * (3.0 * (g @ rhat) * rhat - g) / r**3
    ecef = np.array(model.field_ecef(r, lat, lon))
    assert np.linalg.norm(ecef - ref) < 1e-11 * np.linalg.norm(ref) + 1e-20
    rot = np.array([[math.cos(theta), -math.sin(theta), 0], [math.sin(theta), math.cos(theta), 0], [0, 0, 1]])
    eci = np.array(model.field_eci(r, lat, lon, theta))
    assert np.linalg.norm(eci - rot @ ref) < 1e-11 * np.linalg.norm(ref) + 1e-20


def test_ned_components_and_frames() -> None:
    model = ig.IGRF(ig.decimal_year_to_unix(1990.3))
    r, lat, lon = 6678e3, 0.3, -1.2
    br, bt, bp = model.field_rtp(r, 0.5 * math.pi - lat, lon)
    n, e, d = model.field_ned(r, lat, lon)
    assert (n, e, d) == (-bt, bp, -br)
    # unit vectors at (lat, lon) = (0, 0): north = +z, east = +y, down = −x
    assert ig.ned_to_ecef((1.0, 0.0, 0.0), 0.0, 0.0) == pytest.approx((0.0, 0.0, 1.0))
    assert ig.ned_to_ecef((0.0, 1.0, 0.0), 0.0, 0.0) == pytest.approx((0.0, 1.0, 0.0))
    assert ig.ned_to_ecef((0.0, 0.0, 1.0), 0.0, 0.0) == pytest.approx((-1.0, 0.0, 0.0))
    # Θ rotates about +Z: Earth-fixed x at Θ = 90° is inertial +Y
    assert ig.ecef_to_eci((1.0, 0.0, 0.0), 0.5 * math.pi) == pytest.approx((0.0, 1.0, 0.0))
    # B_r = B·r̂ in ECI: radial component survives the rotation
    theta = 2.2
    b = np.array(model.field_eci(r, lat, lon, theta))
    alpha = lon + theta
    rhat = np.array([math.cos(lat) * math.cos(alpha), math.cos(lat) * math.sin(alpha), math.sin(lat)])
    assert b @ rhat == pytest.approx(br, rel=1e-12)


def test_field_magnitude_in_leo_is_thesis_range() -> None:
    """§3.1: in LEO the field is 2–6e-5 T."""
    model = ig.IGRF(ig.decimal_year_to_unix(1980.0))
    rng = np.random.default_rng(7)
    for _ in range(200):
        b = np.linalg.norm(model.field_rtp(6678e3, rng.uniform(0.01, math.pi - 0.01), rng.uniform(0, 2 * math.pi)))
        assert 1.5e-5 < b < 6e-5


def test_pole_is_finite_and_continuous() -> None:
    model = ig.IGRF(ig.decimal_year_to_unix(2000.0))
    at_pole = np.array(model.field_rtp(6678e3, 0.0, 0.4))
    near = np.array(model.field_rtp(6678e3, 1e-8, 0.4))
    assert np.all(np.isfinite(at_pole))
    # B_r and the horizontal magnitude are continuous at the pole
    assert at_pole[0] == pytest.approx(near[0], rel=1e-6)
    assert math.hypot(at_pole[1], at_pole[2]) == pytest.approx(math.hypot(near[1], near[2]), rel=1e-6)
    south = np.array(model.field_rtp(6678e3, math.pi, 0.4))
    assert south[0] == pytest.approx(model.field_rtp(6678e3, math.pi - 1e-8, 0.4)[0], rel=1e-6)
    vec = np.stack(ig.field_rtp_array(np.array([6678e3]), np.array([0.0]), np.array([0.4]), model.epoch_unix))
    assert np.allclose(vec[:, 0], at_pole, rtol=1e-9, atol=0.0)

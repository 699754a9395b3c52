"""Neutral atmosphere: thesis eq 103a,b and the gridded NRLMSIS against direct pymsis calls."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from components.models.atmosphere import (
    MSISAtmosphere,
    exospheric_temperature,
    msis_density_direct,
    thesis_density,
)
from components.models.daygrid import GridSpec
from components.models.errors import ModelRangeError

DAY = 640180800 // 86400  # 1990-04-15


def test_thesis_reference_value() -> None:
    """model-notes §9: ρ(300 km, T_ex = 1100 K) = 2.96e-11 kg/m³."""
    assert thesis_density(300e3, 1100.0) == pytest.approx(2.96e-11, rel=2e-3)


def test_thesis_branches() -> None:
    """Each altitude branch of eq 103a, evaluated independently."""
    assert thesis_density(100e3, 1100.0) == pytest.approx(11.0 * math.exp(-100.0 / 6.0), rel=1e-12)
    assert thesis_density(150e3, 1100.0) == pytest.approx(55.0**-3 / 2600.0, rel=1e-12)
    t = 1232.0
    assert thesis_density(500e3, t) == pytest.approx(1.47e-16 * t * (3000 - t) / (1 + 2.9 * 300 / t) ** 10, rel=1e-12)
    # the printed branches nearly join (1.3 % at 118 km, 8 % at 200 km for T_ex = 1100 K)
    assert thesis_density(117.999e3, 1100.0) == pytest.approx(thesis_density(118e3, 1100.0), rel=0.02)
    assert thesis_density(199.999e3, 1100.0) == pytest.approx(thesis_density(200e3, 1100.0), rel=0.1)
    with pytest.raises(ModelRangeError, match="70 km"):
        thesis_density(69e3, 1100.0)


def test_exospheric_temperature() -> None:
    """eq 103b: T_ex = 1100(1 + 0.12 cos HRANG): 1232 K at noon, 968 K at midnight."""
    assert exospheric_temperature(0.0) == pytest.approx(1232.0)
    assert exospheric_temperature(math.pi) == pytest.approx(968.0)


@given(z1=st.floats(70e3, 2000e3), z2=st.floats(70e3, 2000e3), h=st.floats(-math.pi, math.pi))
def test_thesis_density_decreases_with_altitude_above_200_km(z1: float, z2: float, h: float) -> None:
    lo, hi = sorted((max(z1, 200e3), max(z2, 200e3)))
    t = exospheric_temperature(h)
    assert thesis_density(hi, t) <= thesis_density(lo, t)


@pytest.fixture(scope="module")
def msis() -> MSISAtmosphere:
    model = MSISAtmosphere(110.634, ap=4.0, lat_half_width=math.radians(6.0), alt_margin=80e3)
    model.grid.prepare(DAY, 0.0, 300e3)
    return model


def test_msis_grid_matches_direct_pymsis(msis: MSISAtmosphere) -> None:
    """Interpolated NRLMSIS 2.1 vs pymsis.calculate at random off-grid points: max error < 1 % (≈ 0.2 %)."""
    rng = np.random.default_rng(11)
    n = 300
    ut = rng.uniform(0.0, 86400.0, n)
    lon = rng.uniform(-180.0, 180.0, n)
    lat = rng.uniform(-6.0, 6.0, n)
    alt = rng.uniform(230.0, 370.0, n)
    ref = msis_density_direct(DAY * 86400.0 + ut, lon, lat, alt, 110.634, 4.0)
    ours = np.array(
        [
            msis.density(DAY * 86400.0 + u, math.radians(a), math.radians(b), c * 1e3)
            for u, a, b, c in zip(ut, lon, lat, alt)
        ]
    )
    err = np.abs(ours / ref - 1.0)
    assert err.max() < 0.01
    assert np.sqrt(np.mean(err**2)) < 0.003


def test_msis_magnitude_near_thesis_model(msis: MSISAtmosphere) -> None:
    """Sanity: at 300 km NRLMSIS (F10.7 ≈ 111) and eq 103 agree to within a factor 3."""
    rho = msis.density(DAY * 86400.0 + 43200.0, 0.0, 0.0, 300e3)
    assert thesis_density(300e3, 1232.0) / 3 < rho < 3 * thesis_density(300e3, 1232.0)


def test_msis_continuous_across_0_ut_between_days() -> None:
    """ρ at 24:00 UT of DAY (the grid's closing node) equals pymsis at 00:00 UT of DAY + 1 and the next day's 0 h."""
    spec = GridSpec(3600.0, math.radians(30.0), math.radians(5.0), 20e3)
    model = MSISAtmosphere(110.634, ap=4.0, spec=spec, lat_half_width=0.0, alt_margin=20e3)
    t_mid = (DAY + 1) * 86400.0
    lon = np.arange(12) * 30.0
    end = np.array([model.grid.value(DAY, 86400.0, math.radians(a), 0.0, 300e3) for a in lon])
    ref = msis_density_direct(np.full(12, t_mid), lon, 0.0, 300.0, 110.634, 4.0)
    np.testing.assert_allclose(end, ref, rtol=1e-9)
    same = msis_density_direct(np.full(12, DAY * 86400.0), lon, 0.0, 300.0, 110.634, 4.0)
    assert np.max(np.abs(ref / same - 1.0)) > 1e-3  # the 0 UT jump of a grid periodic in UT (≈ 0.2 %)
    assert model.grid.builds == 1
    rng = np.random.default_rng(4)
    pts = [(rng.uniform(-np.pi, np.pi), rng.uniform(-0.08, 0.08), rng.uniform(285e3, 315e3)) for _ in range(20)]
    before = [model.density(t_mid - 1e-3, *p) for p in pts]
    at_end = [model.density(t_mid, *p) for p in pts]
    assert model.grid.builds == 1  # t exactly at the day end: the current day's grid
    after = [model.density(t_mid + 1e-3, *p) for p in pts]
    assert model.grid.builds == 2
    np.testing.assert_allclose(at_end, [model.grid.value(DAY + 1, 0.0, *p) for p in pts], rtol=1e-13)
    np.testing.assert_allclose(before, at_end, rtol=1e-6)
    np.testing.assert_allclose(after, at_end, rtol=1e-6)


def test_msis_range_errors(msis: MSISAtmosphere) -> None:
    with pytest.raises(ModelRangeError, match="altitude"):
        msis.density(DAY * 86400.0, 0.0, 0.0, 1200e3)
    with pytest.raises(ModelRangeError, match="version"):
        MSISAtmosphere(110.0, version="3.0")

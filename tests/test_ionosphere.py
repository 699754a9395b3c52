"""Ionosphere: eq 10e, the FLAG G6 electron temperature, the daily grids and PyIRI interpolation."""

from __future__ import annotations

import math
import os
import subprocess
import sys

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from components.constants import E_CHARGE, K_B, M_E
from components.models import ionosphere as io
from components.models.daygrid import DailyGridModel, DayGrid, GridSpec
from components.models.errors import ModelRangeError
from components.models.ionosphere import (
    PyIRIIonosphere,
    date_of_day,
    electron_temperature_day_night,
    f107_from_sunspot_number,
    pyiri_profiles,
    saturation_current_density,
)

DAY = 640180800 // 86400  # 1990-04-15
F107 = 110.634


# --- eq 10e ----------------------------------------------------------------------------


def test_saturation_current_reference() -> None:
    """J_e∞ = e n sqrt(kT/(2π m_e)): n = 1e11 m^-3, T = 1000 K → 7.869e-4 A/m² (hand-computed)."""
    assert saturation_current_density(1e11, 1000.0) == pytest.approx(7.869e-4, rel=1e-3)


@given(n=st.floats(0.0, 1e14), t=st.floats(100.0, 1e5))
def test_saturation_current_is_a_quarter_of_the_random_flux(n: float, t: float) -> None:
    """J_e∞ = e n v̄/4 with the mean thermal speed v̄ = sqrt(8kT/(π m_e))."""
    vbar = math.sqrt(8.0 * K_B * t / (math.pi * M_E))
    assert saturation_current_density(n, t) == pytest.approx(E_CHARGE * n * vbar / 4.0, rel=1e-12, abs=1e-300)


def test_saturation_current_rejects_bad_input() -> None:
    with pytest.raises(ModelRangeError):
        saturation_current_density(-1.0, 1000.0)
    with pytest.raises(ModelRangeError):
        saturation_current_density(1e11, 0.0)


# --- FLAG G6 electron temperature ---------------------------------------------------------


def test_electron_temperature_limits() -> None:
    assert electron_temperature_day_night(1.0) == pytest.approx(2500.0, rel=1e-6)
    assert electron_temperature_day_night(-1.0) == pytest.approx(1000.0, rel=1e-6)
    assert electron_temperature_day_night(0.0) == pytest.approx(1750.0, rel=1e-12)
    assert electron_temperature_day_night(0.3, 800.0, 3000.0, 0.3, 0.2) == pytest.approx(1900.0, rel=1e-12)
    with pytest.raises(ModelRangeError):
        electron_temperature_day_night(0.0, width=0.0)


@given(c1=st.floats(-1.0, 1.0), c2=st.floats(-1.0, 1.0))
@settings(max_examples=200)
def test_electron_temperature_bounded_monotone_continuous(c1: float, c2: float) -> None:
    """T_night ≤ T_e ≤ T_day, non-decreasing in cos z, Lipschitz with (T_day − T_night)/(2w)."""
    t1 = electron_temperature_day_night(c1)
    t2 = electron_temperature_day_night(c2)
    for t in (t1, t2):
        assert 1000.0 <= t <= 2500.0
    if c1 <= c2:
        assert t1 <= t2
    assert abs(t2 - t1) <= 1500.0 / (2 * 0.1) * abs(c2 - c1) + 1e-9


def test_f107_from_sunspot_number() -> None:
    """FLAG F3: R12 = 60 → F10.7 ≈ 110.6 (PyIRI's R12_2_F107 = 63.75 + 0.728 R + 8.9e-4 R²)."""
    assert f107_from_sunspot_number(60.0) == pytest.approx(110.634, rel=1e-12)
    assert f107_from_sunspot_number(0.0) == pytest.approx(63.75, rel=1e-12)
    from PyIRI.main_library import R12_2_F107

    for r12 in (0.0, 1.0, 37.3, 60.0, 120.0, 155.55, 400.0):  # restated: the same bits as PyIRI's
        assert f107_from_sunspot_number(r12) == float(R12_2_F107(r12))


# --- the daily-grid machinery ------------------------------------------------------------


def _multilinear(ut: float, lon: float, lat: float, alt: float) -> float:
    return 1.0 + 0.3 * ut / 86400.0 + 0.2 * lon + 0.5 * lat + 2e-6 * alt + 1e-7 * lat * alt


def test_day_grid_reproduces_a_multilinear_function() -> None:
    """Quadrilinear interpolation is exact for a function linear in each coordinate (inside one period)."""
    ut = np.arange(4) * 21600.0
    lon = np.arange(4) * (math.pi / 2)
    lat = np.radians([-4.0, -2.0, 0.0, 2.0, 4.0])
    alt = np.array([200e3, 210e3, 220e3])
    values = np.array([[[[_multilinear(u, o, a, h) for h in alt] for a in lat] for o in lon] for u in ut])
    grid = DayGrid.from_values(values, 21600.0, math.pi / 2, lat[0], lat[1] - lat[0], alt[0], 10e3, log=False)
    rng = np.random.default_rng(5)
    for _ in range(200):
        u, o = rng.uniform(0, 3 * 21600.0), rng.uniform(0, 3 * math.pi / 2)
        a, h = rng.uniform(lat[0], lat[-1]), rng.uniform(200e3, 220e3)
        assert grid(u, o, a, h) == pytest.approx(_multilinear(u, o, a, h), rel=1e-12)


def test_day_grid_log_mode_is_exponential_in_altitude_closed_in_ut_periodic_in_longitude() -> None:
    ut = np.arange(97) * 900.0  # closed UT day: 0 … 24 h
    alt = np.arange(20) * 10e3 + 200e3
    scale = 50e3
    values = np.exp(-alt / scale)[None, None, None, :] * (2.0 + ut / 86400.0)[:, None, None, None]
    values = np.broadcast_to(values, (97, 72, 1, 20))
    grid = DayGrid.from_values(values, 900.0, math.radians(5.0), 0.0, math.radians(2.0), 200e3, 10e3, log=True)
    assert grid(0.0, 0.0, 0.0, 237.3e3) == pytest.approx(2.0 * math.exp(-237.3e3 / scale), rel=1e-12)
    # the 24 h node is its own value (not 0 h of the same day): 3 vs 2
    assert grid(86400.0, 1.0, 0.0, 300e3) == pytest.approx(3.0 * math.exp(-300e3 / scale), rel=1e-12)
    # between the last two nodes: geometric (log-linear) blend
    mid = math.sqrt((2.0 + 95 / 96) * 3.0) * math.exp(-300e3 / scale)
    assert grid(86400.0 - 450.0, 1.0, 0.0, 300e3) == pytest.approx(mid, rel=1e-12)
    # longitude 2π ≡ 0
    assert grid(1000.0, -math.pi, 0.0, 300e3) == pytest.approx(grid(1000.0, math.pi, 0.0, 300e3), rel=1e-12)
    for ut_bad in (-1.0, 86401.0):
        with pytest.raises(ModelRangeError, match="UT"):
            grid(ut_bad, 0.0, 0.0, 300e3)
    with pytest.raises(ModelRangeError):
        DayGrid.from_values(-values, 900.0, 0.1, 0.0, 0.1, 0.0, 1.0, log=True)


def test_grid_model_widens_band_without_changing_node_values() -> None:
    calls: list[tuple[int, int, int, int]] = []

    def builder(day, ut, lon, lat, alt):
        calls.append((day, ut.size, lon.size, alt.size))
        u, lo, la, h = _points_grid(ut, lon, lat, alt)
        return np.exp(1e-5 * u + np.sin(lo) + la - h / 60e3) * (1 + day % 3)

    spec = GridSpec(3600.0, math.radians(30.0), math.radians(5.0), 20e3)
    model = DailyGridModel("toy", builder, spec, math.radians(4.0), 50e3, (60e3, 2000e3))
    v0 = model.value(DAY, 3600.0, math.radians(30.0), math.radians(5.0), 300e3)  # a node
    # without a track, the whole band: lat −10…10° (5 nodes) × 12 lon nodes, alt 240…360 km
    # (20 km steps); UT 0…23 h of the day in one call, then 0 h of the next date
    assert calls == [(DAY, 24, 60, 7), (DAY + 1, 1, 60, 7)]
    assert model.band() == pytest.approx((-math.radians(10), math.radians(10), 240e3, 360e3))
    model.value(DAY, 100.0, 0.1, 0.0, 330e3)
    assert model.builds == 1 and len(calls) == 2  # inside the band: no rebuild
    model.value(DAY, 100.0, 0.1, math.radians(23.0), 420e3)  # outside in lat and alt: widened
    assert model.builds == 2 and model.band()[1] >= math.radians(23.0) and model.band()[3] >= 420e3
    assert model.value(DAY, 3600.0, math.radians(30.0), math.radians(5.0), 300e3) == v0
    model.value(DAY + 1, 100.0, 0.1, 0.0, 330e3)  # a new day: its own grid
    assert calls[-2][0] == DAY + 1 and calls[-1][:2] == (DAY + 2, 1)
    assert model.builds == 3 and model.builder_calls == 6
    with pytest.raises(ModelRangeError, match="altitude"):
        model.value(DAY, 0.0, 0.0, 0.0, 50e3)
    with pytest.raises(ModelRangeError, match="must divide"):
        DailyGridModel("bad", builder, GridSpec(700.0), 0.1, 50e3, (0.0, 1e6))


def _points_grid(ut, lon, lat, alt):
    """UT, lon, lat, alt broadcast to a builder's output shape (n_ut, n_points, n_alt)."""
    return ut[:, None, None], lon[None, :, None], lat[None, :, None], alt[None, None, :]


def _absolute(day, ut, lon, lat, alt):
    """Toy model linear in absolute time (not periodic in UT): 1 + t/day since DAY, plus lat/alt terms."""
    u, lo, la, h = _points_grid(ut, lon, lat, alt)
    return 1.0 + (day - DAY) + u / 86400.0 + 0.0 * lo + 0.5 * la + 1e-6 * h


def test_day_grid_closes_on_the_next_date_and_day_end_uses_the_current_day() -> None:
    """The 24 h node is 00:00 UT of the next date; t at the day end needs no new grid; continuous at 0 UT."""
    calls: list[int] = []

    def builder(day, ut, lon, lat, alt):
        calls.append(day)
        return _absolute(day, ut, lon, lat, alt)

    spec = GridSpec(3600.0, math.radians(30.0), math.radians(5.0), 20e3)
    model = DailyGridModel("toy", builder, spec, 0.0, 40e3, (60e3, 2000e3), log=False)
    t0 = DAY * 86400.0

    def exact(t: float) -> float:
        return 1.0 + (t - t0) / 86400.0 + 0.5 * 0.01 + 1e-6 * 300e3

    # a run from 00:00 UT of DAY builds DAY's grid (not DAY − 1's)
    assert model.value_at(t0, 0.3, 0.01, 300e3) == pytest.approx(exact(t0), rel=1e-13)
    assert model.builds == 1 and calls == [DAY, DAY + 1]
    # … and reaches 24:00 UT on the same grid: the true value there (not 0 h of DAY again)
    # (± 1e-7 s: Unix-time rounding, 1 ulp here ≈ 1.2e-7 s, counts as the boundary)
    for t in (t0 + 86399.0, t0 + 86400.0, t0 + 86400.0 - 1e-7, t0 + 86400.0 + 1e-7):
        assert model.value_at(t, 0.3, 0.01, 300e3) == pytest.approx(exact(t), rel=1e-11)
    assert model.builds == 1
    at_end = model.value_at(t0 + 86400.0, 0.3, 0.01, 300e3)
    # strictly beyond the end: the next day's grid, continuous with the end node of DAY
    after = model.value_at(t0 + 86400.0 + 1e-3, 0.3, 0.01, 300e3)
    assert model.builds == 2 and calls == [DAY, DAY + 1, DAY + 1, DAY + 2]
    assert after == pytest.approx(exact(t0 + 86400.0 + 1e-3), rel=1e-13)
    assert model.value(DAY + 1, 0.0, 0.3, 0.01, 300e3) == at_end  # 0 h of DAY + 1 ≡ 24 h of DAY
    # with both days cached, the boundary still gives the same value
    assert model.value_at(t0 + 86400.0, 0.3, 0.01, 300e3) == at_end
    assert model.builds == 2


# --- PyIRI ---------------------------------------------------------------------------------


def test_pyiri_rejects_24_hours() -> None:
    with pytest.raises(ModelRangeError, match="UT"):
        pyiri_profiles(date_of_day(DAY), [24.0], [0.0], [0.0], [300.0], F107)


@pytest.fixture(scope="module")
def iono() -> PyIRIIonosphere:
    model = PyIRIIonosphere(F107, lat_half_width=math.radians(4.0), alt_margin=80e3)
    model.grid.prepare(DAY, 0.0, 300e3)
    return model


def test_pyiri_grid_matches_direct_calls(iono: PyIRIIonosphere) -> None:
    """Interpolated n_e vs PyIRI at random off-grid points (default grid 15 min × 5° × 2° × 10 km).

    Achieved: rms ≈ 1 %, 95th percentile ≈ 2 %, max ≈ 6 % (where PyIRI's profile has a slope
    discontinuity: the F1/F2 junction, 230–290 km by day); at and above 300 km max ≈ 2.4 %.
    """
    rng = np.random.default_rng(2024)
    ut = rng.uniform(0.0, 86400.0, 8)
    lon = rng.uniform(-180.0, 180.0, 40)
    lat = rng.uniform(-4.0, 4.0, 40)
    alt = np.array([231.0, 264.0, 287.5, 303.3, 336.0, 371.0])
    ref = pyiri_profiles(date_of_day(DAY), ut / 3600.0, lon, lat, alt, F107)  # (ut, alt, point)
    ours = np.array(
        [
            [
                [
                    iono.electron_density(DAY * 86400.0 + u, math.radians(a), math.radians(b), h * 1e3)
                    for a, b in zip(lon, lat)
                ]
                for h in alt
            ]
            for u in ut
        ]
    )
    err = np.abs(ours / ref - 1.0)
    assert np.sqrt(np.mean(err**2)) < 0.02
    assert np.percentile(err, 95) < 0.04
    assert err.max() < 0.08
    assert err[:, 3:, :].max() < 0.04  # 303 … 371 km


def test_pyiri_values_are_physical(iono: PyIRIIonosphere) -> None:
    """§3.2: F-region n_e at 300 km between 1e10 and 1e13 m^-3; more by day than before dawn."""
    t0 = DAY * 86400.0
    values = [iono.electron_density(t0 + 600.0 * k, 0.0, 0.0, 300e3) for k in range(144)]
    assert 1e10 < min(values) and max(values) < 1e13
    noon = iono.electron_density(t0 + 14 * 3600.0, 0.0, 0.0, 300e3)
    predawn = iono.electron_density(t0 + 5 * 3600.0, 0.0, 0.0, 300e3)
    assert noon > 1.5 * predawn


def test_pyiri_rejects_altitude_outside_model(iono: PyIRIIonosphere) -> None:
    with pytest.raises(ModelRangeError, match="altitude"):
        iono.electron_density(DAY * 86400.0, 0.0, 0.0, 40e3)


def test_pyiri_continuous_across_0_ut_between_days() -> None:
    """n_e at 24:00 UT of DAY (its grid's closing node) equals 0 UT of DAY + 1 and PyIRI on that date.

    The previous periodic grid used 0 UT of DAY itself there, off by the day-to-day change of
    PyIRI's monthly-mean weights (0.2–1.1 % at these nodes, up to 2.2 % elsewhere in the
    band); now n_e is continuous.
    """
    spec = GridSpec(3600.0, math.radians(30.0), math.radians(5.0), 20e3)
    model = PyIRIIonosphere(F107, spec=spec, lat_half_width=0.0, alt_margin=20e3)
    t_mid = (DAY + 1) * 86400.0
    lon = np.radians(np.arange(12) * 30.0)
    # at the nodes: the true value of the next date, not 0 UT of the same date
    end = np.array([model.grid.value(DAY, 86400.0, a, 0.0, 300e3) for a in lon])
    assert model.grid.builds == 1 and model.grid.builder_calls == 2
    nxt = pyiri_profiles(date_of_day(DAY + 1), [0.0], np.degrees(lon), np.zeros(12), [300.0], F107)[0, 0]
    same = pyiri_profiles(date_of_day(DAY), [0.0], np.degrees(lon), np.zeros(12), [300.0], F107)[0, 0]
    np.testing.assert_allclose(end, nxt, rtol=1e-12)
    assert np.max(np.abs(nxt / same - 1.0)) > 3e-3  # the 0 UT jump of a grid periodic in UT
    # off the nodes: value at 24 h of DAY == value at 0 h of DAY + 1 (to rounding), continuous across 0 UT
    rng = np.random.default_rng(3)
    pts = [(rng.uniform(-np.pi, np.pi), rng.uniform(-0.08, 0.08), rng.uniform(285e3, 315e3)) for _ in range(20)]
    before = [model.electron_density(t_mid - 1e-3, *p) for p in pts]
    at_end = [model.electron_density(t_mid, *p) for p in pts]
    assert model.grid.builds == 1  # t exactly at the day end: the current day's grid
    after = [model.electron_density(t_mid + 1e-3, *p) for p in pts]
    assert model.grid.builds == 2
    start = [model.grid.value(DAY + 1, 0.0, *p) for p in pts]
    np.testing.assert_allclose(at_end, start, rtol=1e-13)
    np.testing.assert_allclose(before, at_end, rtol=1e-6)
    np.testing.assert_allclose(after, at_end, rtol=1e-6)


@pytest.mark.slow
def test_pyiri_sh_library_grid_matches_direct_calls() -> None:
    """The spherical-harmonic PyIRI engine through the same grid (≈ 10× slower to build)."""
    model = PyIRIIonosphere(F107, library="sh", fof2_coefficients="ursi", lat_half_width=0.0, alt_margin=30e3)
    rng = np.random.default_rng(9)
    ut = rng.uniform(0.0, 86400.0, 4)
    lon = rng.uniform(-180.0, 180.0, 10)
    lat = rng.uniform(-2.0, 2.0, 10)
    alt = np.array([305.0, 322.0])
    ref = pyiri_profiles(date_of_day(DAY), ut / 3600.0, lon, lat, alt, F107, library="sh", fof2_coefficients="ursi")
    ours = np.array(
        [
            [
                [
                    model.electron_density(DAY * 86400.0 + u, math.radians(a), math.radians(b), h * 1e3)
                    for a, b in zip(lon, lat)
                ]
                for h in alt
            ]
            for u in ut
        ]
    )
    err = np.abs(ours / ref - 1.0)
    assert err.max() < 0.10  # achieved ≈ 6.5 %
    assert np.sqrt(np.mean(err**2)) < 0.03


def test_the_igrf_epoch_interpolation_stand_in_is_scipys_interp1d_bit_for_bit() -> None:
    """PyIRI's IGRF coefficients of a date, ``interp1d(epochs, coefficients, fill_value=
    "extrapolate")(year)``: the stand-in (no scipy.interpolate import) against scipy's own, at the
    epochs, between them, before the first and after the last (extrapolated), on PyIRI's file."""
    from scipy.interpolate import interp1d  # here, not at collection: the other tests run without it

    ml = io.pyiri_main_library()
    assert isinstance(ml.igrf.interpolate, io._Interpolate)  # noqa: SLF001
    with open(os.path.join(ml.PyIRI.coeff_dir, "IGRF", "IGRF13.shc")) as f:
        coeffs = np.genfromtxt(f, delimiter="", skip_header=5)[:, 2:]
    epochs = np.arange(1900, 2025 + 5, 5)
    rng = np.random.default_rng(2)
    years = [*epochs.tolist(), 1899.5, 2031.25, 1900.0 + 1e-9, *rng.uniform(1890.0, 2040.0, 300).tolist()]
    for year in years:
        ours = ml.igrf.interpolate.interp1d(epochs, coeffs, fill_value="extrapolate")(year)
        theirs = interp1d(epochs, coeffs, fill_value="extrapolate")(year)
        assert ours.shape == theirs.shape and ours.dtype == theirs.dtype
        assert ours.tobytes() == theirs.tobytes(), year
    # any other use is scipy's own
    other = ml.igrf.interpolate.interp1d(epochs, coeffs, kind="nearest")(1963.0)
    assert other.tobytes() == interp1d(epochs, coeffs, kind="nearest")(1963.0).tobytes()
    vector = ml.igrf.interpolate.interp1d(epochs, coeffs, fill_value="extrapolate")(np.array([1950.0, 2030.0]))
    assert vector.tobytes() == interp1d(epochs, coeffs, fill_value="extrapolate")(np.array([1950.0, 2030.0])).tobytes()


def test_pyiri_is_imported_without_scipy_interpolate() -> None:
    """A process that builds grid nodes imports PyIRI without scipy.interpolate (≈ 0.33 s), and
    the rest of the process still gets the real module when it asks for it."""
    code = (
        "import sys; from components.models import ionosphere as io; io.pyiri_main_library();"
        "print('scipy.interpolate' in sys.modules);"
        "from scipy import interpolate; print(type(interpolate).__name__, hasattr(interpolate, 'CubicSpline'))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True,
                         cwd=os.path.dirname(os.path.dirname(os.path.abspath(__file__))))  # fmt: skip
    assert out.stdout.split() == ["False", "module", "True"]


def _bits_equal(a: np.ndarray, b: np.ndarray) -> bool:
    a, b = np.asarray(a), np.asarray(b)
    return a.shape == b.shape and a.dtype == b.dtype and a.tobytes() == b.tobytes()


def test_the_geographic_functions_are_pyiris_bit_for_bit(monkeypatch) -> None:
    """edtsim's ``set_global_functions`` (each factor computed once, per distinct latitude and
    longitude) and its memoised ``set_gl_G`` against PyIRI's own functions: every map of PyIRI's
    table, random points (any longitude, latitude, modip; signed zeros) and lattice points
    (repeated latitudes and longitudes), 1 to 6552 points, cold and warm memo."""
    ml = io.pyiri_main_library()
    original = io.PYIRI_ORIGINALS
    coef = ml.highest_power_of_extension()
    rng = np.random.default_rng(4)
    for n in (1, 2, 5, 91, 6552):
        lon, lat, modip = rng.uniform(-180.0, 360.0, n), rng.uniform(-90.0, 90.0, n), rng.uniform(-90.0, 90.0, n)
        half = n // 2
        lon[:half], lat[:half] = np.round(lon[:half] / 5.0) * 5.0, np.round(lat[:half] / 2.0) * 2.0
        lon[:3:2], lat[1:3] = -0.0, -0.0
        for name in coef["QM"]:
            q, nk = coef["QM"][name], coef["nk"][name]
            assert _bits_equal(ml.set_global_functions(q, nk, lon, lat, modip),
                               original["set_global_functions"](q, nk, lon, lat, modip)), (n, name)  # fmt: skip
        with monkeypatch.context() as m:  # PyIRI's set_gl_G on PyIRI's set_global_functions
            m.setattr(ml, "set_global_functions", original["set_global_functions"])
            reference = original["set_gl_G"](lon, lat, modip)
        io.clear_pyiri_memo()
        for _ in ("cold", "warm"):
            for ours, theirs in zip(ml.set_gl_G(lon, lat, modip), reference, strict=True):
                assert _bits_equal(ours, theirs), n


def test_the_per_point_memos_return_pyiris_values_in_any_order() -> None:
    """The inclination and geographic-function memos: a call whose points are partly new, repeated
    and in another order than they were stored gets PyIRI's values for its points, bit for bit."""
    ml = io.pyiri_main_library()
    original = io.PYIRI_ORIGINALS
    rng = np.random.default_rng(8)
    lon, lat = rng.uniform(0.0, 360.0, 40), rng.uniform(-89.0, 89.0, 40)
    io.clear_pyiri_memo()
    coeff_dir = ml.PyIRI.coeff_dir
    ml.igrf.inclination(coeff_dir, 2026.04, lon[:25], lat[:25], 300.0, only_inc=True)
    pick = rng.permutation(np.concatenate([np.arange(40), np.arange(10)]))
    ours = ml.igrf.inclination(coeff_dir, 2026.04, lon[pick], lat[pick], 300.0, only_inc=True)
    assert _bits_equal(ours, original["inclination"](coeff_dir, 2026.04, lon[pick], lat[pick], 300.0, True))
    assert len(io._POINT_MEMO[("inclination", coeff_dir, 2026.04, 300.0)]) == 40  # noqa: SLF001


def test_a_per_point_table_filled_from_several_threads_gives_each_point_its_value() -> None:
    """Threads that look up and add overlapping points of one memo table at once each get the
    value of their own points (a lookup reads one consistent state; a point added twice is held once)."""
    import threading

    table_context = ("test-square",)
    io._POINT_MEMO.pop(table_context, None)  # noqa: SLF001
    rng = np.random.default_rng(9)
    points = rng.normal(size=(400, 2))
    errors = []

    def picks(seed: int) -> list[np.ndarray]:
        r = np.random.default_rng(seed)
        return [r.choice(400, 37) for _ in range(40)]

    def worker(seed: int) -> None:
        for pick in picks(seed):
            coordinates = points[pick]
            values = io._per_point(table_context, coordinates, lambda new, c=coordinates: c[new] ** 2)  # noqa: SLF001
            if not np.array_equal(values, coordinates**2):
                errors.append(seed)

    threads = [threading.Thread(target=worker, args=(seed,)) for seed in range(6)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert not errors
    looked_up = np.unique(np.concatenate([p for seed in range(6) for p in picks(seed)]))
    assert len(io._POINT_MEMO.pop(table_context)) == looked_up.size  # noqa: SLF001 - each point held once

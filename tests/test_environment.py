"""The environment component: declarations, outputs against the models and references, errors, speed."""

from __future__ import annotations

import calendar
import datetime as dt
import math

import numpy as np
import pytest
from envtools import DEG, EPOCH, OMEGA, empty_grid_cache, orbit_inputs  # noqa: F401 (autouse fixture)
from hypothesis import given
from hypothesis import strategies as st

from components.constants import R_EARTH
from components.contract import NS_PER_S, Causality, Kind, ParameterError, StepError
from components.environment import Environment
from components.models import geodesy
from components.models.atmosphere import msis_density_direct, thesis_density
from components.models.igrf import IGRF, decimal_year_to_unix
from components.models.ionosphere import date_of_day, pyiri_profiles, saturation_current_density

DAY = int(EPOCH // 86400)
R300 = R_EARTH + 300e3


def _const_env(**kw) -> Environment:
    params = {"epoch_unix": EPOCH, "ionosphere_model": "constant", "n_e_constant": 2e11, "t_e_constant": 1200.0, **kw}
    return Environment(**params)


# --- declarations -------------------------------------------------------------------------


def test_declared_signals_follow_the_design() -> None:
    """docs/design.md "Required signals per component" and the cross-component table."""
    outs = Environment.output_signals()
    expected_units = {
        "b_eci": "T",
        "b_magnitude": "T",
        "n_e": "m-3",
        "t_e": "K",
        "j_e_sat": "A/m2",
        "rho_atm": "kg/m3",
        "sun_eci": "1",
        "solar_declination": "rad",
        "hour_angle": "rad",
        "local_solar_time": "h",
        "cos_zenith": "1",
        "in_eclipse": "",
        "earth_view_factor": "1",
        "f107": "sfu",
    }
    for name, unit in expected_units.items():
        assert outs[name].unit == unit, name
    assert outs["b_eci"].frame == "eci" and outs["sun_eci"].frame == "eci"
    assert outs["in_eclipse"].kind is Kind.BOOLEAN
    sources = {s.name: s.source for s in Environment.input_signals().values()}
    assert sources == {
        "r_eci": "orbit.r_eci",
        "v_eci": "orbit.v_eci",
        "latitude": "orbit.latitude",
        "longitude": "orbit.longitude",
        "altitude": "orbit.altitude",
        "earth_rotation_angle": "orbit.earth_rotation_angle",
    }
    pars = Environment.parameters()
    for name in ("epoch_unix", "sunspot_number", "atmosphere_model", "ionosphere_model", "band_latitude"):
        assert pars[name].causality is Causality.PARAMETER
    assert set(pars["atmosphere_model"].choices) == {"thesis", "msis"}
    assert set(pars["ionosphere_model"].choices) == {"pyiri", "constant"}
    assert pars["igrf_epoch"].flag == "F1" and pars["t_e_night"].flag == "G6"
    assert pars["declination_model"].flag == "T5"
    for sig in Environment.SIGNALS:
        assert sig.description and (sig.unit is not None)
        if sig.causality is Causality.PARAMETER and sig.kind in (Kind.REAL, Kind.INTEGER):
            assert sig.min is not None and sig.max is not None, sig.name


# --- outputs at fixed conditions ----------------------------------------------------------


def test_noon_point_constant_ionosphere() -> None:
    env = _const_env()
    env.set_inputs(orbit_inputs(0.0, 0.0, 0.0))
    env.initialize(0)
    o = env.get_outputs()
    decl = 11.75 * DEG  # April (model-notes §0)
    assert o["solar_declination"] == pytest.approx(decl, rel=1e-12)
    assert o["sun_eci"] == pytest.approx((math.cos(decl), 0.0, math.sin(decl)), rel=1e-12)
    assert o["hour_angle"] == 0.0 and o["local_solar_time"] == 12.0
    assert o["cos_zenith"] == pytest.approx(math.cos(decl), rel=1e-12)
    assert o["in_eclipse"] is False
    assert o["earth_view_factor"] == pytest.approx(0.3141, abs=5e-5)
    assert o["exospheric_temperature"] == pytest.approx(1232.0)
    assert o["rho_atm"] == pytest.approx(thesis_density(300e3, 1232.0), rel=1e-12)
    assert (o["n_e"], o["t_e"]) == (2e11, 1200.0)
    assert o["j_e_sat"] == pytest.approx(saturation_current_density(2e11, 1200.0), rel=1e-12)
    assert o["f107"] == pytest.approx(110.634, rel=1e-9)
    assert 2e-5 < o["b_magnitude"] < 6e-5


def test_midnight_point_is_in_shadow() -> None:
    env = _const_env()
    env.set_inputs(orbit_inputs(0.0, math.pi, 0.0))
    env.initialize(0)
    o = env.get_outputs()
    assert o["in_eclipse"] is True
    assert o["local_solar_time"] == pytest.approx(0.0, abs=1e-12)
    assert o["cos_zenith"] < 0.0
    assert o["rho_atm"] == pytest.approx(thesis_density(300e3, 968.0), rel=1e-12)


@given(lat=st.floats(-1.4, 1.4), alpha=st.floats(-math.pi, math.pi), theta=st.floats(0.0, 2 * math.pi))
def test_field_frames_are_consistent(lat: float, alpha: float, theta: float) -> None:
    """B·r̂ = −B_down, B·ê = B_east in ECI (FLAG F2), |b_eci| = b_magnitude."""
    env = _const_env()
    inputs = orbit_inputs(lat, alpha, theta)
    env.set_inputs(inputs)
    env.initialize(0)
    o = env.get_outputs()
    b = np.array(o["b_eci"])
    r = np.array(inputs["r_eci"])
    rhat = r / np.linalg.norm(r)
    east = np.array([-math.sin(alpha), math.cos(alpha), 0.0])
    assert b @ rhat == pytest.approx(-o["b_down"], rel=1e-9, abs=1e-15)
    assert b @ east == pytest.approx(o["b_east"], rel=1e-9, abs=1e-15)
    assert np.linalg.norm(b) == pytest.approx(o["b_magnitude"], rel=1e-12)


def test_field_against_ppigrf_with_earth_rotation() -> None:
    """b at (r, lat, lon) equals ppigrf at 12:00 UT of the day (≤ 1e-10) and at the exact time (≤ 2e-5)."""
    ppigrf = pytest.importorskip("ppigrf")
    env = _const_env()
    t_ns = 5 * 3600 * NS_PER_S  # 17:00 UT
    theta = OMEGA * 5 * 3600.0
    lat, alpha = 0.2, 1.0
    inputs = orbit_inputs(lat, alpha, theta)
    env.set_inputs(inputs)
    env.initialize(t_ns)
    o = env.get_outputs()
    lon = inputs["longitude"]
    for when, tol in ((dt.datetime(1990, 4, 15, 12), 1e-10), (dt.datetime(1990, 4, 15, 17), 2e-5)):
        br, bt, bp = (
            c[0] * 1e-9 for c in ppigrf.igrf_gc(R300 / 1e3, 90.0 - math.degrees(lat), math.degrees(lon), when)
        )
        ref = np.array([-bt, bp, -br])
        ours = np.array([o["b_north"], o["b_east"], o["b_down"]])
        assert np.max(np.abs(ours - ref)) < tol * np.linalg.norm(ref)


def test_igrf_epoch_override_and_degree() -> None:
    """FLAG F1: fixed coefficient epoch and truncation degree."""
    inputs = orbit_inputs(0.1, 0.5, 0.0)
    e80 = _const_env(igrf_epoch=1980.0)
    e80.set_inputs(inputs)
    e80.initialize(0)
    ref = IGRF(decimal_year_to_unix(1980.0)).field_ned(R300, 0.1, inputs["longitude"])
    assert (e80.outputs["b_north"], e80.outputs["b_east"], e80.outputs["b_down"]) == pytest.approx(ref, rel=1e-12)
    # DGRF-1980 is published to degree 10 (degrees 11–13 are zero in the file before 2000)
    e10 = _const_env(igrf_epoch=1980.0, igrf_degree=10)
    e10.set_inputs(inputs)
    e10.initialize(0)
    assert e10.outputs["b_magnitude"] == e80.outputs["b_magnitude"]
    e6 = _const_env(igrf_epoch=1980.0, igrf_degree=6)
    e6.set_inputs(inputs)
    e6.initialize(0)
    assert e6.outputs["b_magnitude"] != e80.outputs["b_magnitude"]
    assert e6.outputs["b_magnitude"] == pytest.approx(e80.outputs["b_magnitude"], rel=2e-2)


def test_igrf_coefficients_follow_the_ut_day() -> None:
    env = _const_env()
    env.set_inputs(orbit_inputs(0.0, 0.0, 0.0))
    env.initialize(0)
    assert env._igrf.epoch_unix == DAY * 86400.0 + 43200.0
    env.set_inputs(orbit_inputs(0.0, 0.0, OMEGA * 13 * 3600.0))
    env.step(12 * 3600 * NS_PER_S, 3600 * NS_PER_S)  # ends at 01:00 UT of the next day
    assert env._igrf.epoch_unix == (DAY + 1) * 86400.0 + 43200.0


def test_astronomical_declination_option() -> None:
    epoch = float(calendar.timegm((2024, 6, 20, 20, 51, 0)))
    env = _const_env(epoch_unix=epoch, declination_model="astronomical")
    env.set_inputs(orbit_inputs(0.0, 0.0, 0.0))
    env.initialize(0)
    assert math.degrees(env.outputs["solar_declination"]) == pytest.approx(23.44, abs=0.02)
    thesis = _const_env(epoch_unix=epoch)
    assert math.degrees(thesis.declination) == pytest.approx(23.5, abs=1e-12)  # June


def test_msis_atmosphere_in_the_component() -> None:
    env = _const_env(atmosphere_model="msis", band_latitude=2 * DEG, grid_altitude_margin=50e3)
    lat, alpha, theta = 0.01, 0.7, 0.0
    inputs = orbit_inputs(lat, alpha, theta)
    env.set_inputs(inputs)
    env.initialize(0)
    lat_gd, h_gd = geodesy.geocentric_to_geodetic(lat, R300)
    ref = msis_density_direct(EPOCH, math.degrees(inputs["longitude"]), math.degrees(lat_gd), h_gd / 1e3, 110.634)
    assert env.outputs["rho_atm"] == pytest.approx(float(ref[0]), rel=0.01)


# --- PyIRI in the loop --------------------------------------------------------------------


@pytest.fixture(scope="module")
def pyiri_env() -> Environment:
    env = Environment(epoch_unix=EPOCH, band_latitude=2 * DEG, grid_altitude_margin=60e3)
    env.set_inputs(orbit_inputs(0.0, 0.0, 0.0))
    env.initialize(0)
    return env


def _orbitorbit_inputs(t: float, inc: float = 1.0 * DEG) -> dict:
    """Circular 300 km orbit from +X at t = 0, inclination inc; Θ = ω_E t (Θ0 = 0 at the 12:00 UT epoch)."""
    n = math.sqrt(3.986004e14 / R300**3)
    u = n * t
    x, y, z = R300 * math.cos(u), R300 * math.sin(u) * math.cos(inc), R300 * math.sin(u) * math.sin(inc)
    v = n * R300
    v_eci = (-v * math.sin(u), v * math.cos(u) * math.cos(inc), v * math.cos(u) * math.sin(inc))
    return {**orbit_inputs(math.asin(z / R300), math.atan2(y, x), OMEGA * t), "v_eci": v_eci}


def test_pyiri_density_in_the_component(pyiri_env: Environment) -> None:
    """n_e equals a direct PyIRI call at the geodetic coordinates to the grid accuracy (< 8 %)."""
    env = pyiri_env
    t = 1234.0
    inputs = _orbitorbit_inputs(t)
    env.set_inputs(inputs)
    env.step(0, int(t * NS_PER_S))
    lat_gd, h_gd = geodesy.geocentric_to_geodetic(inputs["latitude"], R300)
    ut_h = (EPOCH + t - DAY * 86400.0) / 3600.0
    ref = pyiri_profiles(
        date_of_day(DAY), [ut_h], [math.degrees(inputs["longitude"])], [math.degrees(lat_gd)], [h_gd / 1e3], 110.634
    )[0, 0, 0]
    o = env.get_outputs()
    assert o["n_e"] == pytest.approx(ref, rel=0.08)
    assert o["j_e_sat"] == pytest.approx(saturation_current_density(o["n_e"], o["t_e"]), rel=1e-12)
    assert 1000.0 <= o["t_e"] <= 2500.0


def test_day_night_electron_temperature_along_an_orbit(pyiri_env: Environment) -> None:
    env = pyiri_env
    day, night = [], []
    for k in range(60):
        t = 90.0 * k
        env.set_inputs(_orbitorbit_inputs(t))
        env.step(0, int(t * NS_PER_S) + 1)
        o = env.get_outputs()
        if o["cos_zenith"] > 0.3:
            day.append(o["t_e"])
        elif o["cos_zenith"] < -0.3:
            night.append(o["t_e"])
    assert day and night
    bound = 1500.0 * 0.5 * (1.0 - math.tanh(3.0))  # distance from T_day/T_night at |cos z| = 0.3, w = 0.1
    assert min(day) >= 2500.0 - bound and max(night) <= 1000.0 + bound


def test_state_round_trip(pyiri_env: Environment) -> None:
    env = pyiri_env
    env.set_inputs(_orbitorbit_inputs(500.0))
    env.step(400 * NS_PER_S, 100 * NS_PER_S)
    state = env.get_state()
    first = env.get_outputs()
    env.set_inputs(_orbitorbit_inputs(3000.0))
    env.step(2990 * NS_PER_S, 10 * NS_PER_S)
    env.set_state(state)
    assert env.get_outputs() == first
    env.set_inputs(_orbitorbit_inputs(500.0))
    env.step(400 * NS_PER_S, 100 * NS_PER_S)
    assert env.get_outputs() == first


def test_new_day_and_leaving_the_band_rebuild_grids() -> None:
    coarse = {"grid_ut_step": 3600.0, "grid_longitude_step": 10 * DEG, "grid_latitude_step": 5 * DEG}
    env = Environment(epoch_unix=EPOCH, band_latitude=1 * DEG, grid_altitude_margin=40e3, **coarse)
    env.set_inputs(orbit_inputs(0.0, 0.0, 0.0))
    env.initialize(0)
    grid = env.grid_models()["ionosphere"]
    assert grid.builds == 1
    # 10° latitude: outside the ±(1° + one step) band → widened, rebuilt, not extrapolated
    inputs = orbit_inputs(10 * DEG, 0.3, OMEGA * 600.0)
    env.set_inputs(inputs)
    env.step(0, 600 * NS_PER_S)
    assert grid.builds == 2 and grid.band()[1] >= 10 * DEG
    lat_gd, h_gd = geodesy.geocentric_to_geodetic(10 * DEG, R300)
    ut_h = (EPOCH + 600.0 - DAY * 86400.0) / 3600.0
    ref = pyiri_profiles(
        date_of_day(DAY), [ut_h], [math.degrees(inputs["longitude"])], [math.degrees(lat_gd)], [h_gd / 1e3], 110.634
    )[0, 0, 0]
    assert env.outputs["n_e"] == pytest.approx(ref, rel=0.15)  # coarse grid
    # next UT day (12 h + 1 s later): the next day's grid
    env.set_inputs(orbit_inputs(0.0, 0.0, OMEGA * 43201.0))
    env.step(600 * NS_PER_S, (43201 - 600) * NS_PER_S)
    assert grid.builds == 3
    assert DAY + 1 in grid._grids


def test_one_day_run_from_midnight_builds_each_grid_once() -> None:
    """A run 00:00 → 24:00 UT (the last sample exactly at t = 86400 s) builds one PyIRI and one MSIS grid.

    The sample at 24:00 UT uses the day's closing node (00:00 UT of the next date); the next
    day's grid is built only strictly after it, and its 0 h value is the same.
    """
    coarse = {"grid_ut_step": 3600.0, "grid_longitude_step": 30 * DEG, "grid_latitude_step": 5 * DEG}
    env = Environment(
        epoch_unix=EPOCH - 43200.0,  # 1990-04-15T00:00Z
        atmosphere_model="msis",
        band_latitude=0.0,
        grid_altitude_margin=20e3,
        **coarse,
    )
    grids = env.grid_models()
    env.set_inputs(orbit_inputs(0.0, 0.0, 0.0))
    env.initialize(0)
    for g in grids.values():
        assert g.builds == 1 and DAY in g._grids
    step_s = 10800
    for k in range(8):  # 03:00, 06:00, …, 24:00 UT
        inputs = orbit_inputs(0.01, 0.4 * k, OMEGA * step_s * (k + 1))
        env.set_inputs(inputs)
        env.step(k * step_s * NS_PER_S, step_s * NS_PER_S)
    assert [g.builds for g in grids.values()] == [1, 1]
    n_e_end, rho_end = env.outputs["n_e"], env.outputs["rho_atm"]
    # one second later: strictly beyond the day's end → the next day's grid
    env.step(86400 * NS_PER_S, NS_PER_S)
    assert [g.builds for g in grids.values()] == [2, 2]
    lat_gd, h_gd = geodesy.geocentric_to_geodetic(inputs["latitude"], R300)
    lon = inputs["longitude"]
    assert grids["ionosphere"].value(DAY + 1, 0.0, lon, lat_gd, h_gd) == pytest.approx(n_e_end, rel=1e-13)
    assert grids["atmosphere"].value(DAY + 1, 0.0, lon, lat_gd, h_gd) == pytest.approx(rho_end, rel=1e-13)
    ref = msis_density_direct((DAY + 1) * 86400.0, math.degrees(lon), math.degrees(lat_gd), h_gd / 1e3, 110.634)
    assert rho_end == pytest.approx(float(ref[0]), rel=0.02)  # coarse grid


# --- errors -------------------------------------------------------------------------------


def test_parameter_errors_list_every_problem() -> None:
    with pytest.raises(ParameterError) as info:
        Environment(
            sunspot_number=-1.0,
            igrf_epoch=1850.0,
            grid_longitude_step=7 * DEG,
            atmosphere_model="jacchia",
            epoch_unix=2e9,
        )
    text = str(info.value)
    for field in ("sunspot_number", "igrf_epoch", "grid_longitude_step", "atmosphere_model", "epoch_unix"):
        assert f"environment.{field}" in text


def test_step_errors_name_the_cause() -> None:
    env = _const_env()
    env.set_inputs(orbit_inputs(0.0, 0.0, 0.0, alt=60e3))
    with pytest.raises(StepError, match="70 km"):
        env.initialize(0)
    with pytest.raises(StepError, match="latitude"):
        env.set_inputs({"latitude": 2.0})
    late = _const_env(epoch_unix=float(calendar.timegm((2029, 12, 31, 23, 0, 0))))
    late.set_inputs(orbit_inputs(0.0, 0.0, 0.0))
    late.initialize(0)
    with pytest.raises(StepError, match="IGRF"):
        late.step(0, 2 * 3600 * NS_PER_S)


# --- geodesy --------------------------------------------------------------------------------


@given(lat=st.floats(-math.pi / 2, math.pi / 2), h=st.floats(-10e3, 3000e3))
def test_geodetic_round_trip(lat: float, h: float) -> None:
    lat_c, r = geodesy.geodetic_to_geocentric(lat, h)
    lat2, h2 = geodesy.geocentric_to_geodetic(lat_c, r)
    assert lat2 == pytest.approx(lat, abs=1e-11)
    assert h2 == pytest.approx(h, abs=1e-5)


def test_geodetic_reference_points() -> None:
    assert geodesy.geocentric_to_geodetic(0.0, geodesy.WGS84_A + 300e3) == pytest.approx((0.0, 300e3), abs=1e-6)
    lat, h = geodesy.geocentric_to_geodetic(math.pi / 2, geodesy.WGS84_B + 300e3)
    assert lat == pytest.approx(math.pi / 2) and h == pytest.approx(300e3, abs=1e-6)
    # 45° geocentric at 300 km: geodetic latitude is larger by ≈ 0.19°
    lat45, _ = geodesy.geocentric_to_geodetic(math.pi / 4, R300)
    assert math.degrees(lat45) - 45.0 == pytest.approx(0.185, abs=0.01)


def test_inertial_frame_moves_the_sun() -> None:
    """frame = inertial: the Sun on the ecliptic (mid-April: RA ≈ 1.5 h, δ ≈ +10°), LST from the RA difference."""
    epoch = 640137600.0  # 1990-04-15T00:00Z
    env = _const_env(epoch_unix=epoch, frame="inertial")
    env.set_inputs(orbit_inputs(0.0, 0.0, 0.0))
    env.initialize(0)
    o = env.get_outputs()
    ra = math.degrees(math.atan2(o["sun_eci"][1], o["sun_eci"][0]))
    assert ra == pytest.approx(23.0, abs=0.5) and math.degrees(o["solar_declination"]) == pytest.approx(9.7, abs=0.5)
    assert math.degrees(o["solar_declination"]) == pytest.approx(math.degrees(env.declination), abs=0.0)
    assert o["local_solar_time"] == pytest.approx(12.0 - ra / 15.0, abs=1e-9)  # vehicle at RA 0
    env.step(0, 30 * 86400 * NS_PER_S)  # a month later the Sun has moved ≈ 29° along the ecliptic
    later = math.degrees(math.atan2(env.outputs["sun_eci"][1], env.outputs["sun_eci"][0]))
    assert later - ra == pytest.approx(29.5, abs=1.5)
    thesis = _const_env(epoch_unix=epoch)
    thesis.set_inputs(orbit_inputs(0.0, 0.0, 0.0))
    thesis.initialize(0)
    assert thesis.outputs["sun_eci"][1] == 0.0 and thesis.outputs["local_solar_time"] == 12.0

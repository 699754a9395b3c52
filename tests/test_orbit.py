"""The orbit component (thesis §4.2, model-notes §13, FLAGs O1–O7)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from components.constants import J2, MU_EARTH, OMEGA_EARTH_THESIS, R_EARTH
from components.contract import NS_PER_S, Causality, ParameterError, StepError
from components.models import equinoctial as eq
from components.models.forces import LocalAcceleration
from components.models.gravity import gravity_acceleration, zonal_perturbation
from components.orbit import DEFAULT_EPOCH_UNIX, Orbit, earth_rotation_angle_at_epoch

NOON_1990 = 640180800.0  # 1990-04-15T12:00:00Z

NS = NS_PER_S
DAY = 86400.0
NO_INPUT_FORCES = {"enable_drag": False, "enable_em_force": False}


def run(orbit: Orbit, dt_s: float, n: int, feedback=None, keys=None) -> dict[str, np.ndarray]:
    """Initialize and step ``n`` macro steps; ``feedback(outputs) -> inputs`` emulates the other components."""
    dt = int(round(dt_s * NS))
    orbit.initialize(0)
    rows = [orbit.get_outputs()]
    for k in range(n):
        if feedback is not None:
            orbit.set_inputs(feedback(orbit.outputs))
        orbit.step(k * dt, dt)
        rows.append(orbit.get_outputs())
    keys = keys or rows[0].keys()
    return {k: np.array([r[k] for r in rows]) for k in keys}


def orbit_average_rate(t: np.ndarray, y: np.ndarray, period: float) -> float:
    """Secular rate from the means over the first and the last orbital period (kills short-period terms)."""
    y = np.unwrap(y)
    m0 = t < t[0] + period
    m1 = t > t[-1] - period
    return (y[m1].mean() - y[m0].mean()) / (t[m1].mean() - t[m0].mean())


def j2_rates(a: float, e: float, i: float, j2: float = J2) -> tuple[float, float]:
    """First-order secular dΩ/dt and dω/dt (rad/s) of the standard analytic theory."""
    n = math.sqrt(MU_EARTH / a**3)
    k = n * j2 * (R_EARTH / (a * (1 - e * e))) ** 2
    return -1.5 * k * math.cos(i), 0.75 * k * (5 * math.cos(i) ** 2 - 1)


# --------------------------------------------------------------------------------------
# Declarations (docs/design.md, "Required signals per component")
# --------------------------------------------------------------------------------------


def test_declared_signals_match_design():
    params = Orbit.parameters()
    for name in (
        "epoch_unix initial_altitude initial_eccentricity initial_inclination initial_raan initial_arg_perigee "
        "initial_true_anomaly vehicle_mass drag_area drag_coefficient earth_rotation_rate substeps"
    ).split():
        assert name in params, name
    outs = Orbit.output_signals()
    for name in (
        "r_eci v_eci latitude longitude altitude earth_rotation_angle semimajor_axis eccentricity inclination raan "
        "arg_perigee true_anomaly p1 p2 q1 q2 mean_longitude true_longitude aero_drag_eci along_track_force speed "
        "orbital_period"
    ).split():
        assert name in outs, name
    for v in ("r_eci", "v_eci", "aero_drag_eci"):
        assert outs[v].size == 3 and outs[v].frame == "eci"
    ins = Orbit.input_signals()
    assert ins["f_em_eci"].source == "tether.f_em_eci" and ins["f_em_eci"].unit == "N"
    assert ins["rho_atm"].source == "environment.rho_atm" and ins["rho_atm"].unit == "kg/m3"
    for s in Orbit.SIGNALS:
        assert s.description and (s.unit or s.causality is Causality.PARAMETER), s.name
    assert params["drag_area"].flag == "O2" and params["substeps"].flag == "O3" and params["epoch_unix"].flag == "O1"


def test_defaults_and_initial_outputs():
    o = Orbit()
    p = o.params
    assert p["initial_altitude"] == 300e3 and p["initial_inclination"] == pytest.approx(math.radians(1.0))
    assert p["vehicle_mass"] == 1e5 and p["drag_area"] == 40.0 and p["drag_coefficient"] == 2.2
    assert p["earth_rotation_rate"] == OMEGA_EARTH_THESIS and p["zonal_degree"] == 4 and p["substeps"] == 1
    o.initialize(0)
    out = o.get_outputs()
    a = R_EARTH + 300e3
    assert out["r_eci"] == pytest.approx((a, 0.0, 0.0), abs=1e-6)  # on +X: toward the Sun, local noon (FLAG O1)
    vc = math.sqrt(MU_EARTH / a)
    assert out["v_eci"] == pytest.approx((0.0, vc * math.cos(math.radians(1)), vc * math.sin(math.radians(1))))
    assert out["altitude"] == pytest.approx(300e3, abs=1e-6)
    assert out["semimajor_axis"] == pytest.approx(a) and out["eccentricity"] == 0.0
    assert out["inclination"] == pytest.approx(math.radians(1.0), abs=1e-15)
    assert out["orbital_period"] == pytest.approx(2 * math.pi * math.sqrt(a**3 / MU_EARTH))
    assert out["orbital_period"] == pytest.approx(5431.18, abs=0.01)
    assert (out["raan"], out["arg_perigee"], out["true_anomaly"]) == (0.0, 0.0, 0.0)
    assert out["latitude"] == 0.0 and out["longitude"] == math.pi and out["earth_rotation_angle"] == math.pi  # 00:00 UT
    assert out["speed"] == pytest.approx(vc)
    assert out["aero_drag_eci"] == (0.0, 0.0, 0.0) and out["along_track_force"] == 0.0
    # declared start values (FMU start values) are the default orbit at t0
    for name, sig in Orbit.output_signals().items():
        assert np.allclose(sig.start, out[name], rtol=1e-12, atol=1e-9), name


# --------------------------------------------------------------------------------------
# J2 secular rates (model-notes §13: −8.48 °/day, +16.96 °/day at 300 km, i = 1°)
# --------------------------------------------------------------------------------------


def test_j2_analytic_reference_values():
    dO, dw = j2_rates(R_EARTH + 300e3, 0.0, math.radians(1.0))
    assert math.degrees(dO) * DAY == pytest.approx(-8.48, abs=0.005)
    assert math.degrees(dw) * DAY == pytest.approx(16.96, abs=0.005)


class _ScaledJ2:
    """J2-only zonal gravity with a scaled J2 (to show that the residual is of order J2²)."""

    def __init__(self, scale: float) -> None:
        self.j2 = J2 * scale

    def acceleration(self, t, r, v):
        return zonal_perturbation(r[0], r[1], r[2], 2, j2=self.j2)


def _propagated_rate(key: str, e0: float, j2_scale: float, dt: float = 20.0) -> tuple[float, float]:
    o = Orbit(zonal_degree=0, initial_eccentricity=e0, **NO_INPUT_FORCES)
    o.extra_forces.append(_ScaledJ2(j2_scale))
    n = int(DAY / dt)
    res = run(o, dt, n, keys=[key, "semimajor_axis", "eccentricity", "inclination", "orbital_period"])
    t = np.arange(n + 1) * dt
    rate = orbit_average_rate(t, res[key], res["orbital_period"][0])
    dO, dw = j2_rates(
        res["semimajor_axis"].mean(), res["eccentricity"].mean(), res["inclination"].mean(), J2 * j2_scale
    )
    return rate, dO if key == "raan" else dw


def test_j2_node_regression_propagated():
    """Circular 300 km, i = 1°: −8.51 °/day propagated vs −8.48 °/day first-order theory (+0.37 %)."""
    rate, ana = _propagated_rate("raan", 0.0, 1.0)
    assert math.degrees(ana) * DAY == pytest.approx(-8.48, abs=0.01)
    assert rate / ana - 1.0 == pytest.approx(0.0, abs=5e-3)
    # the residual is the second-order J2² effect: it shrinks ~10× with J2/10
    rate10, ana10 = _propagated_rate("raan", 0.0, 0.1)
    assert abs(rate10 / ana10 - 1.0) < 0.2 * abs(rate / ana - 1.0)


def test_j2_apsidal_precession_propagated():
    """e = 0.01 (perigee 300 km), i = 1°: dω/dt within 0.5 % of (3/4) n J2 (R/p)² (5 cos² i − 1)."""
    rate, ana = _propagated_rate("arg_perigee", 0.01, 1.0)
    assert math.degrees(ana) * DAY == pytest.approx(16.38, abs=0.01)  # a = 6745 km for this orbit
    assert rate / ana - 1.0 == pytest.approx(0.0, abs=5e-3)


# --------------------------------------------------------------------------------------
# Two-body invariants
# --------------------------------------------------------------------------------------


def test_two_body_conservation_over_a_day():
    o = Orbit(
        zonal_degree=0,
        initial_eccentricity=0.05,
        initial_inclination=0.6,
        initial_raan=1.0,
        initial_arg_perigee=2.0,
        initial_true_anomaly=0.5,
        **NO_INPUT_FORCES,
    )
    dt, n = 10.0, 8640
    res = run(o, dt, n, keys=["r_eci", "v_eci", "p1", "p2", "q1", "q2", "semimajor_axis", "mean_longitude"])
    r, v = res["r_eci"], res["v_eci"]
    energy = 0.5 * np.sum(v * v, axis=1) - MU_EARTH / np.linalg.norm(r, axis=1)
    h = np.cross(r, v)
    a0 = res["semimajor_axis"][0]
    assert np.max(np.abs(energy / (-MU_EARTH / (2 * a0)) - 1.0)) < 1e-12
    assert np.max(np.linalg.norm(h - h[0], axis=1)) / np.linalg.norm(h[0]) < 1e-12
    for k in ("semimajor_axis", "p1", "p2", "q1", "q2"):
        assert np.all(res[k] == res[k][0]), k  # eq. 131a–e vanish exactly without perturbations
    n_mean = math.sqrt(MU_EARTH / a0**3)
    dl = eq.wrap_pi(res["mean_longitude"][-1] - res["mean_longitude"][0] - n_mean * n * dt)
    assert abs(dl) < 1e-9


# --------------------------------------------------------------------------------------
# Independent check: direct Cartesian integration with scipy (model-notes O4 verification)
# --------------------------------------------------------------------------------------


def test_against_cartesian_solve_ivp():
    """J2–J4 + constant (2, 2, 2)e-4 m/s² in (î_r, î_θ, î_h); e = 0.05, i = 30°, 3 orbits at dt = 10 s.

    Measured: 1.4 µm against DOP853 at rtol 1e-13; the rtol 1e-11 reference is itself off by ~0.7 mm.
    """
    kw = dict(
        initial_altitude=600e3,
        initial_eccentricity=0.05,
        initial_inclination=math.radians(30),
        initial_raan=math.radians(40),
        initial_arg_perigee=math.radians(60),
        initial_true_anomaly=math.radians(10),
        **NO_INPUT_FORCES,
    )
    local = LocalAcceleration(2e-4, 2e-4, 2e-4)

    def rhs(t, s):
        r = (s[0], s[1], s[2])
        v = (s[3], s[4], s[5])
        g = gravity_acceleration(r[0], r[1], r[2], degree=4)
        d = local.acceleration(t, r, v)
        return [v[0], v[1], v[2], g[0] + d[0], g[1] + d[1], g[2] + d[2]]

    errors = {}
    for dt in (10.0, 30.0, 60.0):
        o = Orbit(**kw)
        o.extra_forces.append(local)
        o.initialize(0)
        y0 = list(o.outputs["r_eci"]) + list(o.outputs["v_eci"])
        n = int(round(3 * o.outputs["orbital_period"] / dt))
        for k in range(n):
            o.step(int(k * dt * NS), int(dt * NS))
        ref = {}
        for rtol in (1e-11, 1e-13):
            sol = solve_ivp(rhs, (0.0, n * dt), y0, method="DOP853", rtol=rtol, atol=rtol * 1e3)
            ref[rtol] = np.linalg.norm(np.array(o.outputs["r_eci"]) - sol.y[:3, -1])
        errors[dt] = ref
    assert errors[10.0][1e-11] < 5e-3  # model-notes: ~5 mm after 3 orbits
    assert errors[10.0][1e-13] < 1e-4
    # RK4 is 4th order: halving... here doubling the step multiplies the error by ~16
    assert 8.0 < errors[60.0][1e-13] / errors[30.0][1e-13] < 32.0


def test_em_force_held_constant_in_eci():
    """f_em_eci is held constant in eci over the step and divided by vehicle_mass (eq. 124)."""
    F = (3.0, -4.0, 2.0)
    mass = 2.0e4
    o = Orbit(vehicle_mass=mass, zonal_degree=0, enable_drag=False, initial_inclination=0.3)
    o.set_inputs({"f_em_eci": F})
    o.initialize(0)
    y0 = list(o.outputs["r_eci"]) + list(o.outputs["v_eci"])
    dt, n = 10.0, 30
    for k in range(n):
        o.step(int(k * dt * NS), int(dt * NS))

    def rhs(t, s):
        rn = math.sqrt(s[0] ** 2 + s[1] ** 2 + s[2] ** 2)
        k = -MU_EARTH / rn**3
        return [s[3], s[4], s[5], k * s[0] + F[0] / mass, k * s[1] + F[1] / mass, k * s[2] + F[2] / mass]

    sol = solve_ivp(rhs, (0.0, n * dt), y0, method="DOP853", rtol=1e-13, atol=1e-9)
    assert np.linalg.norm(np.array(o.outputs["r_eci"]) - sol.y[:3, -1]) < 1e-5
    assert np.linalg.norm(np.array(o.outputs["v_eci"]) - sol.y[3:, -1]) < 1e-8
    # switched off: no effect
    o2 = Orbit(vehicle_mass=mass, zonal_degree=0, enable_drag=False, enable_em_force=False, initial_inclination=0.3)
    o2.set_inputs({"f_em_eci": F})
    res = run(o2, dt, 5, keys=["semimajor_axis", "along_track_force"])
    assert np.all(res["semimajor_axis"] == res["semimajor_axis"][0]) and np.all(res["along_track_force"] == 0.0)


def test_tangential_em_force_decay_rate():
    """Tangential F on a circular orbit: d(a^(−1/2))/dt = −F/(M √μ) (Gauss, eq. 131a with e = 0)."""
    F, mass = 5.0, 1.0e5

    def tether(out):
        v = np.array(out["v_eci"])
        return {"f_em_eci": tuple(-F * v / np.linalg.norm(v))}

    o = Orbit(zonal_degree=0, enable_drag=False)
    dt, n = 10.0, 1086  # ~2 orbits
    res = run(o, dt, n, feedback=tether, keys=["semimajor_axis", "along_track_force"])
    a0 = res["semimajor_axis"][0]
    a_expected = (a0**-0.5 + F / mass * n * dt / math.sqrt(MU_EARTH)) ** -2
    decay = a0 - res["semimajor_axis"][-1]
    assert decay == pytest.approx(a0 - a_expected, rel=2e-3)  # ~1.4 km
    assert np.allclose(res["along_track_force"][1:], -F, rtol=1e-3)  # ZOH over 10 s: −F cos(nτ)


# --------------------------------------------------------------------------------------
# Step-size independence (FLAG O3) and substeps
# --------------------------------------------------------------------------------------


def _decay_run(dt: float, substeps: int = 1) -> tuple[float, float]:
    """One day with drag (ρ = 3e-11 kg/m³) and a tether-like drag −5 N v̂ updated every macro step."""

    def tether(out):
        v = np.array(out["v_eci"])
        return {"f_em_eci": tuple(-5.0 * v / np.linalg.norm(v)), "rho_atm": 3e-11}

    o = Orbit(substeps=substeps)
    res = run(o, dt, int(DAY / dt), feedback=tether, keys=["semimajor_axis"])
    return res["semimajor_axis"][0], res["semimajor_axis"][-1]


def test_step_size_independence():
    a0, a10 = _decay_run(10.0)
    _, a30 = _decay_run(30.0)
    _, a60s = _decay_run(60.0, substeps=6)
    decay = a0 - a10
    assert 7.0e3 < decay < 8.5e3  # 2 F/(M n) per second ≈ 7.5 km/day
    assert abs(a30 - a10) / a10 < 1e-3  # the FLAG O3 criterion (0.1 % in a) ...
    assert abs(a30 - a10) < 1e-3 * decay  # ... and 0.1 % of the decay itself
    assert abs(a60s - a10) < 2e-3 * decay  # ZOH of 60 s dominates; the RK4 error is far smaller


def test_substeps_equal_finer_macro_steps_without_inputs():
    o1 = Orbit(**NO_INPUT_FORCES)
    r1 = run(o1, 10.0, 60, keys=["r_eci"])["r_eci"][-1]
    o2 = Orbit(substeps=6, **NO_INPUT_FORCES)
    r2 = run(o2, 60.0, 10, keys=["r_eci"])["r_eci"][-1]
    assert np.linalg.norm(r1 - r2) < 1e-6


# --------------------------------------------------------------------------------------
# Drag output, frames and time
# --------------------------------------------------------------------------------------


def test_drag_output_and_along_track_force():
    rho = 4e-11
    F = (1.0, -2.0, 0.5)
    o = Orbit()
    o.set_inputs({"rho_atm": rho, "f_em_eci": F})
    o.initialize(0)
    o.step(0, 10 * NS)
    out = o.outputs
    r, v = np.array(out["r_eci"]), np.array(out["v_eci"])
    vrel = v - np.cross([0.0, 0.0, OMEGA_EARTH_THESIS], r)
    ref = -0.5 * rho * 2.2 * 40.0 * np.linalg.norm(vrel) * vrel  # eq. 128 × M
    np.testing.assert_allclose(out["aero_drag_eci"], ref, rtol=1e-12)
    assert 0.05 < np.linalg.norm(ref) < 0.1  # 0.09 N: the order of model-notes' "about 0.06 N at 300 km" (O2)
    vhat = v / np.linalg.norm(v)
    assert out["along_track_force"] == pytest.approx(float(np.dot(np.array(F) + ref, vhat)), rel=1e-12)
    assert out["along_track_force"] < 0.0


def test_drag_decays_orbit_and_switch():
    def atm(out):
        return {"rho_atm": 1e-9}  # strong, to see it over a few orbits

    on = run(Orbit(zonal_degree=0), 30.0, 360, feedback=atm, keys=["semimajor_axis"])["semimajor_axis"]
    off = run(Orbit(zonal_degree=0, enable_drag=False), 30.0, 360, feedback=atm, keys=["semimajor_axis"])
    assert on[-1] < on[0] - 100.0
    assert np.all(off["semimajor_axis"] == off["semimajor_axis"][0])


def test_earth_rotation_angle_and_longitude():
    assert earth_rotation_angle_at_epoch(NOON_1990) == 0.0  # 12:00 UT: Greenwich faces the Sun
    assert earth_rotation_angle_at_epoch(DEFAULT_EPOCH_UNIX) == pytest.approx(-math.pi)  # baseline: 00:00 UT
    assert earth_rotation_angle_at_epoch(0.0) == pytest.approx(-math.pi)  # 00:00 UT
    assert earth_rotation_angle_at_epoch(-6 * 3600.0) == pytest.approx(math.pi / 2)  # 1969-12-31T18:00Z
    midnight = Orbit(epoch_unix=NOON_1990 - 12 * 3600.0, **NO_INPUT_FORCES)
    midnight.initialize(0)
    assert midnight.outputs["longitude"] == pytest.approx(math.pi)  # vehicle on +X over the antimeridian
    assert midnight.outputs["earth_rotation_angle"] == pytest.approx(math.pi)
    o = Orbit(epoch_unix=NOON_1990, initial_inclination=0.0, zonal_degree=0, **NO_INPUT_FORCES)
    dt = 60.0
    res = run(o, dt, 90, keys=["earth_rotation_angle", "longitude", "r_eci"])
    t = np.arange(91) * dt
    theta = np.mod(OMEGA_EARTH_THESIS * t, 2 * math.pi)
    np.testing.assert_allclose(res["earth_rotation_angle"], theta, atol=1e-12)
    r = res["r_eci"]
    lon = np.arctan2(r[:, 1], r[:, 0]) - theta
    lon = np.angle(np.exp(1j * lon))
    np.testing.assert_allclose(res["longitude"], lon, atol=1e-12)
    assert np.all(res["longitude"] > -math.pi) and np.all(res["longitude"] <= math.pi)


def test_latitude_is_geocentric_and_altitude_spherical():
    i = math.radians(60.0)
    o = Orbit(initial_inclination=i, initial_true_anomaly=math.pi / 2, initial_eccentricity=0.02, **NO_INPUT_FORCES)
    o.initialize(0)
    out = o.outputs
    assert out["latitude"] == pytest.approx(i, abs=1e-12)  # at the argument of latitude 90°
    assert out["altitude"] == pytest.approx(300e3, abs=1e-6)
    assert out["altitude"] == pytest.approx(np.linalg.norm(out["r_eci"]) - R_EARTH, abs=1e-9)
    assert out["perigee_altitude"] < out["altitude"] < out["apogee_altitude"]
    c = eq.classical_from_rv(out["r_eci"], out["v_eci"])
    for k_out, k_c in (("eccentricity", "e"), ("inclination", "i"), ("semimajor_axis", "a")):
        assert out[k_out] == pytest.approx(c[k_c], rel=1e-9)
    assert out["true_anomaly"] == pytest.approx(math.pi / 2, abs=1e-9)


# --------------------------------------------------------------------------------------
# Contract: state, errors, timing
# --------------------------------------------------------------------------------------


def test_state_rollback_is_bit_for_bit():
    o = Orbit(initial_eccentricity=0.01)
    o.set_inputs({"rho_atm": 2e-11, "f_em_eci": (0.3, -2.0, 0.1)})
    o.initialize(0)
    dt = 10 * NS
    for k in range(20):
        o.step(k * dt, dt)
    snap = o.get_state()
    o.set_inputs({"f_em_eci": (1.0, 1.0, 1.0)})
    o.step(20 * dt, dt)
    first = o.get_outputs()
    elements = o._elements
    o.set_inputs({"f_em_eci": (-9.0, 0.0, 0.0), "rho_atm": 1e-9})
    o.step(21 * dt, dt)  # diverge
    o.set_state(snap)
    assert o.time_ns == 20 * dt
    o.set_inputs({"f_em_eci": (1.0, 1.0, 1.0)})
    o.step(20 * dt, dt)
    assert o.get_outputs() == first
    assert o._elements == elements
    assert "_elements" in snap["hidden"]


def test_bad_parameters_name_the_field():
    with pytest.raises(ParameterError, match="initial_eccentricity") as exc:
        Orbit(initial_eccentricity=1.5)
    assert "[0.0, 0.9]" in str(exc.value)
    with pytest.raises(ParameterError, match="zonal_degree"):
        Orbit(zonal_degree=5)
    with pytest.raises(ParameterError) as exc:
        Orbit(substeps=0, vehicle_mass=-1.0, drag_area=-3.0, initial_inclination=math.pi)
    msg = str(exc.value)
    for f in ("substeps", "vehicle_mass", "drag_area", "initial_inclination"):
        assert f in msg
    with pytest.raises(ParameterError, match="perigee altitude"):
        Orbit(initial_altitude=300e3, initial_eccentricity=0.2, initial_true_anomaly=math.pi)  # at apogee
    with pytest.raises(ParameterError, match="unknown parameter"):
        Orbit(altitude_km=300)
    with pytest.raises(ParameterError, match="enable_drag"):
        Orbit(enable_drag="yes")


def test_bad_inputs_and_reentry_raise_step_error():
    o = Orbit()
    with pytest.raises(StepError, match="rho_atm"):
        o.set_inputs({"rho_atm": -1.0})
    with pytest.raises(StepError, match="f_em_eci"):
        o.set_inputs({"f_em_eci": (math.nan, 0.0, 0.0)})

    def retro(out):
        v = np.array(out["v_eci"])
        return {"f_em_eci": tuple(-2.0e5 * v / np.linalg.norm(v))}  # 2 m/s²

    with pytest.raises(StepError, match="re-entered|bound"):
        run(Orbit(), 10.0, 2000, feedback=retro, keys=["altitude"])


# --------------------------------------------------------------------------------------
# Inertial frame (sidereal rotation), drag atmosphere, ballistic coefficient
# --------------------------------------------------------------------------------------

SIDEREAL_DAY = 86164.0905  # s: 86400 × 360 / 360.98564736629


def test_inertial_frame_theta_after_one_sidereal_day():
    """Θ = GMST: it returns to its value after one sidereal day, and matches GMST at the epoch."""
    j2000 = Orbit(epoch_unix=946728000.0, frame="inertial", **NO_INPUT_FORCES)  # 2000-01-01T12:00Z
    j2000.initialize(0)
    # IAU 1982: GMST(J2000.0) = 280.46061837° (18h 41m 50.548s) by definition
    assert math.degrees(j2000.outputs["earth_rotation_angle"]) == pytest.approx(280.46061837, abs=1e-9)
    epoch = 639792000.0  # 1990-04-10T00:00Z
    o = Orbit(epoch_unix=epoch, frame="inertial", zonal_degree=0, **NO_INPUT_FORCES)
    o.initialize(0)
    theta0 = o.outputs["earth_rotation_angle"]
    o.step(0, int(round(SIDEREAL_DAY * NS)))
    assert math.remainder(o.outputs["earth_rotation_angle"] - theta0, 2 * math.pi) == pytest.approx(0.0, abs=1e-7)
    o.step(int(round(SIDEREAL_DAY * NS)), int(round((DAY - SIDEREAL_DAY) * NS)))  # to one solar day
    gain = math.remainder(o.outputs["earth_rotation_angle"] - theta0, 2 * math.pi)
    assert gain == pytest.approx(2 * math.pi * (DAY / SIDEREAL_DAY - 1.0), rel=1e-6)  # ≈ 0.9856°
    thesis = Orbit(epoch_unix=epoch, zonal_degree=0, **NO_INPUT_FORCES)
    thesis.initialize(0)
    thesis.step(0, int(DAY * NS))
    assert thesis.outputs["earth_rotation_angle"] == pytest.approx(math.pi)  # 00:00 UT again, 2π per day


def test_inertial_frame_longitude_of_a_tempest_start():
    """RAAN 0 from the vernal equinox at 1990-04-15T00:00Z: the host starts near 157° E."""
    o = Orbit(epoch_unix=640137600.0, frame="inertial", initial_altitude=300e3, **NO_INPUT_FORCES)
    o.initialize(0)
    assert math.degrees(o.outputs["longitude"]) == pytest.approx(157.0, abs=1.0)


@pytest.mark.parametrize("atmosphere, omega", [("corotating", OMEGA_EARTH_THESIS), ("inertial", 0.0)])
def test_drag_atmosphere_is_chosen_on_its_own(atmosphere, omega):
    rho = 4e-11
    o = Orbit(drag_atmosphere=atmosphere, ballistic_coefficient=1136.0)
    o.set_inputs({"rho_atm": rho})
    o.initialize(0)
    r, v = np.array(o.outputs["r_eci"]), np.array(o.outputs["v_eci"])
    vrel = v - np.cross([0.0, 0.0, omega], r)
    ref = -0.5 * rho * (1.0e5 / 1136.0) * np.linalg.norm(vrel) * vrel  # C_d A = M / BC
    np.testing.assert_allclose(o.outputs["aero_drag_eci"], ref, rtol=1e-12)
    assert o.outputs["earth_rotation_angle"] == pytest.approx(math.pi)  # Θ is the frame's, not the drag's
    with pytest.raises(ParameterError, match="drag_coefficient"):
        Orbit(ballistic_coefficient=1136.0, drag_coefficient=0.0)


# --------------------------------------------------------------------------------------
# The rates closure against the plain composition of the models
# --------------------------------------------------------------------------------------


#: (case, with forces) → (rates at t = 5 s, one RK4 step of 10 s) as the first right-hand side
#: (``Orbit._rates`` calling the model functions, before the closure) computed them
RK4_STEPS = {
    (0, False): (
        (0.0, 0.0, 0.0, 0.0, 0.0, 0.0011568735153215323),
        (6678137.0, 0.0, 0.0, 0.0087, 0.0, 0.011568735153215323),
    ),
    (0, True): (
        (
            -0.053007175136858424,
            1.7146486173468097e-06,
            -7.937419543333481e-09,
            0.0,
            2.8076315542746245e-08,
            0.0011603023240653093,
        ),
        (
            6678136.4721601,
            1.714587186837367e-05,
            -1.7851438321845003e-07,
            0.008700001623960764,
            2.807502366216597e-07,
            0.011603024382790886,
        ),
    ),
    (1, False): (
        (0.0, 0.0, -0.0, -0.0, -0.0, 0.001126377577133895),
        (6798137.0, 0.0012, -0.0004, 0.1, -0.4, 3.9112637757713387),
    ),
    (1, True): (
        (
            -9.763512867894187,
            1.0692049357444603e-06,
            9.672415909063675e-07,
            5.480657640543127e-07,
            5.7583156290151e-07,
            0.0011256860510391025,
        ),
        (
            6798039.903590788,
            0.0012107788286128463,
            -0.00039052884567667665,
            0.10000553219290943,
            -0.39999425268077654,
            3.9112567051671134,
        ),
    ),
    (2, False): (
        (0.0, 0.0, 0.0, -0.0, -0.0, 0.0008232802148643604),
        (8378137.0, 0.5, 0.55, -0.3, 0.2, 123.40823280214865),
    ),
    (2, True): (
        (
            0.09204434268966445,
            -4.914882834616562e-08,
            1.560252976491502e-08,
            -8.471933130709834e-08,
            -8.760129725741895e-08,
            0.0008231477527970999,
        ),
        (
            8378137.92165302,
            0.4999995074320646,
            0.5500001558071833,
            -0.30000084805507604,
            0.1999991246883738,
            123.40823147751686,
        ),
    ),
}


@pytest.mark.parametrize("with_forces", [False, True])
@pytest.mark.parametrize(
    "case, elements",
    [
        (0, (R_EARTH + 300e3, 0.0, 0.0, 0.0087, 0.0, 0.0)),
        (1, (R_EARTH + 420e3, 1.2e-3, -4e-4, 0.1, -0.4, 3.9)),
        (2, (R_EARTH + 2000e3, 0.5, 0.55, -0.3, 0.2, 123.4)),  # e ≈ 0.74: the high-e Kepler start
    ],
)
def test_rates_function_and_rk4_are_the_first_right_hand_side_bit_for_bit(case, elements, with_forces):
    """The closure (force models bound once, stages unrolled) and the reuse of the start terms
    give the rates and the step of the first implementation, with gravity, drag, the EM force
    and an extra force model, or none."""
    o = Orbit()
    o.set_inputs({"rho_atm": 2e-11, "f_em_eci": (0.5, -3.0, 0.1)})
    o.initialize(0)
    if with_forces:
        o.extra_forces.append(LocalAcceleration(1e-7, -2e-7, 3e-8))
    forces = o._active_forces() if with_forces else ()
    assert len(forces) == (4 if with_forces else 0)
    rates = o._rates_function(forces)
    expected_rates, expected_step = RK4_STEPS[(case, with_forces)]
    assert rates(5.0, *elements) == expected_rates
    assert o._rk4(rates, 5.0, 10.0, elements) == expected_step
    a, P1, P2, Q1, Q2, l = elements
    known = (eq.true_longitude_terms(a, P1, P2, l), eq.equinoctial_basis(Q1, Q2))
    assert o._rk4(rates, 5.0, 10.0, elements, known) == expected_step


def test_steps_with_and_without_the_reused_start_terms_are_identical():
    """The first rates of a step reuse the true-longitude terms of the outputs; a state restored by
    set_state with a new elements tuple computes them afresh, with the same result."""
    runs = []
    for restore in (False, True):
        o = Orbit(substeps=2)
        o.set_inputs({"rho_atm": 2e-11, "f_em_eci": (0.5, -3.0, 0.1)})
        o.initialize(0)
        for k in range(30):
            if restore:
                state = o.get_state()
                state["hidden"]["_elements"] = tuple(list(state["hidden"]["_elements"]))  # an equal, new tuple
                o.set_state(state)
                assert o._known[0] is not o._elements
            o.step(k * 10 * NS, 10 * NS)
        runs.append(o.get_state())
    assert runs[0] == runs[1]

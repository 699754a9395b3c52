"""Lumped tether temperature (eqs 97–102, FLAGs T1–T5)."""

from __future__ import annotations

import math

import pytest
from scipy.integrate import solve_ivp

from components.constants import R_EARTH
from components.models.conductor import Conductor
from components.models.thermal import (
    ThermalEnvironment,
    ThermalProperties,
    cos_zenith,
    earth_view_factor,
    equilibrium_temperature,
    heat_flows,
    integrate_temperature,
    solar_declination,
    temperature_rate,
    thermal_time_constant,
)

COND = Conductor()
PROPS = ThermalProperties(mass=COND.mass_single, diameter=2e-3, length=20e3)
F300 = earth_view_factor(R_EARTH + 300e3)


def env(sunlit=False, cz=-1.0, rho=0.0, v=0.0):
    return ThermalEnvironment(sunlit=sunlit, cos_zenith=cz, view_factor=F300, rho_atm=rho, relative_speed=v)


def test_view_factor_reference():
    assert F300 == pytest.approx(0.3141, abs=1e-4)


def test_declination_april():
    assert math.degrees(solar_declination(4)) == pytest.approx(11.75, abs=1e-9)
    assert cos_zenith(0.0, 0.0, 0.0) == pytest.approx(1.0)
    assert cos_zenith(0.0, 0.0, math.pi) == pytest.approx(-1.0)


@pytest.mark.parametrize(
    "environment, t_ref",
    [
        (env(sunlit=False, cz=-1.0), 190.0),  # Earth IR only (night)
        (env(sunlit=True, cz=1.0), 206.0),  # noon: albedo, sin z = 0
        (env(sunlit=True, cz=0.0), 234.0),  # Sun near the horizon: full solar, no albedo
    ],
)
def test_radiative_equilibrium_reference(environment, t_ref):
    assert equilibrium_temperature(PROPS, environment) == pytest.approx(t_ref, abs=1.0)


def test_flux_terms():
    h = heat_flows(200.0, PROPS, env(sunlit=True, cz=0.5, rho=2.96e-11, v=7.3e3))
    dl = 2e-3 * 20e3
    assert h.solar == pytest.approx(1353 * 0.2 * dl * math.sqrt(0.75), rel=1e-12)
    assert h.earth == pytest.approx(0.9 * 237 * F300 * math.pi * dl, rel=1e-12)
    assert h.albedo == pytest.approx(0.3 * 1353 * 0.2 * F300 * math.pi * dl * 0.5, rel=1e-12)
    assert h.aero == pytest.approx(0.5 * 2.96e-11 * 7.3e3**3 * dl, rel=1e-12)
    assert h.aero < 0.03 * h.earth  # small at 300 km (Stanton number 1 upper bound)
    # eclipse removes the solar term; cos z < 0 removes the albedo (FLAG T4)
    dark = heat_flows(200.0, PROPS, env(sunlit=False, cz=-0.2))
    assert dark.solar == 0.0 and dark.albedo == 0.0


def test_time_constant_about_12_minutes():
    assert 600.0 < thermal_time_constant(200.0, PROPS) < 900.0


def test_rk4_matches_reference_ode_solver():
    e = env(sunlit=True, cz=0.3)

    def ohmic(t):
        return 6000.0 * COND.resistance(t) / COND.resistance(200.0)

    got = integrate_temperature(200.0, 600.0, PROPS, e, ohmic, max_substep=60.0)
    ref = solve_ivp(
        lambda _, y: [temperature_rate(y[0], PROPS, e, ohmic)], (0.0, 600.0), [200.0], rtol=1e-11, atol=1e-11
    ).y[0, -1]
    assert got == pytest.approx(ref, abs=1e-4)


def test_step_size_independence_and_relaxation():
    e = env(sunlit=False)
    one = integrate_temperature(260.0, 60.0, PROPS, e)
    many = 260.0
    for _ in range(60):
        many = integrate_temperature(many, 1.0, PROPS, e)
    assert one == pytest.approx(many, abs=1e-6)
    # long integration relaxes to the equilibrium
    t = 260.0
    for _ in range(200):
        t = integrate_temperature(t, 60.0, PROPS, e)
    assert t == pytest.approx(equilibrium_temperature(PROPS, e), abs=1e-3)


def test_ohmic_heating_raises_equilibrium():
    e = env(sunlit=False)
    t0 = equilibrium_temperature(PROPS, e)
    t1 = equilibrium_temperature(PROPS, e, 5000.0)
    assert t1 > t0 + 20.0
    # energy balance at equilibrium
    assert heat_flows(t1, PROPS, e, 5000.0).net == pytest.approx(0.0, abs=1e-6)


def test_zero_dt_and_instability_guard():
    assert integrate_temperature(200.0, 0.0, PROPS, env()) == 200.0
    with pytest.raises(ValueError, match="temperature"):
        integrate_temperature(200.0, 60.0, PROPS, env(), ohmic=-1e9)


def test_fast_heating_is_integrated_with_adaptive_sub_steps():
    """A light tether with a large ohmic heat: the fixed sub-steps (half the radiative time constant
    at the start temperature) would overshoot; the step is redone with sub-steps chosen from the
    current temperature and relaxes to the radiative equilibrium instead of diverging."""
    light = ThermalProperties(mass=COND.mass_single * 82.6 / 2700.0, diameter=2e-3, length=20e3)
    e = env(sunlit=False)
    q = 2.0e5
    t_eq = equilibrium_temperature(light, e, q)
    # one fixed RK4 sub-step from 200 K would jump past the equilibrium (the old result: 180 K after 10 s)
    h = min(10.0, 0.5 * thermal_time_constant(200.0, light))
    assert 200.0 + h * temperature_rate(200.0, light, e, q) > t_eq
    ref = solve_ivp(lambda _, y: [temperature_rate(y[0], light, e, q)], (0.0, 10.0), [200.0], rtol=1e-10, atol=1e-8)
    assert integrate_temperature(200.0, 10.0, light, e, ohmic=q) == pytest.approx(ref.y[0, -1], rel=1e-4)
    t = integrate_temperature(200.0, 600.0, light, e, ohmic=q)
    assert math.isfinite(t) and t == pytest.approx(t_eq, rel=1e-6)

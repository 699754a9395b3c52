"""Helpers shared by the environment tests: orbit-like inputs and an empty day-grid cache."""

from __future__ import annotations

import math

import pytest

from components.constants import R_EARTH
from components.models.daygrid import clear_grid_cache, set_grid_store

DEG = math.pi / 180.0
EPOCH = 640180800.0  # 1990-04-15T12:00:00Z (Θ0 = 0)
OMEGA = 2.0 * math.pi / 86400.0


@pytest.fixture(autouse=True)
def empty_grid_cache():
    """Each test starts with an empty process-wide day-grid cache and no grid store (build counts do
    not depend on test order or on an earlier run's disk cache)."""
    clear_grid_cache()
    previous = set_grid_store(None)
    yield
    set_grid_store(previous)
    clear_grid_cache()


def orbit_inputs(lat: float, alpha: float, theta: float, alt: float = 300e3) -> dict:
    """Inputs as the orbit gives them: r at geocentric lat and inertial azimuth α; lon = α − Θ."""
    r = R_EARTH + alt
    r_eci = (r * math.cos(lat) * math.cos(alpha), r * math.cos(lat) * math.sin(alpha), r * math.sin(lat))
    lon = math.remainder(alpha - theta, 2.0 * math.pi)
    return {"r_eci": r_eci, "latitude": lat, "longitude": lon, "altitude": alt, "earth_rotation_angle": theta}


def circular_state(t: float, inc: float, radius: float, mu: float) -> tuple[tuple, tuple]:
    """(r, v) inertial of a circular orbit of ``radius``, inclination ``inc``, through +X at t = 0."""
    n = math.sqrt(mu / radius**3)
    u = n * t
    r = (radius * math.cos(u), radius * math.sin(u) * math.cos(inc), radius * math.sin(u) * math.sin(inc))
    v = (-n * radius * math.sin(u), n * radius * math.cos(u) * math.cos(inc), n * radius * math.cos(u) * math.sin(inc))
    return r, v

"""Two-body prediction of the vehicle's ground track (which environment grid nodes to build ahead).

The environment's day grids (:mod:`components.models.daygrid`) build their nodes where the
vehicle goes. This module predicts where: Kepler motion from the current inertial state
(r, v) with the f and g functions (Vallado, *Fundamentals of Astrodynamics*, 4th ed.,
§2.3, eqs 2-40 … 2-45, in the eccentric-anomaly form), then the Earth-fixed longitude
λ = atan2(y, x) − (Θ + ω_E Δt) and the geocentric latitude φ = asin(z / r). The prediction
only chooses which nodes to evaluate first; a node it misses is built when the vehicle needs
it, so its error (J2, drag, thrust: a fraction of a degree per hour) never changes a value.
"""

from __future__ import annotations

import math

import numpy as np

from components.constants import MU_EARTH, OMEGA_EARTH_SIDEREAL


def kepler_positions(
    r0: tuple[float, float, float], v0: tuple[float, float, float], dt: np.ndarray, mu: float = MU_EARTH
) -> np.ndarray | None:
    """Inertial positions (n, 3) at times ``dt`` (s) after the state (r0, v0); None if not elliptic.

    Kepler's equation in differences of eccentric anomaly ΔE (Vallado eq 2-41 with
    σ0 = r0·v0/√μ): n Δt = ΔE + (σ0/√a)(1 − cos ΔE) − (1 − r0/a) sin ΔE, solved by Newton;
    then r = f r0 + g v0 with f = 1 − (a/r0)(1 − cos ΔE), g = Δt − √(a³/μ)(ΔE − sin ΔE).
    """
    r0v = np.asarray(r0, dtype=float)
    v0v = np.asarray(v0, dtype=float)
    r = float(np.linalg.norm(r0v))
    energy = 0.5 * float(v0v @ v0v) - mu / r
    if not (r > 0.0 and energy < 0.0):
        return None
    a = -mu / (2.0 * energy)
    n = math.sqrt(mu / a**3)
    sigma = float(r0v @ v0v) / math.sqrt(mu * a)  # e sin E0
    ecos = 1.0 - r / a  # e cos E0
    dt = np.asarray(dt, dtype=float)
    m = n * dt
    de = m.copy()
    for _ in range(30):
        s, c = np.sin(de), np.cos(de)
        f = de + sigma * (1.0 - c) - ecos * s - m
        step = f / (1.0 + sigma * s - ecos * c)
        de -= step
        if np.max(np.abs(step), initial=0.0) < 1e-12:
            break
    f = 1.0 - (a / r) * (1.0 - np.cos(de))
    g = dt - (de - np.sin(de)) / n
    return f[:, None] * r0v[None, :] + g[:, None] * v0v[None, :]


def ground_track(
    r0: tuple[float, float, float],
    v0: tuple[float, float, float],
    theta0: float,
    dt: np.ndarray,
    omega_earth: float = OMEGA_EARTH_SIDEREAL,
) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
    """(east longitude, geocentric latitude, radius) at times ``dt`` (s) after the state (r0, v0, Θ0).

    None if the state is not an elliptic orbit (no prediction).
    """
    pos = kepler_positions(r0, v0, dt)
    if pos is None:
        return None
    x, y, z = pos[:, 0], pos[:, 1], pos[:, 2]
    radius = np.sqrt(x * x + y * y + z * z)
    lon = np.arctan2(y, x) - (theta0 + omega_earth * np.asarray(dt, dtype=float))
    lon = np.mod(lon + math.pi, 2.0 * math.pi) - math.pi
    return lon, np.arcsin(z / radius), radius

"""Geocentric ↔ geodetic (WGS-84) conversion for the empirical environment models.

The orbit gives geocentric (spherical) latitude and the altitude above the R_E sphere; PyIRI
and NRLMSIS are defined on geodetic latitude and height above the WGS-84 ellipsoid. The
difference is up to 0.19° in latitude and 21 km in height at the poles (about 0.4 km at the
thesis's 1° inclination), so the environment converts by default (parameter
``height_reference``).

:func:`geocentric_to_geodetic` uses Heikkinen's exact closed form (Zhu 1994,
IEEE Trans. AES 30(3)): compiled (``components/kernels/igrf.pyx``, the environment's kernel)
when built, else :func:`geocentric_to_geodetic_pure`, the reference, with bit-identical
results; :func:`geodetic_to_geocentric` is the exact forward relation.
"""

from __future__ import annotations

import math

import numpy as np

from components import kernels

#: the compiled kernel (components/kernels/igrf.pyx), or None: the pure path
_K = kernels.load("igrf")

WGS84_A = 6378137.0  # m, semi-major axis
WGS84_F = 1.0 / 298.257223563
WGS84_E2 = WGS84_F * (2.0 - WGS84_F)
WGS84_B = WGS84_A * (1.0 - WGS84_F)

_A2 = WGS84_A * WGS84_A
_B2 = WGS84_B * WGS84_B
_EP2 = (_A2 - _B2) / _B2
_E4 = WGS84_E2 * WGS84_E2


def geocentric_to_geodetic(latitude: float, r: float) -> tuple[float, float]:
    """Geocentric latitude (rad) and radius (m) → geodetic latitude (rad) and ellipsoidal height (m).

    The compiled kernel when built (≈ 0.1 µs), bit-identical to :func:`geocentric_to_geodetic_pure`,
    which runs where the kernel declines (its errors, non-finite values).
    """
    if _K is not None:
        out = _K.geocentric_to_geodetic(latitude, r)
        if out is not None:
            return out
    return geocentric_to_geodetic_pure(latitude, r)


def geocentric_to_geodetic_many(latitude: np.ndarray, r: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """:func:`geocentric_to_geodetic` at each point (latitude[i], r[i]): (latitudes, heights), float arrays.

    One kernel call for the whole array when built (``geocentric_to_geodetic_arrays``: ≈ 0.1 µs a
    point instead of ≈ 0.6 µs through a Python loop), else — or where the kernel declines a
    point — the scalar function point by point; the same bits either way."""
    lat = np.ascontiguousarray(latitude, dtype=float).ravel()
    rad = np.ascontiguousarray(r, dtype=float).ravel()
    many = getattr(_K, "geocentric_to_geodetic_arrays", None)
    out = many(lat, rad) if many is not None and lat.size == rad.size else None
    if out is not None:
        return np.asarray(out[0], dtype=float), np.asarray(out[1], dtype=float)
    pairs = np.array([geocentric_to_geodetic(a, b) for a, b in zip(lat.tolist(), rad.tolist(), strict=True)])
    return pairs.reshape(-1, 2)[:, 0].copy(), pairs.reshape(-1, 2)[:, 1].copy()


def geocentric_to_geodetic_pure(latitude: float, r: float) -> tuple[float, float]:
    """:func:`geocentric_to_geodetic` in Python: the reference of the kernel."""
    p = r * math.cos(latitude)
    z = r * math.sin(latitude)
    if p < 1e-9:  # on the polar axis
        return math.copysign(0.5 * math.pi, z), abs(z) - WGS84_B
    z2 = z * z
    p2 = p * p
    f = 54.0 * _B2 * z2
    g = p2 + (1.0 - WGS84_E2) * z2 - WGS84_E2 * (_A2 - _B2)
    c = _E4 * f * p2 / (g * g * g)
    s = (1.0 + c + math.sqrt(c * c + 2.0 * c)) ** (1.0 / 3.0)
    k = s + 1.0 + 1.0 / s
    pp = f / (3.0 * k * k * g * g)
    q = math.sqrt(1.0 + 2.0 * _E4 * pp)
    r0 = -pp * WGS84_E2 * p / (1.0 + q) + math.sqrt(
        max(0.5 * _A2 * (1.0 + 1.0 / q) - pp * (1.0 - WGS84_E2) * z2 / (q * (1.0 + q)) - 0.5 * pp * p2, 0.0)
    )
    t = p - WGS84_E2 * r0
    u = math.sqrt(t * t + z2)
    v = math.sqrt(t * t + (1.0 - WGS84_E2) * z2)
    z0 = _B2 * z / (WGS84_A * v)
    h = u * (1.0 - _B2 / (WGS84_A * v))
    return math.atan2(z + _EP2 * z0, p), h


def geodetic_to_geocentric(latitude: float, height: float) -> tuple[float, float]:
    """Geodetic latitude (rad) and ellipsoidal height (m) → geocentric latitude (rad) and radius (m)."""
    s = math.sin(latitude)
    n = WGS84_A / math.sqrt(1.0 - WGS84_E2 * s * s)
    p = (n + height) * math.cos(latitude)
    z = (n * (1.0 - WGS84_E2) + height) * s
    return math.atan2(z, p), math.hypot(p, z)


# --- positions and frames for displays (the recording's Map and 3-D panels) -------------------------


def eci_to_geodetic(r_eci: tuple[float, float, float], earth_rotation_angle: float) -> tuple[float, float, float]:
    """Geodetic latitude, east longitude (rad, in (−π, π]) and WGS-84 height (m) of an inertial position.

    Earth-fixed longitude = atan2(Y, X) − Θ (docs/design.md, FLAG O1); geocentric latitude
    asin(Z/|r|), then :func:`geocentric_to_geodetic`.
    """
    x, y, z = r_eci
    r = math.sqrt(x * x + y * y + z * z)
    lat, h = geocentric_to_geodetic(math.asin(z / r), r)
    lon = math.remainder(math.atan2(y, x) - earth_rotation_angle, 2.0 * math.pi)
    return lat, (math.pi if lon == -math.pi else lon), h


def earth_rotation_quaternion(earth_rotation_angle: float) -> tuple[float, float, float, float]:
    """(x, y, z, w) of the Earth-fixed frame in the inertial one: a rotation by Θ about Z."""
    half = 0.5 * earth_rotation_angle
    return 0.0, 0.0, math.sin(half), math.cos(half)


def orbit_frame(
    r_eci: tuple[float, float, float], v_eci: tuple[float, float, float]
) -> tuple[tuple[float, float, float], tuple[float, float, float], tuple[float, float, float]]:
    """Unit axes (in the inertial frame) of the local orbit frame at the vehicle.

    x = r̂ (local vertical, up: the tether's direction, FLAG K4), z = ĥ = (r × v)/|r × v| (orbit
    normal), y = z × x (along-track, horizontal).
    """
    rn = math.sqrt(sum(c * c for c in r_eci))
    x = tuple(c / rn for c in r_eci)
    h = (
        r_eci[1] * v_eci[2] - r_eci[2] * v_eci[1],
        r_eci[2] * v_eci[0] - r_eci[0] * v_eci[2],
        r_eci[0] * v_eci[1] - r_eci[1] * v_eci[0],
    )
    hn = math.sqrt(sum(c * c for c in h))
    z = tuple(c / hn for c in h)
    y = (z[1] * x[2] - z[2] * x[1], z[2] * x[0] - z[0] * x[2], z[0] * x[1] - z[1] * x[0])
    return x, y, z


def rotation_quaternion(
    x: tuple[float, float, float], y: tuple[float, float, float], z: tuple[float, float, float]
) -> tuple[float, float, float, float]:
    """(x, y, z, w) of the rotation whose matrix has the columns ``x``, ``y``, ``z`` (Shepperd's method)."""
    m00, m10, m20 = x
    m01, m11, m21 = y
    m02, m12, m22 = z
    trace = m00 + m11 + m22
    if trace > 0.0:
        s = 2.0 * math.sqrt(1.0 + trace)
        return (m21 - m12) / s, (m02 - m20) / s, (m10 - m01) / s, 0.25 * s
    if m00 > m11 and m00 > m22:
        s = 2.0 * math.sqrt(1.0 + m00 - m11 - m22)
        return 0.25 * s, (m01 + m10) / s, (m02 + m20) / s, (m21 - m12) / s
    if m11 > m22:
        s = 2.0 * math.sqrt(1.0 + m11 - m00 - m22)
        return (m01 + m10) / s, 0.25 * s, (m12 + m21) / s, (m02 - m20) / s
    s = 2.0 * math.sqrt(1.0 + m22 - m00 - m11)
    return (m02 + m20) / s, (m12 + m21) / s, 0.25 * s, (m10 - m01) / s

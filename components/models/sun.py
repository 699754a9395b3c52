"""Sun geometry (model-notes §9, §12.2, §13; FLAGs T2, T5, O1).

The thesis's inertial frame has Z along the spin axis and X toward the (mean) Sun; the annual
motion of the Sun is ignored over a run (§4.2.1), so the Sun direction is fixed:
ŝ = (cos δ, 0, sin δ) (FLAG T2).  The option ``frame = inertial`` (orbit and environment) uses a
truly inertial equatorial frame instead: X toward the vernal equinox, the Earth turning at the
sidereal rate (:func:`greenwich_sidereal_angle`) and the Sun moving along the ecliptic
(:func:`sun_direction_equatorial`).

* Declination δ: the thesis formula δ = −23.5° cos(π M / 6), M = month number 1–12
  (§2.5.5; April → +11.75°; FLAG T5: the month enters only here and through the
  ionosphere), or the astronomical declination at the epoch (:func:`declination_astronomical`,
  the Astronomical Almanac's low-precision solar coordinates, ≈ 0.01° over 1950–2050).
* Hour angle of the sub-vehicle point HRANG = atan2(Y, X) of r (FLAG O1): 0 at local noon,
  ±π at midnight, positive in the afternoon (the Earth turns eastward).
* Local solar time = 12 h + HRANG/15° (§12.2), wrapped to [0, 24) h.
* cos z = sin LAT sin δ + cos LAT cos δ cos HRANG (eq 98).
* Cylindrical shadow (FLAG T2): in shadow iff r·ŝ < 0 and |r − (r·ŝ) ŝ| < R_E.
* Earth view factor F = (θ − sin θ cos θ)/π, θ = asin(R_E/r) (eq 100b; F(300 km) = 0.3141).
"""

from __future__ import annotations

import math

from components import kernels
from components.constants import R_EARTH
from components.models.errors import ModelRangeError

#: the compiled kernel (components/kernels/igrf.pyx, the environment's), or None: the pure path
_K = kernels.load("igrf")

Vec3 = tuple[float, float, float]

_DEG = math.pi / 180.0
#: amplitude of the thesis declination formula (rad)
THESIS_OBLIQUITY = 23.5 * _DEG
_JD_UNIX_EPOCH = 2440587.5  # Julian date of 1970-01-01T00:00:00 UTC
_J2000 = 2451545.0


def declination_thesis(month: int) -> float:
    """Solar declination (rad) by the thesis formula δ = −23.5° cos(π M/6) (§2.5.5)."""
    if not 1 <= int(month) <= 12 or int(month) != month:
        raise ModelRangeError(f"sun: month = {month!r} must be an integer in [1, 12]")
    return -THESIS_OBLIQUITY * math.cos(math.pi * month / 6.0)


def _ecliptic_longitude(t_unix: float) -> tuple[float, float]:
    """(λ, ε): apparent ecliptic longitude of the Sun and obliquity (rad) at Unix time ``t_unix``.

    Low-precision formulae of the Astronomical Almanac (section C, "Sun"):
    n = JD − 2451545.0, L = 280.460° + 0.9856474° n, g = 357.528° + 0.9856003° n,
    λ = L + 1.915° sin g + 0.020° sin 2g, ε = 23.439° − 4e-7° n (UTC ≈ TT here).
    """
    n = t_unix / 86400.0 + _JD_UNIX_EPOCH - _J2000
    L = (280.460 + 0.9856474 * n) * _DEG
    g = (357.528 + 0.9856003 * n) * _DEG
    lam = L + (1.915 * math.sin(g) + 0.020 * math.sin(2.0 * g)) * _DEG
    eps = (23.439 - 4.0e-7 * n) * _DEG
    return lam, eps


def declination_astronomical(t_unix: float) -> float:
    """Apparent solar declination (rad) at Unix time ``t_unix``: sin δ = sin ε sin λ.

    Accuracy about 0.01° over 1950–2050 and a few hundredths of a degree over 1900–2030.
    """
    lam, eps = _ecliptic_longitude(t_unix)
    return math.asin(math.sin(eps) * math.sin(lam))


def sun_direction_equatorial(t_unix: float) -> tuple[float, float, float]:
    """Unit vector to the Sun in the inertial equatorial frame (X toward the vernal equinox, Z
    along the spin axis) at Unix time ``t_unix``: (cos λ, cos ε sin λ, sin ε sin λ) (the Sun's
    annual motion; same accuracy as :func:`declination_astronomical`)."""
    lam, eps = _ecliptic_longitude(t_unix)
    sl = math.sin(lam)
    return (math.cos(lam), math.cos(eps) * sl, math.sin(eps) * sl)


#: Earth rotation rate of the GMST formula below: 360.98564736629° per day of 86400 s, rad/s
OMEGA_GMST = 360.98564736629 * _DEG / 86400.0


def greenwich_sidereal_angle(t_unix: float) -> float:
    """Greenwich mean sidereal angle Θ_G (rad, in [0, 2π)) at Unix time ``t_unix`` (UT1 ≈ UTC).

    IAU 1982: GMST = 280.46061837° + 360.98564736629° D + 0.000387933° T² − T³/38710000°,
    D = JD − 2451545.0, T = D/36525 (the angle from the vernal equinox to Greenwich).
    """
    d = t_unix / 86400.0 + _JD_UNIX_EPOCH - _J2000
    tc = d / 36525.0
    deg = 280.46061837 + 360.98564736629 * d + 0.000387933 * tc * tc - tc * tc * tc / 38710000.0
    return math.fmod(deg, 360.0) * _DEG % (2.0 * math.pi)


def sun_direction(declination: float) -> tuple[float, float, float]:
    """Unit vector to the Sun in the thesis's inertial frame: (cos δ, 0, sin δ) (FLAG T2)."""
    return (math.cos(declination), 0.0, math.sin(declination))


def hour_angle(r_eci: tuple[float, float, float]) -> float:
    """Hour angle of the sub-vehicle point, HRANG = atan2(Y, X) (rad, in (−π, π]; FLAG O1)."""
    return math.atan2(r_eci[1], r_eci[0])


def local_solar_time(hrang: float) -> float:
    """Local solar time (h) = 12 h + HRANG/15°, wrapped to [0, 24)."""
    t = 12.0 + hrang / (15.0 * _DEG)
    t = math.fmod(t, 24.0)
    if t < 0.0:
        t += 24.0
    if t >= 24.0:  # fmod of a value a hair below 24 after the shift
        t -= 24.0
    return t


def cos_zenith(latitude: float, declination: float, hrang: float) -> float:
    """cos z = sin LAT sin δ + cos LAT cos δ cos HRANG (eq 98)."""
    return math.sin(latitude) * math.sin(declination) + math.cos(latitude) * math.cos(declination) * math.cos(hrang)


def in_cylindrical_shadow(
    r_eci: tuple[float, float, float], sun: tuple[float, float, float], earth_radius: float = R_EARTH
) -> bool:
    """Cylindrical Earth shadow (FLAG T2): r·ŝ < 0 and |r − (r·ŝ) ŝ| < R_E."""
    x, y, z = r_eci
    d = x * sun[0] + y * sun[1] + z * sun[2]
    if d >= 0.0:
        return False
    px = x - d * sun[0]
    py = y - d * sun[1]
    pz = z - d * sun[2]
    return px * px + py * py + pz * pz < earth_radius * earth_radius


def earth_view_factor(r: float, earth_radius: float = R_EARTH) -> float:
    """F = (θ − sin θ cos θ)/π, θ = asin(R_E/r) (eq 100b); requires r > R_E."""
    if not r > earth_radius:
        raise ModelRangeError(f"sun: earth view factor needs r > R_E = {earth_radius} m, got r = {r} m")
    th = math.asin(earth_radius / r)
    return (th - math.sin(th) * math.cos(th)) / math.pi


def geometry(
    r_eci: Vec3, r: float, latitude: float, declination: float, sun: Vec3, hrang: float, earth_radius: float = R_EARTH
) -> tuple[float, bool, float, float]:
    """(cos z, in shadow, Earth view factor, local solar time) of the vehicle at ``r_eci`` (|r| = ``r``):
    :func:`cos_zenith`, :func:`in_cylindrical_shadow`, :func:`earth_view_factor`,
    :func:`local_solar_time` in one call, compiled when the kernel is built (bit-identical to
    :func:`geometry_pure`, which runs where the kernel declines: r ≤ R_E)."""
    if _K is not None:
        x, y, z = r_eci
        out = _K.sun_geometry(x, y, z, r, latitude, declination, sun[0], sun[1], sun[2], hrang, earth_radius)
        if out is not None:
            return out
    return geometry_pure(r_eci, r, latitude, declination, sun, hrang, earth_radius)


def geometry_pure(
    r_eci: Vec3, r: float, latitude: float, declination: float, sun: Vec3, hrang: float, earth_radius: float = R_EARTH
) -> tuple[float, bool, float, float]:
    """:func:`geometry` in Python: the reference of the kernel."""
    return (
        cos_zenith(latitude, declination, hrang),
        in_cylindrical_shadow(r_eci, sun, earth_radius),
        earth_view_factor(r, earth_radius),
        local_solar_time(hrang),
    )

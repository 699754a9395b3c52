"""Axially symmetric (zonal) gravity of the Earth to J4 (model-notes §13, thesis §4.2.2).

Eq. 125 of the thesis::

    a_g = −(μ/r²) { î_r − Σ_{k=2..4} J_k (R_E/r)^k [ P'_{k+1}(cos φ) î_r − P'_k(cos φ) î_z ] }

with φ the geocentric co-latitude (cos φ = z/r), P'_k = dP_k/dx the derivatives of the
Legendre polynomials of eq. 127 and J2..J4 of eq. 126 (the values of
:mod:`components.constants`).  The first term is the point mass; the sum is the
*disturbing* gravitational acceleration a_dGRAV that enters the perturbation equations
(eq. 131).  The sum is the gradient of U_k = −(μ/r) J_k (R_E/r)^k P_k(cos φ), because
P'_{k+1}(x) = x P'_k(x) + (k + 1) P_k(x).  For k = 2 it reduces to the textbook
−(3/2) J2 μ R_E²/r⁴ [(1 − 5x²) î_r + 2x î_z] (checked in the tests).

Plain ``math`` floats: this runs four times per RK4 step inside the orbit component.
"""

from __future__ import annotations

import math

from components.constants import J2, J3, J4, MU_EARTH, R_EARTH

#: Allowed values of the zonal degree (0 = point mass only).
ZONAL_DEGREES = (0, 2, 3, 4)


def legendre(k: int, x: float) -> float:
    """Legendre polynomial P_k(x) for k = 0..5 (eq. 127)."""
    if k == 0:
        return 1.0
    if k == 1:
        return x
    if k == 2:
        return 0.5 * (3.0 * x * x - 1.0)
    if k == 3:
        return 0.5 * (5.0 * x * x * x - 3.0 * x)
    if k == 4:
        x2 = x * x
        return (35.0 * x2 * x2 - 30.0 * x2 + 3.0) / 8.0
    if k == 5:
        x2 = x * x
        return (63.0 * x2 * x2 * x - 70.0 * x2 * x + 15.0 * x) / 8.0
    raise ValueError(f"legendre: degree k = {k} not in 0..5")


def legendre_derivative(k: int, x: float) -> float:
    """P'_k(x) = dP_k/dx for k = 0..5 (derivatives of eq. 127)."""
    if k == 0:
        return 0.0
    if k == 1:
        return 1.0
    if k == 2:
        return 3.0 * x
    if k == 3:
        return 0.5 * (15.0 * x * x - 3.0)
    if k == 4:
        return 0.5 * (35.0 * x * x * x - 15.0 * x)
    if k == 5:
        x2 = x * x
        return (315.0 * x2 * x2 - 210.0 * x2 + 15.0) / 8.0
    raise ValueError(f"legendre_derivative: degree k = {k} not in 0..5")


def zonal_perturbation(
    x: float,
    y: float,
    z: float,
    degree: int = 4,
    mu: float = MU_EARTH,
    r_e: float = R_EARTH,
    j2: float = J2,
    j3: float = J3,
    j4: float = J4,
) -> tuple[float, float, float]:
    """Disturbing zonal acceleration a_dGRAV (the J2..J_degree sum of eq. 125), m/s², in eci.

    ``degree`` is 0 (returns zero), 2, 3 or 4.  Position in m in any frame whose Z axis is
    the Earth's spin axis (the eci frame of §4.2.1).
    """
    r2 = x * x + y * y + z * z
    r = math.sqrt(r2)
    if degree == 0:
        return (0.0, 0.0, 0.0)
    c = z / r  # cos φ, φ = geocentric co-latitude
    c2 = c * c
    q = r_e / r
    q2 = q * q
    g = mu / r2
    # radial coefficient A_r = Σ J_k q^k P'_{k+1}(c), axial coefficient A_z = −Σ J_k q^k P'_k(c)
    ar = j2 * q2 * 0.5 * (15.0 * c2 - 3.0)
    az = -j2 * q2 * 3.0 * c
    if degree >= 3:
        q3 = q2 * q
        ar += j3 * q3 * 0.5 * (35.0 * c2 * c - 15.0 * c)
        az -= j3 * q3 * 0.5 * (15.0 * c2 - 3.0)
    if degree >= 4:
        q4 = q2 * q2
        ar += j4 * q4 * (315.0 * c2 * c2 - 210.0 * c2 + 15.0) / 8.0
        az -= j4 * q4 * 0.5 * (35.0 * c2 * c - 15.0 * c)
    ar *= g / r  # multiply î_r = r_vec / r
    return (ar * x, ar * y, ar * z + g * az)


def zonal_perturbation_generic(
    x: float, y: float, z: float, degree: int = 4, mu: float = MU_EARTH, r_e: float = R_EARTH
) -> tuple[float, float, float]:
    """Eq. 125 disturbing term written literally with :func:`legendre_derivative` (slow; for tests)."""
    r = math.sqrt(x * x + y * y + z * z)
    c = z / r
    jk = {2: J2, 3: J3, 4: J4}
    ar = 0.0
    az = 0.0
    for k in range(2, degree + 1):
        f = jk[k] * (r_e / r) ** k
        ar += f * legendre_derivative(k + 1, c)
        az -= f * legendre_derivative(k, c)
    g = mu / (r * r)
    return (g * ar * x / r, g * ar * y / r, g * (ar * z / r + az))


def gravity_acceleration(
    x: float, y: float, z: float, degree: int = 4, mu: float = MU_EARTH, r_e: float = R_EARTH
) -> tuple[float, float, float]:
    """Full eq. 125: point mass plus the zonal terms up to ``degree``, m/s², eci."""
    r2 = x * x + y * y + z * z
    r3 = r2 * math.sqrt(r2)
    dx, dy, dz = zonal_perturbation(x, y, z, degree, mu, r_e)
    k = -mu / r3
    return (k * x + dx, k * y + dy, k * z + dz)


def zonal_potential(x: float, y: float, z: float, degree: int = 4, mu: float = MU_EARTH, r_e: float = R_EARTH) -> float:
    """Disturbing potential U_d = −(μ/r) Σ J_k (R_E/r)^k P_k(z/r), m²/s²; a_dGRAV = ∇U_d."""
    r = math.sqrt(x * x + y * y + z * z)
    c = z / r
    jk = {2: J2, 3: J3, 4: J4}
    return -(mu / r) * sum(jk[k] * (r_e / r) ** k * legendre(k, c) for k in range(2, degree + 1))


def zonal_radial_margin(degree: int, semimajor_axis: float) -> float:
    """Margin (m) on |r| for the short-period oscillation by the zonal harmonics, 1.5 J2 R_E²/a
    (twice the largest J2 radial term, (3/4) J2 R_E²/a); 0 for a point mass (degree < 2)."""
    return 0.0 if degree < 2 else 1.5 * J2 * R_EARTH * R_EARTH / semimajor_axis

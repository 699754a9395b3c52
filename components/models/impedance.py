"""Ionospheric radiation impedance Z_I (model-notes §6, thesis §2.6, eq. 113a–c).

Curve fits to Wang's wave-radiation code at B = 0.4 G, in x = n_e[cm⁻³]/1e6
(= n_e[m⁻³]/1e12)::

    fit_3m   (3 m radius end connector; baseline, also used for bare tethers):
             Z_I = 0.055 − 0.168 x^(−1.2) + 0.911/x      Ω        (eq. 113a)
    fit_1m   (1 m diameter, FLAG Z1):
             Z_I = −0.224 − 2.339 x^(−1.2) + 10.71/x     Ω        (eq. 113b)
    fit_0_5m (0.5 m diameter):
             Z_I = 0.190 + 1.917 x^(−1.2) + 16.558/x     Ω        (eq. 113c)
    fixed    Z_I = constant (the "fixed impedance" runs of Fig. 40e use 100, 200, 300 Ω)

FLAG Z3: eqs 113a/b go negative or non-monotonic outside about x ∈ [0.05, 5]; x is clamped
to ``[x_min, x_max]`` (parameters, default [0.05, 5]) and Z_I to ≥ 0.  FLAG Z2: the fits,
not the ranges quoted in §5.9, define the model.
"""

from __future__ import annotations

from typing import NamedTuple

#: Allowed values of the impedance model.
IMPEDANCE_MODELS = ("fit_3m", "fit_1m", "fit_0_5m", "fixed")
#: Coefficients (c0, c1, c2) of Z_I = c0 + c1 x^(−1.2) + c2/x for each fit.
FITS = {
    "fit_3m": (0.055, -0.168, 0.911),
    "fit_1m": (-0.224, -2.339, 10.71),
    "fit_0_5m": (0.190, 1.917, 16.558),
}
#: Default clamp range of x (FLAG Z3).
X_MIN_DEFAULT = 0.05
X_MAX_DEFAULT = 5.0


class Impedance(NamedTuple):
    """Result of :func:`radiation_impedance`."""

    value: float  #: Z_I, Ω (≥ 0)
    x: float  #: x = n_e[cm⁻³]/1e6 actually used (after the clamp)
    clamped: bool  #: True if x or Z_I was clamped (FLAG Z3)


def impedance_fit(x: float, model: str = "fit_3m") -> float:
    """Raw curve fit Z_I(x), Ω (eq. 113a/b/c), without any clamp."""
    try:
        c0, c1, c2 = FITS[model]
    except KeyError:
        raise ValueError(f"impedance model {model!r} is not a fit; use one of {list(FITS)}") from None
    return c0 + c1 * x**-1.2 + c2 / x


def radiation_impedance(
    n_e: float,
    model: str = "fit_3m",
    *,
    fixed: float = 0.0,
    x_min: float = X_MIN_DEFAULT,
    x_max: float = X_MAX_DEFAULT,
) -> Impedance:
    """Radiation impedance at ambient electron density ``n_e`` (m⁻³), eq. 113a–c with FLAG Z3 clamps.

    Parameters
    ----------
    n_e:
        Ambient electron density at the vehicle, m⁻³ (> 0 for the fits).
    model:
        ``fit_3m`` (113a, default), ``fit_1m`` (113b), ``fit_0_5m`` (113c) or ``fixed``.
    fixed:
        Z_I for ``model = "fixed"``, Ω.
    x_min, x_max:
        Clamp range of x = n_e[cm⁻³]/1e6 (FLAG Z3).
    """
    if model == "fixed":
        return Impedance(float(fixed), n_e * 1e-12, False)
    if not n_e > 0.0:
        raise ValueError(f"n_e = {n_e!r} m-3: the impedance fits need an electron density > 0")
    x = n_e * 1e-12
    clamped = False
    if x < x_min:
        x, clamped = x_min, True
    elif x > x_max:
        x, clamped = x_max, True
    z = impedance_fit(x, model)
    if z < 0.0:
        z, clamped = 0.0, True
    return Impedance(z, x, clamped)

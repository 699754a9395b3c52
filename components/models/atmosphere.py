"""Neutral atmosphere density (model-notes §9, eq 103a,b; used for drag eq 128 and heating eq 102).

``thesis`` (default) — the thesis's model (§2.5.5, after its ref. [8]); z in km, ρ in kg/m³::

    70 ≤ z < 118 km:   ρ = 11 exp(−z/6)
    118 ≤ z < 200 km:  ρ = (z − 95)^(−3) / 2600
    z ≥ 200 km:        ρ = 1.47e-16 T_ex (3000 − T_ex) / (1 + 2.9 (z − 200)/T_ex)^10          (103a)
    T_ex = 1100 (1 + 0.12 cos HRANG)                                                        (103b)

with HRANG the hour angle of the sub-vehicle point (0 at local noon) and z the altitude
above the R_E sphere. Reference: ρ(300 km, T_ex = 1100 K) = 2.96e-11 kg/m³. Below 70 km the
model is undefined (ModelRangeError).

``msis`` — NRLMSIS 2.1 (or 2.0 / NRLMSISE-00) through ``pymsis.calculate`` (total mass
density, output column 0, kg/m³), driven by F10.7 = F10.7a (from the sunspot number, FLAG
F3) and a constant daily Ap. A single pymsis call costs ≈ 60 µs, so MSIS is evaluated once
per UT day on a (UT, lon, lat, alt) grid over the orbit's band and interpolated per step
(quadrilinear in log ρ, :mod:`components.models.daygrid`). The grid covers the closed UT
day [0 h, 24 h], its 24 h node being 00:00 UT of the next date, so ρ is continuous across
0 UT between days. Inputs are geodetic.
"""

from __future__ import annotations

import math

import numpy as np

from components.models.daygrid import DailyGridModel, GridSpec
from components.models.errors import ModelRangeError

#: altitude range (m) of NRLMSIS (surface to the exobase)
MSIS_ALTITUDE_LIMITS = (0.0, 1000e3)
#: altitude range (m) of the thesis atmosphere, eq. 103a (its floor is 70 km; no ceiling)
THESIS_ALTITUDE_LIMITS = (70e3, math.inf)
MSIS_VERSIONS = ("2.1", "2.0", "0")


def exospheric_temperature(hrang: float, t_mean: float = 1100.0, amplitude: float = 0.12) -> float:
    """T_ex = 1100 (1 + 0.12 cos HRANG) in K (eq 103b)."""
    return t_mean * (1.0 + amplitude * math.cos(hrang))


def thesis_density(altitude: float, t_ex: float) -> float:
    """Thesis atmosphere ρ (kg/m³) at ``altitude`` (m above the R_E sphere) and T_ex (K), eq 103a."""
    z = altitude * 1e-3
    if z >= 200.0:
        if not 0.0 < t_ex < 3000.0:
            raise ModelRangeError(f"atmosphere eq 103a: T_ex = {t_ex} K must be in (0, 3000) K")
        return 1.47e-16 * t_ex * (3000.0 - t_ex) / (1.0 + 2.9 * (z - 200.0) / t_ex) ** 10
    if z >= 118.0:
        return (z - 95.0) ** -3 / 2600.0
    if z >= 70.0:
        return 11.0 * math.exp(-z / 6.0)
    raise ModelRangeError(f"atmosphere eq 103a: altitude {z:.3f} km below the model's 70 km floor")


def msis_density_direct(
    t_unix: np.ndarray | float,
    lon_deg: np.ndarray | float,
    lat_deg: np.ndarray | float,
    alt_km: np.ndarray | float,
    f107: float,
    ap: float = 4.0,
    version: str = "2.1",
) -> np.ndarray:
    """Direct pymsis mass density (kg/m³) on aligned (fly-through) arrays of points."""
    import pymsis

    t = np.atleast_1d(np.asarray(t_unix, dtype=float))
    lon = np.broadcast_to(np.asarray(lon_deg, dtype=float), t.shape)
    lat = np.broadcast_to(np.asarray(lat_deg, dtype=float), t.shape)
    alt = np.broadcast_to(np.asarray(alt_km, dtype=float), t.shape)
    dates = (np.round(t * 1e6).astype("int64")).astype("datetime64[us]")
    n = t.size
    out = pymsis.calculate(
        dates, lon, lat, alt, np.full(n, f107), np.full(n, f107), np.full((n, 7), ap), version=version
    )
    return np.asarray(out, dtype=float).reshape(n, 11)[:, 0]


class MSISAtmosphere:
    """NRLMSIS mass density on daily grids, interpolated per call.

    Parameters
    ----------
    f107:
        F10.7 (daily and 81-day mean, sfu).
    ap:
        Daily Ap index.
    version:
        "2.1" | "2.0" | "0" (NRLMSISE-00).
    spec, lat_half_width, alt_margin:
        Grid steps and initial band (see :class:`components.models.daygrid.DailyGridModel`).
    share_grids:
        Share the day grids with every MSISAtmosphere of the process with the same F10.7, Ap,
        version, grid steps and band (process-wide LRU cache of
        :mod:`components.models.daygrid`; bit-identical values, the builder runs once).
    """

    def __init__(
        self,
        f107: float,
        ap: float = 4.0,
        version: str = "2.1",
        spec: GridSpec | None = None,
        lat_half_width: float = math.radians(1.0),
        alt_margin: float = 100e3,
        share_grids: bool = False,
    ) -> None:
        if version not in MSIS_VERSIONS:
            raise ModelRangeError(f"MSIS: version = {version!r} must be one of {list(MSIS_VERSIONS)}")
        self.f107 = float(f107)
        self.ap = float(ap)
        self.version = version
        self.grid = DailyGridModel(
            "atmosphere (NRLMSIS)",
            self._build,
            spec or GridSpec(),
            lat_half_width,
            alt_margin,
            MSIS_ALTITUDE_LIMITS,
            log=True,
            cache_key=("msis", self.f107, self.ap, version) if share_grids else None,
        )

    def _build(self, day: int, ut: np.ndarray, lon: np.ndarray, lat: np.ndarray, alt: np.ndarray) -> np.ndarray:
        """ρ (kg/m³) at UT nodes × points (lon[i], lat[i]) × altitudes, shape (n_ut, n_points, n_alt).

        pymsis's fly-through mode (aligned arrays, one entry per point and altitude) on each UT's
        date: the same per-point inputs (float32) and values as its grid mode.
        """
        import pymsis

        n = lon.size * alt.size
        lon_d = np.repeat(np.degrees(lon), alt.size)
        lat_d = np.repeat(np.degrees(lat), alt.size)
        alt_k = np.tile(alt / 1e3, lon.size)
        f = np.full(n, self.f107)
        aps = np.full((n, 7), self.ap)
        out = np.empty((ut.size, lon.size, alt.size))
        for i, u in enumerate(ut):
            dates = np.full(n, np.datetime64(int(day) * 86400 + int(round(u)), "s"))
            res = pymsis.calculate(dates, lon_d, lat_d, alt_k, f, f, aps, version=self.version)
            out[i] = np.asarray(res, dtype=float).reshape(n, 11)[:, 0].reshape(lon.size, alt.size)
        return out

    def density(self, t_unix: float, longitude: float, latitude: float, altitude: float) -> float:
        """ρ (kg/m³) at Unix time, east longitude and geodetic latitude (rad), geodetic height (m)."""
        return self.grid.value_at(t_unix, longitude, latitude, altitude)

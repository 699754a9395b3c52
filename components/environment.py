"""The environment component: geomagnetic field, ionosphere, neutral atmosphere and the Sun.

Thesis §2.5.5, §3, §4.2.1; model-notes §9 (atmosphere and thermal inputs), §12, FLAGs F1–F3,
G6, T2, T5, O1. Every step it evaluates, at the vehicle position given by the orbit:

* B from our IGRF evaluator (:mod:`components.models.igrf`, eqs 120–123) at the geocentric
  (r, latitude, longitude), rotated NED → ECEF → ECI with the Earth rotation angle Θ
  (FLAG F2). Coefficient epoch (FLAG F1): the UT day of the run (coefficients interpolated
  at 12:00 UT of each day: ≤ 0.3 nT from the exact epoch) or the fixed ``igrf_epoch``.
* n_e from PyIRI (daily grid, interpolated; :mod:`components.models.ionosphere`, FLAG F3) or
  a constant; T_e from the FLAG G6 day/night model or a constant; J_e∞ by eq 10e.
* ρ_atm from the thesis model (eq 103a,b) or NRLMSIS 2.x (daily grid).
* Sun: declination (thesis formula or astronomical, fixed over the run, FLAG T5), direction
  (cos δ, 0, sin δ) (FLAG T2), hour angle HRANG = atan2(Y, X) (FLAG O1), local solar time,
  cos z (eq 98), cylindrical shadow (FLAG T2) and Earth view factor (eq 100b).  With
  ``frame = inertial`` (X toward the vernal equinox, from ``orbit.frame``) the Sun moves along
  the ecliptic: its direction and declination are evaluated at every step and HRANG is the
  vehicle's right ascension minus the Sun's.

Inputs are used as follows: r = |r_eci| for IGRF, the shadow, the view factor and the
geodetic conversion; ``latitude`` (geocentric) and ``longitude`` (east, Earth-fixed) for
IGRF, eq 98 and the grids; ``altitude`` (above the R_E sphere) for the thesis atmosphere
and for PyIRI/MSIS when ``height_reference = "sphere"``; Θ for the ECI rotation. ``v_eci``
is accepted (design.md signal table) but no environment model uses it.

Time: Unix time = ``epoch_unix`` + t; UT of day and the calendar date derive from it.

Speed: the numerical work of a step (the IGRF field and its rotation, the geodetic
conversion, the day-grid interpolation, the Sun geometry) runs in the compiled kernel
``components/kernels/igrf.pyx`` when it is built, bit-identical to the pure-Python functions
it stands behind (docs/environment.md, "Performance").

The component has no hidden state: the IGRF coefficient cache and the PyIRI/MSIS daily
grids are deterministic functions of (day, position) (:mod:`components.models.daygrid`),
so ``STATE_ATTRS`` is empty. The grid nodes are built where the vehicle goes: when a step
needs a missing node, those along the ground track predicted for the next 3 h from
(r_eci, v_eci, Θ) (:meth:`Environment._predict_track`, two-body motion), in a few PyIRI/pymsis
calls (≈ 0.2 s of PyIRI per day on the equator, ≈ 0.35–0.45 s at 97.8°, plus its import). A day grid covers the
closed UT interval [0 h, 24 h] (its 24 h node is 00:00 UT of the next date), so a sample
exactly at 24:00 UT uses it and a one-day run from 00:00 UT starts one grid per model; n_e
and ρ are continuous across 0 UT.

The day grids are shared process-wide (``share_grids=True``; bounded LRU cache of
:mod:`components.models.daygrid`, ``GRID_CACHE_SIZE`` grids per model kind): a second
Environment with the same F10.7, PyIRI engine/foF2 map or MSIS Ap/version, grid steps, day
and band — the next scenario of a design-point solve or sweep in the same process — reuses
the grid objects instead of rebuilding them. Exact-key reuse only, so its outputs are
bit-identical to a run with an empty cache (``clear_grid_cache()``). ``height_reference``
is not part of the key: it changes the coordinates the environment asks for (hence the
band), not the value at a node.
"""

from __future__ import annotations

import datetime as _dt
import math
from typing import Any

import numpy as np

from components.constants import DEFAULT_EPOCH_UNIX, R_EARTH
from components.contract import Component, FieldProblem, Kind, choice, inp, out, par
from components.models import daygrid, sun
from components.models.atmosphere import (
    MSIS_ALTITUDE_LIMITS,
    MSIS_VERSIONS,
    THESIS_ALTITUDE_LIMITS,
    MSISAtmosphere,
    exospheric_temperature,
    thesis_density,
)
from components.models.daygrid import GridSpec
from components.models.equinoctial import apsis_altitudes
from components.models.geodesy import geocentric_to_geodetic, geocentric_to_geodetic_many
from components.models.gravity import zonal_radial_margin
from components.models.igrf import IGRF, decimal_year_to_unix, load_coefficients
from components.models.ionosphere import (
    PYIRI_ALTITUDE_LIMITS,
    PyIRIIonosphere,
    electron_temperature_day_night,
    f107_from_sunspot_number,
    saturation_current_density,
)
from components.models.track import ground_track

_DEG = math.pi / 180.0
#: IGRF-14 coverage, 1900-01-01T00:00Z … 2030-01-01T00:00Z
EPOCH_MIN = -2208988800.0
EPOCH_MAX = 1893456000.0
_R_START = R_EARTH + 300e3


class Environment(Component):
    """Geomagnetic field, plasma, neutral density and Sun geometry at the vehicle (§3, §2.5.5)."""

    name = "environment"

    SIGNALS = (
        # --- inputs ---------------------------------------------------------------------
        inp(
            "r_eci",
            "m",
            "position of the centre of mass",
            "orbit.r_eci",
            start=(_R_START, 0.0, 0.0),
            size=3,
            frame="eci",
        ),
        inp(
            "v_eci",
            "m/s",
            "inertial velocity (accepted, not used by the environment models)",
            "orbit.v_eci",
            start=(0.0, 7725.84, 0.0),
            size=3,
            frame="eci",
        ),
        inp(
            "latitude",
            "rad",
            "geocentric latitude, north positive",
            "orbit.latitude",
            start=0.0,
            min=-0.5 * math.pi,
            max=0.5 * math.pi,
        ),
        inp("longitude", "rad", "east longitude, Earth-fixed", "orbit.longitude", start=0.0),
        inp("altitude", "m", "altitude above the R_E sphere", "orbit.altitude", start=300e3),
        inp(
            "earth_rotation_angle",
            "rad",
            "Θ(t), angle from inertial X to Greenwich",
            "orbit.earth_rotation_angle",
            start=0.0,
        ),
        # --- parameters -------------------------------------------------------------------
        par(
            "epoch_unix",
            "s",
            "epoch = simulation time 0, s since 1970-01-01T00:00:00 UTC (sets UT, date, month)",
            DEFAULT_EPOCH_UNIX,
            min=EPOCH_MIN,
            max=EPOCH_MAX,
            flag="O1",
        ),
        par(
            "sunspot_number",
            "1",
            "12-month mean sunspot number R12 (thesis: 60); F10.7 by PyIRI's R12_2_F107",
            60.0,
            min=0.0,
            max=400.0,
            flag="F3",
        ),
        par(
            "f107_override",
            "sfu",
            "F10.7 given directly to PyIRI/MSIS; 0 = derive from sunspot_number",
            0.0,
            min=0.0,
            max=400.0,
            flag="F3",
        ),
        choice(
            "atmosphere_model", "neutral density: thesis (eq 103a,b) or msis (NRLMSIS via pymsis)", ("thesis", "msis")
        ),
        choice(
            "ionosphere_model",
            "electron density/temperature: pyiri (daily grid) or constant",
            ("pyiri", "constant"),
            flag="F3",
        ),
        choice(
            "pyiri_library",
            "PyIRI engine: main (CCIR/URSI maps, Forsythe 2023) or sh (spherical harmonics)",
            ("main", "sh"),
            flag="F3",
        ),
        choice(
            "pyiri_fof2_coefficients", "foF2 coefficient maps: ccir (as in IRI-86) or ursi", ("ccir", "ursi"), flag="F3"
        ),
        choice(
            "electron_temperature_model",
            "T_e with pyiri: day_night (FLAG G6 blend in cos z) or constant",
            ("day_night", "constant"),
            flag="G6",
        ),
        par(
            "n_e_constant", "m-3", "electron density used when ionosphere_model = constant", 1.0e12, min=0.0, max=1.0e14
        ),
        par(
            "t_e_constant",
            "K",
            "electron temperature when ionosphere_model or electron_temperature_model = constant",
            1500.0,
            min=100.0,
            max=1.0e5,
            flag="G6",
        ),
        par(
            "t_e_night",
            "K",
            "FLAG G6 night-side electron temperature (cos z ≪ t_e_blend_center)",
            1000.0,
            min=100.0,
            max=1.0e5,
            flag="G6",
        ),
        par(
            "t_e_day",
            "K",
            "FLAG G6 day-side electron temperature (cos z ≫ t_e_blend_center)",
            2500.0,
            min=100.0,
            max=1.0e5,
            flag="G6",
        ),
        par(
            "t_e_blend_center",
            "1",
            "cos z at the middle of the day/night T_e transition",
            0.0,
            min=-1.0,
            max=1.0,
            flag="G6",
        ),
        par(
            "t_e_blend_width",
            "1",
            "width w of the tanh((cos z − c0)/w) T_e transition",
            0.1,
            min=1e-3,
            max=2.0,
            flag="G6",
        ),
        par(
            "igrf_epoch",
            "yr",
            "IGRF coefficient epoch (decimal year, fixed); 0 = the run's date (per UT day)",
            0.0,
            min=0.0,
            max=2030.0,
            flag="F1",
        ),
        par(
            "igrf_degree",
            "",
            "IGRF truncation degree (IGRF-14: 13; DGRF-1980 was published to 10)",
            13,
            kind=Kind.INTEGER,
            min=1,
            max=13,
            flag="F1",
        ),
        choice(
            "frame",
            "thesis: Sun fixed at (cos δ, 0, sin δ) (FLAG T2); inertial: X toward the vernal equinox, "
            "the Sun on the ecliptic at each instant (set from orbit.frame)",
            ("thesis", "inertial"),
            "thesis",
            flag="O1",
        ),
        choice(
            "declination_model",
            "solar declination of the thesis frame: thesis (−23.5° cos(πM/6), month of the epoch) or "
            "astronomical (at the epoch); fixed over the run",
            ("thesis", "astronomical"),
            flag="T5",
        ),
        choice(
            "height_reference",
            "coordinates given to PyIRI/MSIS: geodetic (WGS-84 lat/height) or sphere "
            "(geocentric lat, altitude above R_E)",
            ("geodetic", "sphere"),
        ),
        par("msis_ap", "1", "daily Ap index for NRLMSIS", 4.0, min=0.0, max=400.0),
        choice("msis_version", "NRLMSIS version", MSIS_VERSIONS, "2.1"),
        par(
            "band_latitude",
            "rad",
            "half-width of the latitude band of the PyIRI/MSIS grids (set from the "
            "inclination); widened automatically if the vehicle leaves it",
            1.0 * _DEG,
            min=0.0,
            max=0.5 * math.pi,
        ),
        par(
            "grid_altitude_margin",
            "m",
            "PyIRI/MSIS grid altitude band = initial altitude ± this (widened when left)",
            100e3,
            min=10e3,
            max=1000e3,
        ),
        par("grid_ut_step", "s", "UT step of the daily grids (must divide 86400 s)", 900.0, min=60.0, max=3600.0),
        par(
            "grid_longitude_step",
            "rad",
            "longitude step of the daily grids (must divide 2π)",
            5.0 * _DEG,
            min=0.25 * _DEG,
            max=30.0 * _DEG,
        ),
        par(
            "grid_latitude_step",
            "rad",
            "latitude step of the daily grids (must divide π/2)",
            2.0 * _DEG,
            min=0.25 * _DEG,
            max=15.0 * _DEG,
        ),
        par("grid_altitude_step", "m", "altitude step of the daily grids", 10e3, min=1e3, max=100e3),
        # --- outputs --------------------------------------------------------------------
        out(
            "b_eci",
            "T",
            "geomagnetic field (IGRF, eqs 120–123) in the inertial frame (FLAG F2)",
            start=(0.0, 0.0, 0.0),
            size=3,
            frame="eci",
        ),
        out("b_magnitude", "T", "|B|"),
        out("b_north", "T", "geocentric north component of B (−B_θ)"),
        out("b_east", "T", "east component of B (B_φ)"),
        out("b_down", "T", "downward component of B (−B_r; > 0 in the northern magnetic hemisphere)"),
        out("n_e", "m-3", "ambient electron density"),
        out("t_e", "K", "ambient electron temperature (FLAG G6)"),
        out("j_e_sat", "A/m2", "ambient electron saturation current density J_e∞ = e n_e sqrt(kT_e/(2π m_e)), eq 10e"),
        out("rho_atm", "kg/m3", "neutral mass density (eq 103a,b or NRLMSIS)"),
        out("exospheric_temperature", "K", "T_ex = 1100(1 + 0.12 cos HRANG), eq 103b (used by the thesis model)"),
        out(
            "sun_eci",
            "1",
            "unit vector to the Sun: (cos δ, 0, sin δ) in the thesis frame (FLAG T2); on the ecliptic (inertial)",
            start=(1.0, 0.0, 0.0),
            size=3,
            frame="eci",
        ),
        out("solar_declination", "rad", "solar declination δ (thesis frame: fixed over the run, FLAG T5)"),
        out(
            "hour_angle",
            "rad",
            "hour angle of the sub-vehicle point, atan2(Y, X) − RA of the Sun; 0 at noon, > 0 afternoon (FLAG O1)",
        ),
        out("local_solar_time", "h", "12 h + HRANG/15°, in [0, 24)"),
        out("cos_zenith", "1", "cos of the solar zenith angle of the sub-vehicle point, eq 98"),
        out("in_eclipse", "", "vehicle inside the cylindrical Earth shadow (FLAG T2)", start=False, kind=Kind.BOOLEAN),
        out("earth_view_factor", "1", "F = (θ − sinθ cosθ)/π, θ = asin(R_E/r), eq 100b"),
        out("f107", "sfu", "F10.7 used by PyIRI and MSIS"),
    )

    STATE_ATTRS = ()

    @classmethod
    def altitude_ranges(cls, params) -> list[tuple[str, tuple[float, float], bool]]:  # noqa: ANN001
        """(model, (lowest, highest) altitude in m, geodetic height?) of every altitude-bounded model in use."""
        geodetic = params["height_reference"] == "geodetic"
        ranges = []
        if params["ionosphere_model"] == "pyiri":
            ranges.append(("ionosphere_model = pyiri (PyIRI)", PYIRI_ALTITUDE_LIMITS, geodetic))
        if params["atmosphere_model"] == "msis":
            ranges.append(("atmosphere_model = msis (NRLMSIS)", MSIS_ALTITUDE_LIMITS, geodetic))
        else:
            ranges.append(("atmosphere_model = thesis (eq. 103a)", THESIS_ALTITUDE_LIMITS, False))
        return ranges

    @classmethod
    def floor_altitude(cls, params) -> float:  # noqa: ANN001
        """The lowest altitude (m above the sphere) every model in use still covers (the re-entry floor)."""
        return max([0.0, *(lo for _, (lo, _), _ in cls.altitude_ranges(params))])

    @classmethod
    def scenario_problems(cls, params, run) -> list[FieldProblem]:  # noqa: ANN001 - see Component
        """The orbit must stay inside the altitude range of the models in use (perigee and apogee of
        the initial orbit, with the zonal-harmonic margin of :func:`zonal_radial_margin` and, for
        geodetic heights, the ellipsoid's offset at the highest latitude reached), a given F10.7 is
        at least the solar minimum's (sunspot number 0), and the run must end inside the IGRF
        coefficients' time span.  Decay by drag below the floor is the
        re-entry event (:meth:`Orbit.scenario_notes`), not a refusal; so is a perigee below a model's
        lower limit when the orbit's re-entry floor (``orbit.reentry_altitude``) is at or above that
        limit: the run ends at the floor before the model is left."""
        env, orbit = params.get(cls.name), params.get("orbit")
        if env is None or orbit is None:
            return []
        perigee, apogee = apsis_altitudes(orbit)
        margin = zonal_radial_margin(orbit["zonal_degree"], R_EARTH + 0.5 * (perigee + apogee))
        inc = orbit["initial_inclination"]
        lat_max = min(inc, math.pi - inc)
        e = orbit["initial_eccentricity"]
        shown = f"perigee {perigee / 1e3:.1f} km, apogee {apogee / 1e3:.1f} km"
        problems = []
        for model, (lo, hi), geodetic in cls.altitude_ranges(env):
            top = apogee + margin
            if geodetic:
                top = geocentric_to_geodetic(lat_max, R_EARTH + top)[1]
            if perigee - margin < lo and orbit.get("reentry_altitude", 0.0) < lo:
                problems.append(
                    FieldProblem(
                        "orbit.initial_altitude",
                        orbit["initial_altitude"],
                        f"the orbit ({shown}; ± {margin / 1e3:.1f} km of J2 oscillation) goes below "
                        f"{lo / 1e3:g} km, the lower limit of environment.{model}",
                    )
                )
            if top > hi:
                problems.append(
                    FieldProblem(
                        "orbit.initial_eccentricity"
                        if e > 0.0 and perigee - margin <= hi
                        else "orbit.initial_altitude",
                        e if e > 0.0 and perigee - margin <= hi else orbit["initial_altitude"],
                        f"the orbit ({shown}) reaches {top / 1e3:.1f} km (J2 oscillation and height reference "
                        f"included), above {hi / 1e3:g} km, the upper limit of environment.{model}",
                    )
                )
        f107_min = f107_from_sunspot_number(0.0)
        if 0.0 < env["f107_override"] < f107_min and (
            env["ionosphere_model"] == "pyiri" or env["atmosphere_model"] == "msis"
        ):
            problems.append(
                FieldProblem(
                    "environment.f107_override",
                    env["f107_override"],
                    f"must be 0 (derive it from sunspot_number) or ≥ {f107_min:g} sfu, the F10.7 of sunspot number 0 "
                    "(PyIRI's R12_2_F107; NRLMSIS gives non-finite densities near 0 sfu)",
                )
            )
        if env["igrf_epoch"] == 0.0:
            t_max = load_coefficients().t_max
            end = env["epoch_unix"] + run.duration_s + run.dt_s
            if end > t_max:
                problems.append(
                    FieldProblem(
                        "duration_s",
                        run.duration_s,
                        f"the run ends after {_dt.datetime.fromtimestamp(t_max, _dt.UTC):%Y-%m-%d}, the end of the "
                        "IGRF-14 coefficients; start earlier, shorten the run or fix environment.igrf_epoch",
                    )
                )
        return problems

    @classmethod
    def densest(cls, altitude: float) -> float:
        """The thesis air at its densest (kg/m³) at ``altitude``: eq. 103a at the largest T_ex of eq. 103b
        (HRANG = 0); an estimate of the densest air the run meets (NRLMSIS at high solar activity can exceed it)."""
        return thesis_density(max(altitude, THESIS_ALTITUDE_LIMITS[0]), exospheric_temperature(0.0))

    # --- parameters -----------------------------------------------------------------------

    def _validate_parameters(self) -> list[FieldProblem]:
        p = self.params
        problems = []
        y = p["igrf_epoch"]
        if y != 0.0 and not 1900.0 <= y <= 2030.0:
            problems.append(FieldProblem("igrf_epoch", y, "must be 0 (the run's date) or in [1900, 2030] yr"))
        spec = self._grid_spec()
        for name, step, total in (
            ("grid_ut_step", spec.ut_step, 86400.0),
            ("grid_longitude_step", spec.lon_step, 2.0 * math.pi),
            ("grid_latitude_step", spec.lat_step, 0.5 * math.pi),
        ):
            n = total / step
            if abs(n - round(n)) > 1e-9 * n:
                problems.append(FieldProblem(name, step, f"must divide {total!r} exactly (a whole number of steps)"))
        return problems

    def _grid_spec(self) -> GridSpec:
        p = self.params
        return GridSpec(p["grid_ut_step"], p["grid_longitude_step"], p["grid_latitude_step"], p["grid_altitude_step"])

    def _setup(self) -> None:
        p = self.params
        self.epoch_unix = p["epoch_unix"]
        self.f107 = p["f107_override"] if p["f107_override"] > 0.0 else f107_from_sunspot_number(p["sunspot_number"])
        # IGRF (FLAG F1)
        coeffs = load_coefficients()
        self._igrf_fixed = p["igrf_epoch"] > 0.0
        t_igrf = decimal_year_to_unix(p["igrf_epoch"]) if self._igrf_fixed else self._igrf_time(self.epoch_unix)
        self._igrf = IGRF(t_igrf, nmax=p["igrf_degree"], coefficients=coeffs)
        self._igrf_t_min, self._igrf_t_max = coeffs.t_min, coeffs.t_max
        self._igrf_day = math.floor(self.epoch_unix / 86400.0)
        # Sun (FLAGs T2, T5); the inertial frame moves it at every evaluation
        self._inertial = p["frame"] == "inertial"
        if p["declination_model"] == "thesis":
            self.declination = sun.declination_thesis(_utc_month(self.epoch_unix))
        else:
            self.declination = sun.declination_astronomical(self.epoch_unix)
        self.sun_eci = sun.sun_direction(self.declination)
        # grids (built lazily at initialize, once the altitude is known)
        spec = self._grid_spec()
        self._iono = None
        if p["ionosphere_model"] == "pyiri":
            self._iono = PyIRIIonosphere(
                self.f107,
                p["pyiri_library"],
                p["pyiri_fof2_coefficients"],
                spec,
                p["band_latitude"],
                p["grid_altitude_margin"],
                share_grids=True,
            )
        self._msis = None
        if p["atmosphere_model"] == "msis":
            self._msis = MSISAtmosphere(
                self.f107,
                p["msis_ap"],
                p["msis_version"],
                spec,
                p["band_latitude"],
                p["grid_altitude_margin"],
                share_grids=True,
            )
        self._geodetic = p["height_reference"] == "geodetic"
        for grid in self.grid_models().values():
            grid.track = self._predict_track  # build the grid nodes along the predicted ground track

    def _igrf_time(self, t_unix: float) -> float:
        """Coefficient time for the UT day of ``t_unix``: its 12:00 UT, clamped to the file's range."""
        day = math.floor(t_unix / 86400.0)
        tc = day * 86400.0 + 43200.0
        c = load_coefficients()
        if c.t_min <= t_unix <= c.t_max:
            tc = min(max(tc, c.t_min), c.t_max)
        else:
            tc = t_unix  # outside the model: let IGRF raise its range error
        return tc

    # --- contract hooks -----------------------------------------------------------------

    def _initialize(self, t_ns: int) -> None:
        self._evaluate(t_ns)

    def _step(self, t_ns: int, dt_ns: int) -> None:
        self._evaluate(t_ns + dt_ns)

    def _evaluate(self, t_ns: int) -> None:
        p = self.params
        t_unix = self.epoch_unix + t_ns * 1e-9
        inp_ = self.inputs
        r_eci = inp_["r_eci"]
        lat = inp_["latitude"]
        lon = inp_["longitude"]
        alt = inp_["altitude"]
        theta = inp_["earth_rotation_angle"]
        x, y, z = r_eci
        r = math.sqrt(x * x + y * y + z * z)

        # geomagnetic field (eqs 120–123, FLAGs F1, F2)
        if not self._igrf_fixed:
            day = math.floor(t_unix / 86400.0)
            if day != self._igrf_day:
                self._igrf.set_time(self._igrf_time(t_unix))
                self._igrf_day = day
            elif not self._igrf_t_min <= t_unix <= self._igrf_t_max:
                self._igrf.set_time(t_unix)  # raises the range error
        b_ned, b = self._igrf.field_ned_eci(r, lat, lon, theta)

        # Sun geometry (eqs 98, 100b; FLAGs T2, O1)
        if self._inertial:  # the Sun's annual motion: right ascension α_s and declination now
            self.sun_eci = sun.sun_direction_equatorial(t_unix)
            self.declination = math.asin(self.sun_eci[2])
            d = math.atan2(y, x) - math.atan2(self.sun_eci[1], self.sun_eci[0])
            hrang = math.atan2(math.sin(d), math.cos(d))
        else:
            hrang = math.atan2(y, x)
        cz, eclipse, view, lst = sun.geometry(r_eci, r, lat, self.declination, self.sun_eci, hrang)

        # coordinates for PyIRI / MSIS
        if self._geodetic and (self._iono is not None or self._msis is not None):
            lat_m, alt_m = geocentric_to_geodetic(lat, r)
        else:
            lat_m, alt_m = lat, alt

        # ionosphere (FLAGs F3, G6; eq 10e)
        if self._iono is None:
            n_e = p["n_e_constant"]
            t_e = p["t_e_constant"]
        else:
            n_e = self._iono.electron_density(t_unix, lon, lat_m, alt_m)
            if p["electron_temperature_model"] == "day_night":
                t_e = electron_temperature_day_night(
                    cz, p["t_e_night"], p["t_e_day"], p["t_e_blend_center"], p["t_e_blend_width"]
                )
            else:
                t_e = p["t_e_constant"]
        j_sat = saturation_current_density(n_e, t_e)

        # neutral atmosphere (eq 103a,b or NRLMSIS)
        t_ex = exospheric_temperature(hrang)
        if self._msis is None:
            rho = thesis_density(alt, t_ex)
        else:
            rho = self._msis.density(t_unix, lon, lat_m, alt_m)

        o = self.outputs
        o["b_eci"] = b
        o["b_magnitude"] = math.sqrt(b[0] * b[0] + b[1] * b[1] + b[2] * b[2])
        o["b_north"] = b_ned[0]
        o["b_east"] = b_ned[1]
        o["b_down"] = b_ned[2]
        o["n_e"] = n_e
        o["t_e"] = t_e
        o["j_e_sat"] = j_sat
        o["rho_atm"] = rho
        o["exospheric_temperature"] = t_ex
        o["sun_eci"] = self.sun_eci
        o["solar_declination"] = self.declination
        o["hour_angle"] = hrang
        o["local_solar_time"] = lst
        o["cos_zenith"] = cz
        o["in_eclipse"] = eclipse
        o["earth_view_factor"] = view
        o["f107"] = self.f107

    def _predict_track(self, t0: float, t1: float) -> tuple[np.ndarray, ...]:
        """(t, lon, lat, alt) every 5 s from t0 to t1 (Unix s) in the grids' coordinates: two-body
        motion from the current (r_eci, v_eci, Θ) (:mod:`components.models.track`); empty if not elliptic."""
        inp_ = self.inputs
        dt = np.arange(0.0, t1 - t0 + 1e-9, 5.0)
        pred = ground_track(inp_["r_eci"], inp_["v_eci"], inp_["earth_rotation_angle"], dt)
        if pred is None:
            return (np.zeros(0),) * 4
        lon, lat, r = pred
        if self._geodetic:
            lat, alt = geocentric_to_geodetic_many(lat, r)
        else:
            alt = r - R_EARTH
        return t0 + dt, lon, lat, alt

    def terminate(self) -> None:
        """Hand the grid nodes built during the run to the grid store, if one is installed."""
        for grid in self.grid_models().values():
            grid.flush()

    def prepare(self, t_end_ns: int) -> list[str]:
        """Build now the PyIRI/MSIS day grids of every UT day up to ``t_end_ns`` (at most GRID_CACHE_SIZE).

        The grids of later days go to the process-wide cache over the band set up at
        ``initialize`` and the altitude levels predicted from the current state
        (:mod:`components.models.daygrid`), where the step that reaches the day finds them
        if they hold the levels it needs then (else it starts a grid of those): the node
        values a lazy build would make, so the results do not change.  A band widened later (the
        vehicle leaving it) still rebuilds at that step.
        """
        models = [m.grid for m in (self._iono, self._msis) if m is not None]
        if not models:
            return []
        t0_unix = self.epoch_unix + self.time_ns * 1e-9
        t_end_unix = self.epoch_unix + int(t_end_ns) * 1e-9
        day0 = math.floor(t0_unix / 86400.0)
        last = math.floor((t_end_unix - 1e-6) / 86400.0)  # a day is needed once t is strictly inside it
        days = list(range(day0, min(last, day0 + daygrid.GRID_CACHE_SIZE - 1) + 1))
        lat, alt = self.inputs["latitude"], self.inputs["altitude"]
        if self._geodetic:
            x, y, z = self.inputs["r_eci"]
            lat, alt = geocentric_to_geodetic(lat, math.sqrt(x * x + y * y + z * z))
        done = []
        for grid in models:
            for day in days:
                grid.prepare(day, lat, alt, t0_unix)
            grid.prepare(day0, lat, alt, t0_unix)  # the current day in front again (a cache hit)
            done.append(f"{grid.name}: day grids of {len(days)} UT day(s) from {_utc_date(day0 * 86400.0)}")
        return done

    # --- introspection (tests, docs) ------------------------------------------------------

    def grid_models(self) -> dict[str, Any]:
        """The daily-grid models in use (``ionosphere``/``atmosphere``), for diagnostics."""
        out_: dict[str, Any] = {}
        if self._iono is not None:
            out_["ionosphere"] = self._iono.grid
        if self._msis is not None:
            out_["atmosphere"] = self._msis.grid
        return out_


def _utc_date(t_unix: float) -> str:
    return (_dt.datetime(1970, 1, 1) + _dt.timedelta(seconds=math.floor(t_unix))).date().isoformat()


def _utc_month(t_unix: float) -> int:
    """Calendar month (1–12, UTC) of Unix time ``t_unix``."""
    return (_dt.datetime(1970, 1, 1) + _dt.timedelta(seconds=math.floor(t_unix))).month

"""The ``orbit`` component: the vehicle's trajectory in equinoctial elements (thesis §4.2).

State: the six equinoctial elements (a, P1, P2, Q1, Q2, l) of eq. 129 (hidden state,
``STATE_ATTRS``).  Over each macro step [t, t + dt] they are integrated with the classical
4th-order Runge–Kutta method (the thesis's integrator, §4.2.3), ``substeps`` RK4 steps per
macro step (FLAG O3), with the inputs held (zero-order hold): the electrodynamic force
``f_em_eci`` is held constant *in eci* and the density ``rho_atm`` is held constant while
the drag itself is re-evaluated at every RK4 stage from the stage's r and v.

Disturbing accelerations (eqs. 124–128, :mod:`components.models.forces`): zonal gravity
J2..J4, aerodynamic drag, the tether's electrodynamic force F_em/M; their sum is projected
on î_r, î_θ, î_h and fed to the perturbation equations 131a–f
(:mod:`components.models.equinoctial`, FLAGs O4, O5).  r and v come from the Walker et al.
formulas (FLAG O6), which are exact at e = 0 and i = 0.

Outputs are evaluated at the end of the step, t + dt:

* Earth rotation angle Θ(t) = Θ0 + ω_E t, Θ0 = 2π·UT0/24 h − π, UT0 the UT of
  ``epoch_unix`` (Greenwich faces the Sun, i.e. +X, at 12:00 UT; design.md "Frames and
  time", FLAG O1), ω_E = ``earth_rotation_rate``.  Simulation time t = 0 is the epoch.
  Option ``frame = inertial``: X toward the vernal equinox and Θ(t) = GMST(epoch) + ω_G t
  (IAU 1982 at the epoch, ω_G = 360.98564736629°/day, the sidereal rate; the environment then
  moves the Sun along the ecliptic); Ω, ω, f are measured from the equinox.
* Drag (eq. 128): v_rel = v − ω_E × r with the frame's ω_E (``drag_atmosphere = corotating``)
  or v_rel = v (``inertial``); ``ballistic_coefficient`` > 0 sets C_d A⊥ = M/(that value).
* latitude: geocentric, asin(Z/|r|); longitude: atan2(Y, X) − Θ wrapped to (−π, π], east
  positive; altitude: |r| − R_E above the equatorial-radius *sphere* (not the ellipsoid).
* osculating classical elements with the fall-backs of
  :func:`components.models.equinoctial.classical_from_equinoctial` (Ω := 0 for i = 0,
  ω := 0 for e = 0, so that f is then the argument of latitude or the true longitude).

Default initial orbit (model-notes §0 FLAG (orbit), FLAG O1): circular, 300 km, i = 1°,
Ω = ω = f = 0, i.e. the vehicle on the +X axis, toward the Sun: local noon at t0.
"""

from __future__ import annotations

import math

from components import kernels
from components.constants import DEFAULT_EPOCH_UNIX, J2, J3, J4, MU_EARTH, OMEGA_EARTH_THESIS, R_EARTH
from components.contract import NS_PER_S, Component, FieldProblem, Kind, StepError, choice, inp, out, par
from components.environment import Environment
from components.models import equinoctial as eq
from components.models.forces import AerodynamicDrag, ConstantForce, ForceModel, ZonalGravity
from components.models.gravity import ZONAL_DEGREES, zonal_radial_margin
from components.models.sun import OMEGA_GMST, greenwich_sidereal_angle
from components.tether import Tether

TWO_PI = 2.0 * math.pi
_ANGLE = (-TWO_PI, TWO_PI)
# start values of the outputs = the default orbit at t0 (circular, 300 km, i = 1°, on +X)
_A0 = R_EARTH + 300.0e3
_V0 = math.sqrt(MU_EARTH / _A0)
_I0 = math.radians(1.0)
#: the compiled step (components/kernels/orbit.pyx), or None: the pure path
_K = kernels.load("orbit")


def earth_rotation_angle_at_epoch(epoch_unix: float) -> float:
    """Θ0 = 2π·UT0/24 h − π (rad), UT0 = time of day (UTC) of ``epoch_unix`` (design.md)."""
    ut0 = math.fmod(epoch_unix, 86400.0)
    if ut0 < 0.0:
        ut0 += 86400.0
    return TWO_PI * (ut0 / 86400.0 - 0.5)


class Orbit(Component):
    """Orbit of the tether system's centre of mass (thesis §4.2, model-notes §13)."""

    name = "orbit"

    SIGNALS = (
        # --- inputs -------------------------------------------------------------------
        inp(
            "f_em_eci",
            "N",
            "electrodynamic force on the whole system, eq. 124 (L I × B); held constant in eci over the step",
            source="tether.f_em_eci",
            start=(0.0, 0.0, 0.0),
            size=3,
            frame="eci",
        ),
        inp(
            "rho_atm",
            "kg/m3",
            "neutral mass density for the drag of eq. 128; held over the step",
            source="environment.rho_atm",
            start=0.0,
            min=0.0,
        ),
        # --- parameters -----------------------------------------------------------------
        par(
            "epoch_unix",
            "s",
            "epoch = simulation time 0, s since 1970-01-01T00:00:00 UTC; its UT sets Θ0 = 2π UT0/24h − π",
            DEFAULT_EPOCH_UNIX,
            min=-2208988800.0,
            max=4102444800.0,
            flag="O1",
        ),
        par(
            "initial_altitude",
            "m",
            "|r0| − R_E at the initial true anomaly; p = r0 (1 + e cos f0) (eq. 132), a = p/(1 − e²) (eq. 134)",
            300.0e3,
            min=80.0e3,
            max=1.0e8,
            flag="orbit",
        ),
        par("initial_eccentricity", "1", "initial eccentricity e", 0.0, min=0.0, max=0.9, flag="orbit"),
        par(
            "initial_inclination",
            "rad",
            "initial inclination i (≤ 179°: the direct equinoctial set is singular at 180°)",
            math.radians(1.0),
            min=0.0,
            max=math.radians(179.0),
            flag="orbit",
        ),
        par(
            "initial_raan",
            "rad",
            "initial longitude of the ascending node Ω, from +X (Sun)",
            0.0,
            min=_ANGLE[0],
            max=_ANGLE[1],
            flag="O1",
        ),
        par(
            "initial_arg_perigee", "rad", "initial argument of perigee ω", 0.0, min=_ANGLE[0], max=_ANGLE[1], flag="O1"
        ),
        par(
            "initial_true_anomaly",
            "rad",
            "initial true anomaly f (Ω = ω = f = 0: vehicle on +X, local noon at t0)",
            0.0,
            min=_ANGLE[0],
            max=_ANGLE[1],
            flag="O1",
        ),
        par(
            "vehicle_mass",
            "kg",
            "total system mass M for the accelerations (eqs. 124, 128)",
            1.0e5,
            min=1.0,
            max=1.0e9,
            flag="vehicle-mass",
        ),
        par(
            "drag_area",
            "m2",
            "aerodynamic area A⊥ of eq. 128 (default d·L = 2 mm × 20 km)",
            40.0,
            min=0.0,
            max=1.0e6,
            flag="O2",
        ),
        par("drag_coefficient", "1", "drag coefficient C_d of eq. 128", 2.2, min=0.0, max=10.0),
        par(
            "ballistic_coefficient",
            "kg/m2",
            "M/(C_d A⊥) of the drag; 0 = from vehicle_mass, drag_coefficient and drag_area",
            0.0,
            min=0.0,
            max=1.0e9,
        ),
        choice(
            "frame",
            "thesis: X toward the mean Sun, Θ = Θ0 + ω_E t (earth_rotation_rate), Sun fixed; "
            "inertial: X toward the vernal equinox, Θ = GMST (sidereal), the Sun moves",
            ("thesis", "inertial"),
            "thesis",
            flag="O1",
        ),
        choice(
            "drag_atmosphere",
            "atmosphere of the drag: corotating (v_rel = v − ω_E × r, ω_E of the frame) or inertial (v_rel = v)",
            ("corotating", "inertial"),
            "corotating",
        ),
        par(
            "earth_rotation_rate",
            "rad/s",
            "ω_E of the thesis frame: Θ(t) and the co-rotating atmosphere (thesis: 2π per day)",
            OMEGA_EARTH_THESIS,
            min=0.0,
            max=1.0e-3,
        ),
        par(
            "zonal_degree",
            "",
            "highest zonal harmonic of eq. 125 (0 = point mass, 2 = J2, 3 = J2–J3, 4 = J2–J4)",
            4,
            kind=Kind.INTEGER,
            choices=ZONAL_DEGREES,
        ),
        par("enable_drag", "", "apply the aerodynamic drag of eq. 128", True, kind=Kind.BOOLEAN),
        par("enable_em_force", "", "apply the electrodynamic force input f_em_eci (eq. 124)", True, kind=Kind.BOOLEAN),
        par(
            "reentry_altitude",
            "m",
            "re-entry floor: altitude below which the run ends as the event 'reentered' (default: the thesis "
            "atmosphere's 70 km floor, eq 103a)",
            70.0e3,
            min=0.0,
            max=1.0e6,
        ),
        par(
            "substeps",
            "",
            "RK4 steps per macro step (RK4 step = dt/substeps)",
            1,
            kind=Kind.INTEGER,
            min=1,
            max=10000,
            flag="O3",
        ),
        # --- outputs ------------------------------------------------------------------
        out("r_eci", "m", "position of the centre of mass", (_A0, 0.0, 0.0), size=3, frame="eci"),
        out(
            "v_eci",
            "m/s",
            "inertial velocity of the centre of mass",
            (0.0, _V0 * math.cos(_I0), _V0 * math.sin(_I0)),
            size=3,
            frame="eci",
        ),
        out(
            "latitude", "rad", "geocentric latitude asin(Z/|r|), north positive", 0.0, min=-math.pi / 2, max=math.pi / 2
        ),
        out(
            "longitude",
            "rad",
            "Earth-fixed longitude atan2(Y, X) − Θ, east positive, in (−π, π]",
            math.pi,
            min=-math.pi,
            max=math.pi,
        ),
        out("altitude", "m", "|r| − R_E (height above the equatorial-radius sphere)", 300.0e3),
        out(
            "earth_rotation_angle",
            "rad",
            "Θ(t) = Θ0 + ω_E t, angle from X to Greenwich, in [0, 2π)",
            math.pi,
            min=0.0,
            max=TWO_PI,
        ),
        out("semimajor_axis", "m", "osculating semi-major axis a", _A0),
        out("eccentricity", "1", "osculating eccentricity √(P1² + P2²)", 0.0, min=0.0, max=1.0),
        out("inclination", "rad", "osculating inclination 2 atan √(Q1² + Q2²)", _I0, min=0.0, max=math.pi),
        out("raan", "rad", "osculating Ω in [0, 2π); 0 when i = 0", 0.0, min=0.0, max=TWO_PI),
        out("arg_perigee", "rad", "osculating ω in [0, 2π); 0 when e = 0 (ϖ − Ω when i = 0)", 0.0, min=0.0, max=TWO_PI),
        out(
            "true_anomaly",
            "rad",
            "osculating f in [0, 2π); argument of latitude L − Ω when e = 0",
            0.0,
            min=0.0,
            max=TWO_PI,
        ),
        out("p1", "1", "equinoctial P1 = e sin ϖ (eq. 129)", 0.0, min=-1.0, max=1.0),
        out("p2", "1", "equinoctial P2 = e cos ϖ (eq. 129)", 0.0, min=-1.0, max=1.0),
        out("q1", "1", "equinoctial Q1 = tan(i/2) sin Ω (eq. 129)", 0.0),
        out("q2", "1", "equinoctial Q2 = tan(i/2) cos Ω (eq. 129)", math.tan(0.5 * _I0)),
        out("mean_longitude", "rad", "l = ϖ + M in [0, 2π)", 0.0, min=0.0, max=TWO_PI),
        out("true_longitude", "rad", "L = ϖ + f in [0, 2π)", 0.0, min=0.0, max=TWO_PI),
        out("perigee_altitude", "m", "a(1 − e) − R_E (osculating)", 300.0e3),
        out("apogee_altitude", "m", "a(1 + e) − R_E (osculating)", 300.0e3),
        out(
            "aero_drag_eci",
            "N",
            "aerodynamic drag force M·a_drag (eq. 128), opposite v_rel",
            (0.0, 0.0, 0.0),
            size=3,
            frame="eci",
        ),
        out("along_track_force", "N", "(f_em + f_aero)·v̂ of the applied forces; negative = drag", 0.0),
        out("speed", "m/s", "|v| (inertial)", _V0, min=0.0),
        out(
            "reentered",
            "1",
            "altitude < reentry_altitude: the vehicle has re-entered (ends the run)",
            False,
            kind=Kind.BOOLEAN,
        ),
        out("orbital_period", "s", "Keplerian period 2π √(a³/μ) (osculating a)", TWO_PI * _A0 / _V0, min=0.0),
    )

    STATE_ATTRS = ("_elements",)
    END_FLAGS = ("reentered",)

    @classmethod
    def altitude_span(cls, params) -> tuple[float, float]:  # noqa: ANN001 - the orbit's parameters (SI)
        """(perigee, apogee) altitude (m, above the R_E sphere) of the initial orbit (:func:`eq.apsis_altitudes`)."""
        return eq.apsis_altitudes(params)

    @classmethod
    def radial_margin(cls, params) -> float:  # noqa: ANN001
        """Margin (m) on |r| for the zonal harmonics' short-period oscillation (:func:`zonal_radial_margin`)."""
        perigee, apogee = cls.altitude_span(params)
        return zonal_radial_margin(params["zonal_degree"], R_EARTH + 0.5 * (perigee + apogee))

    @classmethod
    def scenario_problems(cls, params, run) -> list[FieldProblem]:  # noqa: ANN001 - see Component
        """The electrodynamic step rule (:meth:`em_step_problems`) and RK4 stability under drag: the
        RK4 step dt/substeps must not exceed 1/λ, λ = ρ v C_d A/M the rate of the drag's velocity
        relaxation (RK4 is stable to h λ ≈ 2.8) at the densest air the run can reach
        (:meth:`lowest_reach`: the initial perigee, or the re-entry floor)."""
        orbit, env = params.get(cls.name), params.get("environment")
        if orbit is None or env is None:
            return []
        problems = cls.em_step_problems(params, run)
        if not orbit["enable_drag"]:
            return problems
        lowest, rho = cls.lowest_reach(params, run)
        lam = rho * math.sqrt(MU_EARTH / (R_EARTH + lowest)) * orbit["drag_coefficient"] * orbit["drag_area"]
        lam /= orbit["vehicle_mass"]
        h = run.dt_s / orbit["substeps"]
        if h * lam <= 1.0:
            return problems
        need = math.ceil(run.dt_s * lam)
        return [
            *problems,
            FieldProblem(
                "orbit.substeps",
                orbit["substeps"],
                f"the RK4 step dt/substeps = {h:.3g} s is unstable under the drag at {lowest / 1e3:.0f} km "
                f"(relaxation time {1.0 / lam:.3g} s for this mass and area): use substeps ≥ {need} or a smaller dt_s"
                + (" (beyond the 10000 allowed: raise orbit.vehicle_mass or lower dt_s)" if need > 10000 else ""),
            ),
        ]

    #: largest speed change by the electrodynamic force over one macro step, as a fraction of the orbital speed
    EM_STEP_FRACTION = 0.01

    @classmethod
    def em_step_problems(cls, params, run) -> list[FieldProblem]:  # noqa: ANN001
        """The electrodynamic force is held constant in eci over each macro step (zero-order hold):
        the speed change it gives in one step, F dt/M with F the tether's largest force
        (:meth:`Tether.em_force_bound`), must stay below :data:`EM_STEP_FRACTION` of the orbital speed."""
        orbit = params[cls.name]
        if not orbit["enable_em_force"]:
            return []
        force = Tether.em_force_bound(params)
        if not force:
            return []
        speed = math.sqrt(MU_EARTH / (R_EARTH + cls.altitude_span(orbit)[0]))
        dv = force * run.dt_s / orbit["vehicle_mass"]
        if dv <= cls.EM_STEP_FRACTION * speed:
            return []
        mass = force * run.dt_s / (cls.EM_STEP_FRACTION * speed)
        return [
            FieldProblem(
                "orbit.vehicle_mass",
                orbit["vehicle_mass"],
                f"the tether's electrodynamic force of up to {force:.3g} N, held over each {run.dt_s:g} s step, "
                f"changes the speed by up to {dv:.3g} m/s per step, more than {cls.EM_STEP_FRACTION:.0%} of the "
                f"orbital speed: raise vehicle_mass to ≥ {mass:.3g} kg or lower dt_s",
            )
        ]

    @classmethod
    def drag_decay_time(cls, params, density, floor: float, em_drag=None, steps: int = 200) -> float:  # noqa: ANN001
        """Estimated time (s) for drag to lower the perigee to ``floor`` (m): ∫ dh / |dh/dt| with the
        circular decay rate dh/dt = −2 √(a³/μ) (½ ρ(h) v² C_d A + F_em(h))/M at the perigee (faster
        than an eccentric orbit decays); ``density(h)`` in kg/m³ (eq. 128), ``em_drag(h)`` an
        electrodynamic drag in N (eq. 124) or None; inf without drag."""
        ballistic = params["drag_coefficient"] * params["drag_area"] if params["enable_drag"] else 0.0
        em = em_drag if em_drag is not None and params["enable_em_force"] else None
        start = cls.altitude_span(params)[0]
        if start <= floor:
            return 0.0
        if ballistic <= 0.0 and em is None:
            return math.inf
        dh = (start - floor) / steps
        total = 0.0
        for k in range(steps):
            h = start - (k + 0.5) * dh
            a = R_EARTH + h
            force = 0.5 * density(h) * (MU_EARTH / a) * ballistic + (em(h) if em is not None else 0.0)
            rate = 2.0 * math.sqrt(a**3 / MU_EARTH) * force / params["vehicle_mass"]
            total += dh / rate if rate > 0.0 else math.inf
        return total

    @classmethod
    def reentry_time(cls, params) -> float:  # noqa: ANN001 - every component's parameters
        """Earliest time (s) drag can bring the perigee to the environment's floor
        (:meth:`Environment.floor_altitude`; inf: never): :meth:`drag_decay_time` with the air at its
        densest (:meth:`Environment.densest`) and the tether's largest electrodynamic drag
        (:meth:`Tether.em_drag_bound`)."""
        floor = Environment.floor_altitude(params["environment"])
        return cls.drag_decay_time(params[cls.name], Environment.densest, floor, Tether.em_drag_bound(params))

    @classmethod
    def lowest_reach(cls, params, run) -> tuple[float, float]:  # noqa: ANN001
        """(lowest altitude m, densest air kg/m³ there) the run can reach: the floor if re-entry is possible."""
        orbit = params[cls.name]
        if cls.reentry_time(params) < run.duration_s:
            lowest = Environment.floor_altitude(params["environment"])
        else:
            lowest = cls.altitude_span(orbit)[0] - cls.radial_margin(orbit)
        return lowest, Environment.densest(lowest)

    @classmethod
    def scenario_notes(cls, params, run) -> list[str]:  # noqa: ANN001 - see Component
        """The earliest possible re-entry, when it falls inside the run: the time drag needs to bring
        the perigee to the environment's floor (the lowest altitude every model in use covers), with
        the thesis air at its densest (eq. 103a at the largest T_ex of eq. 103b) and the tether's
        largest electrodynamic drag (:meth:`Tether.em_drag_bound`), integrated with the circular decay
        rate at the perigee (:meth:`drag_decay_time`)."""
        if params.get(cls.name) is None or params.get("environment") is None:
            return []
        floor = Environment.floor_altitude(params["environment"])
        t = cls.reentry_time(params)
        if t >= run.duration_s:
            return []
        return [
            f"drag may bring the perigee down to {floor / 1e3:g} km (the models' floor) as early as "
            f"{t / 86400.0:.3g} days (the thesis air at its densest, the largest electrodynamic drag): the run then "
            "ends with the re-entry"
        ]

    # ----------------------------------------------------------------------------------

    def _initial_elements(self) -> tuple[float, float, float, float, float, float]:
        """(a, P1, P2, Q1, Q2, l) at t0 from the initial_* parameters (eqs. 132, 134, 129, 135, 136)."""
        p = self.params
        e = p["initial_eccentricity"]
        f0 = p["initial_true_anomaly"]
        r0 = R_EARTH + p["initial_altitude"]
        semi_latus = r0 * (1.0 + e * math.cos(f0))  # eq. 132
        a = semi_latus / (1.0 - e * e)  # eq. 134, FLAG O5
        return eq.equinoctial_from_classical(
            a, e, p["initial_inclination"], p["initial_raan"], p["initial_arg_perigee"], f0
        )

    def _validate_parameters(self) -> list[FieldProblem]:
        p = self.params
        problems: list[FieldProblem] = []
        if p["ballistic_coefficient"] > 0.0 and not p["drag_coefficient"] > 0.0:
            problems.append(
                FieldProblem("drag_coefficient", p["drag_coefficient"], "must be > 0 with a ballistic_coefficient")
            )
        e, f0, h0 = p["initial_eccentricity"], p["initial_true_anomaly"], p["initial_altitude"]
        floor, h_min = p["reentry_altitude"], self.parameters()["initial_altitude"].min
        if isinstance(h0, float) and isinstance(floor, float) and h_min <= h0 <= floor:  # else h0 is the problem
            problems.append(FieldProblem("reentry_altitude", floor, f"must be below initial_altitude = {h0} m"))
        if isinstance(e, float) and isinstance(f0, float) and isinstance(h0, float) and 0.0 <= e < 1.0:
            r0 = R_EARTH + h0
            rp = r0 * (1.0 + e * math.cos(f0)) / (1.0 + e)
            if rp - R_EARTH < 50.0e3:
                problems.append(
                    FieldProblem(
                        "initial_eccentricity",
                        e,
                        f"with initial_altitude = {h0} m and initial_true_anomaly = {f0} rad the perigee altitude "
                        f"is {(rp - R_EARTH) / 1e3:.1f} km; it must be ≥ 50 km",
                    )
                )
        return problems

    def _setup(self) -> None:
        p = self.params
        self.mu = MU_EARTH
        self.mass = p["vehicle_mass"]
        if p["frame"] == "inertial":  # X toward the vernal equinox, sidereal rotation
            self.omega_e = OMEGA_GMST
            self.theta0 = greenwich_sidereal_angle(p["epoch_unix"])
        else:  # the thesis frame (FLAG O1)
            self.omega_e = p["earth_rotation_rate"]
            self.theta0 = earth_rotation_angle_at_epoch(p["epoch_unix"])
        self.gravity = ZonalGravity(p["zonal_degree"]) if p["zonal_degree"] > 0 else None
        area = p["drag_area"]
        if p["ballistic_coefficient"] > 0.0:  # C_d A⊥ = M / (ballistic coefficient)
            area = self.mass / (p["ballistic_coefficient"] * p["drag_coefficient"])
        w_atm = self.omega_e if p["drag_atmosphere"] == "corotating" else 0.0
        self.drag = AerodynamicDrag(area, p["drag_coefficient"], self.mass, w_atm)
        self.em = ConstantForce((0.0, 0.0, 0.0), self.mass)
        #: Further force models (Python-level hook, e.g. verification or thruster studies);
        #: configuration, not state: they are not part of get_state/set_state.
        self.extra_forces: list[ForceModel] = []
        self._elements = self._initial_elements()
        self._known: tuple = (None, None)
        #: the compiled step bound to these force models (None: the pure path), see :meth:`_step`
        self._kernel = None
        if _K is not None:
            self._kernel = _K.Propagator(
                self.gravity,
                self.drag,
                self.em,
                self.mu,
                J2,
                J3,
                J4,
                self.theta0,
                self.omega_e,
                R_EARTH,
                eq.SINGULAR_TOLERANCE,
                p["reentry_altitude"],
                p["enable_drag"],
                p["enable_em_force"],
            )

    # ----------------------------------------------------------------------------------

    def _active_forces(self) -> tuple[ForceModel, ...]:
        """Force models acting over the coming step, with the inputs latched (zero-order hold)."""
        forces: list[ForceModel] = []
        if self.gravity is not None:
            forces.append(self.gravity)
        if self.params["enable_drag"]:
            self.drag.density = self.inputs["rho_atm"]
            if self.drag.density > 0.0 and self.drag.area > 0.0 and self.drag.drag_coefficient > 0.0:
                forces.append(self.drag)
        if self.params["enable_em_force"]:
            self.em.force = self.inputs["f_em_eci"]
            if self.em.force != (0.0, 0.0, 0.0):
                forces.append(self.em)
        forces.extend(self.extra_forces)
        return tuple(forces)

    def _rates_function(self, forces):
        """Eq. 131a–f for the element set (a, P1, P2, Q1, Q2, l) under ``forces``, as a closure
        ``rates(t, a, P1, P2, Q1, Q2, l, known=None)`` with the models' functions bound once.

        ``known`` = ((sin L, cos L, r), equinoctial basis) of these very elements when already
        computed (by :meth:`_set_outputs` for the state at the start of a step): the same values,
        not computed twice.
        """
        mu = self.mu
        longitude_terms = eq.true_longitude_terms
        basis = eq.equinoctial_basis
        element_rates = eq.element_rates
        sqrt = math.sqrt
        accelerations = tuple(m.acceleration for m in forces)

        def rates(t, a, P1, P2, Q1, Q2, l, known=None):
            sL, cL, r = longitude_terms(a, P1, P2, l) if known is None else known[0]
            if not accelerations:
                return element_rates(a, P1, P2, Q1, Q2, sL, cL, 0.0, 0.0, 0.0, mu)
            fx, fy, fz, gx, gy, gz, wx, wy, wz = basis(Q1, Q2) if known is None else known[1]
            # î_r = cos L f̂ + sin L ĝ, î_θ = −sin L f̂ + cos L ĝ, î_h = ŵ (= r/|r|, ĥ × î_r, r × v/|r × v|)
            rx, ry, rz = cL * fx + sL * gx, cL * fy + sL * gy, cL * fz + sL * gz
            tx, ty, tz = cL * gx - sL * fx, cL * gy - sL * fy, cL * gz - sL * fz
            k = sqrt(mu / (a * (1.0 - P1 * P1 - P2 * P2)))
            cr = -(P1 + sL) * k
            cg = (P2 + cL) * k
            rv = (r * rx, r * ry, r * rz)
            vv = (cr * fx + cg * gx, cr * fy + cg * gy, cr * fz + cg * gz)
            ax = ay = az = 0.0
            for acceleration in accelerations:
                x, y, z = acceleration(t, rv, vv)
                ax += x
                ay += y
                az += z
            return element_rates(
                a,
                P1,
                P2,
                Q1,
                Q2,
                sL,
                cL,
                ax * rx + ay * ry + az * rz,
                ax * tx + ay * ty + az * tz,
                ax * wx + ay * wy + az * wz,
                mu,
            )

        return rates

    @staticmethod
    def _rk4(rates, t, h, y, known=None):
        """One classical RK4 step of size h from (t, y); ``known`` as in :meth:`_rates_function`."""
        a, P1, P2, Q1, Q2, l = y
        h2 = 0.5 * h
        # the rates at (t + dt, y + dt k) for the stages
        a1, b1, c1, d1, e1, f1 = rates(t, a, P1, P2, Q1, Q2, l, known)
        a2, b2, c2, d2, e2, f2 = rates(
            t + h2, a + h2 * a1, P1 + h2 * b1, P2 + h2 * c1, Q1 + h2 * d1, Q2 + h2 * e1, l + h2 * f1
        )
        a3, b3, c3, d3, e3, f3 = rates(
            t + h2, a + h2 * a2, P1 + h2 * b2, P2 + h2 * c2, Q1 + h2 * d2, Q2 + h2 * e2, l + h2 * f2
        )
        a4, b4, c4, d4, e4, f4 = rates(
            t + h, a + h * a3, P1 + h * b3, P2 + h * c3, Q1 + h * d3, Q2 + h * e3, l + h * f3
        )
        h6 = h / 6.0
        return (
            a + h6 * (a1 + 2.0 * (a2 + a3) + a4),
            P1 + h6 * (b1 + 2.0 * (b2 + b3) + b4),
            P2 + h6 * (c1 + 2.0 * (c2 + c3) + c4),
            Q1 + h6 * (d1 + 2.0 * (d2 + d3) + d4),
            Q2 + h6 * (e1 + 2.0 * (e2 + e3) + e4),
            l + h6 * (f1 + 2.0 * (f2 + f3) + f4),
        )

    # ----------------------------------------------------------------------------------

    def _initialize(self, t_ns: int) -> None:
        self._elements = self._initial_elements()
        self._active_forces()  # latch the inputs for the drag output
        self._set_outputs(t_ns)

    def _step(self, t_ns: int, dt_ns: int) -> None:
        """``substeps`` RK4 steps, then the outputs at t + dt.  With the compiled kernel
        (:class:`components.kernels.orbit.Propagator`) one call does both, bit-identical to the
        Python code below; it declines (None) a force model it does not have (``extra_forces``)
        and every case where this code raises (Kepler's equation not converged, an unbound or
        non-finite orbit, a re-entry below the sphere, a division by zero): the Python code then
        runs and raises its own error."""
        forces = self._active_forces()
        n = self.params["substeps"]
        h = dt_ns / NS_PER_S / n
        if self._kernel is not None:
            y = self._kernel.step(self.outputs, self._elements, forces, h, n, (t_ns + dt_ns) / NS_PER_S)
            if y is not None:
                self._elements = y
                self._known = (None, None)  # the kernel computes the start terms itself
                return
        rates = self._rates_function(forces)
        t = t_ns / NS_PER_S
        y = self._elements
        key, known = self._known
        y = self._rk4(rates, t, h, y, known if key is y else None)
        for k in range(1, n):
            y = self._rk4(rates, t + k * h, h, y)
        a, P1, P2, Q1, Q2, l = y
        t_end = t_ns + dt_ns
        finite = math.isfinite
        if not (a > 0.0 and P1 * P1 + P2 * P2 < 1.0) or not (
            finite(a) and finite(P1) and finite(P2) and finite(Q1) and finite(Q2) and finite(l)
        ):
            raise StepError(self.name, t_ns, f"orbit no longer bound/finite: a = {a!r} m, P1 = {P1!r}, P2 = {P2!r}")
        self._elements = (a, P1, P2, Q1, Q2, eq.wrap_2pi(l))
        self._set_outputs(t_end)

    def _set_outputs(self, t_ns: int) -> None:
        mu = self.mu
        elements = self._elements
        a, P1, P2, Q1, Q2, l = elements
        terms = eq.true_longitude_terms(a, P1, P2, l)
        basis = eq.equinoctial_basis(Q1, Q2)
        #: the terms of these elements, for the first rates of the next step (:meth:`_rates_function`)
        self._known = (elements, (terms, basis))
        sL, cL, r = terms
        fx, fy, fz, gx, gy, gz, _, _, _ = basis
        e2 = P1 * P1 + P2 * P2
        k = math.sqrt(mu / (a * (1.0 - e2)))
        cr = -(P1 + sL) * k
        cg = (P2 + cL) * k
        X, Y, Z = r * (cL * fx + sL * gx), r * (cL * fy + sL * gy), r * (cL * fz + sL * gz)
        rv = (X, Y, Z)
        vv = (cr * fx + cg * gx, cr * fy + cg * gy, cr * fz + cg * gz)
        altitude = r - R_EARTH
        if altitude < 0.0:
            raise StepError(self.name, t_ns, f"the vehicle has re-entered: altitude {altitude:.1f} m < 0")
        theta = eq.wrap_2pi(self.theta0 + self.omega_e * (t_ns / NS_PER_S))
        speed = math.sqrt(vv[0] * vv[0] + vv[1] * vv[1] + vv[2] * vv[2])

        if self.params["enable_drag"] and self.drag.density > 0.0:
            fd = self.drag.force(rv, vv)
        else:
            fd = (0.0, 0.0, 0.0)
        fe = self.em.force if self.params["enable_em_force"] else (0.0, 0.0, 0.0)
        along = ((fe[0] + fd[0]) * vv[0] + (fe[1] + fd[1]) * vv[1] + (fe[2] + fd[2]) * vv[2]) / speed

        # classical elements with the fall-backs of eq.classical_from_equinoctial
        e = math.sqrt(e2)
        tq = math.sqrt(Q1 * Q1 + Q2 * Q2)
        tol = eq.SINGULAR_TOLERANCE
        raan = math.atan2(Q1, Q2) if tq > tol else 0.0
        varpi = math.atan2(P1, P2) if e > tol else raan
        L = math.atan2(sL, cL)
        wrap = eq.wrap_2pi
        o = self.outputs
        o["r_eci"] = rv
        o["v_eci"] = vv
        o["latitude"] = math.asin(max(-1.0, min(1.0, Z / r)))
        o["longitude"] = eq.wrap_pi(math.atan2(Y, X) - theta)
        o["altitude"] = altitude
        o["earth_rotation_angle"] = theta
        o["semimajor_axis"] = a
        o["eccentricity"] = e
        o["inclination"] = 2.0 * math.atan(tq)
        o["raan"] = wrap(raan)
        o["arg_perigee"] = wrap(varpi - raan)
        o["true_anomaly"] = wrap(L - varpi)
        o["p1"] = P1
        o["p2"] = P2
        o["q1"] = Q1
        o["q2"] = Q2
        o["mean_longitude"] = wrap(l)
        o["true_longitude"] = wrap(L)
        o["perigee_altitude"] = a * (1.0 - e) - R_EARTH
        o["apogee_altitude"] = a * (1.0 + e) - R_EARTH
        o["aero_drag_eci"] = fd
        o["along_track_force"] = along
        o["speed"] = speed
        o["reentered"] = altitude < self.params["reentry_altitude"]
        o["orbital_period"] = TWO_PI * math.sqrt(a * a * a / mu)

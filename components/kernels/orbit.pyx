"""Compiled kernel of the orbit component's step (:meth:`components.orbit.Orbit._step`).

One call does what the pure path does in Python: ``substeps`` classical RK4 steps of the
perturbation equations 131a–f (:func:`components.models.equinoctial.element_rates`), the true
longitude from Kepler's equation in equinoctial form
(:func:`~components.models.equinoctial.solve_kepler_equinoctial`,
:func:`~components.models.equinoctial.true_longitude_terms`), the disturbing accelerations of
zonal gravity J2–J4 (eq. 125, :func:`components.models.gravity.zonal_perturbation`), drag
(eq. 128, :class:`components.models.forces.AerodynamicDrag`) and the constant force F/M
(eq. 124, :class:`components.models.forces.ConstantForce`), then the outputs at the end of the
step (:meth:`components.orbit.Orbit._set_outputs`).

Bit-identical to the pure path: the same floating-point operations in the same order (Cython
keeps Python's parenthesisation; the build uses ``-ffp-contract=off``), the same libm calls
(``sqrt``, ``sin``, ``cos``, ``atan2``, ``atan``, ``asin``, ``fmod``, ``floor``).  Where the pure
path would raise (Kepler's equation not converged, an unbound or non-finite orbit, a re-entry
below the R_E sphere, a division by zero, a math domain error, which here shows as a NaN or an
infinity in the result), :meth:`Propagator.step` returns None and changes nothing: the caller
reruns the pure path, which raises its own error.
"""

from libc.math cimport M_PI, asin, atan, atan2, copysign, cos, floor, fmod, isfinite, sin, sqrt

cdef double TWO_PI = 2.0 * M_PI
cdef double KEPLER_TOL = 1e-14
cdef int KEPLER_MAX_ITER = 60


cdef struct Forces:
    double mu  # μ of eq. 131
    int degree  # zonal degree: 0 = no zonal gravity, else 2, 3 or 4
    double mu_g, r_e, j2, j3, j4  # ZonalGravity's μ and R_E, the J_k of zonal_perturbation
    bint drag  # the drag acts over the step
    double drag_k, density, omega  # AerodynamicDrag: ½C, the held ρ, ω of the atmosphere
    bint em  # the constant force acts over the step
    double fx, fy, fz, mass  # ConstantForce: F (eci) and M


cdef struct Elements:
    double a, P1, P2, Q1, Q2, l


cdef struct Basis:
    double fx, fy, fz, gx, gy, gz, wx, wy, wz  # f̂, ĝ, ŵ in eci


cdef inline double wrap_2pi(double x):
    """equinoctial.wrap_2pi."""
    cdef double w = fmod(x, TWO_PI)
    if w < 0.0:
        w += TWO_PI
    return 0.0 if w >= TWO_PI else w


cdef inline double wrap_pi(double x):
    """equinoctial.wrap_pi."""
    return M_PI - wrap_2pi(M_PI - x)


cdef int longitude_terms(double a, double P1, double P2, double l, double* sL, double* cL, double* r) except -1:
    """equinoctial.true_longitude_terms (with solve_kepler_equinoctial) → sin L, cos L, r;
    returns 0 when Kepler's equation did not converge (the pure path raises), else 1."""
    cdef double F = l, turns, m, sF, cF, dF, beta, pb
    cdef int k
    if P1 != 0.0 or P2 != 0.0:
        turns = floor(l / TWO_PI + 0.5) * TWO_PI
        l -= turns
        F = l
        if P1 * P1 + P2 * P2 >= 0.64:
            m = wrap_pi(l - atan2(P1, P2))
            F = l - m + (copysign(M_PI, m) if m != 0.0 else 0.0)
        for k in range(KEPLER_MAX_ITER):
            sF = sin(F)
            cF = cos(F)
            dF = (F + P1 * cF - P2 * sF - l) / (1.0 - P1 * sF - P2 * cF)
            F -= dF
            if -KEPLER_TOL < dF < KEPLER_TOL:
                break
        else:
            return 0
    sF = sin(F)
    cF = cos(F)
    beta = 1.0 / (1.0 + sqrt(1.0 - P1 * P1 - P2 * P2))
    r[0] = a * (1.0 - P2 * cF - P1 * sF)
    pb = P1 * P2 * beta
    cL[0] = ((1.0 - P1 * P1 * beta) * cF + pb * sF - P2) * a / r[0]
    sL[0] = ((1.0 - P2 * P2 * beta) * sF + pb * cF - P1) * a / r[0]
    return 1


cdef int basis(double Q1, double Q2, Basis* b) except -1:
    """equinoctial.equinoctial_basis (Walker et al., FLAG O6) into ``b``."""
    cdef double q11 = Q1 * Q1
    cdef double q22 = Q2 * Q2
    cdef double q12 = 2.0 * Q1 * Q2
    cdef double s2 = 1.0 / (1.0 + q11 + q22)
    cdef double al2 = q22 - q11
    b.fx = (1.0 + al2) * s2
    b.fy = q12 * s2
    b.fz = -2.0 * Q1 * s2
    b.gx = q12 * s2
    b.gy = (1.0 - al2) * s2
    b.gz = 2.0 * Q2 * s2
    b.wx = 2.0 * Q1 * s2
    b.wy = -2.0 * Q2 * s2
    b.wz = (1.0 - q11 - q22) * s2
    return 0


cdef int element_rates(double a, double P1, double P2, double Q1, double Q2, double sL, double cL,
                       double adr, double adt, double adh, double mu, Elements* d) except -1:
    """equinoctial.element_rates (eq. 131a–f, FLAG O4) into ``d``."""
    cdef double e2 = P1 * P1 + P2 * P2
    cdef double w = sqrt(1.0 - e2)
    cdef double p = a * (1.0 - e2)
    cdef double h = sqrt(mu * p)
    cdef double n = sqrt(mu / (a * a * a))
    cdef double por = 1.0 + P1 * sL + P2 * cL
    cdef double roh = p / (por * h)
    cdef double alpha = 1.0 / (1.0 + w)
    cdef double kq = Q1 * cL - Q2 * sL
    cdef double s2h = 0.5 * roh * (1.0 + Q1 * Q1 + Q2 * Q2) * adh
    cdef double opr = 1.0 + por
    d.a = 2.0 * a * a / h * ((P2 * sL - P1 * cL) * adr + por * adt)
    d.P1 = roh * (-por * cL * adr + (P1 + opr * sL) * adt - P2 * kq * adh)
    d.P2 = roh * (por * sL * adr + (P2 + opr * cL) * adt + P1 * kq * adh)
    d.Q1 = s2h * sL
    d.Q2 = s2h * cL
    d.l = n - roh * (
        (alpha * por * (P1 * sL + P2 * cL) + 2.0 * w) * adr
        + alpha * opr * (P1 * cL - P2 * sL) * adt
        + kq * adh
    )
    return 0


cdef int zonal(double x, double y, double z, const Forces* f, double* acc) except -1:
    """gravity.zonal_perturbation (eq. 125 without the point mass), degree 2..4, into ``acc``."""
    cdef double r2 = x * x + y * y + z * z
    cdef double r = sqrt(r2)
    cdef double c = z / r
    cdef double c2 = c * c
    cdef double q = f.r_e / r
    cdef double q2 = q * q
    cdef double g = f.mu_g / r2
    cdef double ar = f.j2 * q2 * 0.5 * (15.0 * c2 - 3.0)
    cdef double az = -f.j2 * q2 * 3.0 * c
    cdef double q3, q4
    if f.degree >= 3:
        q3 = q2 * q
        ar += f.j3 * q3 * 0.5 * (35.0 * c2 * c - 15.0 * c)
        az -= f.j3 * q3 * 0.5 * (15.0 * c2 - 3.0)
    if f.degree >= 4:
        q4 = q2 * q2
        ar += f.j4 * q4 * (315.0 * c2 * c2 - 210.0 * c2 + 15.0) / 8.0
        az -= f.j4 * q4 * 0.5 * (35.0 * c2 * c - 15.0 * c)
    ar *= g / r
    acc[0] = ar * x
    acc[1] = ar * y
    acc[2] = ar * z + g * az
    return 0


cdef inline void drag_acceleration(double k_half, double density, double w, double x, double y,
                                   double vx, double vy, double vz, double* acc) noexcept:
    """AerodynamicDrag.acceleration (eq. 128): −½C ρ |v_rel| v_rel, v_rel = v − ω × r."""
    cdef double ux = vx + w * y
    cdef double uy = vy - w * x
    cdef double uz = vz
    cdef double k = -k_half * density * sqrt(ux * ux + uy * uy + uz * uz)
    acc[0] = k * ux
    acc[1] = k * uy
    acc[2] = k * uz


cdef int rates(const Elements* y, const Forces* f, Elements* d) except -1:
    """Orbit._rates_function's ``rates`` (without known terms) into ``d``; 0: Kepler not converged."""
    cdef double a = y.a, P1 = y.P1, P2 = y.P2, Q1 = y.Q1, Q2 = y.Q2
    cdef double sL, cL, r
    cdef Basis b
    cdef double fx, fy, fz, gx, gy, gz, wx, wy, wz
    cdef double rx, ry, rz, tx, ty, tz, k, cr, cg, px, py, pz, vx, vy, vz, ax, ay, az
    cdef double acc[3]
    if not longitude_terms(a, P1, P2, y.l, &sL, &cL, &r):
        return 0
    if f.degree == 0 and not f.drag and not f.em:
        element_rates(a, P1, P2, Q1, Q2, sL, cL, 0.0, 0.0, 0.0, f.mu, d)
        return 1
    basis(Q1, Q2, &b)
    fx, fy, fz, gx, gy, gz, wx, wy, wz = b.fx, b.fy, b.fz, b.gx, b.gy, b.gz, b.wx, b.wy, b.wz
    rx = cL * fx + sL * gx
    ry = cL * fy + sL * gy
    rz = cL * fz + sL * gz
    tx = cL * gx - sL * fx
    ty = cL * gy - sL * fy
    tz = cL * gz - sL * fz
    k = sqrt(f.mu / (a * (1.0 - P1 * P1 - P2 * P2)))
    cr = -(P1 + sL) * k
    cg = (P2 + cL) * k
    px = r * rx
    py = r * ry
    pz = r * rz
    vx = cr * fx + cg * gx
    vy = cr * fy + cg * gy
    vz = cr * fz + cg * gz
    ax = ay = az = 0.0
    if f.degree > 0:
        zonal(px, py, pz, f, acc)
        ax += acc[0]
        ay += acc[1]
        az += acc[2]
    if f.drag:
        drag_acceleration(f.drag_k, f.density, f.omega, px, py, vx, vy, vz, acc)
        ax += acc[0]
        ay += acc[1]
        az += acc[2]
    if f.em:
        ax += f.fx / f.mass
        ay += f.fy / f.mass
        az += f.fz / f.mass
    element_rates(
        a, P1, P2, Q1, Q2, sL, cL,
        ax * rx + ay * ry + az * rz,
        ax * tx + ay * ty + az * tz,
        ax * wx + ay * wy + az * wz,
        f.mu, d,
    )
    return 1


cdef inline void advance(const Elements* y, double h, const Elements* k, Elements* out) noexcept:
    """The stage elements y + h k."""
    out.a = y.a + h * k.a
    out.P1 = y.P1 + h * k.P1
    out.P2 = y.P2 + h * k.P2
    out.Q1 = y.Q1 + h * k.Q1
    out.Q2 = y.Q2 + h * k.Q2
    out.l = y.l + h * k.l


cdef int rk4(Elements* y, double h, const Forces* f) except -1:
    """Orbit._rk4: one classical RK4 step of size h, in place; 0: a Kepler solve did not converge."""
    cdef Elements k1, k2, k3, k4, s
    cdef double h2 = 0.5 * h
    cdef double h6
    if not rates(y, f, &k1):
        return 0
    advance(y, h2, &k1, &s)
    if not rates(&s, f, &k2):
        return 0
    advance(y, h2, &k2, &s)
    if not rates(&s, f, &k3):
        return 0
    advance(y, h, &k3, &s)
    if not rates(&s, f, &k4):
        return 0
    h6 = h / 6.0
    y.a = y.a + h6 * (k1.a + 2.0 * (k2.a + k3.a) + k4.a)
    y.P1 = y.P1 + h6 * (k1.P1 + 2.0 * (k2.P1 + k3.P1) + k4.P1)
    y.P2 = y.P2 + h6 * (k1.P2 + 2.0 * (k2.P2 + k3.P2) + k4.P2)
    y.Q1 = y.Q1 + h6 * (k1.Q1 + 2.0 * (k2.Q1 + k3.Q1) + k4.Q1)
    y.Q2 = y.Q2 + h6 * (k1.Q2 + 2.0 * (k2.Q2 + k3.Q2) + k4.Q2)
    y.l = y.l + h6 * (k1.l + 2.0 * (k2.l + k3.l) + k4.l)
    return 1


cdef class Propagator:
    """The step of one :class:`components.orbit.Orbit`, bound to its force models and constants.

    ``gravity`` (ZonalGravity or None), ``drag`` (AerodynamicDrag), ``em`` (ConstantForce) are the
    orbit's model objects: their attributes are read at every step (the held ρ and F included),
    so the kernel always sees what the pure path sees.  ``j2, j3, j4`` are
    zonal_perturbation's J_k; ``enable_drag``/``enable_em_force`` the orbit's parameters, which
    select the drag and force outputs.
    """

    cdef object gravity, drag, em
    cdef double mu, j2, j3, j4, theta0, omega_e, r_earth, tol, reentry_altitude
    cdef bint enable_drag, enable_em_force

    def __init__(self, gravity, drag, em, double mu, double j2, double j3, double j4, double theta0,
                 double omega_e, double r_earth, double singular_tolerance, double reentry_altitude,
                 bint enable_drag, bint enable_em_force):
        self.gravity = gravity
        self.drag = drag
        self.em = em
        self.mu = mu
        self.j2 = j2
        self.j3 = j3
        self.j4 = j4
        self.theta0 = theta0
        self.omega_e = omega_e
        self.r_earth = r_earth
        self.tol = singular_tolerance
        self.reentry_altitude = reentry_altitude
        self.enable_drag = enable_drag
        self.enable_em_force = enable_em_force

    cdef bint forces(self, tuple models, Forces* f) except -1:
        """``models`` (Orbit._active_forces) as ``f``; False when one of them is not the kernel's."""
        f.mu = self.mu
        f.degree = 0
        f.mu_g = f.r_e = f.j2 = f.j3 = f.j4 = 0.0
        f.drag = f.em = False
        f.drag_k = f.density = f.omega = 0.0
        f.fx = f.fy = f.fz = 0.0
        f.mass = 1.0
        for model in models:
            if model is self.gravity and model.degree in (2, 3, 4):
                f.degree = model.degree
                f.mu_g = model.mu
                f.r_e = model.r_e
                f.j2 = self.j2
                f.j3 = self.j3
                f.j4 = self.j4
            elif model is self.drag:
                f.drag = True
                f.drag_k = model._k
                f.density = model.density
                f.omega = model.omega
            elif model is self.em:
                fx, fy, fz = model.force
                f.em = True
                f.fx = fx
                f.fy = fy
                f.fz = fz
                f.mass = model.mass
            else:
                return False
        return True

    def step(self, dict outputs, tuple elements, tuple models, double h, int substeps, double t_end):
        """Orbit._step from ``elements`` under ``models`` (Orbit._active_forces, inputs latched):
        ``substeps`` RK4 steps of size h, then the outputs at ``t_end`` (s) written to ``outputs``.

        Returns the new elements (l wrapped to [0, 2π)), or None, with ``outputs`` untouched, when
        a force model is not the kernel's or the pure path would raise (see the module's docstring).
        """
        try:
            return self._step(outputs, elements, models, h, substeps, t_end)
        except ZeroDivisionError:  # Cython's message differs from Python's: the pure path raises
            return None

    cdef object _step(self, dict outputs, tuple elements, tuple models, double h, int substeps, double t_end):
        cdef Forces f
        cdef Elements y
        cdef int s
        if not self.forces(models, &f):
            return None
        y.a, y.P1, y.P2, y.Q1, y.Q2, y.l = elements
        for s in range(substeps):
            if not rk4(&y, h, &f):
                return None
        if not (y.a > 0.0 and y.P1 * y.P1 + y.P2 * y.P2 < 1.0) or not (
            isfinite(y.a) and isfinite(y.P1) and isfinite(y.P2) and isfinite(y.Q1) and isfinite(y.Q2)
            and isfinite(y.l)
        ):
            return None
        y.l = wrap_2pi(y.l)
        if not self.set_outputs(outputs, &y, t_end):
            return None
        return (y.a, y.P1, y.P2, y.Q1, y.Q2, y.l)

    cdef bint set_outputs(self, dict o, const Elements* y, double t) except -1:
        """Orbit._set_outputs at time t (s); False (nothing written) where it would raise."""
        cdef double a = y.a, P1 = y.P1, P2 = y.P2, Q1 = y.Q1, Q2 = y.Q2, l = y.l
        cdef Basis b
        cdef double sL, cL, r, fx, fy, fz, gx, gy, gz
        cdef double e2, k, cr, cg, X, Y, Z, vx, vy, vz, altitude, theta, speed
        cdef double fex = 0.0, fey = 0.0, fez = 0.0, along, e, tq, raan, varpi, L, sin_lat, m
        cdef double fd[3]
        if not longitude_terms(a, P1, P2, l, &sL, &cL, &r):
            return False
        basis(Q1, Q2, &b)
        fx, fy, fz, gx, gy, gz = b.fx, b.fy, b.fz, b.gx, b.gy, b.gz
        e2 = P1 * P1 + P2 * P2
        k = sqrt(self.mu / (a * (1.0 - e2)))
        cr = -(P1 + sL) * k
        cg = (P2 + cL) * k
        X = r * (cL * fx + sL * gx)
        Y = r * (cL * fy + sL * gy)
        Z = r * (cL * fz + sL * gz)
        vx = cr * fx + cg * gx
        vy = cr * fy + cg * gy
        vz = cr * fz + cg * gz
        altitude = r - self.r_earth
        if altitude < 0.0:
            return False
        theta = wrap_2pi(self.theta0 + self.omega_e * t)
        speed = sqrt(vx * vx + vy * vy + vz * vz)
        fd[0] = fd[1] = fd[2] = 0.0
        drag = self.drag
        if self.enable_drag and drag.density > 0.0:  # AerodynamicDrag.force
            drag_acceleration(drag._k, drag.density, drag.omega, X, Y, vx, vy, vz, fd)
            m = drag.mass
            fd[0] = m * fd[0]
            fd[1] = m * fd[1]
            fd[2] = m * fd[2]
        if self.enable_em_force:
            fex, fey, fez = self.em.force
        along = ((fex + fd[0]) * vx + (fey + fd[1]) * vy + (fez + fd[2]) * vz) / speed
        e = sqrt(e2)
        tq = sqrt(Q1 * Q1 + Q2 * Q2)
        raan = atan2(Q1, Q2) if tq > self.tol else 0.0
        varpi = atan2(P1, P2) if e > self.tol else raan
        L = atan2(sL, cL)
        sin_lat = Z / r
        sin_lat = sin_lat if sin_lat < 1.0 else 1.0  # min(1.0, Z/r)
        sin_lat = sin_lat if sin_lat > -1.0 else -1.0  # max(-1.0, ·)
        o["r_eci"] = (X, Y, Z)
        o["v_eci"] = (vx, vy, vz)
        o["latitude"] = asin(sin_lat)
        o["longitude"] = wrap_pi(atan2(Y, X) - theta)
        o["altitude"] = altitude
        o["earth_rotation_angle"] = theta
        o["semimajor_axis"] = a
        o["eccentricity"] = e
        o["inclination"] = 2.0 * atan(tq)
        o["raan"] = wrap_2pi(raan)
        o["arg_perigee"] = wrap_2pi(varpi - raan)
        o["true_anomaly"] = wrap_2pi(L - varpi)
        o["p1"] = P1
        o["p2"] = P2
        o["q1"] = Q1
        o["q2"] = Q2
        o["mean_longitude"] = wrap_2pi(l)
        o["true_longitude"] = wrap_2pi(L)
        o["perigee_altitude"] = a * (1.0 - e) - self.r_earth
        o["apogee_altitude"] = a * (1.0 + e) - self.r_earth
        o["aero_drag_eci"] = (fd[0], fd[1], fd[2])
        o["along_track_force"] = along
        o["speed"] = speed
        o["reentered"] = altitude < self.reentry_altitude
        o["orbital_period"] = TWO_PI * sqrt(a * a * a / self.mu)
        return True

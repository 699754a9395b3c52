# cython: language_level=3
"""Compiled kernel of the tether component: the contactor generator's maximum-power search,
the temperature integration, the geometry and the whole operating-point step of a contactor tether.

The same floating-point operations, in the same order and with the same C library calls, as
the pure-Python reference (bit-identical results, tests/test_kernel_tether.py):

* :func:`max_power` — the numerical core of
  :func:`components.models.operating.generator_max_power`: the no-operating-point test
  V_ind − V_loss(I_ia0) ≤ 0, the bracket end of :meth:`ContactorCircuit.upper_current`,
  :func:`components.models.operating.maximize_scalar` (Brent) applied to P(I) = I (V_ind −
  V_loss(I)) of :func:`components.models.operating.circuit_functions`, and the end-point
  comparison with P(I_ia0);
* :func:`anode_terms` — ΔV_A, the FLAG N5 guard and the cloud radius r1 at one current
  (:meth:`ContactorAnode.drop_and_guard` and :meth:`ContactorAnode.cloud_radius`).
* :class:`Thermal` — Tether._integrate_temperature (eq. 97, RK4 sub-steps);
* :func:`geometry` — operating.tether_geometry (eq. 2b);
* :class:`ContactorStep` — Tether._solve_general of a contactor tether in every mode
  (the circuit of the step's inputs, the search, the ramp, the thruster currents, scipy's
  brentq for the roots, the point, the force, the mass flows), writing the outputs dict.

V_loss(I) = ΔV_A(I) + ΔV_C(I) + I (Z_I + R_T): the anode drop of
:meth:`components.models.contactor.ContactorAnode.drop_function` (eq. 24, or eq. 59a with the
FLAG N5 guard) and the cathode drop of eqs 82–83 (ΔV_C = 0 for I ≤ α, else kT_e/e ln(I/α);
an ideal cathode is α = ∞).  The circuit's parameters are those of
:meth:`components.models.operating.ContactorCircuit.kernel_args`.
"""

cimport cython
from libc.math cimport M_PI, ceil, exp, fabs, isfinite, log, pow, signbit, sqrt

cdef double GOLD = 0.3819660112501051
#: the exponent of Python's ``x ** 2`` as libm's pow: a variable, not the literal, which GCC
#: would fold into x * x (not always the same double: glibc's pow is not correctly rounded)
cdef double TWO = 2.0


cdef struct Circuit:
    double v          # V_ind, V
    double r_total    # Z_I + R_T, ohm
    double ref        # cathode α (inf: ideal cathode), A
    double te         # cathode kT_e/e, V
    double i0         # I_ia0, A
    bint eq24         # eq. 24 (else eq. 59a)
    double den        # D of eq. 24, A
    double k1f        # 2 β52
    double phif       # 1.5 ᾱ
    double k2f        # 0.75 π β52 α
    double ea         # e^(−ᾱ)
    double psi_den    # 2π J_e∞
    double j          # J_e∞
    double u_den      # 4e


cdef inline double anode_drop(const Circuit* c, double current, bint* guard):
    """drop24 / drop59a of ContactorAnode.drop_function; ``guard`` ← _eq59a's guard flag."""
    cdef double u, u2, u4, phi, k1, k2, k, psi, r, k_sq, bracket, arg
    guard[0] = False
    if current <= c.i0:
        return 0.0
    if c.eq24:
        u = (current - c.i0) / c.den
        u2 = u * u
        u4 = u2 * u2
        return u4 * u4
    phi = (current - c.i0) / c.i0
    k1 = c.k1f * (1.0 + c.phif * phi)
    k2 = c.k2f * phi
    k = k2 / k1
    psi = c.ea * (current - c.i0) / c.psi_den
    r = sqrt(psi)
    k_sq = k * k
    bracket = 0.25 * psi * psi + (2.0 / 3.0) * k * psi * r - 0.5 * k_sq * psi - k_sq * k * r
    if k > 0.0:
        arg = k1 * r - k2
        if arg > 0.0 and r > k:
            bracket += (k_sq * psi - k_sq * k_sq) * log(arg)
        else:
            guard[0] = True
    if bracket <= 0.0:
        guard[0] = True
        return 0.0
    u = c.j * bracket / (c.u_den * k1)
    u2 = u * u
    return u2 * u2


cdef inline double cathode_drop(const Circuit* c, double current):
    """Eqs 82–83 as circuit_functions writes them inline."""
    return 0.0 if current <= c.ref else c.te * log(current / c.ref)


cdef inline double loss(const Circuit* c, double current):
    """circuit_functions' ``loss`` closure."""
    cdef bint guard
    return anode_drop(c, current, &guard) + cathode_drop(c, current) + current * c.r_total


cdef inline double power(const Circuit* c, double current):
    """circuit_functions' ``power`` closure."""
    cdef bint guard
    return current * (c.v - (anode_drop(c, current, &guard) + cathode_drop(c, current) + current * c.r_total))


cdef bint upper_current(const Circuit* c, double voltage, double* out):
    """ContactorCircuit.upper_current; False where the pure path raises (no current reaches
    ``voltage`` in 400 doublings)."""
    cdef double hi, lo_v, cand
    cdef int n
    lo_v = 1e-300 if 1e-300 > voltage else voltage  # Python's max(voltage, 1e-300)
    hi = c.i0 + c.den * pow(lo_v, 0.125)
    if c.r_total > 0.0:
        cand = c.i0 + voltage / c.r_total
        if cand < hi:  # min(hi, cand)
            hi = cand
    cand = c.i0 * (1.0 + 1e-12) + 1e-12
    if cand > hi:  # max(hi, cand)
        hi = cand
    for n in range(400):
        if loss(c, hi) >= voltage:
            out[0] = hi
            return True
        hi = c.i0 + 2.0 * (hi - c.i0)
    return False


cdef bint maximize(const Circuit* c, double a, double b, double xtol, double rtol, int maxiter,
                   double* x_out, double* f_out):
    """maximize_scalar(power, a, b, xtol, rtol, maxiter): (x, P(x)) in the pointers, converged."""
    cdef double gold = GOLD
    cdef double x, w, v, fx, fw, fv, d, e, m, tol1, tol2, dx, r, q, p, etemp, bound, u, fu
    cdef bint converged = False
    cdef int it
    x = a + gold * (b - a)
    w = x
    v = x
    fx = -power(c, x)
    fw = fx
    fv = fx
    d = 0.0
    e = 0.0
    for it in range(maxiter):
        m = 0.5 * (a + b)
        tol1 = rtol * (x if x >= 0.0 else -x) + xtol
        tol2 = 2.0 * tol1
        dx = x - m
        if (dx if dx >= 0.0 else -dx) <= tol2 - 0.5 * (b - a):
            converged = True
            break
        if e > tol1 or e < -tol1:
            r = (x - w) * (fx - fv)
            q = (x - v) * (fx - fw)
            p = (x - v) * q - (x - w) * r
            q = 2.0 * (q - r)
            if q > 0.0:
                p = -p
            elif q < 0.0:
                q = -q
            etemp = e
            e = d
            bound = 0.5 * q * etemp
            if (p if p >= 0.0 else -p) >= (bound if bound >= 0.0 else -bound) or p <= q * (a - x) or p >= q * (b - x):
                e = (a - x) if x >= m else (b - x)
                d = gold * e
            else:
                d = p / q
                u = x + d
                if u - a < tol2 or b - u < tol2:
                    d = tol1 if m >= x else -tol1
        else:
            e = (a - x) if x >= m else (b - x)
            d = gold * e
        u = x + d if (d >= tol1 or d <= -tol1) else x + (tol1 if d > 0.0 else -tol1)
        fu = -power(c, u)
        if fu <= fx:
            if u >= x:
                a = x
            else:
                b = x
            v = w
            w = x
            x = u
            fv = fw
            fw = fx
            fx = fu
        else:
            if u < x:
                a = u
            else:
                b = u
            if fu <= fw or w == x:
                v = w
                w = u
                fv = fw
                fw = fu
            elif fu <= fv or v == x or v == w:
                v = u
                fv = fu
    x_out[0] = x
    f_out[0] = -fx
    return converged


cdef inline void fill(Circuit* c, double v, double r_total, double ref, double te, double i0, bint eq24,
                      double den, double k1f, double phif, double k2f, double ea, double psi_den, double j,
                      double u_den) noexcept:
    c.v = v
    c.r_total = r_total
    c.ref = ref
    c.te = te
    c.i0 = i0
    c.eq24 = eq24
    c.den = den
    c.k1f = k1f
    c.phif = phif
    c.k2f = k2f
    c.ea = ea
    c.psi_den = psi_den
    c.j = j
    c.u_den = u_den


def max_power(double v, double r_total, double ref, double te, double i0, bint eq24, double den, double k1f,
              double phif, double k2f, double ea, double psi_den, double j, double u_den):
    """generator_max_power's search → (status, I_opt, P_opt, converged).

    status 0: no operating point (V_ind − V_loss(I_ia0) ≤ 0); 1: the maximum (I_opt, P_opt),
    already compared with P(I_ia0); −1: no bracket end (the pure path raises its error).
    """
    cdef Circuit c
    cdef double x = 0.0, p = 0.0
    cdef bint ok = False
    cdef int status
    fill(&c, v, r_total, ref, te, i0, eq24, den, k1f, phif, k2f, ea, psi_den, j, u_den)
    status = search(&c, &x, &p, &ok)
    return status, x, p, ok


cdef int search(const Circuit* c, double* x_out, double* p_out, bint* ok_out):
    """:func:`max_power`'s status; (I_opt, P_opt, converged) in the pointers when it is 1."""
    cdef double hi = 0.0, x = 0.0, p = 0.0, p0, xtol
    cdef double i0 = c.i0
    if c.v - loss(c, i0) <= 0.0:
        return 0
    if not upper_current(c, c.v, &hi):
        return -1
    xtol = 1e-9 * (i0 if i0 > 1.0 else 1.0)  # 1e-9 * max(1.0, i0)
    ok_out[0] = maximize(c, i0, hi, xtol, 1e-10, 200, &x, &p)
    p0 = power(c, i0)
    if p0 >= p:
        x = i0
        p = p0
    x_out[0] = x
    p_out[0] = p
    return 1


def maximize_power(double a, double b, double xtol, double rtol, int maxiter, double v, double r_total,
                   double ref, double te, double i0, bint eq24, double den, double k1f, double phif, double k2f,
                   double ea, double psi_den, double j, double u_den):
    """maximize_scalar(P, a, b, xtol, rtol, maxiter) → (x, P(x), converged) (the tests' entry)."""
    cdef Circuit c
    cdef double x, p
    cdef bint ok
    fill(&c, v, r_total, ref, te, i0, eq24, den, k1f, phif, k2f, ea, psi_den, j, u_den)
    ok = maximize(&c, a, b, xtol, rtol, maxiter, &x, &p)
    return x, p, ok


def anode_terms(double current, double i0, bint eq24, double den, double k1f, double phif, double k2f,
                double ea, double psi_den, double j, double u_den):
    """(ΔV_A, FLAG N5 guard, cloud radius r1) at I: ContactorAnode.drop_and_guard and cloud_radius."""
    cdef Circuit c
    cdef double drop
    cdef bint guard
    fill(&c, 0.0, 0.0, 0.0, 0.0, i0, eq24, den, k1f, phif, k2f, ea, psi_den, j, u_den)
    drop = anode_drop(&c, current, &guard)
    if current <= i0:
        return drop, False, 0.0
    return drop, guard, sqrt(ea * (current - i0) / psi_den)


# --------------------------------------------------------------------------------------
# Temperature: Tether._integrate_temperature with thermal.integrate_temperature (eq. 97)
# --------------------------------------------------------------------------------------

import builtins

cdef object _py_sum = builtins.sum  # thermal.external_heat's sum (its algorithm differs between Pythons)
cdef double NAN = float("nan")
cdef double INF = float("inf")


cdef class Thermal:
    """Tether._integrate_temperature for fixed parameters: ThermalProperties/ThermalEnvironment
    of the step, :func:`components.models.thermal.integrate_temperature` (RK4 sub-steps) and the
    held-current ohmic heat Q_OHM(T) = Q_prev R_T(T)/(R_prev N), R_T(T) of
    :meth:`components.models.conductor.Conductor.resistance_function` or ``fixed_resistance``.

    :meth:`integrate` returns NaN where the pure path must run instead: the fixed sub-steps go
    unstable (the pure path's adaptive integration, or its error), or an operation of the pure
    path would raise (an overflow of ``** 3``, a non-finite sub-step count).
    """

    cdef double mass, diameter, length0, cte, specific_heat, emissivity, absorptivity, solar_constant
    cdef double earth_ir, albedo, max_substep, omega, area, n, fixed, sigma_sb, t_ref
    cdef double rho_c0, rho_c1, rho_c2
    cdef bint aero_heating, superconducting

    def __init__(self, double mass, double diameter, double length0, double cte, double specific_heat,
                 double emissivity, double absorptivity, double solar_constant, double earth_ir, double albedo,
                 bint aero_heating, double max_substep, double earth_rotation_rate, double conducting_area,
                 int n_tethers, bint superconducting, double fixed_resistance, double sigma_sb, double t_ref,
                 double rho_c0, double rho_c1, double rho_c2):
        self.mass = mass
        self.diameter = diameter
        self.length0 = length0
        self.cte = cte
        self.specific_heat = specific_heat
        self.emissivity = emissivity
        self.absorptivity = absorptivity
        self.solar_constant = solar_constant
        self.earth_ir = earth_ir
        self.albedo = albedo
        self.aero_heating = aero_heating
        self.max_substep = max_substep
        self.omega = earth_rotation_rate
        self.area = conducting_area
        self.n = n_tethers
        self.superconducting = superconducting
        self.fixed = fixed_resistance
        self.sigma_sb = sigma_sb
        self.t_ref = t_ref
        self.rho_c0 = rho_c0
        self.rho_c1 = rho_c1
        self.rho_c2 = rho_c2

    cdef inline double resistance(self, double t):
        """Tether._resistance_of: fixed_resistance, or Conductor.resistance_function."""
        cdef double rho
        if self.fixed > 0.0:
            return self.fixed
        if self.superconducting:
            return 0.0 / self.n
        rho = (self.rho_c0 + t * (self.rho_c1 + self.rho_c2 * t)) * 1e-8
        rho = rho if rho > 0.0 else 0.0
        return rho * (self.length0 * (1.0 + self.cte * (t - self.t_ref))) / self.area / self.n

    cdef inline double rate(self, double t, double q_ext, double k_rad, double cap, bint held, double q_prev,
                            double r_prev):
        """integrate_temperature's ``rate`` with Tether's ``ohmic``."""
        cdef double q = q_prev * self.resistance(t) / (r_prev * self.n) if held else 0.0
        return (q_ext + q - k_rad * t * t * t * t) / cap

    def integrate(self, double t0, double dt, bint in_eclipse, double cos_zenith, double view_factor,
                  double rho_atm, r, v, double q_prev, double r_prev):
        """T after ``dt`` seconds from ``t0`` (K), or NaN: the pure path decides."""
        cdef double rx = r[0], ry = r[1], vx = v[0], vy = v[1], vz = v[2]
        cdef double w = self.omega
        cdef double ux, uy, uz, sx, sy, sz, speed, length, d_l, area, cz, sin_z, s_alpha, solar, earth, albedo, aero, cube
        cdef double q_ext, cap, k_rad, prop_area, tmax, tau, h_max, x, h, t, k1, k2, k3, k4, t_next
        cdef bint held
        cdef long n, i
        if dt <= 0.0:
            return t0
        ux = vx + w * ry
        uy = vy - w * rx
        uz = vz
        sx = pow(fabs(ux), TWO)  # Python's x ** 2: pow of |x| (float_pow)
        sy = pow(fabs(uy), TWO)
        sz = pow(fabs(uz), TWO)
        if (sx == INF and fabs(ux) != INF) or (sy == INF and fabs(uy) != INF) or (sz == INF and fabs(uz) != INF):
            return NAN  # Python's ** raises OverflowError
        speed = sqrt(sx + sy + sz)
        length = self.length0 * (1.0 + self.cte * (t0 - self.t_ref))
        # thermal._absorbed
        d_l = self.diameter * length
        area = M_PI * d_l
        cz = cos_zenith if cos_zenith < 1.0 else 1.0  # max(-1.0, min(1.0, cos z)) as Python orders it
        cz = cz if cz > -1.0 else -1.0
        sin_z = sqrt(1.0 - cz * cz)
        s_alpha = self.solar_constant * self.absorptivity
        solar = s_alpha * d_l * sin_z if not in_eclipse else 0.0
        earth = self.emissivity * self.earth_ir * view_factor * area
        albedo = self.albedo * s_alpha * view_factor * area * cz if cz > 0.0 else 0.0
        if self.aero_heating:
            cube = pow(speed, 3.0)
            if cube == INF and speed != INF:
                return NAN  # Python's ** raises OverflowError
            aero = 0.5 * rho_atm * cube * d_l
        else:
            aero = 0.0
        q_ext = _py_sum((solar, earth, albedo, aero))
        # integrate_temperature
        cap = self.mass * self.specific_heat
        prop_area = M_PI * self.diameter * length
        k_rad = self.emissivity * self.sigma_sb * prop_area
        held = q_prev > 0.0 and r_prev > 0.0
        tmax = t0 if not 1.0 > t0 else 1.0  # max(t0, 1.0)
        cube = pow(tmax, 3.0)
        if cube == INF and tmax != INF:
            return NAN  # Python's ** raises OverflowError
        tau = cap / (4.0 * self.emissivity * self.sigma_sb * cube * prop_area)
        h_max = 0.5 * tau
        h_max = h_max if h_max < self.max_substep else self.max_substep  # min(max_substep, ½τ)
        x = dt / h_max - 1e-12
        if not (x < 1e15):  # math.ceil of inf/NaN raises; huge counts: the pure path
            return NAN
        n = <long>ceil(x)
        if n < 1:
            n = 1
        h = dt / <double>n
        t = t0
        for i in range(n):
            k1 = self.rate(t, q_ext, k_rad, cap, held, q_prev, r_prev)
            if fabs(h * k1) <= 0.25 * t:
                k2 = self.rate(t + 0.5 * h * k1, q_ext, k_rad, cap, held, q_prev, r_prev)
                k3 = self.rate(t + 0.5 * h * k2, q_ext, k_rad, cap, held, q_prev, r_prev)
                k4 = self.rate(t + h * k3, q_ext, k_rad, cap, held, q_prev, r_prev)
                t_next = t + h * (k1 + 2.0 * k2 + 2.0 * k3 + k4) / 6.0
            else:
                t_next = NAN
            if not (t_next > 0.0 and isfinite(t_next)):
                return NAN  # the adaptive sub-steps of the pure path
            t = t_next
        return t


# --------------------------------------------------------------------------------------
# Geometry: operating.tether_geometry (eq. 2b and the force geometry)
# --------------------------------------------------------------------------------------

cdef inline bint load3(object seq, double* out):
    """The three items of ``seq`` when each is exactly a float (else False: the pure path,
    whose int arithmetic may differ)."""
    cdef object a = seq[0], b = seq[1], c = seq[2]
    if type(a) is not float or type(b) is not float or type(c) is not float:
        return False
    out[0] = a
    out[1] = b
    out[2] = c
    return True


cdef struct Geom:
    double emf            # signed (v × B)·û_r L, V
    double ur[3]          # û_r
    double vh[3]          # v̂
    double b[3]           # B, T
    double urxb[3]        # û_r × B, T
    double b_perp         # |û_r × B|, T
    double b_magnitude    # |B|, T
    double motional_field # |(v × B)·û_r|, V/m


cdef bint geometry_fill(object r_eci, object v_eci, object b_eci, double length, bint corotating,
                        double earth_rotation_rate, Geom* g):
    """tether_geometry's fields in ``g``; False where the pure path decides (an input not made of
    floats, r = 0)."""
    cdef double r[3]
    cdef double vi[3]
    cdef double rn, vn, v0, v1, v2, c0, c1, c2, e_field, w
    cdef double* b = g.b
    if not (load3(r_eci, r) and load3(v_eci, vi) and load3(b_eci, b)):
        return False
    rn = sqrt(r[0] * r[0] + r[1] * r[1] + r[2] * r[2])
    vn = sqrt(vi[0] * vi[0] + vi[1] * vi[1] + vi[2] * vi[2])
    if not rn > 0.0:
        return False
    g.ur[0] = r[0] / rn
    g.ur[1] = r[1] / rn
    g.ur[2] = r[2] / rn
    if vn > 0.0:
        g.vh[0] = vi[0] / vn
        g.vh[1] = vi[1] / vn
        g.vh[2] = vi[2] / vn
    else:
        g.vh[0] = g.vh[1] = g.vh[2] = 0.0
    if corotating:
        w = earth_rotation_rate
        v0 = vi[0] + w * r[1]
        v1 = vi[1] - w * r[0]
        v2 = vi[2]
    else:
        v0 = vi[0]
        v1 = vi[1]
        v2 = vi[2]
    # _dot(_cross(v, b), u_r)
    c0 = v1 * b[2] - v2 * b[1]
    c1 = v2 * b[0] - v0 * b[2]
    c2 = v0 * b[1] - v1 * b[0]
    e_field = c0 * g.ur[0] + c1 * g.ur[1] + c2 * g.ur[2]
    # _cross(u_r, b)
    g.urxb[0] = g.ur[1] * b[2] - g.ur[2] * b[1]
    g.urxb[1] = g.ur[2] * b[0] - g.ur[0] * b[2]
    g.urxb[2] = g.ur[0] * b[1] - g.ur[1] * b[0]
    g.emf = e_field * length
    g.b_perp = sqrt(g.urxb[0] * g.urxb[0] + g.urxb[1] * g.urxb[1] + g.urxb[2] * g.urxb[2])
    g.b_magnitude = sqrt(b[0] * b[0] + b[1] * b[1] + b[2] * b[2])
    g.motional_field = fabs(e_field)
    return True


def geometry(r_eci, v_eci, b_eci, double length, bint corotating, double earth_rotation_rate):
    """tether_geometry's fields (emf, û_r, v̂, B, B⊥, |B|, |E|) as a tuple, or None: the pure path
    decides (an input not made of floats, r = 0)."""
    cdef Geom g
    if not geometry_fill(r_eci, v_eci, b_eci, length, corotating, earth_rotation_rate, &g):
        return None
    return (
        g.emf,
        (g.ur[0], g.ur[1], g.ur[2]),
        (g.vh[0], g.vh[1], g.vh[2]),
        (g.b[0], g.b[1], g.b[2]),
        g.b_perp,
        g.b_magnitude,
        g.motional_field,
    )


# --------------------------------------------------------------------------------------
# One operating-point step: Tether._solve for a contactor tether (every mode)
# --------------------------------------------------------------------------------------

#: the validity bits the step sets (components.models.operating.FLAG_*; the tests compare them)
cdef int FLAG_ALPHA_BAR = 1 << 0
cdef int FLAG_NO_OPERATING_POINT = 1 << 1
cdef int FLAG_ION_CURRENT_CLIPPED = 1 << 2
cdef int FLAG_IMPEDANCE_CLAMPED = 1 << 3
cdef int FLAG_CATHODE_GUARD = 1 << 4
cdef int FLAG_THRUSTER_OFF = 1 << 5
cdef int FLAG_ANODE_GUARD = 1 << 6
cdef int FLAG_ION_CURRENT_AT_CAP = 1 << 7
cdef int FLAG_POWER_LIMITED = 1 << 8
cdef int FLAG_ION_CURRENT_RAISED = 1 << 9
cdef int FLAG_TEMPERATURE_RANGE = 1 << 11
cdef int FLAG_SOLVER_FAILURE = 1 << 12
cdef int SEVERE_FLAGS = FLAG_ALPHA_BAR | FLAG_SOLVER_FAILURE
FLAGS = {
    "FLAG_ALPHA_BAR": FLAG_ALPHA_BAR,
    "FLAG_NO_OPERATING_POINT": FLAG_NO_OPERATING_POINT,
    "FLAG_ION_CURRENT_CLIPPED": FLAG_ION_CURRENT_CLIPPED,
    "FLAG_IMPEDANCE_CLAMPED": FLAG_IMPEDANCE_CLAMPED,
    "FLAG_CATHODE_GUARD": FLAG_CATHODE_GUARD,
    "FLAG_THRUSTER_OFF": FLAG_THRUSTER_OFF,
    "FLAG_ANODE_GUARD": FLAG_ANODE_GUARD,
    "FLAG_ION_CURRENT_AT_CAP": FLAG_ION_CURRENT_AT_CAP,
    "FLAG_POWER_LIMITED": FLAG_POWER_LIMITED,
    "FLAG_ION_CURRENT_RAISED": FLAG_ION_CURRENT_RAISED,
    "FLAG_TEMPERATURE_RANGE": FLAG_TEMPERATURE_RANGE,
    "FLAG_SOLVER_FAILURE": FLAG_SOLVER_FAILURE,
    "SEVERE_FLAGS": SEVERE_FLAGS,
}


#: the modes ContactorStep takes (the caller gives their values in this order)
cdef enum:
    KIND_MAX_POWER = 0
    KIND_CURRENT = 1
    KIND_THRUST = 2
    KIND_VOLTAGE = 3
    KIND_POWER = 4
    KIND_FIXED_LOAD = 5
    KIND_LIMITED = 6
    KIND_IDLE = 7
    N_KINDS = 8
    MAX_DOUBLINGS = 2000
    MAX_RAMP = 1000000
KINDS = ("GENERATOR_MAX_POWER", "THRUSTER_CURRENT", "THRUSTER_THRUST", "THRUSTER_VOLTAGE", "THRUSTER_POWER",
         "GENERATOR_FIXED_LOAD", "GENERATOR_LIMITED", "IDLE")


cdef inline double root_function(const Circuit* c, int kind, double value, double x):
    """The function of the pure solver's brentq: thruster_at_voltage's V_PS(I) − V_sup,
    thruster_at_power's I V_PS(I) − P, generator_at_power's P(I) − UL, generator_at_load's
    V_ind − V_loss(I) − I R_L."""
    if kind == KIND_VOLTAGE:
        return (c.v + loss(c, x)) - value
    if kind == KIND_POWER:
        return x * (c.v + loss(c, x)) - value
    if kind == KIND_LIMITED:
        return power(c, x) - value
    return c.v - loss(c, x) - x * value


@cython.cdivision(True)
cdef int brentq(const Circuit* c, int kind, double value, double xa, double xb, double xtol, double rtol,
                int iterations, double* root):
    """scipy.optimize.brentq (scipy/optimize/Zeros/brentq.c, the same operations in C) on
    :func:`root_function`: 0 and the root, or −1 (no sign change), −2 (not converged), −3 (a NaN:
    scipy raises): the pure path decides."""
    cdef double xpre = xa, xcur = xb, xblk = 0.0, fpre, fcur, fblk = 0.0, spre = 0.0, scur = 0.0, sbis
    cdef double delta, stry, dpre, dblk, lim
    cdef int it
    fpre = root_function(c, kind, value, xpre)
    fcur = root_function(c, kind, value, xcur)
    if fpre != fpre or fcur != fcur:
        return -3
    if fpre * fcur > 0 or signbit(fpre) == signbit(fcur) and fpre != 0 and fcur != 0:
        return -1
    if fpre == 0:
        root[0] = xpre
        return 0
    if fcur == 0:
        root[0] = xcur
        return 0
    for it in range(iterations):
        if fpre != 0 and fcur != 0 and signbit(fpre) != signbit(fcur):
            xblk = xpre
            fblk = fpre
            spre = scur = xcur - xpre
        if fabs(fblk) < fabs(fcur):
            xpre = xcur
            xcur = xblk
            xblk = xpre
            fpre = fcur
            fcur = fblk
            fblk = fpre
        delta = (xtol + rtol * fabs(xcur)) / 2
        sbis = (xblk - xcur) / 2
        if fcur == 0 or fabs(sbis) < delta:
            root[0] = xcur
            return 0
        if fabs(spre) > delta and fabs(fcur) < fabs(fpre):
            if xpre == xblk:  # interpolate
                stry = -fcur * (xcur - xpre) / (fcur - fpre)
            else:  # extrapolate
                dpre = (fpre - fcur) / (xpre - xcur)
                dblk = (fblk - fcur) / (xblk - xcur)
                stry = -fcur * (fblk * dblk - fpre * dpre) / (dblk * dpre * (fblk - fpre))
            lim = 3 * fabs(sbis) - delta
            if 2 * fabs(stry) < (fabs(spre) if fabs(spre) < lim else lim):  # good short step
                spre = scur
                scur = stry
            else:  # bisect
                spre = sbis
                scur = sbis
        else:  # bisect
            spre = sbis
            scur = sbis
        xpre = xcur
        fpre = fcur
        if fabs(scur) > delta:
            xcur += scur
        else:
            xcur += delta if sbis > 0 else -delta
        fcur = root_function(c, kind, value, xcur)
        if fcur != fcur:
            return -3
    return -2


cdef struct Point:
    double i, a_drop, c_drop, r1, impedance_drop, resistive_drop, ci, ohmic
    double v_load, load_power, load_resistance, efficiency, v_ps, supply_power
    int flags


cdef inline void clear(Point* pt) noexcept:
    """The fields of the zero-current points (no_operating_point, thruster_off): 0."""
    pt.i = pt.a_drop = pt.c_drop = pt.r1 = pt.impedance_drop = pt.resistive_drop = pt.ci = pt.ohmic = 0.0
    pt.v_load = pt.load_power = pt.load_resistance = pt.efficiency = pt.v_ps = pt.supply_power = 0.0
    pt.flags = 0


cdef inline void circuit_point(const Circuit* c, double i, bint generator, bint ideal_cathode, double z_i,
                               double resistance, double length, Point* pt):
    """ContactorCircuit.generator_point / thruster_point at I (``pt.flags``: its guard bits)."""
    cdef bint anode_guard = False
    clear(pt)
    pt.i = i
    pt.a_drop = anode_drop(c, i, &anode_guard)
    pt.r1 = 0.0 if i <= c.i0 else sqrt(c.ea * (i - c.i0) / c.psi_den)
    if i <= c.i0:
        anode_guard = False
    if i > 0.0 and not ideal_cathode and i <= c.ref:
        pt.flags |= FLAG_CATHODE_GUARD
    if anode_guard:
        pt.flags |= FLAG_ANODE_GUARD
    pt.c_drop = cathode_drop(c, i)
    pt.impedance_drop = i * z_i
    pt.resistive_drop = i * resistance
    pt.ci = i * length
    pt.ohmic = i * i * resistance
    if generator:  # generator_point
        pt.v_load = c.v - pt.a_drop - pt.c_drop - pt.impedance_drop - pt.resistive_drop
        pt.load_power = i * pt.v_load
        pt.load_resistance = pt.v_load / i if i > 0.0 else 0.0
        pt.efficiency = pt.v_load / c.v if c.v > 0.0 else 0.0
    else:  # thruster_point
        pt.v_ps = c.v + pt.a_drop + pt.c_drop + pt.impedance_drop + pt.resistive_drop
        pt.supply_power = i * pt.v_ps
        pt.efficiency = c.v / pt.v_ps if pt.v_ps > 0.0 else 0.0


cdef class ContactorStep:
    """Tether._solve for anode_model = contactor in every mode (:data:`KINDS`), for fixed
    parameters: L(T) and R_T(T) (eq. 85), the geometry (eq. 2b), Z_I (eq. 113, FLAG Z3), the
    cathode (eqs 82–83) and the anode (eq. 24 / 59a, the factors of ContactorAnode) of the step's
    inputs; the operating point of the mode — generator_max_power, limited_generator (the I_ia0
    ramp and the clip to power_upper), generator_at_load, thruster_at_current / _voltage /
    _power / _thrust (FLAG K4), idle_point — with scipy's brentq for the roots
    (:func:`brentq`) and ContactorCircuit.generator_point / thruster_point; the force (eq. 124),
    the mass flows (eqs 25, 84) and every output, written into the outputs dict.

    The run-constant factors come from the caller (components.tether.Tether._make_contactor_step),
    each grouped as the pure code groups it.  :meth:`solve` returns None, having written nothing,
    where the pure path decides: another mode, an input the checks refuse (the pure path raises),
    a vector not made of floats, no bracket end, a root brentq refuses, an overflow of ``** 2``.
    """

    cdef double length0, cte, t_ref, fixed, rho_c0, rho_c1, rho_c2, area, n
    cdef bint superconducting
    cdef bint imp_fixed_model
    cdef double imp_fixed, imp_c0, imp_c1, imp_c2, x_min, x_max, fit_lo, fit_hi
    cdef bint corotating
    cdef double w
    cdef bint ideal_cathode
    cdef double cathode_te, cathode_ref_factor
    cdef double c16pi, sqrt_beta16, mw375, base_den, nu, sqrt_me_eps0
    cdef bint eq24
    cdef double neutral_factor, lam_num, sigma_en, exit_radius, e_charge
    cdef double alpha_bar_limit, ion_step, ion_mass, e_f, cathode_flow, tether_mass
    cdef long modes[N_KINDS]

    def __init__(self, modes, double length0, double cte, double t_ref, double fixed_resistance, double rho_c0,
                 double rho_c1, double rho_c2, double conducting_area, int n_tethers, bint superconducting,
                 bint impedance_fixed_model, double impedance_fixed, double imp_c0, double imp_c1, double imp_c2,
                 double x_min, double x_max, double fit_lo, double fit_hi, bint corotating,
                 double earth_rotation_rate, bint ideal_cathode, double cathode_te, double cathode_ref_factor,
                 double c16pi, double sqrt_beta16, double mw375, double base_den, double nu, double sqrt_me_eps0,
                 bint eq24, double neutral_factor, double lam_num, double sigma_en, double exit_radius,
                 double e_charge, double alpha_bar_limit, double ion_step, double ion_mass, double e_f, double cathode_flow,
                 double tether_mass):
        cdef int kind
        if len(modes) != N_KINDS:
            raise ValueError(f"ContactorStep: {N_KINDS} mode values, in the order of its kinds, not {len(modes)}")
        for kind in range(N_KINDS):
            self.modes[kind] = modes[kind]
        self.length0 = length0
        self.cte = cte
        self.t_ref = t_ref
        self.fixed = fixed_resistance
        self.rho_c0 = rho_c0
        self.rho_c1 = rho_c1
        self.rho_c2 = rho_c2
        self.area = conducting_area
        self.n = n_tethers
        self.superconducting = superconducting
        self.imp_fixed_model = impedance_fixed_model
        self.imp_fixed = impedance_fixed
        self.imp_c0 = imp_c0
        self.imp_c1 = imp_c1
        self.imp_c2 = imp_c2
        self.x_min = x_min
        self.x_max = x_max
        self.fit_lo = fit_lo
        self.fit_hi = fit_hi
        self.corotating = corotating
        self.w = earth_rotation_rate
        self.ideal_cathode = ideal_cathode
        self.cathode_te = cathode_te
        self.cathode_ref_factor = cathode_ref_factor
        self.c16pi = c16pi
        self.sqrt_beta16 = sqrt_beta16
        self.mw375 = mw375
        self.base_den = base_den
        self.nu = nu
        self.sqrt_me_eps0 = sqrt_me_eps0
        self.eq24 = eq24
        self.neutral_factor = neutral_factor
        self.lam_num = lam_num
        self.sigma_en = sigma_en
        self.exit_radius = exit_radius
        self.e_charge = e_charge
        self.alpha_bar_limit = alpha_bar_limit
        self.ion_step = ion_step
        self.ion_mass = ion_mass
        self.e_f = e_f
        self.cathode_flow = cathode_flow
        self.tether_mass = tether_mass

    cdef double fill_anode(self, Circuit* c, double i0, double b, double j):
        """ContactorAnode(I_ia0, |B|, J_e∞).drop_factors() into ``c``; returns its ᾱ."""
        cdef double b52, neutral, lam, alpha_bar, alpha
        c.i0 = i0
        c.eq24 = self.eq24
        c.den = self.c16pi / (b * self.sqrt_beta16) * sqrt(j) * pow(i0, 0.75) * self.mw375
        b52 = pow(i0 / self.base_den, 1.5) * self.nu * self.sqrt_me_eps0 / (b * b)
        if self.eq24:
            alpha_bar = 0.0
        else:
            neutral = i0 * self.neutral_factor
            lam = INF if neutral <= 0.0 else self.lam_num / (neutral * self.sigma_en)
            alpha_bar = self.exit_radius / lam
        alpha = self.exit_radius * alpha_bar
        c.k1f = 2.0 * b52
        c.phif = 1.5 * alpha_bar
        c.k2f = 0.75 * M_PI * b52 * alpha
        c.ea = exp(-alpha_bar)
        c.psi_den = 2.0 * M_PI * j
        c.j = j
        c.u_den = 4.0 * self.e_charge
        return alpha_bar

    cdef int max_power_point(self, Circuit* c, double z_i, double resistance, double length, Point* opt,
                             bint* has_point):
        """generator_max_power of the circuit ``c``: 0 and the point, or −1 (no bracket end)."""
        cdef double x = 0.0, p = 0.0
        cdef bint ok = False
        cdef int status = search(c, &x, &p, &ok)
        if status < 0:
            return -1
        has_point[0] = status == 1
        if status == 0:  # no_operating_point
            clear(opt)
            opt.flags = FLAG_NO_OPERATING_POINT
            return 0
        circuit_point(c, x, True, self.ideal_cathode, z_i, resistance, length, opt)
        if not ok:
            opt.flags |= FLAG_SOLVER_FAILURE
        return 0

    cdef int limited(self, Circuit* c, dict inputs, double ion_cmd, double b, double j, double z_i,
                     double resistance, double length, Point* pt, bint* has_point, double* alpha_bar,
                     double* p_avail):
        """limited_generator (§14.2, FLAGs K1–K3): ion_current_ramp of generator_max_power, then
        generator_at_power at ``power_upper_cmd``; 0 and the point (``c`` at the I_ia0 used), or
        −1: the pure path decides."""
        cdef double cap = inputs["ion_current_cap_cmd"], upper = inputs["power_upper_cmd"]
        cdef double lower = inputs["power_lower_cmd"], ion, p0, root = 0.0
        cdef int rflags = 0, opt_flags
        cdef long k = 0
        cdef Point opt
        if self.max_power_point(c, z_i, resistance, length, &opt, has_point) < 0:
            return -1
        p_avail[0] = opt.load_power if has_point[0] else 0.0
        if lower > 0.0 and p_avail[0] < lower and cap > ion_cmd:  # ion_current_ramp
            while opt.load_power < lower or not has_point[0]:
                k += 1
                if k > MAX_RAMP:
                    return -1
                ion = ion_cmd + <double>k * self.ion_step
                if ion >= cap - 1e-9 * (cap if cap > 1.0 else 1.0):  # max(1.0, cap)
                    ion = cap
                alpha_bar[0] = self.fill_anode(c, ion, b, j)
                if self.max_power_point(c, z_i, resistance, length, &opt, has_point) < 0:
                    return -1
                rflags |= FLAG_ION_CURRENT_RAISED
                if ion >= cap:
                    if opt.load_power < lower:
                        rflags |= FLAG_ION_CURRENT_AT_CAP
                    break
        if not has_point[0] or upper >= opt.load_power:  # generator_at_power returns the optimum
            pt[0] = opt
        else:
            opt_flags = opt.flags
            p0 = power(c, c.i0)
            if p0 >= upper:
                circuit_point(c, c.i0, True, self.ideal_cathode, z_i, resistance, length, pt)
                pt.flags |= FLAG_ION_CURRENT_CLIPPED | FLAG_POWER_LIMITED
            else:
                if brentq(c, KIND_LIMITED, upper, c.i0, opt.i, 1e-12, 1e-13, 100, &root) != 0:
                    return -1
                circuit_point(c, root, True, self.ideal_cathode, z_i, resistance, length, pt)
                pt.flags |= FLAG_POWER_LIMITED
            pt.flags |= opt_flags & FLAG_SOLVER_FAILURE
        pt.flags |= rflags
        return 0

    def solve(self, dict inputs, dict outputs, double temp):
        """Tether._solve at temperature ``temp`` (K): writes ``outputs`` and returns (Q_OHM, R_T),
        or None (nothing written): the pure path decides."""
        cdef object mode = inputs["mode"]
        cdef double n_e, i0, j, length, resistance, rho, z_i, x, z, alpha_bar, b
        cdef double i = 0.0, load_power = 0.0, sp, current, s, k, f0, f1, f2, q0, q1, q2, thrust, ion
        cdef double r_load = 0.0, hi = 0.0, value
        cdef int flags = 0, status, kind
        cdef bint has_point = True, at_point = False, generator
        cdef Geom g
        cdef Circuit c
        cdef Point pt
        clear(&pt)
        if type(mode) is not int:
            return None
        for kind in range(N_KINDS + 1):
            if kind == N_KINDS:
                return None
            if <long>mode == self.modes[kind]:
                break
        generator = kind == KIND_MAX_POWER or kind == KIND_FIXED_LOAD or kind == KIND_LIMITED or kind == KIND_IDLE
        if kind == KIND_FIXED_LOAD:
            r_load = inputs["load_resistance_cmd"]
            if not r_load > 0.0:
                return None  # Tether._load_resistance's StepError
        n_e = inputs["n_e"]
        i0 = inputs["ion_current_cmd"]
        ion = i0
        j = inputs["j_e_sat"]
        # Tether._check_inputs (its refusals are the pure path's StepError; IDLE: r ≠ 0 only)
        if kind != KIND_IDLE and not (n_e > 0.0 and i0 > 0.0 and j > 0.0):
            return None
        # the conductor: Conductor.length and Tether._resistance_of (as Thermal.resistance)
        length = self.length0 * (1.0 + self.cte * (temp - self.t_ref))
        if self.fixed > 0.0:
            resistance = self.fixed
        elif self.superconducting:
            resistance = 0.0 / self.n
        else:
            rho = (self.rho_c0 + temp * (self.rho_c1 + self.rho_c2 * temp)) * 1e-8
            rho = rho if rho > 0.0 else 0.0
            resistance = rho * (self.length0 * (1.0 + self.cte * (temp - self.t_ref))) / self.area / self.n
        if not geometry_fill(inputs["r_eci"], inputs["v_eci"], inputs["b_eci"], length, self.corotating, self.w, &g):
            return None
        if kind != KIND_IDLE and not (g.b[0] * g.b[0] + g.b[1] * g.b[1] + g.b[2] * g.b[2]) > 0.0:
            return None
        # radiation_impedance
        if self.imp_fixed_model:
            z_i = self.imp_fixed
        elif not n_e > 0.0:  # IDLE without plasma
            z_i = 0.0
        else:
            x = n_e * 1e-12
            if x < self.x_min:
                x = self.x_min
                flags |= FLAG_IMPEDANCE_CLAMPED
            elif x > self.x_max:
                x = self.x_max
                flags |= FLAG_IMPEDANCE_CLAMPED
            z = self.imp_c0 + self.imp_c1 * pow(x, -1.2) + self.imp_c2 / x
            if z < 0.0:
                z = 0.0
                flags |= FLAG_IMPEDANCE_CLAMPED
            z_i = z
        if not (self.fit_lo <= temp <= self.fit_hi) and not self.fixed > 0.0:
            flags |= FLAG_TEMPERATURE_RANGE
        # the circuit: CathodeModel / IdealCathode and ContactorAnode's factors (drop_factors)
        b = g.b_magnitude
        c.v = fabs(g.emf)
        c.r_total = resistance + z_i
        if self.ideal_cathode:
            c.ref = INF
            c.te = 0.0
        else:
            c.ref = self.cathode_ref_factor * n_e
            c.te = self.cathode_te
        if kind == KIND_IDLE:  # idle_point: I = 0, no contactor emitting
            alpha_bar = ion = 0.0
        else:
            alpha_bar = self.fill_anode(&c, i0, b, j)
        if kind == KIND_IDLE:
            pass
        elif kind == KIND_MAX_POWER:  # generator_max_power
            if self.max_power_point(&c, z_i, resistance, length, &pt, &has_point) < 0:
                return None
            flags |= pt.flags
            load_power = pt.load_power  # p_max_available
        elif kind == KIND_LIMITED:  # limited_generator
            if self.limited(&c, inputs, i0, b, j, z_i, resistance, length, &pt, &has_point, &alpha_bar,
                            &load_power) < 0:
                return None
            flags |= pt.flags
            ion = c.i0
        elif kind == KIND_FIXED_LOAD:  # generator_at_load
            if c.v - loss(&c, i0) - i0 * r_load <= 0.0:
                flags |= FLAG_NO_OPERATING_POINT
                has_point = False
            else:
                if not upper_current(&c, c.v, &hi):
                    return None
                if brentq(&c, kind, r_load, i0, hi, 1e-12, 1e-13, 100, &i) != 0:
                    return None  # scipy's brentq raises
                at_point = True
        elif kind == KIND_VOLTAGE:  # thruster_at_voltage
            sp = inputs["setpoint_cmd"]
            if sp < c.v + loss(&c, i0):
                flags |= FLAG_THRUSTER_OFF
            else:
                if not upper_current(&c, sp - c.v, &hi):
                    return None
                if brentq(&c, kind, sp, i0, hi, 1e-12, 1e-13, 100, &i) != 0:
                    return None
                at_point = True
        elif kind == KIND_POWER:  # thruster_at_power
            sp = inputs["setpoint_cmd"]
            if sp <= 0.0:
                flags |= FLAG_THRUSTER_OFF
            else:
                value = i0 * (c.v + loss(&c, i0))  # p_min
                if sp <= value:
                    i = i0
                    if sp < value:
                        flags |= FLAG_ION_CURRENT_CLIPPED
                    at_point = True
                else:
                    hi = 1.0 if 1.0 > c.v else c.v  # max(V_ind, 1.0)
                    hi = sp / hi
                    hi = hi if hi > 2.0 * i0 else 2.0 * i0  # max(2.0 * i0, P / ...)
                    for status in range(MAX_DOUBLINGS + 1):
                        if status == MAX_DOUBLINGS:
                            return None  # the pure path's own loop decides
                        if not hi * (c.v + loss(&c, hi)) < sp:
                            break
                        hi *= 2.0
                    if brentq(&c, kind, sp, i0, hi, 1e-12, 1e-13, 100, &i) != 0:
                        return None
                    at_point = True
        else:  # thruster_at_current, thruster_at_thrust
            sp = inputs["setpoint_cmd"]
            if kind == KIND_THRUST and sp > 0.0 and not g.b_perp > 0.0:  # no_operating_point(False)
                flags |= FLAG_NO_OPERATING_POINT
                has_point = False
                ion = alpha_bar = 0.0
            else:
                current = sp if kind == KIND_CURRENT or sp <= 0.0 else sp / (length * g.b_perp)
                if current <= 0.0:  # thruster_off
                    flags |= FLAG_THRUSTER_OFF
                elif current < i0:
                    i = i0
                    flags |= FLAG_ION_CURRENT_CLIPPED
                    at_point = True
                else:
                    i = current
                    at_point = True
        if at_point:
            circuit_point(&c, i, generator, self.ideal_cathode, z_i, resistance, length, &pt)
            flags |= pt.flags
        if alpha_bar > self.alpha_bar_limit:
            flags |= FLAG_ALPHA_BAR
        # Geometry.force (generator: along the EMF) and |F| = sqrt(F·F) with Python's ** 2
        if pt.i > 0.0:
            s = 1.0 if g.emf >= 0.0 else -1.0
            if not generator:
                s = -s
            k = s * pt.ci
            f0 = k * g.urxb[0]
            f1 = k * g.urxb[1]
            f2 = k * g.urxb[2]
        else:
            f0 = f1 = f2 = 0.0
        q0 = pow(fabs(f0), TWO)
        q1 = pow(fabs(f1), TWO)
        q2 = pow(fabs(f2), TWO)
        if (q0 == INF and fabs(f0) != INF) or (q1 == INF and fabs(f1) != INF) or (q2 == INF and fabs(f2) != INF):
            return None  # Python's ** raises OverflowError
        thrust = sqrt(q0 + q1 + q2)
        outputs["current"] = pt.i
        outputs["anode_drop"] = pt.a_drop
        outputs["cathode_drop"] = pt.c_drop
        outputs["impedance_drop"] = pt.impedance_drop
        outputs["load_power"] = pt.load_power
        outputs["load_voltage"] = pt.v_load
        outputs["load_resistance"] = pt.load_resistance
        outputs["supply_voltage"] = pt.v_ps
        outputs["supply_power"] = pt.supply_power
        outputs["efficiency"] = pt.efficiency
        outputs["cloud_radius"] = pt.r1
        outputs["anode_current"] = pt.i
        outputs["current_integral"] = pt.ci
        outputs["ohmic_heat"] = pt.ohmic
        outputs["alpha_bar"] = alpha_bar
        outputs["resistive_drop"] = pt.resistive_drop
        outputs["induced_voltage"] = c.v
        outputs["impedance"] = z_i
        outputs["resistance"] = resistance
        outputs["temperature"] = temp
        outputs["length_actual"] = length
        outputs["f_em_eci"] = (f0, f1, f2)
        outputs["thrust"] = thrust
        outputs["force_along_track"] = f0 * g.vh[0] + f1 * g.vh[1] + f2 * g.vh[2]
        outputs["bare_collecting_length"] = 0.0
        outputs["ion_current"] = ion
        outputs["gas_mass_flow"] = self.ion_mass * ion / self.e_f if ion > 0.0 else 0.0
        outputs["cathode_gas_mass_flow"] = fabs(pt.i) * self.cathode_flow
        outputs["p_max_available"] = load_power if kind == KIND_MAX_POWER or kind == KIND_LIMITED else 0.0
        outputs["validity_code"] = flags
        outputs["model_valid"] = not (flags & SEVERE_FLAGS)
        outputs["has_operating_point"] = has_point
        outputs["effective_length"] = length
        outputs["b_perp"] = g.b_perp
        outputs["tether_mass"] = self.tether_mass
        return pt.ohmic, resistance

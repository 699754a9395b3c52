# cython: language_level=3
"""Compiled kernel of the IGRF field evaluation (components/models/igrf.py, eqs 120–123).

:class:`Field` holds the Gauss coefficients of one epoch (the Schmidt factors and nT → T
folded in, as :meth:`components.models.igrf.IGRF.set_time` prepares them) in C arrays and
evaluates the recursion of ``IGRF.field_rtp``: the same floating-point operations in the same
order as the generated straight-line code of :func:`components.models.igrf.unrolled_source`
(itself bit-identical to the loop ``IGRF.field_rtp_loop``), including its two exact
shortcuts (the first term of each order m has no K_nm u_{n−2} term; order 1 starts from
u_0^0 = (a/r)², ∂u_0^0/∂θ = 0 and (cos φ, sin φ)).  The pure-Python methods stay the
reference (``IGRF(..., kernel=False)``); ``tests/test_kernel_igrf.py`` compares them bit
for bit.

Every method returns None where the pure path raises (a radius r ≤ 0 or NaN): the caller
then runs the pure path, which raises the same error.
"""

cimport cython
from libc.math cimport cos, sin, fabs, M_PI
from libc.stdlib cimport malloc, free

#: IGRF reference radius a (m); the same constant as components.models.igrf
cdef double _A = 6371.2e3


cdef class Field:
    """The IGRF recursion of degree ``nmax`` on coefficient arrays in the packed order
    (m outer, n inner: (1,0), (2,0) … (nmax,0), (1,1) … (nmax,1), …, (nmax,nmax)).

    ``k_factors``: K_nm of every packed term (``IGRF._K``); :meth:`set_coefficients` takes
    g, h (T, Schmidt factors folded in; h of the m = 0 terms ignored).
    """

    cdef int nmax
    cdef int n_terms
    cdef double *g
    cdef double *h
    cdef double *k

    def __cinit__(self, int nmax, k_factors):
        cdef int n_terms = nmax * (nmax + 3) // 2
        if nmax < 1:
            raise ValueError(f"IGRF kernel: nmax = {nmax} must be >= 1")
        if len(k_factors) != n_terms:
            raise ValueError(f"IGRF kernel: {len(k_factors)} K factors, expected {n_terms} for nmax = {nmax}")
        self.nmax = nmax
        self.n_terms = n_terms
        self.g = <double *> malloc(n_terms * sizeof(double))
        self.h = <double *> malloc(n_terms * sizeof(double))
        self.k = <double *> malloc(n_terms * sizeof(double))
        if self.g == NULL or self.h == NULL or self.k == NULL:
            raise MemoryError()
        cdef int i
        for i in range(n_terms):
            self.k[i] = k_factors[i]
            self.g[i] = 0.0
            self.h[i] = 0.0

    def __dealloc__(self):
        free(self.g)
        free(self.h)
        free(self.k)

    def set_coefficients(self, g, h):
        """Take the epoch's g, h (sequences of ``n_terms`` floats, packed order)."""
        if len(g) != self.n_terms or len(h) != self.n_terms:
            raise ValueError(f"IGRF kernel: g, h need {self.n_terms} terms, got {len(g)}, {len(h)}")
        cdef int i
        for i in range(self.n_terms):
            self.g[i] = g[i]
            self.h[i] = h[i]

    cdef void _field(self, double ar, double ct, double st, double c1, double s1, double *out) noexcept nogil:
        """(B_r, B_θ, sinθ B_φ) into ``out``: unrolled_source's operations, in its order."""
        cdef double *G = self.g
        cdef double *H = self.h
        cdef double *K = self.k
        cdef int nmax = self.nmax
        cdef double ar2 = ar * ar
        cdef double act = ar * ct
        cdef double ast = ar * st
        cdef double u, du, u1, du1, u2 = 0.0, du2 = 0.0, ka, f, qg, qh
        cdef double rc, rs = 0.0, pc, ps = 0.0, tc, ts = 0.0
        cdef double umm = 0.0, dumm = 0.0, cm = 1.0, sm = 0.0, cm_new
        cdef double br = 0.0, bt = 0.0, bp = 0.0
        cdef int m, n, i = 0
        # order m = 0: u_0^0 = (a/r)^2, its derivative 0; no h terms
        f = 1.0
        u1 = ar2
        du1 = 0.0
        rc = 0.0
        pc = 0.0
        tc = 0.0
        for n in range(1, nmax + 1):
            if n == 1:  # first term of the order: K = 0 and u_{n-2} = 0
                u = act * u1
                du = act * du1 - ast * u1
            else:
                ka = K[i] * ar2
                u = act * u1 - ka * u2
                du = act * du1 - ast * u1 - ka * du2
            f += 1.0
            qg = u * G[i]
            if n == 1:
                rc = f * qg
                tc = du * G[i]
            else:
                rc += f * qg
                tc += du * G[i]
            u2 = u1
            du2 = du1
            u1 = u
            du1 = du
            i += 1
        br = rc
        bt = -tc
        for m in range(1, nmax + 1):
            if m == 1:  # from u_0^0 = ar2, du = 0, (cos, sin) 0φ = (1, 0)
                dumm = act * ar2
                umm = ast * ar2
                cm = c1
                sm = s1
            else:
                dumm = ast * dumm + act * umm
                umm = ast * umm
                cm_new = cm * c1 - sm * s1
                sm = sm * c1 + cm * s1
                cm = cm_new
            f = m + 1.0
            qg = umm * G[i]
            qh = umm * H[i]
            rc = f * qg
            rs = f * qh
            pc = qg
            ps = qh
            tc = dumm * G[i]
            ts = dumm * H[i]
            i += 1
            u1 = umm
            du1 = dumm
            for n in range(m + 1, nmax + 1):
                if n == m + 1:  # first term of the order: K = 0 and u_{n-2} = 0
                    u = act * u1
                    du = act * du1 - ast * u1
                else:
                    ka = K[i] * ar2
                    u = act * u1 - ka * u2
                    du = act * du1 - ast * u1 - ka * du2
                f += 1.0
                qg = u * G[i]
                rc += f * qg
                pc += qg
                tc += du * G[i]
                qh = u * H[i]
                rs += f * qh
                ps += qh
                ts += du * H[i]
                u2 = u1
                du2 = du1
                u1 = u
                du1 = du
                i += 1
            br += cm * rc + sm * rs
            bt -= cm * tc + sm * ts
            if m == 1:
                bp = sm * pc - cm * ps
            else:
                bp += m * (sm * pc - cm * ps)
        out[0] = br
        out[1] = bt
        out[2] = bp

    @cython.cdivision(True)  # r > 0 and |sin θ| ≥ 1e-9 here (or NaN): no division by zero to raise
    cdef bint _rtp(self, double r, double colatitude, double longitude, double *out) noexcept nogil:
        """IGRF.field_rtp into ``out`` (B_r, B_θ, B_φ); False where the pure path raises (r ≤ 0, NaN)."""
        cdef double ct, st
        if not r > 0.0:
            return False
        # _cos_sin_off_axis: on the polar axis take the limit along the meridian
        ct = cos(colatitude)
        st = sin(colatitude)
        if fabs(st) < 1e-9:
            colatitude = 1e-9 if ct > 0.0 else M_PI - 1e-9
            ct = cos(colatitude)
            st = sin(colatitude)
        self._field(_A / r, ct, st, cos(longitude), sin(longitude), out)
        out[2] = out[2] / st
        return True

    def field_rtp(self, double r, double colatitude, double longitude):
        """IGRF.field_rtp: (B_r, B_θ, B_φ) in T, or None (r ≤ 0 or NaN)."""
        cdef double b[3]
        if not self._rtp(r, colatitude, longitude, b):
            return None
        return b[0], b[1], b[2]

    def field_ned(self, double r, double latitude, double longitude):
        """IGRF.field_ned: (B_north, B_east, B_down) in T, or None (r ≤ 0 or NaN)."""
        cdef double b[3]
        if not self._rtp(r, 0.5 * M_PI - latitude, longitude, b):
            return None
        return -b[1], b[2], -b[0]

    def field_ned_eci(self, double r, double latitude, double longitude, double earth_rotation_angle):
        """IGRF.field_ned_eci: ((B_north, B_east, B_down), B_eci) in T, or None (r ≤ 0 or NaN);
        the ECI vector is ned_to_eci's (ned_to_ecef at the azimuth longitude + Θ)."""
        cdef double b[3]
        cdef double bn, be, bd, sl, cl, so, co, lam
        if not self._rtp(r, 0.5 * M_PI - latitude, longitude, b):
            return None
        bn = -b[1]
        be = b[2]
        bd = -b[0]
        lam = longitude + earth_rotation_angle
        sl = sin(latitude)
        cl = cos(latitude)
        so = sin(lam)
        co = cos(lam)
        return (bn, be, bd), (
            -sl * co * bn - so * be - cl * co * bd,
            -sl * so * bn + co * be - cl * so * bd,
            cl * bn - sl * bd,
        )

# cython: language_level=3
"""Compiled kernel of the environment's per-step work: the IGRF field evaluation
(components/models/igrf.py, eqs 120–123), the geocentric → geodetic conversion
(components/models/geodesy.py), the quadrilinear interpolation of the PyIRI/MSIS day
grids (components/models/daygrid.py, ``DayGrid.evaluate``) and the Sun geometry of the
vehicle (components/models/sun.py, ``geometry``).

:class:`Field` holds the Gauss coefficients of one epoch (the Schmidt factors and nT → T
folded in, as :meth:`components.models.igrf.IGRF.set_time` prepares them) in C arrays and
evaluates the recursion of ``IGRF.field_rtp``: the same floating-point operations in the same
order as the generated straight-line code of :func:`components.models.igrf.unrolled_source`
(itself bit-identical to the loop ``IGRF.field_rtp_loop``), including its two exact
shortcuts (the first term of each order m has no K_nm u_{n−2} term; order 1 starts from
u_0^0 = (a/r)², ∂u_0^0/∂θ = 0 and (cos φ, sin φ)).  The pure-Python methods stay the
reference (``IGRF(..., kernel=False)``); ``tests/test_kernel_igrf.py`` compares them bit
for bit.

:func:`geocentric_to_geodetic` is :func:`components.models.geodesy.geocentric_to_geodetic_pure`
(Heikkinen's closed form) with the same operations, same order and libm calls (``x ** y`` →
``pow``).

:class:`GridCell` is ``DayGrid.evaluate_pure`` (cell search, Python's float ``%`` and
``int``, the blend of the 8 corner profiles, ``exp``) on the grid's own buffers.

:func:`sun_geometry` is ``sun.geometry_pure``: eq 98, the cylindrical shadow, eq 100b and the
local solar time, one call instead of four.

Every function returns None where the pure path raises (a radius r ≤ 0 or NaN; a zero
divisor, the square root of a negative number, a non-finite result of the conversion): the
caller then runs the pure path, which raises the same error or returns the same values.
"""

cimport cython
from libc.math cimport asin, atan2, copysign, cos, exp, fabs, fmod, isfinite, isinf, pow, sin, sqrt, INFINITY
from libc.stdlib cimport malloc, free
from cpython cimport array

#: template of the double arrays :func:`geocentric_to_geodetic_arrays` returns
cdef array.array _DOUBLES = array.array("d")

#: IGRF reference radius a (m); the same constant as components.models.igrf
cdef double _A = 6371.2e3
#: π, the double of math.pi (M_PI is not declared by every C compiler's math.h)
cdef double PI = 3.141592653589793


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

    def __reduce__(self):  # pickle and deepcopy (an Environment is deep-copied with its IGRF)
        cdef int i
        return _field_from, (
            self.nmax,
            [self.k[i] for i in range(self.n_terms)],
            [self.g[i] for i in range(self.n_terms)],
            [self.h[i] for i in range(self.n_terms)],
        )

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
        cdef double rc, rs, pc, ps, tc, ts
        cdef double umm = 0.0, dumm = 0.0, cm = 1.0, sm = 0.0, cm_new
        cdef double br = 0.0, bt = 0.0, bp = 0.0
        cdef int m, n, i = 0
        # The accumulators start at −0.0, the identity of IEEE addition (−0.0 + x is x for every
        # x, −0.0 and NaN included): the same values as the generated code's "=" on the first term.
        for m in range(nmax + 1):
            rc = rs = pc = ps = tc = ts = -0.0
            if m == 0:  # u_0^0 = (a/r)^2, its derivative 0; no h terms
                f = 1.0
                u1 = ar2
                du1 = 0.0
            else:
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
                rc += f * qg
                rs += f * qh
                pc += qg
                ps += qh
                tc += dumm * G[i]
                ts += dumm * H[i]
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
                if m:
                    qh = u * H[i]
                    rs += f * qh
                    ps += qh
                    ts += du * H[i]
                u2 = u1
                du2 = du1
                u1 = u
                du1 = du
                i += 1
            if m == 0:
                br = rc
                bt = -tc
            else:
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
            colatitude = 1e-9 if ct > 0.0 else PI - 1e-9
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
        if not self._rtp(r, 0.5 * PI - latitude, longitude, b):
            return None
        return -b[1], b[2], -b[0]

    def field_ned_eci(self, double r, double latitude, double longitude, double earth_rotation_angle):
        """IGRF.field_ned_eci: ((B_north, B_east, B_down), B_eci) in T, or None (r ≤ 0 or NaN);
        the ECI vector is ned_to_eci's (ned_to_ecef at the azimuth longitude + Θ)."""
        cdef double b[3]
        cdef double bn, be, bd, sl, cl, so, co, lam
        if not self._rtp(r, 0.5 * PI - latitude, longitude, b):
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


def _field_from(nmax, k_factors, g, h):
    """A :class:`Field` with these K factors and coefficients (unpickling)."""
    field = Field(nmax, k_factors)
    field.set_coefficients(g, h)
    return field


# --- geocentric → geodetic (WGS-84), components/models/geodesy.py -------------------------------
# The constants with the same operations as geodesy.py (each one correctly rounded in both);
# ``wgs84_constants`` gives them to the tests, which compare them with geodesy's.
cdef double WGS84_A = 6378137.0
cdef double WGS84_F = 1.0 / 298.257223563
cdef double WGS84_E2 = WGS84_F * (2.0 - WGS84_F)
cdef double WGS84_B = WGS84_A * (1.0 - WGS84_F)
cdef double _A2 = WGS84_A * WGS84_A
cdef double _B2 = WGS84_B * WGS84_B
cdef double _EP2 = (_A2 - _B2) / _B2
cdef double _E4 = WGS84_E2 * WGS84_E2


def wgs84_constants():
    """(A, F, E2, B, A², B², e'², E2²) as the kernel uses them."""
    return WGS84_A, WGS84_F, WGS84_E2, WGS84_B, _A2, _B2, _EP2, _E4


@cython.cdivision(True)  # the divisors that could be 0 are checked (return 0), the others are ≥ 1 or NaN
cdef int _geodetic(double latitude, double r, double* lat_out, double* h_out) noexcept nogil:
    """geodesy.geocentric_to_geodetic_pure into (lat_out, h_out); 0 where the pure path raises
    or gives a non-finite value (the caller then runs it), else 1."""
    cdef double p = r * cos(latitude)
    cdef double z = r * sin(latitude)
    cdef double z2, p2, f, g, g3, c, s, k, pp, q, a, r0, t, u, v, z0, h, lat
    if p < 1e-9:  # on the polar axis
        lat_out[0] = copysign(0.5 * PI, z)
        h_out[0] = fabs(z) - WGS84_B
        return 1
    z2 = z * z
    p2 = p * p
    f = 54.0 * _B2 * z2
    g = p2 + (1.0 - WGS84_E2) * z2 - WGS84_E2 * (_A2 - _B2)
    g3 = g * g * g
    if g3 == 0.0:
        return 0
    c = _E4 * f * p2 / g3
    s = pow(1.0 + c + sqrt(c * c + 2.0 * c), 1.0 / 3.0)
    if s == 0.0:
        return 0
    k = s + 1.0 + 1.0 / s
    pp = f / (3.0 * k * k * g * g)
    q = sqrt(1.0 + 2.0 * _E4 * pp)
    a = 0.5 * _A2 * (1.0 + 1.0 / q) - pp * (1.0 - WGS84_E2) * z2 / (q * (1.0 + q)) - 0.5 * pp * p2
    if 0.0 > a:  # Python's max(a, 0.0): a unless 0.0 is larger (NaN stays)
        a = 0.0
    r0 = -pp * WGS84_E2 * p / (1.0 + q) + sqrt(a)
    t = p - WGS84_E2 * r0
    u = sqrt(t * t + z2)
    v = sqrt(t * t + (1.0 - WGS84_E2) * z2)
    z0 = _B2 * z / (WGS84_A * v)
    h = u * (1.0 - _B2 / (WGS84_A * v))
    lat = atan2(z + _EP2 * z0, p)
    if not (isfinite(lat) and isfinite(h)):
        return 0
    lat_out[0] = lat
    h_out[0] = h
    return 1


def geocentric_to_geodetic(double latitude, double r):
    """geodesy.geocentric_to_geodetic_pure: (geodetic latitude, ellipsoidal height), or None where
    the pure path raises or gives a non-finite value (the caller then runs it)."""
    cdef double lat, h
    if not _geodetic(latitude, r, &lat, &h):
        return None
    return lat, h


def geocentric_to_geodetic_arrays(const double[::1] latitude, const double[::1] r):
    """geocentric_to_geodetic at each (latitude[i], r[i]): (latitudes, heights) as two ``array('d')``, or
    None if the lengths differ or any point is declined (the caller then runs the pure path)."""
    cdef Py_ssize_t i, n = latitude.shape[0]
    cdef int ok = 1
    if r.shape[0] != n:
        return None
    lat_arr = array.clone(_DOUBLES, n, zero=False)
    h_arr = array.clone(_DOUBLES, n, zero=False)
    cdef double[::1] lat_v = lat_arr
    cdef double[::1] h_v = h_arr
    with nogil:
        for i in range(n):
            if not _geodetic(latitude[i], r[i], &lat_v[i], &h_v[i]):
                ok = 0
                break
    return (lat_arr, h_arr) if ok else None


# --- day-grid interpolation, components/models/daygrid.py ----------------------------------------

cdef double _TWO_PI = 2.0 * PI


cdef inline double _py_mod(double x, double y) noexcept nogil:
    """Python's float ``x % y`` for y > 0 (fmod, then the divisor added when the signs differ)."""
    cdef double mod = fmod(x, y)
    if mod:
        if (y < 0.0) != (mod < 0.0):
            mod += y
    else:
        mod = copysign(0.0, y)
    return mod


cdef inline long long _cell_index(double f, long long n) noexcept nogil:
    """DayGrid.cell's index of the fraction f: ``int(f) if f > 0.0 else 0``, at most n − 1 (f not +inf)."""
    if f > 0.0:
        return n - 1 if f >= n else <long long> f
    return 0


cdef class GridCell:
    """``DayGrid.evaluate_pure`` of one grid, on its buffers (:meth:`set_buffers` after each
    reallocation): the lattice constants are read once from the grid.  Its own memo of the last
    cell's 8 corner offsets (append-only nodes: an offset never changes)."""

    cdef double ut_step, fu_max, lon_step, lat0, lat_step, alt0, alt_step
    cdef long long n_ut_cells, n_lon, n_lat, n_lat_cells, n_alt_cells, level0, n_levels
    cdef bint log, wide, partial
    cdef const double[::1] data
    cdef const int[::1] index32
    cdef const long long[::1] index64
    cdef long long last_key
    cdef Py_ssize_t corners[8]

    def __init__(self, grid):
        self.ut_step = grid.ut_step
        self.fu_max = grid._fu_max
        self.n_ut_cells = grid.n_ut_cells
        self.n_lon = grid.n_lon
        self.lon_step = grid.lon_step
        self.lat0 = grid.lat0
        self.lat_step = grid.lat_step
        self.n_lat = grid.n_lat
        self.n_lat_cells = grid.n_lat_cells
        self.alt0 = grid.alt0
        self.alt_step = grid.alt_step
        self.n_alt_cells = grid.n_alt_cells
        self.level0 = grid.level0  # the profiles hold the levels level0 … level0 + n_levels − 1
        self.n_levels = grid.n_levels
        self.partial = grid._partial
        self.log = grid.log
        self.last_key = -1
        if not (self.ut_step > 0.0 and self.lon_step > 0.0 and self.lat_step > 0.0 and self.alt_step > 0.0):
            raise ValueError("grid kernel: the lattice steps must be > 0")

    def set_buffers(self, index, data):
        """The grid's node index (memoryview of C int or long long) and value buffer (of double)."""
        self.wide = index.format == "q"
        if self.wide:
            self.index64 = index
        else:
            self.index32 = index
        self.data = data

    cdef inline Py_ssize_t _offset(self, long long key) noexcept nogil:
        return self.index64[key] if self.wide else self.index32[key]

    def evaluate(self, double ut, double lon, double lat, double alt):
        """DayGrid.evaluate_pure's value, or None where it returns None (a corner not stored) or raises."""
        cdef double fu, fl, fa, fh, wu, wl, wa, wh, wl0, z0, z1, value, out
        cdef double x[8]
        cdef long long iu, il, ia, ih, il1, key, u, lo, la
        cdef Py_ssize_t o
        cdef int j
        fu = ut / self.ut_step
        if not (-1e-9 <= fu <= self.fu_max):
            return None
        iu = _cell_index(fu, self.n_ut_cells)
        fl = _py_mod(lon, _TWO_PI) / self.lon_step
        if not isfinite(fl):  # int() of NaN raises ValueError
            return None
        il = _cell_index(fl, self.n_lon)
        fa = (lat - self.lat0) / self.lat_step
        fh = (alt - self.alt0) / self.alt_step
        if fa == INFINITY or fh == INFINITY:  # int() of inf raises OverflowError
            return None
        ia = _cell_index(fa, self.n_lat_cells)
        ih = _cell_index(fh, self.n_alt_cells)
        wu = fu - iu
        wl = fl - il
        wa = fa - ia
        wh = fh - ih
        key = (iu * self.n_lon + il) * self.n_lat + ia
        if key != self.last_key:
            il1 = il + 1 if il + 1 < self.n_lon else 0  # periodic in longitude
            for j in range(8):  # the order of DayGrid.cell_corners: UT-major, then lon, then lat
                u = iu + (j >> 2)
                lo = il1 if j & 2 else il
                la = ia + (j & 1)
                o = self._offset((u * self.n_lon + lo) * self.n_lat + la)
                if o == 0:  # a corner not stored
                    return None
                self.corners[j] = o
            self.last_key = key
        ih -= self.level0  # the cell's lower level in the stored profile
        if self.partial and not 0 <= ih <= self.n_levels - 2:
            return None  # DayGrid.evaluate_pure raises ModelRangeError
        cdef const double[::1] d = self.data
        for j in range(8):
            o = self.corners[j] + ih
            x[j] = d[o] + wh * (d[o + 1] - d[o])
        wl0 = 1.0 - wl
        z0 = wl0 * (x[0] + wa * (x[1] - x[0])) + wl * (x[2] + wa * (x[3] - x[2]))
        z1 = wl0 * (x[4] + wa * (x[5] - x[4])) + wl * (x[6] + wa * (x[7] - x[6]))
        value = (1.0 - wu) * z0 + wu * z1
        if not self.log:
            return value
        out = exp(value)
        if isinf(out) and isfinite(value):  # math.exp raises OverflowError
            return None
        return out


# --- Sun geometry, components/models/sun.py --------------------------------------------------------


@cython.cdivision(True)  # r > earth_radius > 0 is checked (None otherwise); the other divisors are constants
def sun_geometry(
    double x, double y, double z, double r, double latitude, double declination,
    double sx, double sy, double sz, double hrang, double earth_radius,
):
    """sun.geometry_pure: (cos z, in shadow, Earth view factor, local solar time), or None where
    the pure path raises (r ≤ R_E: no view factor)."""
    cdef double cz, d, px, py, pz, th, view, t
    cdef bint eclipse
    if not r > earth_radius:
        return None
    # cos_zenith, eq 98
    cz = sin(latitude) * sin(declination) + cos(latitude) * cos(declination) * cos(hrang)
    # in_cylindrical_shadow (FLAG T2)
    d = x * sx + y * sy + z * sz
    if d >= 0.0:
        eclipse = False
    else:
        px = x - d * sx
        py = y - d * sy
        pz = z - d * sz
        eclipse = px * px + py * py + pz * pz < earth_radius * earth_radius
    # earth_view_factor, eq 100b
    th = asin(earth_radius / r)
    view = (th - sin(th) * cos(th)) / PI
    # local_solar_time: 12 h + HRANG/15°, wrapped to [0, 24)
    t = 12.0 + hrang / (15.0 * (PI / 180.0))
    t = fmod(t, 24.0)
    if t < 0.0:
        t += 24.0
    if t >= 24.0:
        t -= 24.0
    return cz, eclipse, view, t

# cython: language_level=3
"""Compiled kernel of the environment's whole step (``Environment._evaluate_pure`` in
components/environment.py): the IGRF field and its rotation to ECI, the Sun (thesis frame or
inertial), the geodetic conversion, the PyIRI/MSIS day-grid values (``DailyGridModel.value_at``
with its day choice and ``DayGrid.covers``), the constant ionosphere, the FLAG G6 electron
temperature, eq 10e, eq 103a,b, and the 18 outputs written into the component's dict.

It calls the C-level functions of components/kernels/igrf.pyx (``cimport``: ``Field.ned_eci``,
``GridCell.covers``/``value``, ``geodetic``, ``sun_geometry_c``) — the same operations, in the
same order and with the same libm calls, as the pure-Python functions they stand behind — and
repeats the few lines of the models around them (components/models/sun.py,
ionosphere.py, atmosphere.py) with the same operations and parenthesisation.

:meth:`Step.evaluate` returns False — having written nothing — wherever the pure path would
do anything else than compute: a new UT day of the IGRF coefficients or a time outside them
(``IGRF.set_time``), a grid that is not held or does not cover the point (``prepare``), a
missing node (``_fill``), an input that is not a finite float, or any case where a model raises
(r ≤ R_E, altitude below 70 km, a geodetic conversion that fails …).  The caller then runs
the pure path, which does that work or raises its error.
"""

cimport cython
from cpython.dict cimport PyDict_GetItem
from cpython.float cimport PyFloat_AS_DOUBLE, PyFloat_CheckExact
from cpython.object cimport PyObject
from cpython.tuple cimport PyTuple_GET_ITEM, PyTuple_GET_SIZE, PyTuple_CheckExact
from libc.math cimport asin, atan2, cos, exp, floor, isfinite, isinf, pow, sin, sqrt, tanh

from components.kernels.igrf cimport Field, GridCell, geodetic, sun_geometry_c

#: π, the double of math.pi
cdef double PI = 3.141592653589793
#: sun._DEG
cdef double _DEG = PI / 180.0
#: daygrid.SECONDS_PER_DAY, daygrid.BOUNDARY_TOLERANCE
cdef double _DAY = 86400.0
cdef double _TOL = 1e-6
#: sun._JD_UNIX_EPOCH, sun._J2000
cdef double _JD_UNIX_EPOCH = 2440587.5
cdef double _J2000 = 2451545.0

# the inputs' keys
cdef str K_R = "r_eci"
cdef str K_LAT = "latitude"
cdef str K_LON = "longitude"
cdef str K_ALT = "altitude"
cdef str K_THETA = "earth_rotation_angle"


cdef inline bint _float(dict d, str key, double *out) noexcept:
    """d[key] as a double if it is a finite float (False otherwise: missing, int, NaN …)."""
    cdef PyObject *v = PyDict_GetItem(d, key)
    if v == NULL or not PyFloat_CheckExact(<object> v):
        return False
    out[0] = PyFloat_AS_DOUBLE(<object> v)
    return isfinite(out[0])


cdef class GridModel:
    """One ``DailyGridModel`` as :meth:`Step.evaluate` reads it: its dict of day grids (shared with
    the model, mutated in place by it) and its altitude limits."""

    cdef dict grids
    cdef double amin, amax

    def __init__(self, dict grids, double amin, double amax):
        self.grids = grids
        self.amin = amin
        self.amax = amax

    def __reduce__(self):
        return GridModel, (self.grids, self.amin, self.amax)

    cdef object _cell(self, long long day, double lat, double alt):
        """The GridCell of the day's grid if it is held and covers (lat, alt) (the tests of
        ``value_at`` before it evaluates), else None."""
        cdef PyObject *g = PyDict_GetItem(self.grids, day)
        cdef object cell
        if g == NULL:
            return None
        cell = getattr(<object> g, "_kernel")
        if type(cell) is not GridCell:
            return None
        if not (self.amin <= alt <= self.amax and (<GridCell> cell).covers(lat, alt)):
            return None
        return cell

    cdef bint value_at(self, double t_unix, double lon, double lat, double alt, double *out):
        """``DailyGridModel.value_at`` where it needs no grid to be prepared (``prepare``) or
        filled (``_fill``); False there."""
        cdef double dayf = floor(t_unix / _DAY)
        cdef double ut = t_unix - dayf * _DAY
        cdef long long day
        cdef object cell
        if ut >= _DAY - _TOL:  # just below a boundary (rounding): at it
            dayf += 1.0
            ut = 0.0
        day = <long long> dayf
        if ut <= _TOL:  # at a boundary: the earlier day's 24 h node if that grid is held and covers
            ut = 0.0
            cell = self._cell(day - 1, lat, alt)
            if cell is not None:
                return (<GridCell> cell).value(_DAY, lon, lat, alt, out)
        cell = self._cell(day, lat, alt)
        if cell is None:
            return False
        return (<GridCell> cell).value(ut, lon, lat, alt, out)


cdef class Step:
    """``Environment._evaluate_pure`` of one configured environment (see the module docstring).

    ``igrf_day``: the UT day of the IGRF coefficients the ``field`` holds (``Environment._igrf_day``;
    the caller copies it back after every pure step); None for a fixed epoch.
    """

    cdef Field field
    cdef bint igrf_fixed, inertial, geodetic, te_day_night
    cdef public double igrf_day
    cdef double igrf_t_min, igrf_t_max, epoch_unix
    cdef GridModel iono, msis
    cdef double n_e_c, t_e_c, t_night, t_day, t_center, t_width
    cdef double e_charge, k_b, m_e, r_earth, f107
    cdef double declination, sx, sy, sz
    cdef object sun_eci, f107_obj, n_e_obj, t_e_obj
    cdef tuple args

    def __init__(
        self, Field field, bint igrf_fixed, double igrf_day, double igrf_t_min, double igrf_t_max,
        double epoch_unix, bint inertial, double declination, tuple sun_eci, bint geodetic,
        GridModel iono, GridModel msis, bint te_day_night, double n_e_constant, double t_e_constant,
        double t_night, double t_day, double t_center, double t_width, double f107,
        double e_charge, double k_b, double m_e, double r_earth,
    ):
        self.args = (
            field, igrf_fixed, igrf_day, igrf_t_min, igrf_t_max, epoch_unix, inertial, declination, sun_eci,
            geodetic, iono, msis, te_day_night, n_e_constant, t_e_constant, t_night, t_day, t_center, t_width,
            f107, e_charge, k_b, m_e, r_earth,
        )
        self.field = field
        self.igrf_fixed = igrf_fixed
        self.igrf_day = igrf_day
        self.igrf_t_min = igrf_t_min
        self.igrf_t_max = igrf_t_max
        self.epoch_unix = epoch_unix
        self.inertial = inertial
        self.declination = declination
        self.sun_eci = sun_eci
        self.sx = sun_eci[0]
        self.sy = sun_eci[1]
        self.sz = sun_eci[2]
        self.geodetic = geodetic and (iono is not None or msis is not None)
        self.iono = iono
        self.msis = msis
        self.te_day_night = te_day_night
        self.n_e_c = n_e_constant
        self.t_e_c = t_e_constant
        self.t_night = t_night
        self.t_day = t_day
        self.t_center = t_center
        self.t_width = t_width
        self.f107 = f107
        self.f107_obj = f107
        self.n_e_obj = n_e_constant
        self.t_e_obj = t_e_constant
        self.e_charge = e_charge
        self.k_b = k_b
        self.m_e = m_e
        self.r_earth = r_earth

    def __reduce__(self):  # pickle and deepcopy (with the Environment); igrf_day as it is now
        args = list(self.args)
        args[2] = self.igrf_day
        return Step, tuple(args)

    @cython.cdivision(True)  # every divisor is a non-zero constant or checked (t_ex > 0, width > 0)
    def evaluate(self, double t_ns, dict inputs, dict outputs):
        """Write the outputs at time ``t_ns`` (ns after the epoch) from ``inputs``; True, or False
        (nothing written) where the pure path must run."""
        cdef double t_unix = self.epoch_unix + t_ns * 1e-9
        cdef double x, y, z, lat, lon, alt, theta, r, hrang, d, n, L, g, lam, eps, sl
        cdef double sx, sy, sz, decl, lat_m, alt_m, n_e, t_e, s, j_sat, t_ex, rho, zk, base
        cdef double ned[3]
        cdef double b[3]
        cdef double sun[3]
        cdef double gd[2]
        cdef bint eclipse
        cdef int i
        cdef PyObject *rv = PyDict_GetItem(inputs, K_R)
        cdef object r_eci
        if rv == NULL:
            return False
        r_eci = <object> rv
        if not PyTuple_CheckExact(r_eci) or PyTuple_GET_SIZE(r_eci) != 3:
            return False
        for i in range(3):
            if not PyFloat_CheckExact(<object> PyTuple_GET_ITEM(r_eci, i)):
                return False
        x = PyFloat_AS_DOUBLE(<object> PyTuple_GET_ITEM(r_eci, 0))
        y = PyFloat_AS_DOUBLE(<object> PyTuple_GET_ITEM(r_eci, 1))
        z = PyFloat_AS_DOUBLE(<object> PyTuple_GET_ITEM(r_eci, 2))
        if not (isfinite(x) and isfinite(y) and isfinite(z)):
            return False
        if not (
            _float(inputs, K_LAT, &lat) and _float(inputs, K_LON, &lon) and _float(inputs, K_ALT, &alt)
            and _float(inputs, K_THETA, &theta)
        ):
            return False
        r = sqrt(x * x + y * y + z * z)

        # geomagnetic field (eqs 120–123, FLAGs F1, F2): the coefficients of the UT day held
        if not self.igrf_fixed:
            if floor(t_unix / _DAY) != self.igrf_day or not self.igrf_t_min <= t_unix <= self.igrf_t_max:
                return False  # IGRF.set_time: a new day, or its range error
        if not self.field.ned_eci(r, lat, lon, theta, ned, b):
            return False

        # Sun geometry (eqs 98, 100b; FLAGs T2, O1); sun.sun_direction_equatorial when inertial
        if self.inertial:
            n = t_unix / 86400.0 + _JD_UNIX_EPOCH - _J2000
            L = (280.460 + 0.9856474 * n) * _DEG
            g = (357.528 + 0.9856003 * n) * _DEG
            lam = L + (1.915 * sin(g) + 0.020 * sin(2.0 * g)) * _DEG
            eps = (23.439 - 4.0e-7 * n) * _DEG
            sl = sin(lam)
            sx = cos(lam)
            sy = cos(eps) * sl
            sz = sin(eps) * sl
            decl = asin(sz)
            d = atan2(y, x) - atan2(sy, sx)
            hrang = atan2(sin(d), cos(d))
        else:
            sx = self.sx
            sy = self.sy
            sz = self.sz
            decl = self.declination
            hrang = atan2(y, x)
        if not sun_geometry_c(x, y, z, r, lat, decl, sx, sy, sz, hrang, self.r_earth, sun, &eclipse):
            return False

        # coordinates for PyIRI / MSIS
        if self.geodetic:
            if not geodetic(lat, r, gd):
                return False
            lat_m = gd[0]
            alt_m = gd[1]
        else:
            lat_m = lat
            alt_m = alt

        # ionosphere (FLAGs F3, G6; eq 10e)
        if self.iono is None:
            n_e = self.n_e_c
            t_e = self.t_e_c
        else:
            if not self.iono.value_at(t_unix, lon, lat_m, alt_m, &n_e):
                return False
            if self.te_day_night:
                if self.t_width <= 0.0:
                    return False  # electron_temperature_day_night raises
                s = 0.5 * (1.0 + tanh((sun[0] - self.t_center) / self.t_width))
                t_e = self.t_night + (self.t_day - self.t_night) * s
            else:
                t_e = self.t_e_c
        if n_e < 0.0 or t_e <= 0.0:
            return False  # saturation_current_density raises
        j_sat = self.e_charge * n_e * sqrt(self.k_b * t_e / (2.0 * PI * self.m_e))

        # neutral atmosphere (eq 103a,b or NRLMSIS)
        t_ex = 1100.0 * (1.0 + 0.12 * cos(hrang))
        if self.msis is None:
            zk = alt * 1e-3
            if zk >= 200.0:
                if not 0.0 < t_ex < 3000.0:
                    return False
                base = pow(1.0 + 2.9 * (zk - 200.0) / t_ex, 10.0)
                if isinf(base) or base == 0.0:
                    return False  # float ** raises OverflowError / the division ZeroDivisionError
                rho = 1.47e-16 * t_ex * (3000.0 - t_ex) / base
            elif zk >= 118.0:
                rho = pow(zk - 95.0, -3.0) / 2600.0
            elif zk >= 70.0:
                rho = 11.0 * exp(-zk / 6.0)
            else:
                return False  # below the model's floor: ModelRangeError
        else:
            if not self.msis.value_at(t_unix, lon, lat_m, alt_m, &rho):
                return False

        outputs["b_eci"] = (b[0], b[1], b[2])
        outputs["b_magnitude"] = sqrt(b[0] * b[0] + b[1] * b[1] + b[2] * b[2])
        outputs["b_north"] = ned[0]
        outputs["b_east"] = ned[1]
        outputs["b_down"] = ned[2]
        if self.iono is None:
            outputs["n_e"] = self.n_e_obj
            outputs["t_e"] = self.t_e_obj
        else:
            outputs["n_e"] = n_e
            outputs["t_e"] = t_e if self.te_day_night else self.t_e_obj
        outputs["j_e_sat"] = j_sat
        outputs["rho_atm"] = rho
        outputs["exospheric_temperature"] = t_ex
        if self.inertial:
            outputs["sun_eci"] = (sx, sy, sz)
        else:
            outputs["sun_eci"] = self.sun_eci
        outputs["solar_declination"] = decl
        outputs["hour_angle"] = hrang
        outputs["local_solar_time"] = sun[2]
        outputs["cos_zenith"] = sun[0]
        outputs["in_eclipse"] = True if eclipse else False
        outputs["earth_view_factor"] = sun[1]
        outputs["f107"] = self.f107_obj
        return True

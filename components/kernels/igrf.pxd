# cython: language_level=3
"""C-level interface of components/kernels/igrf.pyx, for the kernels that cimport it (the
environment's step, components/kernels/environment.pyx): the same functions the Python
wrappers of igrf.pyx call, without the Python objects."""


cdef class Field:
    cdef int nmax
    cdef int n_terms
    cdef double *g
    cdef double *h
    cdef double *k

    cdef void _field(self, double ar, double ct, double st, double c1, double s1, double *out) noexcept nogil
    cdef bint _rtp(self, double r, double colatitude, double longitude, double *out) noexcept nogil
    cdef bint ned_eci(
        self, double r, double latitude, double longitude, double earth_rotation_angle, double *ned, double *eci
    ) noexcept nogil


cdef class GridCell:
    cdef double ut_step, fu_max, lon_step, lat0, lat_step, alt0, alt_step, lat_max, alt_max
    cdef long long n_ut_cells, n_lon, n_lat, n_lat_cells, n_alt_cells, level0, n_levels
    cdef bint log, wide, partial
    cdef const double[::1] data
    cdef const int[::1] index32
    cdef const long long[::1] index64
    cdef long long last_key
    cdef Py_ssize_t corners[8]

    cdef Py_ssize_t _offset(self, long long key) noexcept nogil
    cdef bint covers(self, double lat, double alt) noexcept nogil
    cdef bint value(self, double ut, double lon, double lat, double alt, double *out) noexcept nogil


cdef bint geodetic(double latitude, double r, double *out) noexcept nogil
cdef bint sun_geometry_c(
    double x, double y, double z, double r, double latitude, double declination,
    double sx, double sy, double sz, double hrang, double earth_radius, double *out, bint *eclipse,
) noexcept nogil

# cython: language_level=3
"""Compiled kernel of edtsim's PyIRI wrapper (components/models/ionosphere.py): the coefficient
products of PyIRI's ``gamma`` (foF2, M3000 and foEs from the diurnal functions, the coefficient
maps and the geographic functions), summed term by term, and the accumulation loop of PyIRI's
IGRF field synthesis (:func:`synth_accumulate`); and the lookups of the per-point memo tables
(:func:`point_hash`, :func:`point_rows`: integer work, the pure functions' results exactly).

:func:`sequential_matmul` is :func:`components.models.ionosphere.sequential_matmul_pure`: each
element of a @ b is a₀b₀ + a₁b₁ + … in index order, every product rounded to double and then
added (the NumPy ``multiply`` and ``add`` of the pure loop; ``-ffp-contract=off`` forbids a fused
multiply-add), so the bits are the same — in one pass over the arrays instead of two NumPy calls
per term.  ``tests/test_kernel_pyiri.py`` compares them.
"""

cimport cython
from libc.math cimport sqrt
from libc.stdint cimport int64_t, uint64_t

import numpy as np


cdef void _by_rows(const double[:, ::1] a, const double[:, :] b, double[:, ::1] o) noexcept nogil:
    """o = a @ b, b a row per row of memory: the rows of b scaled and added in turn."""
    cdef Py_ssize_t r, k, c
    cdef double x
    for r in range(a.shape[0]):
        x = a[r, 0]
        for c in range(b.shape[1]):
            o[r, c] = x * b[0, c]
        for k in range(1, a.shape[1]):
            x = a[r, k]
            for c in range(b.shape[1]):
                o[r, c] = o[r, c] + x * b[k, c]


cdef void _by_columns(const double[:, ::1] a, const double[:, :] b, double[:, ::1] o) noexcept nogil:
    """o = a @ b, b a column per row of memory (its transpose C-contiguous by rows): one dot product per element."""
    cdef Py_ssize_t r, k, c
    cdef double acc
    for r in range(a.shape[0]):
        for c in range(b.shape[1]):
            acc = a[r, 0] * b[0, c]
            for k in range(1, a.shape[1]):
                acc = acc + a[r, k] * b[k, c]
            o[r, c] = acc


def sequential_matmul(const double[:, ::1] a, const double[:, :] b):
    """a @ b (float64; a C-contiguous (R, K), b (K, C) with contiguous rows or columns) summed in
    index order; None if K = 0, the shapes do not match or b has neither layout (the pure function
    then runs).  Both loops make the same operations on each element, in the same order."""
    cdef Py_ssize_t n_k = a.shape[1]
    if n_k == 0 or b.shape[0] != n_k:
        return None
    out = np.empty((a.shape[0], b.shape[1]))
    cdef double[:, ::1] o = out
    if b.strides[1] == sizeof(double) or b.shape[1] == 1:
        _by_rows(a, b, o)
    elif b.strides[0] == sizeof(double):
        _by_columns(a, b, o)
    else:
        return None
    return out


@cython.cdivision(True)  # IEEE division as NumPy's: x / 0 is ±inf or NaN, never an exception
def synth_accumulate(const double[:, :, ::1] pnm, const double[::1] r_n0, const double[::1] radius,
                     const double[::1] theta, const double[:, ::1] cos_mp, const double[:, ::1] sin_mp,
                     const double[::1] coeffs, int nmax, double pole):
    """The accumulation loop of PyIRI's ``igrf_library.synth_values`` (nmin = 1, one point per
    element of the 1-D inputs, 1-D coefficients): (B_radius, B_theta, B_phi), each element the
    same sums of the same products in the same order as PyIRI's NumPy statements
    (``components.models.ionosphere._synth_values`` prepares the inputs with PyIRI's own code;
    ``pole`` is ``np.degrees(np.pi)``).  None if the shapes do not fit (PyIRI's function runs)."""
    cdef Py_ssize_t n_pt = r_n0.shape[0], p
    cdef int n, m, num
    cdef double r_n, c0, c1, br, bt, bp, s, div, dn, dm
    if (radius.shape[0] != n_pt or theta.shape[0] != n_pt or pnm.shape[0] < nmax + 1
            or pnm.shape[1] < nmax + 2 or pnm.shape[2] != n_pt or cos_mp.shape[0] < nmax + 1
            or sin_mp.shape[0] < nmax + 1 or cos_mp.shape[1] != n_pt or sin_mp.shape[1] != n_pt
            or coeffs.shape[0] < (nmax + 1) * (nmax + 1) - 1):
        return None
    b_radius = np.zeros(n_pt)
    b_theta = np.zeros(n_pt)
    b_phi = np.zeros(n_pt)
    cdef double[::1] o_r = b_radius, o_t = b_theta, o_p = b_phi
    with nogil:
        for p in range(n_pt):
            r_n = r_n0[p]
            br = 0.0
            bt = 0.0
            bp = 0.0
            num = 0
            for n in range(1, nmax + 1):
                dn = <double>(n + 1)
                c0 = coeffs[num]
                br = br + dn * pnm[n, 0, p] * r_n * c0
                bt = bt + -pnm[0, n + 1, p] * r_n * c0
                num = num + 1
                for m in range(1, n + 1):
                    c0 = coeffs[num]
                    c1 = coeffs[num + 1]
                    s = c0 * cos_mp[m, p] + c1 * sin_mp[m, p]
                    br = br + dn * pnm[n, m, p] * r_n * s
                    bt = bt + -pnm[m, n + 1, p] * r_n * s
                    if theta[p] == 0.0:
                        div = pnm[m, n + 1, p]
                    else:
                        div = pnm[n, m, p] / pnm[1, 1, p]
                    if theta[p] == pole:
                        div = -pnm[m, n + 1, p]
                    dm = <double>m
                    bp = bp + dm * div * r_n * (c0 * sin_mp[m, p] - c1 * cos_mp[m, p])
                    num = num + 2
                r_n = r_n / radius[p]
            o_r[p] = br
            o_t[p] = bt
            o_p[p] = bp
    return b_radius, b_theta, b_phi


def legendre_fill(int nmax, const double[::1] costh, const double[::1] sinth, const double[::1] rootn):
    """PyIRI's ``igrf_library.legendre_poly(nmax, theta)`` from its ``costh``, ``sinth`` and
    ``rootn`` (computed by NumPy as PyIRI computes them): the Schmidt quasi-normalised P(n, m)
    and, in the columns m = n + 1, their derivatives, shape (nmax + 1, nmax + 2, points).

    The recursions of Langel (1987) exactly as PyIRI writes them, point by point: each value is
    made by the same multiplications, divisions, subtractions and square roots, in PyIRI's order
    (its integer factors converted to double first, as NumPy's int × float array does).
    ``tests/test_cold_grids.py`` compares it with PyIRI's function bit for bit."""
    cdef Py_ssize_t npts = costh.shape[0], i
    cdef int n, m, d, e
    cdef double tmp, s1, s2, p1, p2
    if nmax < 1 or sinth.shape[0] != npts or rootn.shape[0] < 2 * nmax * nmax + 1:
        return None
    pnm_arr = np.zeros((nmax + 1, nmax + 2, npts))
    cdef double[:, :, ::1] P = pnm_arr
    with nogil:
        for i in range(npts):
            P[0, 0, i] = 1.0
            P[1, 1, i] = sinth[i]
        for m in range(nmax):
            for i in range(npts):
                tmp = rootn[m + m + 1] * P[m, m, i]
                P[m + 1, m, i] = costh[i] * tmp
                if m > 0:
                    P[m + 1, m + 1, i] = sinth[i] * tmp / rootn[m + m + 2]
            for n in range(m + 2, nmax + 1):
                d = n * n - m * m
                e = n + n - 1
                for i in range(npts):
                    P[n, m, i] = (<double>e * costh[i] * P[n - 1, m, i] - rootn[d - e] * P[n - 2, m, i]) / rootn[d]
        for i in range(npts):
            P[0, 2, i] = -P[1, 1, i]
            P[1, 2, i] = P[1, 0, i]
        for n in range(2, nmax + 1):
            s1 = -sqrt(<double>(n * n + n) / 2.0)
            s2 = sqrt(2.0 * <double>(n * n + n))
            tmp = sqrt(<double>(n * n + n - 2))
            for i in range(npts):
                P[0, n + 1, i] = s1 * P[n, 1, i]
                P[1, n + 1, i] = (s2 * P[n, 0, i] - tmp * P[n, 2, i]) / 2.0
            for m in range(2, n):
                p1 = sqrt(<double>((n + m) * (n - m + 1)))
                p2 = sqrt((<double>(n + m) + 1.0) * <double>(n - m))
                for i in range(npts):
                    P[m, n + 1, i] = 0.5 * (p1 * P[n, m - 1, i]) - p2 * P[n, m + 1, i]
            s1 = sqrt(2.0 * <double>n)
            for i in range(npts):
                P[n, n + 1, i] = s1 * P[n, n - 1, i] / 2.0
    return pnm_arr


cdef inline uint64_t _splitmix_step(uint64_t h, uint64_t x) noexcept nogil:
    """One coordinate into the hash: splitmix64's increment and finaliser on h xor x (wrapping uint64)."""
    h = (h ^ x) + 0x9E3779B97F4A7C15ULL
    h = (h ^ (h >> 30)) * 0xBF58476D1CE4E5B9ULL
    h = (h ^ (h >> 27)) * 0x94D049BB133111EBULL
    return h ^ (h >> 31)


def point_hash(const uint64_t[:, ::1] bits):
    """``ionosphere._point_hash_pure(bits)``: the 64-bit hash of each row of ``bits`` (points, c),
    splitmix64's step coordinate by coordinate from 0 — the same integer operations, so the same
    hashes (``tests/test_point_memo.py``)."""
    cdef Py_ssize_t n = bits.shape[0], c = bits.shape[1], i, j
    cdef uint64_t h
    out = np.empty(n, dtype=np.uint64)
    cdef uint64_t[::1] o = out
    with nogil:
        for i in range(n):
            h = 0
            for j in range(c):
                h = _splitmix_step(h, bits[i, j])
            o[i] = h
    return out


def point_rows(const uint64_t[::1] sorted_hashes, const int64_t[::1] sorted_rows, const uint64_t[:, ::1] held_bits,
               Py_ssize_t n, const uint64_t[:, ::1] bits, const uint64_t[::1] hashes):
    """``ionosphere._PointTable._rows_pure``: the row of each point (``bits`` (m, c), ``hashes``) in a
    table of n points (their hashes sorted, the row of each, the points' bits by row), −1 where the
    point is not held: a binary search for the first of the hash's run, then along the run until a
    row of the same bits. None (the pure path runs) for arrays that do not fit together."""
    cdef Py_ssize_t m = hashes.shape[0], c = bits.shape[1], i, j, lo, hi, mid
    cdef uint64_t h
    cdef int64_t r
    cdef bint same, bad = False
    if bits.shape[0] != m or n < 0 or n > sorted_hashes.shape[0] or n > sorted_rows.shape[0]:
        return None
    if n and held_bits.shape[1] != c:
        return None
    out = np.full(m, -1, dtype=np.int64)
    cdef int64_t[::1] o = out
    with nogil:
        for i in range(m):
            h = hashes[i]
            lo = 0
            hi = n
            while lo < hi:
                mid = lo + ((hi - lo) >> 1)
                if sorted_hashes[mid] < h:
                    lo = mid + 1
                else:
                    hi = mid
            while lo < n and sorted_hashes[lo] == h:
                r = sorted_rows[lo]
                if r < 0 or r >= held_bits.shape[0]:
                    bad = True
                    break
                same = True
                for j in range(c):
                    if held_bits[r, j] != bits[i, j]:
                        same = False
                        break
                if same:
                    o[i] = r
                    break
                lo += 1
            if bad:
                break
    return None if bad else out

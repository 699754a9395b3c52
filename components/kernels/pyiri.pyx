# cython: language_level=3
"""Compiled kernel of edtsim's PyIRI wrapper (components/models/ionosphere.py): the coefficient
products of PyIRI's ``gamma`` (foF2, M3000 and foEs from the diurnal functions, the coefficient
maps and the geographic functions), summed term by term.

:func:`sequential_matmul` is :func:`components.models.ionosphere.sequential_matmul_pure`: each
element of a @ b is a₀b₀ + a₁b₁ + … in index order, every product rounded to double and then
added (the NumPy ``multiply`` and ``add`` of the pure loop; ``-ffp-contract=off`` forbids a fused
multiply-add), so the bits are the same — in one pass over the arrays instead of two NumPy calls
per term.  ``tests/test_kernel_pyiri.py`` compares them.
"""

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

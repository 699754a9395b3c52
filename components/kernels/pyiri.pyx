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


def sequential_matmul(const double[:, ::1] a, const double[:, ::1] b):
    """a @ b (C-contiguous float64, a (R, K), b (K, C)) summed in index order; None if K = 0 or
    the shapes do not match (the pure function then runs)."""
    cdef Py_ssize_t n_r = a.shape[0], n_k = a.shape[1], n_c = b.shape[1]
    cdef Py_ssize_t r, k, c
    cdef double x
    if n_k == 0 or b.shape[0] != n_k:
        return None
    out = np.empty((n_r, n_c))
    cdef double[:, ::1] o = out
    for r in range(n_r):
        x = a[r, 0]
        for c in range(n_c):
            o[r, c] = x * b[0, c]
        for k in range(1, n_k):
            x = a[r, k]
            for c in range(n_c):
                o[r, c] = o[r, c] + x * b[k, c]
    return out


def sequential_matmul_t(const double[:, ::1] a, const double[:, :] bt):
    """a @ bt.T (a C-contiguous (R, K), bt (C, K) of any strides: best with contiguous rows)
    summed in index order — the same operations as :func:`sequential_matmul` on b = bt.T, for a b
    stored a column per row of memory (edtsim's per-point memo of PyIRI's geographic functions);
    None if K = 0 or the shapes do not match."""
    cdef Py_ssize_t n_r = a.shape[0], n_k = a.shape[1], n_c = bt.shape[0]
    cdef Py_ssize_t r, k, c
    cdef double acc
    if n_k == 0 or bt.shape[1] != n_k:
        return None
    out = np.empty((n_r, n_c))
    cdef double[:, ::1] o = out
    for r in range(n_r):
        for c in range(n_c):
            acc = a[r, 0] * bt[c, 0]
            for k in range(1, n_k):
                acc = acc + a[r, k] * bt[c, k]
            o[r, c] = acc
    return out

"""The compiled PyIRI coefficient product (components/kernels/pyiri.pyx) against the pure path, bit for bit.

``sequential_matmul`` (the kernel when built, with a right factor stored by rows or, as the
per-point memo keeps PyIRI's geographic functions, a column per row of memory) and
``sequential_matmul_pure`` (NumPy, the reference) on random matrices of the shapes PyIRI's
``gamma`` makes (one to a few hundred rows, 1–76 terms, 1 to thousands of points) and of edge
shapes (one term, one row, one column, views that are not C-contiguous, object arrays as
PyIRI's CCIR maps are), with values that make the order of the sum visible (magnitudes over 60
decades, cancellations), signed zeros, infinities, NaN and subnormals: the same bit patterns everywhere.
"""

from __future__ import annotations

import os

import numpy as np
import pytest

from components import kernels
from components.models import ionosphere
from components.models.ionosphere import sequential_matmul, sequential_matmul_pure

_K = kernels.load("pyiri")

needs_kernel = pytest.mark.skipif(_K is None, reason=f"pyiri kernel: {kernels.status()['pyiri']}")


def test_the_kernel_is_compiled_in_ci():
    if os.environ.get("CI"):
        assert _K is not None, kernels.status()["pyiri"]


def _same_bits(x: np.ndarray, y: np.ndarray) -> bool:
    return x.shape == y.shape and x.dtype == y.dtype and bool(np.all(x.view(np.int64) == y.view(np.int64)))


def _random(rng: np.random.Generator, shape: tuple[int, int]) -> np.ndarray:
    """Values of every sign and of magnitudes 1e-30 … 1e30, with a few special values."""
    x = rng.normal(size=shape) * 10.0 ** rng.integers(-30, 31, size=shape)
    special = rng.random(shape)
    x[special < 0.02] = 0.0
    x[(special >= 0.02) & (special < 0.04)] = -0.0
    x[(special >= 0.04) & (special < 0.045)] = 5e-324
    return x


@needs_kernel
def test_the_kernel_is_the_pure_product_bit_for_bit():
    rng = np.random.default_rng(2026)
    shapes = [(1, 1, 1), (2, 76, 1), (8, 76, 350), (28, 76, 190), (2, 13, 152), (24, 49, 350), (194, 55, 3)]
    shapes += [tuple(int(n) for n in rng.integers(1, m, size=3)) for m in (4, 40, 200) for _ in range(40)]
    for n_r, n_k, n_c in shapes:
        a, b = _random(rng, (n_r, n_k)), _random(rng, (n_k, n_c))
        assert _same_bits(sequential_matmul(a, b), sequential_matmul_pure(a, b)), (n_r, n_k, n_c)
        # b stored a column per row of memory, inside a wider table (the per-point memo's layout)
        table = _random(rng, (n_c, n_k + 7))
        b_view = table[:, 3 : 3 + n_k].T
        assert _same_bits(sequential_matmul(a, b_view), sequential_matmul_pure(a, np.array(b_view))), (n_r, n_k, n_c)
        # magnitudes that cancel: the order of the terms shows in the result
        a, b = rng.normal(size=(n_r, n_k)), rng.normal(size=(n_k, n_c)) * 1e16 ** rng.integers(0, 2, size=(n_k, 1))
        assert _same_bits(sequential_matmul(a, b), sequential_matmul_pure(a, b)), (n_r, n_k, n_c)


@needs_kernel
def test_the_kernel_propagates_infinities_and_nan_as_numpy_does():
    rng = np.random.default_rng(7)
    a, b = rng.normal(size=(6, 9)), rng.normal(size=(9, 11))
    a[0, 3], a[1, 0], a[2, 8] = np.inf, -np.inf, np.nan
    b[4, 2], b[0, 5] = np.inf, 0.0
    with np.errstate(invalid="ignore"):
        x, y = sequential_matmul(a, b), sequential_matmul_pure(a, b)
    assert np.array_equal(np.isnan(x), np.isnan(y))
    finite = ~np.isnan(x)
    assert _same_bits(np.where(finite, x, 0.0), np.where(finite, y, 0.0))


def test_views_object_arrays_and_no_terms_take_the_same_values():
    """Inputs the kernel does not take as they are (transposed views, object arrays) are made
    C-contiguous float64 first; no terms at all go to the pure path (its result or error)."""
    rng = np.random.default_rng(3)
    a, b = rng.normal(size=(13, 5)), rng.normal(size=(7, 13))
    ref = sequential_matmul_pure(a.T, b.T)
    assert _same_bits(sequential_matmul(a.T, b.T), ref)
    assert _same_bits(sequential_matmul(a.T.astype(object), b.T.astype(object)), ref)
    numpy_object_product = np.asarray(a.T.astype(object) @ b.T.astype(object), dtype=float)  # PyIRI's CCIR maps
    assert _same_bits(sequential_matmul(a.T, b.T.astype(object)), numpy_object_product)
    with pytest.raises(ValueError):
        sequential_matmul_pure(np.zeros((2, 0)), np.zeros((0, 3)))
    with pytest.raises(ValueError):
        sequential_matmul(np.zeros((2, 0)), np.zeros((0, 3)))


def test_pure_path_is_taken_without_the_kernel(monkeypatch):
    rng = np.random.default_rng(5)
    a, b = rng.normal(size=(4, 9)), rng.normal(size=(9, 6))
    monkeypatch.setattr(ionosphere, "_KERNEL", None)
    assert _same_bits(sequential_matmul(a, b), sequential_matmul_pure(a, b))

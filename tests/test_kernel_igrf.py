"""The compiled IGRF kernel (components/kernels/igrf.pyx) against the pure-Python evaluator, bit for bit."""

from __future__ import annotations

import math
import os
import struct

import numpy as np
import pytest

from components import kernels
from components.models import igrf as ig
from components.models.errors import ModelRangeError

KERNEL = kernels.load("igrf")

if os.environ.get("CI"):

    def test_kernel_is_compiled_in_ci() -> None:
        """In CI the kernel must be built: a missing build would silently test the pure path only."""
        assert KERNEL is not None, kernels.status()["igrf"]


needs_kernel = pytest.mark.skipif(KERNEL is None, reason=f"IGRF kernel: {kernels.status()['igrf']}")


def _bits(values) -> list[int]:  # noqa: ANN001 - nested tuples of floats
    """The IEEE-754 bit patterns of a (nested) tuple of floats (tells −0.0 from 0.0, NaN payloads apart)."""
    flat: list[float] = []
    stack = [values]
    while stack:
        v = stack.pop()
        if isinstance(v, tuple):
            stack.extend(reversed(v))
        else:
            flat.append(v)
    return [struct.unpack("<Q", struct.pack("<d", x))[0] for x in flat]


def _points(rng: np.random.Generator, n: int) -> list[tuple[float, float, float, float]]:
    """(r, geocentric latitude, longitude, Θ): altitudes 100–2000 km, latitudes uniform over
    [−90°, 90°] plus a third within 1e-3 … 1e-16 rad of a pole (and on it), longitudes and Θ
    over several turns either way."""
    r = 6371.2e3 + rng.uniform(100e3, 2000e3, n)
    lat = rng.uniform(-0.5 * math.pi, 0.5 * math.pi, n)
    near = rng.random(n) < 1.0 / 3.0
    gap = 10.0 ** rng.uniform(-16.0, -3.0, n)
    lat = np.where(near, np.sign(lat) * (0.5 * math.pi - gap), lat)
    lat[:6] = (0.5 * math.pi, -0.5 * math.pi, 0.0, -0.0, 0.5 * math.pi - 1e-9, -0.5 * math.pi + 2e-9)
    lon = rng.uniform(-4.0 * math.pi, 4.0 * math.pi, n)
    theta = rng.uniform(-4.0 * math.pi, 4.0 * math.pi, n)
    return list(zip(r.tolist(), lat.tolist(), lon.tolist(), theta.tolist()))


@needs_kernel
@pytest.mark.parametrize("year", [1900.0, 1945.3, 1980.29, 2003.77, 2025.0, 2029.99])
def test_kernel_equals_pure_bit_for_bit(year: float) -> None:
    """field_rtp, field_ned and field_ned_eci with the kernel == the pure path (the generated
    straight-line code and ned_to_eci) exactly, at 3000 random points per epoch."""
    t = ig.decimal_year_to_unix(year)
    fast, pure = ig.IGRF(t), ig.IGRF(t, kernel=False)
    assert fast.kernel is not None and pure.kernel is None
    for r, lat, lon, theta in _points(np.random.default_rng(int(year * 100)), 3000):
        colat = 0.5 * math.pi - lat
        assert _bits(fast.field_rtp(r, colat, lon)) == _bits(pure.field_rtp(r, colat, lon)), (r, colat, lon)
        assert _bits(fast.field_ned(r, lat, lon)) == _bits(pure.field_ned(r, lat, lon)), (r, lat, lon)
        got = fast.field_ned_eci(r, lat, lon, theta)
        assert _bits(got) == _bits(pure.field_ned_eci(r, lat, lon, theta)), (r, lat, lon, theta)
        assert _bits(got[1]) == _bits(pure.field_eci(r, lat, lon, theta))


@needs_kernel
@pytest.mark.parametrize("nmax", [1, 2, 3, 8, 13])
def test_kernel_equals_the_loop_at_every_degree(nmax: int) -> None:
    """Every truncation degree: the kernel == field_rtp_loop (the loop reference) exactly, also at
    colatitudes beyond [0, π] and on the polar axis, after set_time moves the epoch."""
    rng = np.random.default_rng(100 + nmax)
    model = ig.IGRF(ig.decimal_year_to_unix(1970.0), nmax=nmax)
    model.set_decimal_year(1991.6 + nmax)
    r = (6371.2e3 + rng.uniform(100e3, 2000e3, 1000)).tolist()
    colat = rng.uniform(-0.5, math.pi + 0.5, 1000).tolist()
    colat[:6] = (0.0, math.pi, 1e-10, -1e-10, math.pi - 1e-12, 2.0 * math.pi)
    lon = rng.uniform(-10.0, 10.0, 1000).tolist()
    for a, b, c in zip(r, colat, lon):
        assert _bits(model.kernel.field_rtp(a, b, c)) == _bits(model.field_rtp_loop(a, b, c)), (a, b, c)


@needs_kernel
def test_kernel_follows_set_time() -> None:
    """A kernel model moved to another epoch gives what a pure model made at that epoch gives."""
    model = ig.IGRF(ig.decimal_year_to_unix(1980.0))
    t = ig.decimal_year_to_unix(2011.4)
    model.set_time(t)
    pure = ig.IGRF(t, kernel=False)
    for r, lat, lon, theta in _points(np.random.default_rng(7), 200):
        assert _bits(model.field_ned_eci(r, lat, lon, theta)) == _bits(pure.field_ned_eci(r, lat, lon, theta))


@needs_kernel
@pytest.mark.parametrize("r", [0.0, -1.0, math.nan])
def test_bad_radius_gives_the_pure_error(r: float) -> None:
    """r ≤ 0 or NaN: the kernel declines (None) and every method raises the pure path's ModelRangeError."""
    model = ig.IGRF(ig.decimal_year_to_unix(1980.0))
    assert model.kernel.field_rtp(r, 1.0, 0.5) is None
    assert model.kernel.field_ned_eci(r, 0.3, 0.5, 0.1) is None
    for call in (
        lambda: model.field_rtp(r, 1.0, 0.5),
        lambda: model.field_ned(r, 0.3, 0.5),
        lambda: model.field_ned_eci(r, 0.3, 0.5, 0.1),
    ):
        with pytest.raises(ModelRangeError, match="radius r = .* must be > 0"):
            call()


@needs_kernel
def test_kernel_rejects_mismatched_arrays() -> None:
    """The kernel's coefficient arrays must match the degree: a clear error, not a silent misread."""
    with pytest.raises(ValueError, match="expected 104 for nmax = 13"):
        KERNEL.Field(13, [0.0] * 103)
    field = KERNEL.Field(2, [0.0] * 5)
    with pytest.raises(ValueError, match="need 5 terms"):
        field.set_coefficients([0.0] * 5, [0.0] * 4)


def test_pure_model_has_no_kernel() -> None:
    """kernel=False gives the pure reference whether or not the kernel is built."""
    assert ig.IGRF(ig.decimal_year_to_unix(1980.0), kernel=False).kernel is None

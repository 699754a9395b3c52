"""The environment's compiled step (components/kernels/environment.pyx) against the pure-Python
step it stands behind (``Environment._evaluate_pure``), bit for bit, in every configuration it
takes: IGRF per UT day or at a fixed epoch, the thesis or the inertial Sun, thesis or astronomical
declination, PyIRI day grids or a constant ionosphere, day/night or constant T_e, the thesis
atmosphere or MSIS day grids, geodetic or spherical heights; and its declines (new IGRF day,
grids to prepare or fill, error cases, inputs that are not finite floats), where the pure path
runs and gives its own values or error.

The PyIRI/MSIS grids are filled by a synthetic deterministic builder (the real models cost
seconds; tests/test_kernels.py and tests/test_digests.py run them through whole runs)."""

from __future__ import annotations

import copy
import math
import os
import struct
import zlib

import numpy as np
import pytest
from envtools import DEG, empty_grid_cache  # noqa: F401 (autouse fixture)

from components import kernels
from components.constants import R_EARTH
from components.environment import Environment
from components.models import geodesy

KERNEL = kernels.load("environment")

if os.environ.get("CI"):

    def test_kernel_is_compiled_in_ci() -> None:
        """In CI the kernel must be built: a missing build would silently test the pure path only."""
        assert KERNEL is not None, kernels.status()["environment"]
        assert kernels.load("igrf") is not None, kernels.status()["igrf"]


pytestmark = pytest.mark.skipif(KERNEL is None, reason=f"environment kernel: {kernels.status()['environment']}")

#: 1990-04-15T00:00:00Z: t = k·86400 s is a UT day boundary
EPOCH0 = 640137600.0
DAY_NS = 86_400_000_000_000


def _builder(scale: float):
    """A deterministic positive field of (day, UT, lon, lat, alt), shape (n_ut, n_points, n_alt)."""

    def build(day, ut, lon, lat, alt):  # noqa: ANN001, ANN202 - the GridBuilder signature
        u = (np.asarray(ut, dtype=float) / 86400.0 + (day % 5))[:, None, None]
        lo = np.asarray(lon, dtype=float)[None, :, None]
        la = np.asarray(lat, dtype=float)[None, :, None]
        h = np.asarray(alt, dtype=float)[None, None, :]
        return scale * (1.5 + np.sin(lo + u) * np.cos(3.0 * la)) * np.exp(-h / 80e3) * (1.0 + 0.1 * u)

    return build


def _environment(kernel: bool, **params) -> Environment:
    env = Environment(**params)
    for model, scale in ((env._iono, 1e14), (env._msis, 1e-8)):
        if model is not None:
            model.grid.builder = _builder(scale)
            model.grid.cache_key = None  # private grids: nothing shared with the other tests
    if not kernel:
        env._kernel = None
    else:
        assert env._kernel is not None
    return env


def _bits(value):  # noqa: ANN001, ANN202 - an output value
    if isinstance(value, tuple):
        return tuple(_bits(v) for v in value)
    if isinstance(value, bool):
        return value
    return struct.unpack("<Q", struct.pack("<d", value))[0]


def _same(a: dict, b: dict) -> None:
    assert a.keys() == b.keys()
    for k in a:
        assert type(a[k]) is type(b[k]), k
        assert _bits(a[k]) == _bits(b[k]), (k, a[k], b[k])


def _states(rng: np.random.Generator, n: int, band: float) -> list[tuple[int, dict]]:
    """(t_ns, orbit-like inputs): mostly 10 s steps along a circular orbit inclined by ``band``
    over three UT days, with jumps back and forth (a new random position), samples within a few
    µs of the day boundaries (both sides, exactly on them), an excursion out of the band now and
    then; altitudes 250–600 km, |r_eci| not tied to the altitude input."""
    t, u, alt = 0, 0.0, 400e3
    out = []
    for _ in range(n):
        p = rng.random()
        if p < 0.12:
            t = max(int(rng.integers(0, 4)) * DAY_NS + int(rng.choice([-3000, -1000, -999, -1, 0, 1, 999, 3000])), 0)
        elif p < 0.17:
            t, u, alt = int(rng.integers(0, 3 * DAY_NS)), rng.uniform(-math.pi, math.pi), rng.uniform(250e3, 600e3)
        else:
            t += 10_000_000_000
            u += 10.0 * 1.13e-3
        lat = math.asin(math.sin(band) * math.sin(u))
        if rng.random() < 0.03:
            lat = rng.uniform(-0.5 * math.pi, 0.5 * math.pi)
        alpha = math.atan2(math.sin(u) * math.cos(band), math.cos(u))
        r = R_EARTH + alt + rng.uniform(-5e3, 5e3)
        theta = math.fmod(7.292115e-5 * t * 1e-9, 2.0 * math.pi)
        v = 7.7e3
        out.append(
            (
                t,
                {
                    "r_eci": (
                        r * math.cos(lat) * math.cos(alpha),
                        r * math.cos(lat) * math.sin(alpha),
                        r * math.sin(lat),
                    ),
                    "v_eci": (-v * math.sin(u), v * math.cos(u) * math.cos(band), v * math.cos(u) * math.sin(band)),
                    "latitude": lat,
                    "longitude": math.remainder(alpha - theta, 2.0 * math.pi),
                    "altitude": alt,
                    "earth_rotation_angle": theta,
                },
            )
        )
    return out


def _run(params: dict, n: int, seed: int) -> tuple[int, int]:
    """Step a kernel environment and a pure one through the same states; every output (or error)
    the same bits. Returns (steps the kernel computed itself, steps)."""
    rng = np.random.default_rng(seed)
    fast, pure = _environment(True, **params), _environment(False, **params)
    band = params.get("band_latitude", 1.0 * DEG)
    computed = 0
    for t_ns, state in _states(rng, n, band):
        fast.inputs.update(state)
        pure.inputs.update(state)
        scratch = dict(fast.outputs)
        before = dict(scratch)
        accepted = fast._kernel.evaluate(t_ns, fast.inputs, scratch)
        try:
            pure._evaluate_pure(t_ns)
            expected = None
        except Exception as exc:  # noqa: BLE001 - compared with the dispatching path's below
            expected = exc
        if accepted:
            computed += 1
            assert expected is None
            _same(scratch, pure.outputs)
        else:
            _same(scratch, before)  # a decline writes nothing
        try:
            fast._evaluate(t_ns)
        except Exception as exc:  # noqa: BLE001
            assert expected is not None and type(exc) is type(expected) and str(exc) == str(expected)
            continue
        assert expected is None
        _same(fast.outputs, pure.outputs)
        assert fast.sun_eci == pure.sun_eci and _bits(fast.declination) == _bits(pure.declination)
        assert fast._igrf_day == pure._igrf_day and fast._igrf.epoch_unix == pure._igrf.epoch_unix
    return computed, n


CONFIGS = [
    pytest.param(dict(igrf_epoch=y, frame=f, declination_model=d), id=f"igrf{y:g}-{f}-{d}")
    for y in (0.0, 2005.5)
    for f in ("thesis", "inertial")
    for d in ("thesis", "astronomical")
]
MODELS = [
    pytest.param(dict(ionosphere_model=i, electron_temperature_model=te, atmosphere_model=a, height_reference=h),
                 id=f"{i}-{te}-{a}-{h}")
    for i, te in (("constant", "day_night"), ("pyiri", "day_night"), ("pyiri", "constant"))
    for a in ("thesis", "msis")
    for h in ("geodetic", "sphere")
]  # fmt: skip


@pytest.mark.parametrize("models", MODELS)
@pytest.mark.parametrize("config", CONFIGS)
def test_kernel_step_equals_the_pure_step(config: dict, models: dict) -> None:
    """Random states over three UT days: the kernel's outputs are the pure step's, bit for bit, and
    it computes most steps itself (the declines are the grid builds and the IGRF day changes)."""
    params = {"epoch_unix": EPOCH0, "grid_ut_step": 3600.0, **config, **models}
    computed, n = _run(params, 150, seed=zlib.crc32(repr((config, models)).encode()))
    assert computed >= 0.5 * n


def test_kernel_step_other_parameters() -> None:
    """Non-default T_e blend, constants, F10.7, degree and grid steps."""
    params = dict(
        epoch_unix=EPOCH0 + 12345.0, t_e_night=800.0, t_e_day=3100.0, t_e_blend_center=0.2, t_e_blend_width=0.03,
        t_e_constant=1234.5, n_e_constant=3.3e11, f107_override=150.0, igrf_degree=7, band_latitude=10 * DEG,
        grid_longitude_step=10 * DEG, grid_latitude_step=5 * DEG, grid_altitude_step=20e3,
        atmosphere_model="msis", height_reference="geodetic",
    )  # fmt: skip
    computed, n = _run(params, 300, seed=7)
    assert computed >= 0.5 * n


def _ready(**params) -> tuple[Environment, dict]:
    env = _environment(True, epoch_unix=EPOCH0 + 3600.0, **params)
    state = _states(np.random.default_rng(1), 1, 0.5 * DEG)[0][1]
    env.inputs.update(state)
    env._evaluate(0)  # builds the grids (pure path)
    env._evaluate(10_000_000_000)
    out = dict(env.outputs)
    assert env._kernel.evaluate(10_000_000_000, env.inputs, out)
    return env, state


@pytest.mark.parametrize(
    "change",
    [
        pytest.param({"altitude": 50e3}, id="below-70km"),
        pytest.param({"r_eci": (R_EARTH - 1.0, 0.0, 0.0)}, id="r-below-R_E"),
        pytest.param({"r_eci": (0.0, 0.0, 0.0)}, id="r-zero"),
        pytest.param({"latitude": math.nan}, id="nan"),
        pytest.param({"longitude": 0}, id="int"),
        pytest.param({"altitude": True}, id="bool"),
        pytest.param({"r_eci": [R_EARTH + 400e3, 0.0, 0.0]}, id="list"),
        pytest.param({"r_eci": (R_EARTH + 400e3, 0, 0.0)}, id="int-component"),
    ],
)
def test_kernel_declines_what_it_cannot_reproduce(change: dict) -> None:
    """The kernel writes nothing and answers False; the dispatching step gives the pure step's result."""
    env, state = _ready()
    pure = _environment(False, epoch_unix=EPOCH0 + 3600.0)
    for e in (env, pure):
        e.inputs.update(state)
        e.inputs.update(change)
    out = dict(env.outputs)
    assert not env._kernel.evaluate(20_000_000_000, env.inputs, out)
    assert out == env.outputs
    try:
        pure._evaluate_pure(20_000_000_000)
    except Exception as exc:  # noqa: BLE001
        with pytest.raises(type(exc), match=None) as info:
            env._evaluate(20_000_000_000)
        assert str(info.value) == str(exc)
    else:
        env._evaluate(20_000_000_000)
        _same(env.outputs, pure.outputs)


def test_kernel_declines_grid_work_and_igrf_days() -> None:
    """A missing grid (a new day, a point outside the band) and a new IGRF day go to the pure path,
    after which the kernel takes the following steps again."""
    env, state = _ready(atmosphere_model="msis")
    out = dict(env.outputs)
    t = DAY_NS + 5_000_000_000  # the next UT day: IGRF coefficients and day grids to set up
    assert not env._kernel.evaluate(t, env.inputs, out)
    env._evaluate(t)
    assert env._kernel.evaluate(t + 10_000_000_000, env.inputs, out)
    env.inputs.update(latitude=40 * DEG)  # outside the band: prepare widens it
    assert not env._kernel.evaluate(t + 20_000_000_000, env.inputs, out)
    env._evaluate(t + 20_000_000_000)
    assert env._kernel.evaluate(t + 30_000_000_000, env.inputs, out)


def test_kernel_follows_a_deep_copy() -> None:
    """A deep copy of an environment has its own kernel, reading the copy's grids and coefficients."""
    env, state = _ready(atmosphere_model="msis")
    twin = copy.deepcopy(env)
    t = DAY_NS + 5_000_000_000
    twin._evaluate(t)  # the copy builds its next day; the original does not see it
    out = dict(twin.outputs)
    assert twin._kernel.evaluate(t + 10_000_000_000, twin.inputs, out)
    assert not env._kernel.evaluate(t + 10_000_000_000, env.inputs, dict(env.outputs))
    env._evaluate(t)
    env._evaluate(t + 10_000_000_000)
    _same(env.outputs, out)


def test_the_environment_step_uses_the_kernel() -> None:
    """Without kernels (EDTSIM_KERNELS=0) or the IGRF kernel, no step kernel is built."""
    env = Environment()
    assert env._kernel is not None
    env._igrf.kernel = None
    assert env._step_kernel() is None


def test_the_track_conversion_is_the_per_point_one() -> None:
    """geocentric_to_geodetic_arrays (the predicted track's heights, one kernel call) gives the bits of
    geocentric_to_geodetic_pure point by point; a point the kernel declines (NaN) sends the whole
    array through the per-point function."""
    rng = np.random.default_rng(3)
    lat = rng.uniform(-0.5 * math.pi, 0.5 * math.pi, 500)
    lat[:4] = (0.5 * math.pi, -0.5 * math.pi, 0.0, -0.0)
    r = R_EARTH + rng.uniform(100e3, 2000e3, 500)
    for la, rr in ((lat, r), (np.append(lat, 0.1), np.append(r, math.nan))):
        got = geodesy.geocentric_to_geodetic_arrays(la, rr)
        want = [geodesy.geocentric_to_geodetic_pure(a, b) for a, b in zip(la.tolist(), rr.tolist())]
        assert [_bits(x) for x in got[0].tolist()] == [_bits(w[0]) for w in want]
        assert [_bits(x) for x in got[1].tolist()] == [_bits(w[1]) for w in want]

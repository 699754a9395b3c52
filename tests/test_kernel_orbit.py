"""The compiled orbit step (components/kernels/orbit.pyx) against the pure path, bit for bit.

Two orbits with the same parameters, inputs and elements, one with its kernel and one on the
pure path (``_kernel = None``), take the same steps: the outputs and the elements must have the
same bit patterns (signed zeros included), or both steps must fail with the same error.  The
random element sets cover e = 0 (the circular Kepler branch), 0 < e < 0.8 (Newton from F = l),
0.8 ≤ e ≤ 0.85 (Newton from E0 = ±π, and E0 = 0 where the mean anomaly is exactly 0), i up to
120°, mean longitudes of many turns, every force combination and 1–3 RK4 substeps.
"""

from __future__ import annotations

import math
import os
import random
import struct

import pytest

from components import kernels
from components.constants import R_EARTH
from components.contract import NS_PER_S
from components.models.forces import LocalAcceleration
from components.orbit import Orbit

_K = kernels.load("orbit")


def test_the_kernel_is_compiled_in_ci():
    if os.environ.get("CI"):
        assert _K is not None, kernels.status()["orbit"]


needs_kernel = pytest.mark.skipif(_K is None, reason=f"orbit kernel: {kernels.status()['orbit']}")


def _bits(value):  # noqa: ANN001, ANN202 - an output value: float, bool or a tuple of floats
    """The exact bit pattern of a value (so that 0.0 ≠ −0.0 and NaN = NaN)."""
    if isinstance(value, tuple):
        return tuple(_bits(v) for v in value)
    if isinstance(value, float):
        return struct.pack("<d", value)
    return (type(value).__name__, value)


def _outcome(orbit: Orbit, t_ns: int, dt_ns: int):  # noqa: ANN202
    """("ok", outputs, elements) as bit patterns after one step, or ("error", message)."""
    try:
        orbit.step(t_ns, dt_ns)
    except Exception as exc:  # noqa: BLE001 - any error: both paths must give the same one
        return ("error", type(exc).__name__, str(exc), _bits(tuple(orbit.outputs.values())), _bits(orbit._elements))
    return ("ok", {k: _bits(v) for k, v in orbit.outputs.items()}, _bits(orbit._elements))


def _pair(params: dict, inputs: dict, elements: tuple) -> tuple[Orbit, Orbit]:
    kernel, pure = Orbit(**params), Orbit(**params)
    pure._kernel = None
    for o in (kernel, pure):
        o.set_inputs(inputs)
        o.initialize(0)
        o._elements = elements
    return kernel, pure


def _compare(params: dict, inputs: dict, elements: tuple, dt_ns: int, steps: int = 2, kernel_used: bool = True) -> list:
    """Both orbits take ``steps`` steps; returns the outcomes (asserted equal)."""
    kernel, pure = _pair(params, inputs, elements)
    assert kernel._kernel is not None
    outcomes = []
    for s in range(steps):
        t_ns = s * dt_ns
        if kernel_used:  # the kernel itself takes the step (the test does not compare pure with pure)
            n = params.get("substeps", 1)
            y = kernel._kernel.step(
                dict(kernel.outputs),
                kernel._elements,
                kernel._active_forces(),
                dt_ns / NS_PER_S / n,
                n,
                (t_ns + dt_ns) / NS_PER_S,
            )
            assert y is not None
        expected = _outcome(pure, t_ns, dt_ns)
        got = _outcome(kernel, t_ns, dt_ns)
        assert got == expected, (params, inputs, elements, s)
        outcomes.append(expected)
        if expected[0] == "error":
            break
    return outcomes


def _random_case(rng: random.Random) -> tuple[dict, dict, tuple, int]:
    params = {
        "zonal_degree": rng.choice((0, 2, 3, 4)),
        "enable_drag": rng.random() < 0.75,
        "enable_em_force": rng.random() < 0.75,
        "drag_atmosphere": rng.choice(("corotating", "inertial")),
        "frame": rng.choice(("thesis", "inertial")),
        "substeps": rng.randint(1, 3),
        "vehicle_mass": 10.0 ** rng.uniform(3.0, 6.0),
        "drag_area": rng.choice((0.0, 40.0, rng.uniform(1.0, 500.0))),
        "epoch_unix": rng.uniform(0.0, 2.0e9),
    }
    if rng.random() < 0.2:
        params["ballistic_coefficient"] = rng.uniform(10.0, 1000.0)
    rho = rng.choice((0.0, 10.0 ** rng.uniform(-14.0, -9.0)))
    force = (0.0, 0.0, 0.0) if rng.random() < 0.25 else tuple(rng.uniform(-5.0, 5.0) for _ in range(3))
    inputs = {"rho_atm": rho, "f_em_eci": force}
    branch = rng.random()
    e = 0.0 if branch < 0.15 else rng.uniform(0.0, 0.8) if branch < 0.6 else rng.uniform(0.8, 0.85)
    i = 0.0 if rng.random() < 0.1 else rng.uniform(0.0, math.radians(120.0))
    raan, varpi = rng.uniform(-math.pi, math.pi), rng.uniform(-math.pi, math.pi)
    a = (R_EARTH + rng.uniform(150.0e3, 3000.0e3)) / (1.0 - e)
    t = math.tan(0.5 * i)
    P1, P2 = e * math.sin(varpi), e * math.cos(varpi)
    if rng.random() < 0.1:
        l = math.atan2(P1, P2)  # mean anomaly exactly 0: the high-e start E0 = 0
    else:
        l = varpi + rng.uniform(-math.pi, math.pi) + 2.0 * math.pi * rng.choice((0, 1, -3, 250, 10**5))
    dt_ns = rng.choice((10 * NS_PER_S, rng.randint(1, 60) * NS_PER_S, rng.randint(1, 60_000) * 1_000_000))
    return params, inputs, (a, P1, P2, t * math.sin(raan), t * math.cos(raan), l), dt_ns


@needs_kernel
def test_kernel_steps_are_the_pure_steps_bit_for_bit_on_random_orbits():
    rng = random.Random(12)
    seen = set()
    for _ in range(400):
        params, inputs, elements, dt_ns = _random_case(rng)
        _compare(params, inputs, elements, dt_ns)
        e2 = elements[1] ** 2 + elements[2] ** 2
        seen.add(("circular" if e2 == 0.0 else "low e" if e2 < 0.64 else "high e", params["substeps"]))
    assert len(seen) == 9  # every Kepler branch with 1, 2 and 3 substeps


@needs_kernel
@pytest.mark.parametrize("zonal_degree", [0, 2, 3, 4])
@pytest.mark.parametrize("enable_drag", [False, True])
@pytest.mark.parametrize("enable_em_force", [False, True])
@pytest.mark.parametrize("substeps", [1, 2, 3])
def test_every_force_combination_and_substep_count(zonal_degree, enable_drag, enable_em_force, substeps):
    params = {
        "zonal_degree": zonal_degree,
        "enable_drag": enable_drag,
        "enable_em_force": enable_em_force,
        "substeps": substeps,
    }
    inputs = {"rho_atm": 3e-11, "f_em_eci": (0.4, -2.5, 0.2)}
    for elements in [
        (R_EARTH + 300e3, 0.0, 0.0, 0.0, 0.0, 0.0),
        (R_EARTH + 420e3, 1.2e-3, -4e-4, 0.1, -0.4, 3.9),
        (R_EARTH + 6000e3, 0.5, 0.6, -0.3, 0.2, 123.4),  # e ≈ 0.78
        (R_EARTH + 9000e3, -0.62, 0.55, 0.9, 1.2, -77.0),  # e ≈ 0.83, i ≈ 113°
    ]:
        _compare(params, inputs, elements, 10 * NS_PER_S, steps=3)


@needs_kernel
def test_a_long_run_stays_identical():
    """500 steps of the default orbit with every force: the kernel's own states chain as the pure ones."""
    kernel, pure = _pair({"substeps": 2}, {"rho_atm": 2e-11, "f_em_eci": (0.5, -3.0, 0.1)}, Orbit()._elements)
    for k in range(500):
        assert _outcome(kernel, k * 10 * NS_PER_S, 10 * NS_PER_S) == _outcome(pure, k * 10 * NS_PER_S, 10 * NS_PER_S)


@needs_kernel
@pytest.mark.parametrize(
    "elements",
    [
        (R_EARTH + 300e3, 1.2, 0.3, 0.0, 0.1, 1.0),  # e > 1: math domain error in the pure path
        (R_EARTH + 300e3, math.nan, 0.0, 0.0, 0.1, 1.0),  # Kepler's equation does not converge
        (R_EARTH + 300e3, 0.01, 0.0, 0.0, 0.1, math.nan),  # floor(NaN)
        (R_EARTH + 300e3, 0.01, 0.0, 0.0, 0.1, math.inf),  # floor(inf)
        (0.5 * R_EARTH, 0.0, 0.0, 0.0, 0.1, 1.0),  # below the R_E sphere
        (R_EARTH + 100e3, 0.0, 0.0, 0.0, 0.1, 1.0),  # below the re-entry floor: reentered, no error
        (-R_EARTH, 0.0, 0.0, 0.0, 0.1, 1.0),  # a < 0
        (1e-300, 0.0, 0.0, 0.0, 0.1, 1.0),  # n overflows: no longer finite
        (R_EARTH + 300e3, 0.0, 0.0, 0.0, 0.1, 1.0),  # the control: a good orbit
    ],
)
def test_where_the_pure_path_fails_the_kernel_gives_the_same_error(elements):
    params = {"reentry_altitude": 150e3}
    inputs = {"rho_atm": 2e-11, "f_em_eci": (0.5, -3.0, 0.1)}
    kernel, _ = _pair(params, inputs, elements)
    y = kernel._kernel.step(dict(kernel.outputs), elements, kernel._active_forces(), 10.0, 1, 10.0)
    outcomes = _compare(params, inputs, elements, 10 * NS_PER_S, steps=1, kernel_used=False)
    assert (y is not None) == (outcomes[0][0] == "ok")


@needs_kernel
def test_a_force_model_the_kernel_lacks_takes_the_pure_path():
    kernel, pure = _pair({}, {"rho_atm": 2e-11, "f_em_eci": (0.5, -3.0, 0.1)}, Orbit()._elements)
    for o in (kernel, pure):
        o.extra_forces.append(LocalAcceleration(1e-7, -2e-7, 3e-8))
    assert kernel._kernel.step(dict(kernel.outputs), kernel._elements, kernel._active_forces(), 10.0, 1, 10.0) is None
    for k in range(5):
        assert _outcome(kernel, k * 10 * NS_PER_S, 10 * NS_PER_S) == _outcome(pure, k * 10 * NS_PER_S, 10 * NS_PER_S)


@needs_kernel
def test_the_kernel_writes_nothing_when_it_declines():
    kernel, _ = _pair({}, {"rho_atm": 2e-11, "f_em_eci": (0.5, -3.0, 0.1)}, Orbit()._elements)
    outputs = dict(kernel.outputs)
    before = _bits(tuple(outputs.values()))
    bad = (0.5 * R_EARTH, 0.0, 0.0, 0.0, 0.1, 1.0)
    assert kernel._kernel.step(outputs, bad, kernel._active_forces(), 10.0, 1, 10.0) is None
    assert _bits(tuple(outputs.values())) == before

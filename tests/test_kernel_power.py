"""The compiled power step (components/kernels/power.pyx) against the pure path, bit for bit.

Two power components with the same parameters, inputs and hidden state take the same step, one
by the kernel (:meth:`Regulator.step`, asserted to have taken it) and one by
:meth:`Power._step_pure`: the hidden state and the outputs must have the same bit patterns
(signed zeros included) and types.  The random states cover every branch: each mode (generators,
thrusters, IDLE), charge below the capacity and up to it (spill), discharge above zero and down
to it (unserved), a zero battery power, both battery models, a fixed and an online level (no
generating time yet, a negative one, one beyond 2**53 ns), both thruster sources, energies
outside [0, C], and the outputs' full / empty cases.
"""

from __future__ import annotations

import math
import os
import random
import struct

import pytest

from components import kernels
from components.contract import NS_PER_S
from components.modes import Mode
from components.power import Power

_K = kernels.load("power")

needs_kernel = pytest.mark.skipif(_K is None, reason=f"power kernel: {kernels.status()['power']}")

_FLOAT_STATE = tuple(a for a in Power.STATE_ATTRS if a != "_gen_time_ns")


def test_the_kernel_is_compiled_in_ci():
    if os.environ.get("CI"):
        assert _K is not None, kernels.status()["power"]


def _bits(value):  # noqa: ANN001, ANN202 - a state or output value
    """The exact bit pattern of a value with its type (so that 0.0 ≠ −0.0, 1 ≠ 1.0 and NaN = NaN)."""
    if isinstance(value, float):
        return ("float", struct.pack("<d", value))
    return (type(value).__name__, value)


def _snapshot(c: Power) -> tuple:
    return (
        {a: _bits(getattr(c, a)) for a in Power.STATE_ATTRS},
        {k: _bits(v) for k, v in c.outputs.items()},
    )


def _outcome(c: Power, step, dt_ns: int):  # noqa: ANN001, ANN202
    """("ok", state, outputs) after ``step``, or ("error", type, message)."""
    try:
        step(0, dt_ns)
    except Exception as exc:  # noqa: BLE001 - any error: both paths must give the same one
        return ("error", type(exc).__name__, str(exc), _snapshot(c))
    return ("ok", *_snapshot(c))


def _pair(params: dict, inputs: dict, state: dict) -> tuple[Power, Power]:
    kernel, pure = Power(**params), Power(**params)
    for c in (kernel, pure):
        c.inputs.update(inputs)
        for a, v in state.items():
            setattr(c, a, v)
    return kernel, pure


def _compare(params: dict, inputs: dict, state: dict, dt_ns: int, taken: bool = True) -> tuple:
    """The kernel's step (asserted ``taken`` or declined) against the pure step; returns the outcome."""
    kernel, pure = _pair(params, inputs, state)
    assert kernel._kernel is not None
    before = _snapshot(kernel)
    done = kernel._kernel.step(kernel.__dict__, kernel.inputs, kernel.outputs, dt_ns)
    assert done is taken, (params, inputs, state, dt_ns)
    if not done:  # declined: nothing changed, and the component's own step gives the pure outcome
        assert _snapshot(kernel) == before
        got = _outcome(kernel, kernel._step, dt_ns)
    else:
        got = ("ok", *_snapshot(kernel))
    expected = _outcome(pure, pure._step_pure, dt_ns)
    assert got == expected, (params, inputs, state, dt_ns)
    return expected


def _random_case(rng: random.Random) -> tuple[dict, dict, dict, int]:
    capacity = rng.choice((72.0e6, 10.0 ** rng.uniform(3.0, 9.0)))
    params = {
        "regulator_efficiency": rng.choice((0.97, 1.0, rng.uniform(0.01, 1.0))),
        "battery_efficiency": rng.choice((0.9, rng.uniform(0.01, 1.0))),
        "battery_model": rng.choice(("literal", "eta_b")),
        "battery_capacity": capacity,
        "initial_state_of_charge": rng.random(),
        "delivered_power": rng.choice((0.0, 0.0, rng.uniform(1.0, 3.0e4))),
        "thruster_source": rng.choice(("external", "battery")),
    }
    power = rng.choice((0.0, -0.0, rng.uniform(-3.0e4, 3.0e4), rng.uniform(0.0, 3.0e4), 10.0 ** rng.uniform(-6, 6)))
    inputs = {
        "mode": rng.choice([int(m) for m in Mode]),
        "load_power": power,
        "supply_power": rng.choice((0.0, -0.0, rng.uniform(-1.0e3, 3.0e4), rng.uniform(0.0, 3.0e4))),
    }
    energy = rng.choice(
        (0.0, capacity, capacity * rng.random(), capacity * rng.uniform(-0.1, 1.1), capacity * (1.0 - 1e-6))
    )
    state = {"_energy": energy}
    for a in _FLOAT_STATE[1:]:
        state[a] = rng.choice((0.0, rng.uniform(0.0, 1.0e9), rng.uniform(-1.0e6, 1.0e9)))
    state["_level"] = rng.choice((0.0, rng.uniform(0.0, 3.0e4)))
    dt_ns = rng.choice((10 * NS_PER_S, rng.randint(1, 600) * NS_PER_S, rng.randint(1, 10**12)))
    state["_gen_time_ns"] = rng.choice(
        (0, -dt_ns, rng.randint(0, 10**15), rng.randint(2**53 - 10**10, 2**53 + 10**10), rng.randint(2**53, 2**70))
    )
    return params, inputs, state, dt_ns


def _branches(params: dict, inputs: dict, state: dict, dt_ns: int, outcome: tuple) -> set:
    """Labels of the branches the case took (pure step's results)."""
    mode = Mode(inputs["mode"])
    out = outcome[2]
    value = {k: struct.unpack("<d", v[1])[0] for k, v in out.items() if v[0] == "float"}
    seen = {mode.name}
    if value["spilled_power"] > 0.0:
        seen.add("full")
    if value["unserved_power"] > 0.0:
        seen.add("empty")
    if value["battery_power"] > 0.0:
        seen.add("charging")
    if value["battery_power"] < 0.0:
        seen.add("discharging")
    if mode.name.startswith("GENERATOR") or mode is Mode.GENERATOR_FIXED_LOAD:
        t_gen = (state["_gen_time_ns"] + dt_ns) / NS_PER_S
        level = "fixed" if params["delivered_power"] > 0.0 else "none" if t_gen <= 0.0 else params["battery_model"]
        seen.add(f"level {level}")
        if abs(state["_gen_time_ns"] + dt_ns) > 2**53:
            seen.add("long generating time")
    else:
        seen.add(f"source {params['thruster_source']}")
    return seen


@needs_kernel
def test_kernel_steps_are_the_pure_steps_bit_for_bit_on_random_states():
    rng = random.Random(2026)
    seen: set = set()
    for _ in range(1500):
        params, inputs, state, dt_ns = _random_case(rng)
        outcome = _compare(params, inputs, state, dt_ns)
        assert outcome[0] == "ok"
        seen |= _branches(params, inputs, state, dt_ns, outcome)
    expected = {m.name for m in Mode} | {"full", "empty", "charging", "discharging"}
    expected |= {"level fixed", "level none", "level literal", "level eta_b", "long generating time"}
    expected |= {"source external", "source battery"}
    assert expected <= seen, expected - seen


@needs_kernel
@pytest.mark.parametrize("model", ["literal", "eta_b"])
@pytest.mark.parametrize("source", ["external", "battery"])
@pytest.mark.parametrize("fixed", [0.0, 12.0e3])
def test_a_run_through_every_mode_stays_identical(model, source, fixed):
    """400 steps with the mode, load and supply changing: the kernel's own states chain as the pure
    ones, through a small battery that fills up and runs empty."""
    params = {
        "battery_model": model,
        "thruster_source": source,
        "delivered_power": fixed,
        "battery_capacity": 2.0e6,
        "initial_state_of_charge": 0.3,
    }
    kernel, pure = Power(**params), Power(**params)
    assert kernel._kernel is not None
    pure._kernel = None
    rng = random.Random(7)
    for k in range(400):
        inputs = {
            "mode": int(rng.choice((Mode.GENERATOR_MAX_POWER, Mode.GENERATOR_LIMITED, Mode.THRUSTER_POWER, Mode.IDLE))),
            "load_power": 12.0e3 + 10.0e3 * math.sin(k / 9.0),
            "supply_power": rng.uniform(0.0, 2.0e4),
        }
        for c in (kernel, pure):
            c.set_inputs(inputs)
            if k == 0:
                c.initialize(0)
        dt_ns = rng.choice((10 * NS_PER_S, 7_500_000_000))
        assert _outcome(kernel, kernel.step, dt_ns) == _outcome(pure, pure.step, dt_ns)
        assert kernel.get_state() == pure.get_state()


@needs_kernel
@pytest.mark.parametrize(
    "change",
    [
        {"inputs": {"mode": Mode.GENERATOR_MAX_POWER}},  # the enum, not a plain int
        {"inputs": {"mode": True}},  # a bool is an int to Python, not to the kernel
        {"inputs": {"mode": 9}},  # no such mode: the pure path raises
        {"inputs": {"mode": -1}},
        {"inputs": {"mode": 2**80}},
        {"inputs": {"mode": 1, "load_power": 5}},  # an int where a float is expected
        {"inputs": {"mode": 5, "supply_power": 5}},
        {"state": {"_energy": 1}},
        {"state": {"_gen_time_ns": 0.0}},
        {"dt_ns": 2**53 + 1},  # beyond the exact int → double conversion
        {"dt_ns": 2**70},
    ],
)
def test_what_the_kernel_declines_takes_the_pure_path(change):
    inputs = {"mode": 1, "load_power": 15.0e3, "supply_power": 2.0e3} | change.get("inputs", {})
    state = {"_energy": 30.0e6, "_gen_time_ns": 10**12} | change.get("state", {})
    _compare({}, inputs, state, change.get("dt_ns", 10 * NS_PER_S), taken=False)


@needs_kernel
def test_an_unknown_mode_is_the_pure_paths_step_error():
    kernel, pure = _pair({}, {"mode": 9}, {})
    outcomes = [_outcome(c, c.step, 10 * NS_PER_S) for c in (kernel, pure)]
    assert outcomes[0] == outcomes[1]
    assert outcomes[0][:2] == ("error", "StepError") and "9 is not a valid Mode" in outcomes[0][2]


def test_without_the_kernel_the_pure_path_steps():
    c, ref = Power(), Power()
    c._kernel = None
    for x in (c, ref):
        x.set_inputs({"mode": 1, "load_power": 15.0e3})
        x.initialize(0)
    c.step(0, 10 * NS_PER_S)
    ref._step_pure(0, 10 * NS_PER_S)
    assert _snapshot(c) == _snapshot(ref)

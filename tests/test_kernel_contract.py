"""The compiled stepper (components/kernels/contract.pyx) against the closure of
``Component.stepper`` it stands behind (``components.contract._K = None``): the same outputs, the
same inputs stored, the same clock, and the same error (type and text) for every case the contract
names — an input outside its range or choices (floats, ints, bools, NaN), a failure of the physics
(an EdtsimError as it is, a ZeroDivisionError as the StepError, another exception untouched),
a missing output, non-finite outputs among scalars and vectors, values of other types."""

from __future__ import annotations

import math

import numpy as np
import pytest

from components import contract, kernels
from components.contract import NS_PER_S, Component, Kind, StepError, inp, out
from components.models.errors import ModelRangeError

KERNEL = kernels.load("contract")
S = NS_PER_S

if __import__("os").environ.get("CI"):

    def test_kernel_is_compiled_in_ci() -> None:
        assert KERNEL is not None, kernels.status()["contract"]


pytestmark = pytest.mark.skipif(KERNEL is None, reason=f"contract kernel: {kernels.status()['contract']}")


class Box(Component):
    """Copies its inputs to its outputs, or fails as ``plan`` says: a ranged real, an integer with
    choices, a free real, a vector; outputs a scalar, a vector, a flag and a count."""

    name = "box"
    SIGNALS = (
        inp("a", "1", "ranged", source="x.a", start=0.5, min=0.0, max=1.0),
        inp("m", "", "choices", source="x.m", start=1, kind=Kind.INTEGER, choices=(0, 1, 2)),
        inp("f", "1", "free", source="x.f", start=0.0),
        inp("v", "m", "vector", source="x.v", start=(0.0, 0.0, 0.0), size=3, frame="eci"),
        out("y", "1", "a copy of a + f", start=0.0),
        out("w_eci", "m", "a copy of v", start=(0.0, 0.0, 0.0), size=3, frame="eci"),
        out("on", "", "a flag", start=False, kind=Kind.BOOLEAN),
        out("n", "", "a count", start=0, kind=Kind.INTEGER),
    )
    plan: dict = {}

    def _initialize(self, t_ns: int) -> None:
        pass

    def _step(self, t_ns: int, dt_ns: int) -> None:
        how = self.plan.get("raise")
        if how == "zero":
            1.0 / 0.0  # noqa: B018
        elif how == "model":
            raise ModelRangeError("out of the model")
        elif how == "step":
            raise StepError(self.name, t_ns, "own")
        elif how == "key":
            raise KeyError("other")
        o = self.outputs
        o["y"] = self.inputs["a"] + self.inputs["f"]
        o["w_eci"] = self.inputs["v"]
        o["on"] = self.inputs["m"] == 2
        o["n"] = self.plan.get("n", 3)
        o.update(self.plan.get("outputs", {}))
        for name in self.plan.get("drop", ()):
            del o[name]


NAMES = ("a", "m", "f", "v")
GOOD = (0.25, 2, -1.5, (1.0, 2.0, 3.0))
CASES = [
    pytest.param({}, GOOD, id="plain"),
    pytest.param({}, list(GOOD), id="list"),
    pytest.param({}, (1, 0, 7, (0.0, 0.0, 0.0)), id="int-in-range"),
    pytest.param({}, (True, 0, 1.0, (0.0, 0.0, 0.0)), id="bool-in-range"),
    pytest.param({}, (1.5, 1, 0.0, (0.0, 0.0, 0.0)), id="above"),
    pytest.param({}, (-0.0, 1, 0.0, (0.0, 0.0, 0.0)), id="minus-zero"),
    pytest.param({}, (math.nan, 1, 0.0, (0.0, 0.0, 0.0)), id="nan"),
    pytest.param({}, (2, 1, 0.0, (0.0, 0.0, 0.0)), id="int-above"),
    pytest.param({}, (0.5, 5, 0.0, (0.0, 0.0, 0.0)), id="bad-choice"),
    pytest.param({}, (np.float64(0.5), 1, 0.0, (0.0, 0.0, 0.0)), id="numpy-value"),
    pytest.param({}, (0.5, 1, 0.0), id="short"),
    pytest.param({"raise": "zero"}, GOOD, id="zero-division"),
    pytest.param({"raise": "model"}, GOOD, id="model-error"),
    pytest.param({"raise": "step"}, GOOD, id="step-error"),
    pytest.param({"raise": "key"}, GOOD, id="other-exception"),
    pytest.param({"drop": ("n",)}, GOOD, id="missing-output"),
    pytest.param({"drop": ("y",), "outputs": {"n": math.inf}}, GOOD, id="missing-and-non-finite"),
    pytest.param({"outputs": {"y": math.nan}}, GOOD, id="nan-scalar"),
    pytest.param({"outputs": {"w_eci": (0.0, -math.inf, 1.0)}}, GOOD, id="inf-vector"),
    pytest.param({"outputs": {"y": 1e308, "n": 1e308}}, GOOD, id="huge-finite"),
    pytest.param({"outputs": {"y": np.float64(math.nan)}}, GOOD, id="numpy-nan"),
    pytest.param({"outputs": {"w_eci": (1.0, 2, 3.0)}}, GOOD, id="int-in-vector"),
    pytest.param({"outputs": {"w_eci": 1.0}}, GOOD, id="scalar-for-vector"),
    pytest.param({"outputs": {"y": (1.0, math.nan)}}, GOOD, id="tuple-for-scalar"),
    pytest.param({"outputs": {"y": "text"}}, GOOD, id="string"),
    pytest.param({"n": 2**2000}, GOOD, id="huge-int"),
]


def _outcome(compiled: bool, plan: dict, values, monkeypatch) -> tuple:  # noqa: ANN001
    monkeypatch.setattr(contract, "_K", KERNEL if compiled else None)
    Box.plan = plan
    box = Box()
    advance = box.stepper(NAMES, 2 * S)
    assert (type(advance).__name__ == "Advance") is compiled
    try:
        result = ("ok", advance(values, 4 * S))
    except Exception as exc:  # noqa: BLE001 - compared between the two paths
        cause = exc.__cause__
        result = ("raised", type(exc), str(exc), type(cause), str(cause))
    return result, dict(box.inputs), box.time_ns, dict(box.outputs)


def _same(a, b) -> bool:  # noqa: ANN001 - nested outcomes; NaN equal to NaN
    if isinstance(a, (tuple, list)):
        return type(a) is type(b) and len(a) == len(b) and all(_same(x, y) for x, y in zip(a, b))
    if isinstance(a, dict):
        return a.keys() == b.keys() and all(_same(a[k], b[k]) for k in a)
    if isinstance(a, float) and isinstance(b, float) and math.isnan(a):
        return math.isnan(b)
    return type(a) is type(b) and a == b


@pytest.mark.parametrize(("plan", "values"), CASES)
def test_the_compiled_stepper_does_what_the_closure_does(plan, values, monkeypatch):
    pure = _outcome(False, plan, values, monkeypatch)
    compiled = _outcome(True, plan, values, monkeypatch)
    assert _same(compiled, pure), (compiled, pure)


def test_the_compiled_stepper_follows_a_restored_state(monkeypatch):
    """set_state installs new dicts: the stepper reads and writes those."""
    Box.plan = {}
    box = Box()
    advance = box.stepper(NAMES, S)
    state = box.get_state()
    assert advance(GOOD, 0) == (-1.25, (1.0, 2.0, 3.0), True, 3)
    box.set_state(state)
    assert box.inputs["a"] == 0.5 and box.time_ns == 0
    assert advance((1.0, 0, 0.0, (0.0, 0.0, 1.0)), S) == (1.0, (0.0, 0.0, 1.0), False, 3)
    assert box.inputs["v"] == (0.0, 0.0, 1.0) and box.time_ns == 2 * S


def test_a_component_without_ranged_inputs_or_inputs_at_all(monkeypatch):
    class Free(Component):
        name = "free"
        SIGNALS = (out("k", "1", "a constant", start=1.0),)

        def _initialize(self, t_ns: int) -> None:
            pass

        def _step(self, t_ns: int, dt_ns: int) -> None:
            self.outputs["k"] += 1.0

    for compiled in (False, True):
        monkeypatch.setattr(contract, "_K", KERNEL if compiled else None)
        free = Free()
        advance = free.stepper((), S)
        assert advance((), 0) == (2.0,) and advance([], S) == (3.0,) and free.time_ns == 2 * S

"""Throw-away components for testing the master algorithm, the recorder and the scenario loader.

They follow the contract exactly, with dynamics simple enough that the Gauss–Seidel and
Jacobi sequences can be written down by hand (see tests/test_orchestrator.py).
"""

from __future__ import annotations

import math
import time

from components.contract import NS_PER_S, Component, Kind, StepError, inp, out, par


class Acc(Component):
    """Accumulator: x ← x + gain·u + 1 over each step (u held); outputs x and the u seen at init."""

    name = "acc"
    SIGNALS = (
        par("x0", "1", "initial state", 0.0, min=-1e6, max=1e6),
        par("gain", "1", "input gain", 1.0, min=-10.0, max=10.0),
        par("epoch_unix", "s", "epoch of t = 0 (s since 1970)", 0.0),
        par("length", "m", "a length (for suffix tests)", 20e3, min=100.0, max=1e5),
        par("angle", "rad", "an angle (for suffix tests)", 0.0, min=-math.pi, max=math.pi),
        inp("u", "1", "input", source="alg.y", start=0.0),
        out("x", "1", "state", start=0.0),
        out("u_init", "1", "input seen at initialisation", start=0.0),
        out("t_first", "s", "time of the first step (NaN-free marker)", start=-1.0),
    )
    STATE_ATTRS = ("x", "steps")

    def _setup(self) -> None:
        self.x = self.params["x0"]
        self.steps = []

    def _initialize(self, t_ns: int) -> None:
        self.outputs["x"] = self.x
        self.outputs["u_init"] = self.inputs["u"]

    def _step(self, t_ns: int, dt_ns: int) -> None:
        self.steps.append((t_ns, dt_ns))
        self.x = self.x + self.params["gain"] * self.inputs["u"] + 1.0
        self.outputs["x"] = self.x
        if self.outputs["t_first"] < 0:
            self.outputs["t_first"] = t_ns / NS_PER_S


class Alg(Component):
    """Algebraic: y = 2·v, evaluated from the input that was set (declared start y = 5)."""

    name = "alg"
    SIGNALS = (
        par("factor", "1", "multiplier", 2.0, min=-10.0, max=10.0),
        par("mode", "", "a string choice", "double", kind=Kind.STRING, choices=("double", "other")),
        inp("v", "1", "input", source="acc.x", start=0.0),
        out("y", "1", "output", start=5.0),
    )

    def _initialize(self, t_ns: int) -> None:
        self.outputs["y"] = self.params["factor"] * self.inputs["v"]

    def _step(self, t_ns: int, dt_ns: int) -> None:
        self.outputs["y"] = self.params["factor"] * self.inputs["v"]


class Faulty(Component):
    """Steps normally until ``fail_at_step``, then fails (StepError, or a Python error)."""

    name = "faulty"
    SIGNALS = (
        par("fail_at_step", "", "step index that fails (-1: never)", -1, kind=Kind.INTEGER, min=-1),
        par("how", "", "kind of failure", "step_error", kind=Kind.STRING, choices=("step_error", "zero", "nan")),
        inp("x", "1", "input", source="acc.x"),
        out("z", "1", "copy of x", start=0.0),
    )
    STATE_ATTRS = ("k",)

    def _setup(self) -> None:
        self.k = 0

    def _initialize(self, t_ns: int) -> None:
        self.outputs["z"] = self.inputs["x"]

    def _step(self, t_ns: int, dt_ns: int) -> None:
        if self.k == self.params["fail_at_step"]:
            if self.params["how"] == "step_error":
                raise StepError(self.name, t_ns, "operating point not found (test)")
            if self.params["how"] == "zero":
                self.outputs["z"] = 1.0 / 0.0
            self.outputs["z"] = math.nan
        else:
            self.outputs["z"] = self.inputs["x"]
        self.k += 1


class Signals(Component):
    """Every value kind the recorder maps: real, integer, boolean, vectors in two frames."""

    name = "sig"
    SIGNALS = (
        par("scale", "1", "amplitude", 1.0),
        out("r", "m", "a real", start=0.0),
        out("n", "", "an integer", start=0, kind=Kind.INTEGER),
        out("flag", "", "a boolean", start=False, kind=Kind.BOOLEAN),
        out("v_eci", "m/s", "a vector in eci", start=(0.0, 0.0, 0.0), size=3, frame="eci"),
        out("w_body", "T", "a vector in a frame with a longer name", start=(0.0, 0.0, 0.0), size=3, frame="body_fixed"),
    )

    def _values(self, t_ns: int) -> None:
        t = t_ns / NS_PER_S
        k = t_ns // (10 * NS_PER_S)
        s = self.params["scale"]
        self.outputs["r"] = s * math.sin(0.001 * t) + 1e-300
        self.outputs["n"] = int(k % 7) - 3 - (2**31 - 1 if k == 5 else 0)
        self.outputs["flag"] = bool(k % 3 == 0)
        self.outputs["v_eci"] = (s * t, -2.5e-5 * t, 7.0e3)
        self.outputs["w_body"] = (math.cos(t), math.sin(t), -1e-9 * t)

    def _initialize(self, t_ns: int) -> None:
        self._values(t_ns)

    def _step(self, t_ns: int, dt_ns: int) -> None:
        self._values(t_ns + dt_ns)


class Slow(Component):
    """Copies its input; one step takes ``seconds`` of wall time (a busy node, not a hung one)."""

    name = "slow"
    SIGNALS = (
        par("slow_at_step", "", "step index that is slow (-1: none)", -1, kind=Kind.INTEGER, min=-1),
        par("seconds", "s", "wall time of the slow step", 0.0, min=0.0, max=60.0),
        inp("x", "1", "input", source="acc.x"),
        out("z", "1", "copy of x", start=0.0),
    )
    STATE_ATTRS = ("k",)

    def _setup(self) -> None:
        self.k = 0

    def _initialize(self, t_ns: int) -> None:
        self.outputs["z"] = self.inputs["x"]

    def _step(self, t_ns: int, dt_ns: int) -> None:
        if self.k == self.params["slow_at_step"]:
            time.sleep(self.params["seconds"])
        self.outputs["z"] = self.inputs["x"]
        self.k += 1


def toy_classes(*names: str) -> dict[str, type[Component]]:
    all_ = {c.name: c for c in (Acc, Alg, Faulty, Signals, Slow)}
    return {n: all_[n] for n in names}

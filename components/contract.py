"""The one contract shared by the five co-simulation components.

A component declares its signals once (:class:`Signal`): inputs, outputs and parameters,
each with a unit, a frame for vectors, a one-line description that states the sign
convention, and a start value.  FMU variables, ROS 2 topics, MCAP channels and scenario
fields are all derived from these declarations; no adapter lists them again.

Co-simulation semantics (the same for every transport)::

    c = Tether(**parameters)          # parameters validated against their declared range
    c.set_inputs({...})               # inputs at t0
    c.initialize(t0_ns)               # outputs now hold y(t0)
    loop:
        c.set_inputs({...})           # inputs at t_{k+1} (Gauss-Seidel) or t_k (Jacobi)
        c.step(t_k_ns, dt_ns)         # advance hidden state over [t_k, t_k + dt]
        c.get_outputs()               # y(t_{k+1})
    state = c.get_state(); ...; c.set_state(state)   # roll back, hidden state included

``step`` always leaves the outputs at the *end* of the macro step.  Continuous states
(orbit elements, tether temperature, battery energy) are integrated over the step with the
inputs held (zero-order hold of whatever the master set); algebraic outputs are evaluated
at the end time with the inputs that were set.

Values are plain Python: ``float`` for reals, ``int`` for integers, ``bool`` for booleans,
``str`` for string parameters and a ``tuple`` of three floats for 3-vectors.  Time is an
integer number of nanoseconds; it is converted to float seconds only where a model needs it.

This module is pure Python: no transport, I/O or serialisation library may be imported
anywhere in ``components/`` (checked by the import-linter contract in ``pyproject.toml``).
"""

from __future__ import annotations

import copy
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from enum import StrEnum
from typing import Any, ClassVar

NS_PER_S = 1_000_000_000


class Causality(StrEnum):
    """FMI-style causality of a declared signal."""

    INPUT = "input"
    OUTPUT = "output"
    PARAMETER = "parameter"


class Kind(StrEnum):
    """Value type of a declared signal."""

    REAL = "real"
    INTEGER = "integer"
    BOOLEAN = "boolean"
    STRING = "string"  # parameters only (model choices such as ``anode_model``)


@dataclass(frozen=True)
class Signal:
    """One declared signal of a component.

    Attributes
    ----------
    name:
        Identifier, unique inside the component, SI-unit value (``altitude`` in m, not km).
        The frame of a vector is part of its name (``r_eci``, ``f_em_eci``).
    causality:
        input, output or parameter.
    unit:
        SI unit string as used in FMI ``UnitDefinitions`` (``"m"``, ``"m/s"``, ``"T"``,
        ``"A/m2"``, ``"1"`` for dimensionless, ``""`` for enums/flags/strings).
    description:
        One line; says the sign convention where there is one.
    start:
        Start / default value (a tuple of three floats for a vector).
    kind:
        Value type.
    size:
        1 for scalars, 3 for vectors.
    frame:
        Reference frame of a vector (``"eci"``), ``None`` for scalars.
    min, max:
        Inclusive allowed range for parameters (validated) and documented range otherwise.
    choices:
        Allowed values of a string or integer enum parameter.
    source:
        For inputs only: the ``"component.output"`` this input is connected to by default.
        The connection graph of the system is derived from these.
    flag:
        For parameters that expose a FLAGged modelling choice: the FLAG id in
        ``model-notes.md`` (``"N1"``); documentation only.
    """

    name: str
    causality: Causality
    unit: str
    description: str
    start: Any
    kind: Kind = Kind.REAL
    size: int = 1
    frame: str | None = None
    min: float | None = None
    max: float | None = None
    choices: tuple[Any, ...] | None = None
    source: str | None = None
    flag: str | None = None

    def __post_init__(self) -> None:
        if self.size not in (1, 3):
            raise ValueError(f"signal {self.name}: size must be 1 or 3, got {self.size}")
        if self.size == 3 and self.frame is None:
            raise ValueError(f"signal {self.name}: a vector must declare its frame")
        if self.causality is Causality.INPUT and self.source is None:
            raise ValueError(f"input {self.name}: declare its default source 'comp.signal'")
        if self.kind is Kind.STRING and self.causality is not Causality.PARAMETER:
            raise ValueError(f"signal {self.name}: string signals may only be parameters")

    @property
    def is_vector(self) -> bool:
        return self.size == 3


def inp(name: str, unit: str, description: str, source: str, start: Any = 0.0, **kw: Any) -> Signal:
    """Declare an input (shorthand)."""
    return Signal(name, Causality.INPUT, unit, description, start, source=source, **kw)


def out(name: str, unit: str, description: str, start: Any = 0.0, **kw: Any) -> Signal:
    """Declare an output (shorthand)."""
    return Signal(name, Causality.OUTPUT, unit, description, start, **kw)


def par(name: str, unit: str, description: str, start: Any, **kw: Any) -> Signal:
    """Declare a parameter (shorthand)."""
    return Signal(name, Causality.PARAMETER, unit, description, start, **kw)


def choice(name: str, description: str, choices: Sequence[str], start: str | None = None, **kw: Any) -> Signal:
    """Declare a string parameter that takes one of ``choices`` (default: ``start`` or the first)."""
    choices = tuple(choices)
    return par(name, "", description, choices[0] if start is None else start, kind=Kind.STRING, choices=choices, **kw)


def vec(x: Sequence[float]) -> tuple[float, float, float]:
    """Convert any 3-sequence (numpy array included) into the contract's vector value."""
    return (float(x[0]), float(x[1]), float(x[2]))


# --------------------------------------------------------------------------------------
# Errors: specific, carrying context, never a bare Exception.
# --------------------------------------------------------------------------------------


class EdtsimError(Exception):
    """Base class of every error edtsim raises on purpose."""


@dataclass
class FieldProblem:
    """One invalid field: which one, the value given, and what is allowed."""

    field: str
    value: Any
    allowed: str

    def __str__(self) -> str:
        return f"{self.field} = {self.value!r}: {self.allowed}"


class ParameterError(EdtsimError, ValueError):
    """One or more parameters are invalid; every problem is listed at once."""

    def __init__(self, component: str, problems: Sequence[FieldProblem]):
        self.component = component
        self.problems = list(problems)
        lines = "\n".join(f"  - {component}.{p}" for p in self.problems)
        super().__init__(f"invalid parameters of component '{component}':\n{lines}")


class StepError(EdtsimError, RuntimeError):
    """A component failed to step: names the component, the simulation time and why."""

    def __init__(self, component: str, t_ns: int, reason: str):
        self.component = component
        self.t_ns = int(t_ns)
        self.reason = reason
        super().__init__(f"component '{component}' failed at t = {t_ns / NS_PER_S:.3f} s: {reason}")


@dataclass(frozen=True)
class RunContext:
    """What the scenario-wide checks (:meth:`Component.scenario_problems`) know of the run."""

    duration_s: float
    dt_s: float


# --------------------------------------------------------------------------------------
# The component base class
# --------------------------------------------------------------------------------------


def _check_value(sig: Signal, value: Any) -> tuple[Any, str | None]:
    """Coerce ``value`` to the signal's type; return (value, problem or None)."""
    if sig.kind is Kind.STRING:
        if not isinstance(value, str):
            return value, "must be a string" + (f", one of {list(sig.choices)}" if sig.choices else "")
        if sig.choices is not None and value not in sig.choices:
            return value, f"must be one of {list(sig.choices)}"
        return value, None
    if sig.kind is Kind.BOOLEAN:
        if isinstance(value, bool):
            return value, None
        if isinstance(value, (int, float)) and value in (0, 1):
            return bool(value), None
        return value, "must be true or false"
    if sig.is_vector:
        try:
            v = vec(value)
        except (TypeError, ValueError, IndexError):
            return value, "must be a sequence of three numbers"
        if not all(math.isfinite(c) for c in v):
            return value, "must be finite"
        return v, None
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        return value, "must be a number"
    if sig.kind is Kind.INTEGER:
        if float(value) != int(value):
            return value, "must be an integer"
        value = int(value)
    else:
        value = float(value)
    if not math.isfinite(value) and not (sig.min is None and sig.max is None and math.isnan(value)):
        return value, "must be finite"
    if sig.choices is not None and value not in sig.choices:
        return value, f"must be one of {list(sig.choices)}"
    lo, hi = sig.min, sig.max
    if (lo is not None and value < lo) or (hi is not None and value > hi):
        rng = f"[{'-inf' if lo is None else lo}, {'inf' if hi is None else hi}]"
        return value, f"must be in {rng} {sig.unit}".rstrip()
    return value, None


class Declared:
    """What a co-simulation unit declares of itself: its name and its signals.

    :class:`Component` declares its own; :func:`declared` makes the same from signals that a
    model describes of itself (a foreign FMU's ``modelDescription.xml``), so the connection
    graph, the topic map, the recorder and the summary take either, through these queries.
    """

    name: ClassVar[str] = "component"
    SIGNALS: ClassVar[tuple[Signal, ...]] = ()

    @classmethod
    def signals(cls, causality: Causality | None = None) -> dict[str, Signal]:
        return {s.name: s for s in cls.SIGNALS if causality is None or s.causality is causality}

    @classmethod
    def parameters(cls) -> dict[str, Signal]:
        return cls.signals(Causality.PARAMETER)

    @classmethod
    def input_signals(cls) -> dict[str, Signal]:
        return cls.signals(Causality.INPUT)

    @classmethod
    def output_signals(cls) -> dict[str, Signal]:
        return cls.signals(Causality.OUTPUT)


def declared(label: str, name: str, signals: Sequence[Signal]) -> type[Declared]:
    """The declarations of a model that is not a :class:`Component` (``label`` names it)."""
    return type(label, (Declared,), {"name": name, "SIGNALS": tuple(signals), "__doc__": f"declarations of {label}"})


class Component(Declared):
    """Base class of the five components.

    Subclasses set ``name`` and ``SIGNALS`` and implement :meth:`_initialize` and
    :meth:`_step`; they keep every piece of hidden state in attributes listed in
    ``STATE_ATTRS`` so that :meth:`get_state` / :meth:`set_state` capture it.
    """

    #: names of instance attributes that hold hidden state (deep-copied by get_state)
    STATE_ATTRS: ClassVar[tuple[str, ...]] = ()
    #: boolean outputs that end the run when true (an event, not a failure: the orbit's
    #: ``reentered``); the master stops at that step and names the run status after the flag
    END_FLAGS: ClassVar[tuple[str, ...]] = ()

    def __init__(self, **parameters: Any) -> None:
        self.params: dict[str, Any] = {}
        problems: list[FieldProblem] = []
        declared = self.parameters()
        for key in parameters:
            if key not in declared:
                problems.append(FieldProblem(key, parameters[key], f"unknown parameter; known: {sorted(declared)}"))
        for sig in declared.values():
            value, problem = _check_value(sig, parameters.get(sig.name, sig.start))
            if problem:
                problems.append(FieldProblem(sig.name, value, problem))
            self.params[sig.name] = value
        problems.extend(self._validate_parameters())
        if problems:
            raise ParameterError(self.name, problems)
        self.inputs: dict[str, Any] = {s.name: s.start for s in self.SIGNALS if s.causality is Causality.INPUT}
        self.outputs: dict[str, Any] = {s.name: s.start for s in self.SIGNALS if s.causality is Causality.OUTPUT}
        self.time_ns: int = 0
        self._setup()

    # --- whole-scenario rules -----------------------------------------------------------

    @classmethod
    def scenario_problems(cls, params: Mapping[str, Mapping[str, Any]], run: RunContext) -> list[FieldProblem]:
        """Problems of a whole scenario this component can see before the first step.

        ``params`` holds the validated parameters (SI) of every component of the scenario by
        component name (a component missing from a custom set is absent); each problem's field
        is ``component.parameter``.  The rules live beside the models they protect: a scenario
        that passes them runs to its end (or to a documented event such as re-entry).
        """
        return []

    @classmethod
    def scenario_notes(cls, params: Mapping[str, Mapping[str, Any]], run: RunContext) -> list[str]:
        """What a valid scenario should expect (e.g. an estimated re-entry); none by default."""
        return []

    # --- hooks for subclasses ---------------------------------------------------------

    def _validate_parameters(self) -> list[FieldProblem]:
        """Cross-field parameter checks (beyond each field's own range)."""
        return []

    def _setup(self) -> None:
        """Build derived constants and hidden state from ``self.params``."""

    def _initialize(self, t_ns: int) -> None:
        raise NotImplementedError

    def _step(self, t_ns: int, dt_ns: int) -> None:
        raise NotImplementedError

    # --- the contract -----------------------------------------------------------------

    def set_inputs(self, values: Mapping[str, Any]) -> None:
        """Set some or all inputs. Unknown names and non-finite values are errors."""
        declared = self.input_signals()
        problems = []
        for key, value in values.items():
            sig = declared.get(key)
            if sig is None:
                problems.append(FieldProblem(key, value, f"not an input of {self.name}"))
                continue
            v, problem = _check_value(sig, value)
            if problem:
                problems.append(FieldProblem(key, value, problem))
            else:
                self.inputs[key] = v
        if problems:
            raise StepError(self.name, self.time_ns, "bad input: " + "; ".join(map(str, problems)))

    def get_outputs(self) -> dict[str, Any]:
        return dict(self.outputs)

    def initialize(self, t0_ns: int) -> None:
        """Compute the outputs at the start time from the inputs set so far."""
        self.time_ns = int(t0_ns)
        self._guard(self._initialize, int(t0_ns))

    def step(self, t_ns: int, dt_ns: int) -> None:
        """Advance over [t, t + dt]; afterwards the outputs hold y(t + dt)."""
        if dt_ns <= 0:
            raise StepError(self.name, t_ns, f"step size must be > 0 ns, got {dt_ns}")
        self._guard(self._step, int(t_ns), int(dt_ns))
        self.time_ns = int(t_ns) + int(dt_ns)

    def prepare(self, t_end_ns: int) -> list[str]:
        """After :meth:`initialize`: do now the costly set-up that steps up to ``t_end_ns`` would do.

        Never changes a result (only *when* deterministic work happens); a node of a
        distributed run calls it so that no step does unbounded work.  Returns one line per
        thing prepared (for the log); the default prepares nothing.
        """
        return []

    def _guard(self, fn, *args) -> None:
        try:
            fn(*args)
        except EdtsimError:
            raise
        except (ArithmeticError, ValueError, FloatingPointError, RuntimeError) as exc:
            raise StepError(self.name, args[0], f"{type(exc).__name__}: {exc}") from exc
        bad = [k for k, v in self.outputs.items() if _non_finite(v)]
        if bad:
            raise StepError(self.name, args[0], f"non-finite outputs: {', '.join(bad)}")

    def get_state(self) -> dict[str, Any]:
        """Snapshot of everything needed to resume: inputs, outputs, time and hidden state."""
        return copy.deepcopy(
            {
                "time_ns": self.time_ns,
                "inputs": self.inputs,
                "outputs": self.outputs,
                "hidden": {a: getattr(self, a) for a in self.STATE_ATTRS},
            }
        )

    def set_state(self, state: Mapping[str, Any]) -> None:
        state = copy.deepcopy(dict(state))
        self.time_ns = int(state["time_ns"])
        self.inputs = dict(state["inputs"])
        self.outputs = dict(state["outputs"])
        for a, v in state["hidden"].items():
            setattr(self, a, v)

    def terminate(self) -> None:
        """Release resources (nothing to release for the pure-Python components)."""


def _non_finite(v: Any) -> bool:
    if isinstance(v, tuple):
        return not all(math.isfinite(c) for c in v)
    if isinstance(v, float):
        return not math.isfinite(v)
    return False

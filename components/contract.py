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
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from enum import StrEnum
from itertools import chain
from operator import itemgetter
from typing import Any, ClassVar

from components import kernels

NS_PER_S = 1_000_000_000
#: the compiled stepper (components/kernels/contract.pyx), or None: the closure of Component.stepper
_K = kernels.load("contract")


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


def _signal_table(cls: type[Declared], causality: Causality | None) -> dict[str, Signal]:
    """``name → signal`` of ``cls`` (one causality or all), built once per class and ``SIGNALS``
    tuple; shared, never handed out (:meth:`Declared.signals` returns a copy)."""
    cache = cls.__dict__.get("_signal_tables")
    if cache is None or cache[0] is not cls.SIGNALS:
        cache = (cls.SIGNALS, {})
        type.__setattr__(cls, "_signal_tables", cache)
    table = cache[1].get(causality)
    if table is None:
        table = cache[1][causality] = {s.name: s for s in cls.SIGNALS if causality is None or s.causality is causality}
    return table


def tuple_getter(names: Sequence[str]) -> Callable[[Mapping[str, Any]], tuple]:
    """``mapping → tuple of mapping[name] for name in names`` (a tuple also for one name or none)."""
    names = tuple(names)
    if len(names) > 1:
        return itemgetter(*names)
    if names:
        (only,) = names
        return lambda mapping: (mapping[only],)
    return lambda mapping: ()


def step_in_three(
    set_values: Callable[[Sequence[Any]], None] | None,
    step: Callable[[int, int], None],
    read: Callable[[], tuple],
    dt_ns: int,
) -> Callable[[Sequence[Any], int], tuple]:
    """``(values, t_ns) → outputs`` made of three calls: ``set_values(values)`` (None: no inputs to
    set), ``step(t_ns, dt_ns)``, ``read()`` — what :meth:`Component.stepper` does in one."""

    def advance(values: Sequence[Any], t_ns: int) -> tuple:
        if set_values is not None:
            set_values(values)
        step(t_ns, dt_ns)
        return read()

    return advance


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
        return dict(_signal_table(cls, causality))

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
        """Set some or all inputs. Unknown names and non-finite values are errors.

        The boundary of the component (scenario values, FMU and ROS 2 adapters, users): every
        value is checked against its declaration.  The in-process master, whose values are other
        components' outputs already found finite after their step, uses :meth:`input_setter`.
        """
        declared = _signal_table(type(self), Causality.INPUT)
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

    def input_setter(self, names: Sequence[str]) -> Callable[[Sequence[Any]], None]:
        """A setter of the inputs ``names`` from a sequence of values in that order (in-process master).

        The values are trusted to have their declared type and to be finite: they are outputs of
        other components, which :meth:`step` found finite (:meth:`_guard`).  Only the inputs that
        declare a range or choices are checked at every call, with :meth:`set_inputs`' error.
        Unknown names are refused here, once.
        """
        names, check, _ = self._input_check(names)

        def set_values(values: Sequence[Any]) -> None:
            if check is not None:
                check(values)
            self.inputs.update(zip(names, values))

        return set_values

    def _input_check(
        self, names: Sequence[str]
    ) -> tuple[tuple[str, ...], Callable[[Sequence[Any]], None] | None, tuple[tuple, tuple]]:
        """``(names, check, (bounds, choices))`` of :meth:`input_setter` and :meth:`stepper`:
        ``check(values)`` raises :meth:`set_inputs`' error, naming each bad value, when an input with
        a declared range or choices is outside them (None: no such input); ``bounds`` are the
        (position, min, max) and ``choices`` the (position, allowed values) it tests.  Unknown names
        are refused here."""
        declared = _signal_table(type(self), Causality.INPUT)
        names = tuple(names)
        unknown = [FieldProblem(n, None, f"not an input of {self.name}") for n in names if n not in declared]
        if unknown:
            raise StepError(self.name, self.time_ns, "bad input: " + "; ".join(map(str, unknown)))
        sigs = [declared[n] for n in names]
        bounds = tuple(
            (i, -math.inf if s.min is None else s.min, math.inf if s.max is None else s.max)
            for i, s in enumerate(sigs)
            if s.min is not None or s.max is not None
        )
        choices = tuple((i, s.choices) for i, s in enumerate(sigs) if s.choices is not None)
        if not bounds and not choices:
            return names, None, ((), ())
        checked = tuple(sorted({i for i, _, _ in bounds} | {i for i, _ in choices}))

        def refuse(values: Sequence[Any]) -> None:
            self.set_inputs({names[i]: values[i] for i in checked})  # raises, naming each bad value

        def check(values: Sequence[Any]) -> None:
            for i, lo, hi in bounds:
                if not lo <= values[i] <= hi:
                    refuse(values)
            for i, allowed in choices:
                if values[i] not in allowed:
                    refuse(values)

        return names, check, (bounds, choices)

    def get_outputs(self) -> dict[str, Any]:
        return dict(self.outputs)

    def output_getter(self) -> Callable[[], tuple]:
        """``() → every declared output, in declared order, as a tuple`` (no copy of the dict)."""
        get = _output_check(type(self))[0]
        return lambda: get(self.outputs)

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

    def stepper(self, names: Sequence[str], dt_ns: int) -> Callable[[Sequence[Any], int], tuple]:
        """``(values, t_ns) → outputs``: :meth:`input_setter` (``names``), :meth:`step` over
        [t, t + dt] and :meth:`output_getter` in one prepared call (the in-process master).

        The same contract, every check included: an input outside its range or choices is
        refused with :meth:`set_inputs`' error, a failure of the physics becomes a
        :class:`StepError` naming the component and ``t_ns``, and non-finite outputs are named
        after the step that produced them.  ``t_ns`` must be an ``int`` (the master's clock);
        ``dt_ns`` is checked here, once.  A class that redefines :meth:`step` or :meth:`_guard`
        gets exactly the three calls.
        """
        if dt_ns <= 0:
            raise StepError(self.name, self.time_ns, f"step size must be > 0 ns, got {dt_ns}")
        dt_ns = int(dt_ns)
        cls = type(self)
        if cls.step is not Component.step or cls._guard is not Component._guard:
            return step_in_three(self.input_setter(names), self.step, self.output_getter(), dt_ns)
        names, check, tests = self._input_check(names)
        get, finite = _output_check(cls)
        physics, name = self._step, self.name
        if _K is not None:  # the same steps in one C call
            out_names = tuple(_signal_table(cls, Causality.OUTPUT))
            args = (names, check, *tests, out_names, get, finite, physics, name, dt_ns)
            return _K.Advance(self, *args, EdtsimError, _STEP_FAILURES, StepError)

        def advance(values: Sequence[Any], t_ns: int) -> tuple:
            if check is not None:
                check(values)
            self.inputs.update(zip(names, values))
            try:
                physics(t_ns, dt_ns)
            except EdtsimError:
                raise
            except _STEP_FAILURES as exc:
                raise StepError(name, t_ns, f"{type(exc).__name__}: {exc}") from exc
            try:
                outs = get(self.outputs)
            except KeyError:  # an output missing: what is there is checked first, as in step
                self._refuse_non_finite(t_ns)
                raise
            if not finite(outs):
                self._refuse_non_finite(t_ns)
            self.time_ns = t_ns + dt_ns
            return outs

        return advance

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
        except _STEP_FAILURES as exc:
            raise StepError(self.name, args[0], f"{type(exc).__name__}: {exc}") from exc
        get, finite = _output_check(type(self))
        try:
            outs = get(self.outputs)
        except KeyError:  # an output missing: what is there is checked, the reader names the missing one
            outs = None
        if outs is None or not finite(outs):
            self._refuse_non_finite(args[0])

    def _refuse_non_finite(self, t_ns: int) -> None:
        """Raise the :class:`StepError` naming every non-finite output (none: a sum that overflowed)."""
        bad = [k for k, v in self.outputs.items() if _non_finite(v)]
        if bad:
            raise StepError(self.name, t_ns, f"non-finite outputs: {', '.join(bad)}")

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


#: what the physics of a step may raise that becomes a :class:`StepError` naming the component
_STEP_FAILURES = (ArithmeticError, ValueError, FloatingPointError, RuntimeError)


def _output_check(cls: type[Component]) -> tuple[Callable[[Mapping[str, Any]], tuple], Callable[[tuple], bool]]:
    """``(get, finite)`` of ``cls``, built once per class: ``get(outputs)`` is the tuple of every
    declared output in declared order, ``finite(tuple) → True`` when each is surely finite.

    One sum over every scalar and every vector component (:func:`_runs`): a sum of floats is
    finite iff every term is, except when huge finite terms overflow, or a value is not a number
    or of the wrong shape; then it answers False and the caller checks each output exactly
    (:func:`_non_finite`).
    """
    _signal_table(cls, None)
    tables = cls.__dict__["_signal_tables"][1]
    pair = tables.get("finite")
    if pair is None:
        outs = tuple(_signal_table(cls, Causality.OUTPUT).values())
        get = tuple_getter([s.name for s in outs])
        isfinite = math.isfinite
        if any(s.is_vector for s in outs):
            parts = tuple_getter(_runs(outs))

            def finite(values: tuple) -> bool:
                try:
                    return isfinite(sum(chain.from_iterable(parts(values))))
                except (TypeError, ValueError, OverflowError):
                    return False
        else:

            def finite(values: tuple) -> bool:
                try:
                    return isfinite(sum(values))
                except (TypeError, ValueError, OverflowError):
                    return False

        pair = tables["finite"] = (get, finite)
    return pair


def _runs(signals: Sequence[Signal]) -> list[int | slice]:
    """Keys that cut a tuple of ``signals``' values into tuples of numbers: a slice per run of
    scalars, the position of each vector (a tuple itself); chained, they give every number once."""
    keys: list[int | slice] = []
    first = None  # of the current run of scalars
    for i, s in enumerate(signals):
        if not s.is_vector:
            first = i if first is None else first
            continue
        if first is not None:
            keys.append(slice(first, i))
            first = None
        keys.append(i)
    if first is not None:
        keys.append(slice(first, len(signals)))
    return keys


def _non_finite(v: Any) -> bool:
    if isinstance(v, tuple):
        return not all(math.isfinite(c) for c in v)
    if isinstance(v, float):
        return not math.isfinite(v)
    return False

"""FMU transport: each component runs as its FMI 2.0 co-simulation FMU, loaded with fmpy.

``edtsim run SCENARIO --transport fmu`` builds the five FMUs into a cache folder keyed by
the hash of the components' source (:func:`fmus.build.cached_fmus`) unless ``fmu_dir``
names a folder of prebuilt FMUs, and drives one :class:`fmpy.fmi2.FMU2Slave` instance per
component through :class:`FmuHandle` under the same master algorithm as the in-process run.

FMI call sequence of one handle::

    fmi2Instantiate → fmi2SetupExperiment(t0) → fmi2Set*(every scenario parameter)
    → fmi2EnterInitializationMode            (make_handles)
    → fmi2Set*(inputs at t0) → fmi2ExitInitializationMode → fmi2Get*   (initialize)
    → [fmi2Set*(inputs) → fmi2DoStep(t_k, dt) → fmi2Get*] …               (step)
    → fmi2Terminate → fmi2FreeInstance                                    (terminate)

Values cross as FMI doubles, ints and booleans without conversion, so the numbers are
those of the in-process run bit for bit.  Time crosses as ``t_ns / 1e9`` seconds; the slave
keeps its own integer-ns clock (:mod:`fmus.slave`).

A call that returns ``fmi2Error``, ``fmi2Fatal`` or ``fmi2Discard`` raises :class:`FmuError`
(a :class:`~components.contract.StepError`) naming the component, the simulation time, the
FMI function and the FMU's own log message, so the orchestrator stops the run cleanly and
the recorder finalises the MCAP written so far.  After ``fmi2Fatal`` no further function of
that instance is called (FMI 2.0 §2.1.3; pythonfmu 0.7 has already released the instance's
Python objects, so freeing it again would release them twice); the instance is left
allocated until the process exits.
"""

from __future__ import annotations

import atexit
import ctypes
import shutil
import sys
import tempfile
import weakref
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any, NamedTuple

from fmpy import extract, read_model_description
from fmpy.fmi1 import FMICallException, calloc, free
from fmpy.fmi2 import (
    FMU2Slave,
    fmi2Boolean,
    fmi2CallbackAllocateMemoryTYPE,
    fmi2CallbackFreeMemoryTYPE,
    fmi2CallbackFunctions,
    fmi2CallbackLoggerTYPE,
    fmi2Integer,
    fmi2Real,
    fmi2String,
    fmi2ValueReference,
)
from fmpy.logging import addLoggerProxy

from components import kernels
from components.contract import NS_PER_S, Causality, Component, Declared, Signal, StepError, declared
from components.registry import component_classes
from edtsim.runtypes import ConfigurationError
from edtsim.transports.base import scenario_classes
from edtwire.layout import flattener, unflattener
from fmus.build import cached_fmus, model_identifier, replace_folder
from fmus.slave import CALL_TYPE, SlaveError, enum_item, enum_value, fmi_type, scalar_variables

if TYPE_CHECKING:
    from edtsim.scenario import Scenario

try:  # the per-step host path in C (fmi2_host.pyx, built by setup.py like the kernels)
    from edtsim.transports import fmi2_host as _HOST
except ImportError:
    _HOST = None
if not kernels.ENABLED:  # EDTSIM_KERNELS=0: the pure path everywhere
    _HOST = None

#: FMI element types in the order of the per-type get/set calls, and their ctypes
_TYPE_ORDER = {"Real": 0, "Integer": 1, "Enumeration": 2, "Boolean": 3, "String": 4}
_CTYPE = {"Real": fmi2Real, "Integer": fmi2Integer, "Boolean": fmi2Boolean, "String": fmi2String}
#: ``(signals, values) → values`` into / out of FMI for the types that do not cross as they are
_TO_FMI = {
    "Enumeration": lambda sigs, part: list(map(enum_value, sigs, part)),
    "String": lambda sigs, part: [str(x).encode("utf-8") for x in part],
}
_FROM_FMI = {
    "Boolean": lambda sigs, buf: list(map(bool, buf[:])),  # a slice first: ≈ 0.2 µs less than over the array
    "Enumeration": lambda sigs, buf: list(map(enum_item, sigs, buf)),
    "String": lambda sigs, buf: [(x or b"").decode("utf-8", "replace") for x in buf],
}


class _Call(NamedTuple):
    """One planned fmi2Get*/fmi2Set* call of a handle (see FmuHandle._typed_calls)."""

    fmi_type: str
    #: the bound fmpy function (fmi2GetReal, fmi2SetBoolean, …)
    fn: Any
    #: value references and their number (a ``c_size_t``)
    vr: Any
    n: Any
    #: the value buffer (fmi2Real * n, …), reused by every call
    buffer: Any
    #: ``(position, axis or None)`` of each value among the signals planned
    entries: list[tuple[int, int | None]]
    #: the signal of each value
    signals: tuple[Signal, ...]


STATUS_LABELS = ("fmi2OK", "fmi2Warning", "fmi2Discard", "fmi2Error", "fmi2Fatal", "fmi2Pending")
FMI2_OK, FMI2_WARNING, FMI2_DISCARD, FMI2_ERROR, FMI2_FATAL = range(5)
_FMI2_TRUE = fmi2Boolean(1)  # noSetFMUStatePriorToCurrentPoint of every fmi2DoStep
_PY_PREFIX = "Fatal py exception encountered: "


#: handles not yet terminated; freed at interpreter exit (an FMU instance that is still
#: allocated when the process exits makes pythonfmu 0.7's library crash in its destructors)
_LIVE_HANDLES: weakref.WeakSet = weakref.WeakSet()


@atexit.register
def _terminate_live_handles() -> None:
    for handle in list(_LIVE_HANDLES):
        try:
            handle.terminate()
        except Exception:  # noqa: BLE001, S110 — best effort at exit
            pass


#: instance name → handle, for routing log messages (see :func:`_shared_callbacks`)
_HANDLES_BY_INSTANCE: weakref.WeakValueDictionary = weakref.WeakValueDictionary()
#: messages of instances no handle claims
UNROUTED_LOG: list[tuple[str, int, str]] = []
_CALLBACKS: list = []


def _on_log(env, instance_name, status, category, message) -> None:
    name = instance_name.decode("utf-8", "replace") if isinstance(instance_name, bytes) else str(instance_name)
    text = message.decode("utf-8", "replace") if isinstance(message, bytes) else str(message)
    handle = _HANDLES_BY_INSTANCE.get(name)
    if handle is not None:
        handle.log.append((int(status), text))
    else:
        UNROUTED_LOG.append((name, int(status), text))


def _shared_callbacks():
    """One ``fmi2CallbackFunctions`` for every instance; messages are routed by instance name.

    pythonfmu 0.7 delivers log messages through the callbacks of the *last* instantiated
    pythonfmu FMU of the process, whatever instance they come from (the instance name in
    the message is right), so per-instance callback structs cannot be relied on.

    fmpy's logger proxy (``addLoggerProxy``: formats the variadic message in C) hands every
    message to ONE process-wide logger, the last one given to it (a static of
    ``fmpy/logging``).  Any other user of fmpy in the process (a test, the user's own script)
    replaces it, and once that logger is freed the next message calls freed memory.  So the
    proxy is pointed at our logger (which lives as long as the process) again at every
    instantiation: our instances' messages always reach :func:`_on_log`.
    """
    if not _CALLBACKS:
        callbacks = fmi2CallbackFunctions()
        logger = fmi2CallbackLoggerTYPE(_on_log)
        callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
        callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
        _CALLBACKS.extend([callbacks, logger])
    callbacks, logger = _CALLBACKS
    callbacks.logger = logger  # the proxy takes the struct's logger as its target, then replaces it
    try:
        addLoggerProxy(ctypes.byref(callbacks))
    except Exception:  # noqa: BLE001 — without the proxy messages arrive unformatted, still readable
        pass
    return callbacks


class FmuError(StepError):
    """An FMU call failed: component, simulation time, FMI function, status and the FMU's message."""

    def __init__(self, component: str, t_ns: int, function: str, status: int, message: str):
        self.function = function
        self.status = status
        self.fmu_message = message
        label = STATUS_LABELS[status] if 0 <= status < len(STATUS_LABELS) else f"status {status}"
        super().__init__(component, t_ns, f"{message} ({function} returned {label})")


def _clean_message(text: str) -> str:
    """pythonfmu's 'Fatal py exception encountered: [doStep] PyObject_CallMethod\\n<msg>' → '<msg>'."""
    if text.startswith(_PY_PREFIX):
        head, _, rest = text.partition("\n")
        return rest.strip() or head[len(_PY_PREFIX) :].strip()
    return text.strip()


@dataclass(frozen=True)
class FmuState:
    """Serialised FMU state of one component (``fmi2SerializeFMUstate`` bytes)."""

    component: str
    data: bytes


class FmuHandle:
    """:class:`~edtsim.transports.base.ComponentHandle` over one FMU instance (fmpy ``FMU2Slave``).

    Parameters
    ----------
    name, cls:
        Component name and the class whose declarations the FMU was built from.
    fmu_path:
        The ``.fmu`` file.
    params:
        Parameter values set before initialisation (every declared parameter may be given).
    t0_ns:
        Start time passed to ``fmi2SetupExperiment``.
    work_dir:
        Folder the FMU is extracted into (removed by :meth:`terminate`).
    unpacked:
        The FMU already unpacked (:func:`unpacked_fmu`), used in place and left there; then
        nothing is extracted and ``work_dir`` is not used.
    """

    def __init__(
        self,
        name: str,
        cls: type[Component],
        fmu_path: str | Path,
        params: Mapping[str, Any],
        *,
        t0_ns: int = 0,
        work_dir: str | Path | None = None,
        unpacked: str | Path | None = None,
    ) -> None:
        self.name = name
        self.cls = cls
        self.fmu_path = Path(fmu_path)
        self.log: list[tuple[int, str]] = []
        self._t_ns = int(t0_ns)
        self._dead = False
        self._fatal = False
        self._terminated = False
        self._initialized = False
        self._fmu: FMU2Slave | None = None
        self._setters: dict[tuple[Causality, tuple[str, ...]], Callable[[Sequence[Any]], None]] = {}
        self._sent: dict[int, tuple] = {}  # index of a call of the last writer -> what it sent (see _setter)
        self._writer: Any = None  # the setter that wrote last
        self._unpacked = Path(unpacked) if unpacked is not None else None
        self._own_work_dir = work_dir is None and unpacked is None
        self._work_dir = Path(tempfile.mkdtemp(prefix=f"edtsim-fmu-{name}-")) if self._own_work_dir else work_dir
        _LIVE_HANDLES.add(self)
        try:
            self._open(params)
        except BaseException:
            self.terminate()
            raise

    # --- set-up -------------------------------------------------------------------------

    def _open(self, params: Mapping[str, Any]) -> None:
        md = read_model_description(str(self.fmu_path), validate=False)
        if md.coSimulation is None:
            raise FmuError(self.name, self._t_ns, "read", FMI2_ERROR, f"{self.fmu_path} has no co-simulation interface")
        by_name = {v.name: v for v in md.modelVariables}
        svars = scalar_variables(self.cls)
        problems = [
            f"{v.name} ({v.fmi_type}, {v.causality})"
            for v in svars
            if v.name not in by_name or by_name[v.name].type != v.fmi_type or by_name[v.name].causality != v.causality
        ]
        if problems:
            raise FmuError(
                self.name,
                self._t_ns,
                "read",
                FMI2_ERROR,
                f"{self.fmu_path.name} does not match {self.cls.__name__}'s declarations (rebuild it): "
                f"missing or different: {', '.join(problems[:8])}{' …' if len(problems) > 8 else ''}",
            )
        # (causality, signal, axis or None) -> value reference, from the model description
        self._vr = {(v.signal.causality, v.signal.name, v.index): by_name[v.name].valueReference for v in svars}
        self._declared = {c: self.cls.signals(c) for c in Causality}
        if self._unpacked is not None:
            self._unzip = self._unpacked
        else:
            self._unzip = Path(extract(str(self.fmu_path), unzipdir=str(Path(self._work_dir) / "unzipped")))
        self._fmu = FMU2Slave(
            guid=md.guid,
            unzipDirectory=str(self._unzip),
            modelIdentifier=md.coSimulation.modelIdentifier,
            instanceName=self.name,
        )
        self._callbacks = _shared_callbacks()
        _HANDLES_BY_INSTANCE[self.name] = self
        try:
            self._fmu.instantiate(callbacks=self._callbacks, loggingOn=True)
        except Exception as exc:  # fmpy raises a bare Exception when fmi2Instantiate returns NULL
            self._dead = self._fatal = True
            raise FmuError(self.name, self._t_ns, "fmi2Instantiate", FMI2_FATAL, self._last_message(str(exc))) from None
        self._c = self._fmu.component
        self._c_arg = ctypes.c_void_p(self._c)  # the instance, as the per-step calls take it
        self._do_step = self._hot("fmi2DoStep")
        self._step_args = (ctypes.c_double(), ctypes.c_double())  # currentCommunicationPoint, step size
        self._call("fmi2SetupExperiment", self._c, 0, 0.0, self._t_ns / NS_PER_S, 0, 0.0)
        if params:
            self._set_values(dict(params), Causality.PARAMETER)
        self._call("fmi2EnterInitializationMode", self._c)
        self._plan_outputs()

    def _typed_calls(self, signals: Sequence[Signal], causality: Causality, get: bool) -> list[_Call]:
        """One fmi2Get*/fmi2Set* call per FMI type of ``signals``, in :data:`_TYPE_ORDER`.

        Within a type the scalars come first, then the vectors axis by axis, so that a set call
        takes its values with one :func:`~edtwire.layout.flattener` and the values read come
        back with one :func:`~edtwire.layout.unflattener`.  Every call has its value references
        and its value buffer made here, once; an Enumeration crosses as fmi2Get/SetInteger of its
        choices' numbers, a String as UTF-8.
        """
        by_type: dict[str, list[int]] = {}
        for pos in sorted(range(len(signals)), key=lambda p: (_TYPE_ORDER[fmi_type(signals[p])], signals[p].is_vector)):
            by_type.setdefault(fmi_type(signals[pos]), []).append(pos)
        calls = []
        for t, positions in by_type.items():
            entries = [(p, axis) for p in positions for axis in ((0, 1, 2) if signals[p].is_vector else (None,))]
            vrs = [self._vr[(causality, signals[p].name, axis)] for p, axis in entries]
            family = CALL_TYPE[t]
            fn = self._hot(f"fmi2{'Get' if get else 'Set'}{family}")
            n = len(vrs)
            sigs = tuple(signals[p] for p, _ in entries)
            vr_array, buffer = (fmi2ValueReference * n)(*vrs), (_CTYPE[family] * n)()
            calls.append(_Call(t, fn, vr_array, ctypes.c_size_t(n), buffer, entries, sigs))
        return calls

    def _plan_outputs(self) -> None:
        """Fixed read plan of every declared output: :meth:`output_getter`."""
        outs = list(self._declared[Causality.OUTPUT].values())
        self._out_names = tuple(s.name for s in outs)
        calls = self._typed_calls(outs, Causality.OUTPUT, get=True)
        offset, fields = 0, {}
        for call in calls:
            for p, axis in call.entries:
                if axis in (None, 0):
                    fields[p] = (offset, outs[p].size)
                offset += 1
        unflatten = unflattener([fields[p] for p in range(len(outs))])
        reads = [
            (call.fn, call.vr, call.n, call.buffer, _FROM_FMI.get(call.fmi_type), call.signals, call.fmi_type)
            for call in calls
        ]
        c = self._c_arg

        def read_outputs() -> tuple:
            if self._dead or self._terminated:
                self._alive("get_outputs")
            flat: list[Any] = []
            for fn, vr, n, buf, convert, sigs, t in reads:
                status = fn(c, vr, n, buf)
                if status > FMI2_WARNING:
                    self._raise(f"fmi2Get{CALL_TYPE[t]}", status)
                if convert is None:
                    flat += buf[:]
                    continue
                try:
                    flat += convert(sigs, buf)
                except SlaveError as exc:  # an Enumeration value that is none of the choices
                    raise FmuError(self.name, self._t_ns, f"fmi2Get{CALL_TYPE[t]}", FMI2_ERROR, str(exc)) from None
            return unflatten(flat)

        self._read_outputs = read_outputs

    # --- FMI plumbing -------------------------------------------------------------------

    def _last_message(self, default: str) -> str:
        for status, text in reversed(self.log):
            if status >= FMI2_DISCARD:
                return _clean_message(text)
        return default

    def _raise(self, function: str, status: int) -> None:
        if status in (FMI2_ERROR, FMI2_FATAL):
            self._dead = True
            self._fatal = status == FMI2_FATAL
        message = self._last_message(f"{function} failed without a log message")
        raise FmuError(self.name, self._t_ns, function, status, message)

    def _alive(self, what: str) -> None:
        if self._dead or self._terminated:
            state = "failed" if self._dead else "terminated"
            raise FmuError(self.name, self._t_ns, what, FMI2_ERROR, f"the FMU instance has {state}")

    def _hot(self, function: str):
        """A per-step FMI function of the FMU's library (``self._fmu.dll``, as fmpy loaded it) as a
        ctypes function object without argument types, returning the ``fmi2Status``.

        The caller passes ctypes objects made once per plan (:attr:`_c_arg`, the value-reference
        array, a ``c_size_t`` count, the value buffer; ``c_double`` times), so no argument is
        converted per call.  Through fmpy's ``FMU2Slave`` method a call cost ≈ 0.8 µs more
        (its method and ``_call`` layers ≈ 0.25 µs, the conversion by the ``argtypes`` fmpy
        declares ≈ 0.55 µs): ≈ 16 µs per step of the five FMUs (docs/performance.md).  The
        signatures are FMI 2.0's (``fmi2Functions.h``), the same for any FMU.
        """
        return ctypes.CFUNCTYPE(ctypes.c_int)((function, self._fmu.dll))

    def _call(self, function: str, *args) -> None:
        """Call an FMI function through fmpy's public ``FMU2Slave`` method; a failure raises :class:`FmuError`."""
        try:
            getattr(self._fmu, function)(*args)
        except FMICallException as exc:
            self._raise(function, exc.status)

    def _setter(self, keys: tuple[str, ...], causality: Causality) -> Callable[[Sequence[Any]], None]:
        """``values in the order of keys → fmi2Set*`` (one call per FMI type), made once per key tuple.

        Integer, Boolean, Enumeration and String values that equal what this setter sent last are
        not sent again (FMI 2.0 §4.2.4: a set input keeps its value until it is set again; Reals
        are always sent, so that a −0.0 after a 0.0 crosses as it is).  What was sent is forgotten
        when another setter writes or a state is restored.
        """
        setter = self._setters.get((causality, keys))
        if setter is not None:
            return setter
        declared = self._declared[causality]
        unknown = [k for k in keys if k not in declared]
        if unknown:
            raise StepError(self.name, self._t_ns, f"{unknown}: not {causality.value}s of {self.cls.__name__}")
        calls = []
        for call in self._typed_calls([declared[k] for k in keys], causality, get=False):
            t = call.fmi_type
            convert, held = _TO_FMI.get(t), t != "Real"
            flatten = flattener(call.entries)
            calls.append((call.fn, call.vr, call.n, call.buffer, flatten, convert, held, call.signals, t))
        c, sent, what = self._c_arg, self._sent, causality.value

        def set_values(values: Sequence[Any]) -> None:
            if self._writer is not set_values:
                sent.clear()
                self._writer = set_values
            for key, (fn, vr, n, buf, flatten, convert, held, sigs, t) in enumerate(calls):
                try:
                    part = flatten(values)
                except (TypeError, IndexError) as exc:
                    raise StepError(self.name, self._t_ns, f"bad {what} value: {exc}") from exc
                if held and sent.get(key) == part:
                    continue
                try:
                    data = part if convert is None else convert(sigs, part)
                except ValueError:  # an Enumeration item that is none of the choices
                    bad = {sig.name: x for sig, x in zip(sigs, part) if x not in sig.choices}
                    raise StepError(self.name, self._t_ns, f"bad {what} value: {bad}") from None
                try:
                    buf[:] = data
                except (TypeError, ValueError) as exc:
                    raise StepError(self.name, self._t_ns, f"bad {what} value for {t} variables: {exc}") from exc
                status = fn(c, vr, n, buf)
                if status > FMI2_WARNING:
                    sent.clear()
                    self._raise(f"fmi2Set{CALL_TYPE[t]}", status)
                if held:
                    sent[key] = part

        self._setters[(causality, keys)] = set_values
        return set_values

    def _set_values(self, values: Mapping[str, Any], causality: Causality) -> None:
        self._setter(tuple(values), causality)(list(values.values()))

    # --- the handle protocol --------------------------------------------------------------

    def set_inputs(self, values: Mapping[str, Any]) -> None:
        if self._dead or self._terminated:
            self._alive("set_inputs")
        if values:
            self._set_values(values, Causality.INPUT)

    def input_setter(self, names: Sequence[str]) -> Callable[[Sequence[Any]], None]:
        """A setter of the inputs ``names`` from a sequence of values in that order (the master's
        fast path, as :meth:`components.contract.Component.input_setter`): the values cross FMI
        and the slave checks them (:mod:`fmus.slave`), as :meth:`set_inputs`' do."""
        set_values = self._setter(tuple(names), Causality.INPUT)

        def set_inputs(values: Sequence[Any]) -> None:
            if self._dead or self._terminated:
                self._alive("set_inputs")
            set_values(values)

        return set_inputs

    def initialize(self, t0_ns: int) -> None:
        self._alive("initialize")
        if self._initialized:
            raise FmuError(self.name, self._t_ns, "fmi2ExitInitializationMode", FMI2_ERROR, "already initialised")
        if int(t0_ns) != self._t_ns:
            raise FmuError(
                self.name,
                int(t0_ns),
                "fmi2ExitInitializationMode",
                FMI2_ERROR,
                f"initialize({t0_ns}) differs from the start time {self._t_ns} ns given to fmi2SetupExperiment",
            )
        self._call("fmi2ExitInitializationMode", self._c)
        self._initialized = True

    def step(self, t_ns: int, dt_ns: int) -> None:
        if self._dead or self._terminated:
            self._alive("step")
        self._t_ns = int(t_ns)
        t_arg, h_arg = self._step_args
        t_arg.value, h_arg.value = t_ns / NS_PER_S, dt_ns / NS_PER_S
        status = self._do_step(self._c_arg, t_arg, h_arg, _FMI2_TRUE)
        if status > FMI2_WARNING:
            self._raise("fmi2DoStep", status)
        self._t_ns = int(t_ns) + int(dt_ns)

    def stepper(self, names: Sequence[str], dt_ns: int) -> Callable[[Sequence[Any], int], tuple]:
        """``(values, t_ns) → outputs``: :meth:`input_setter` (``names``; none: nothing set),
        :meth:`step` over [t, t + dt] and :meth:`output_getter` in one prepared call (the master's
        path, as the in-process handle's): the same FMI calls, without the three Python layers."""
        if dt_ns <= 0:
            raise StepError(self.name, self._t_ns, f"step size must be > 0 ns, got {dt_ns}")
        compiled = self._compiled_advance(tuple(names), int(dt_ns))
        if compiled is not None:
            return compiled
        set_values = self._setter(tuple(names), Causality.INPUT) if names else None
        read, do_step, c = self._read_outputs, self._do_step, self._c_arg
        t_arg, h_arg = self._step_args
        dt_ns = int(dt_ns)
        h = dt_ns / NS_PER_S

        def advance(values: Sequence[Any], t_ns: int) -> tuple:
            if self._dead or self._terminated:
                self._alive("step")
            if set_values is not None:
                set_values(values)
            self._t_ns = t_ns
            t_arg.value, h_arg.value = t_ns / NS_PER_S, h
            status = do_step(c, t_arg, h_arg, _FMI2_TRUE)
            if status > FMI2_WARNING:
                self._raise("fmi2DoStep", status)
            self._t_ns = t_ns + dt_ns
            return read()

        return advance

    def _compiled_advance(self, names: tuple[str, ...], dt_ns: int) -> Callable[[Sequence[Any], int], tuple] | None:
        """:meth:`stepper`'s ``advance`` in C (:mod:`edtsim.transports.fmi2_host`), or None: not
        built, or an input or output that is not Real, Integer or Boolean (an Enumeration, a String)."""
        if _HOST is None:
            return None
        declared_in = self._declared[Causality.INPUT]
        unknown = [k for k in names if k not in declared_in]
        if unknown:
            raise StepError(self.name, self._t_ns, f"{unknown}: not inputs of {self.cls.__name__}")
        ins, outs = [declared_in[k] for k in names], list(self._declared[Causality.OUTPUT].values())
        if any(fmi_type(s) not in _HOST.TYPES or (s.is_vector and fmi_type(s) != "Real") for s in ins + outs):
            return None

        def plan(signals: list[Signal], causality: Causality, get: bool) -> tuple[list, list]:
            vrs: list[list[int]] = [[], [], []]
            spec: list[tuple[int, int, bool]] = [(0, 0, False)] * len(signals)
            for call in self._typed_calls(signals, causality, get=get):
                t = _HOST.TYPES.index(call.fmi_type)
                vrs[t] = list(call.vr)
                for slot, (p, axis) in enumerate(call.entries):
                    if axis in (None, 0):
                        spec[p] = (t, slot, axis is not None)
            return vrs, spec

        set_vrs, in_spec = plan(ins, Causality.INPUT, get=False)
        get_vrs, out_spec = plan(outs, Causality.OUTPUT, get=True)
        functions = [
            ctypes.cast(getattr(self._fmu.dll, f"fmi2{f}"), ctypes.c_void_p).value
            for f in ("SetReal", "SetInteger", "SetBoolean", "DoStep", "GetReal", "GetInteger", "GetBoolean")
        ]
        return _HOST.Advance(self, self._c, functions, set_vrs, get_vrs, in_spec, out_spec, dt_ns, dt_ns / NS_PER_S)

    def get_outputs(self) -> dict[str, Any]:
        return dict(zip(self._out_names, self._read_outputs()))

    def output_getter(self) -> Callable[[], tuple]:
        """``() → every declared output, in declared order, as a tuple`` (one fmi2Get* per FMI type)."""
        return self._read_outputs

    def get_state(self) -> FmuState:
        self._alive("get_state")
        fmu = self._fmu
        state = ctypes.c_void_p()
        self._call("fmi2GetFMUstate", self._c, ctypes.byref(state))
        try:
            size = ctypes.c_size_t()
            self._call("fmi2SerializedFMUstateSize", self._c, state, ctypes.byref(size))
            buf = ctypes.create_string_buffer(size.value)
            self._call("fmi2SerializeFMUstate", self._c, state, buf, size)
            data = buf.raw
        finally:
            if not self._dead:
                fmu.fmi2FreeFMUstate(self._c, ctypes.byref(state))
        return FmuState(self.name, data)

    def set_state(self, state: FmuState) -> None:
        self._alive("set_state")
        if not isinstance(state, FmuState) or state.component != self.name:
            raise StepError(self.name, self._t_ns, f"not an FMU state of {self.name}: {type(state).__name__}")
        st = ctypes.c_void_p()
        buf = ctypes.create_string_buffer(state.data, len(state.data))
        self._call("fmi2DeSerializeFMUstate", self._c, buf, len(state.data), ctypes.byref(st))
        self._sent.clear()  # the inputs are the state's now: every setter sends them all again
        self._writer = None
        try:
            self._call("fmi2SetFMUstate", self._c, st)
        finally:
            if not self._dead:
                self._fmu.fmi2FreeFMUstate(self._c, ctypes.byref(st))

    def terminate(self) -> None:
        """Terminate and free the instance (once; safe to call again), remove the extracted FMU.

        After ``fmi2Fatal`` the instance is neither terminated nor freed (see the module
        docstring); after ``fmi2Error`` it is freed without ``fmi2Terminate``.
        """
        if self._terminated:
            return
        self._terminated = True
        fmu, self._fmu = self._fmu, None
        leave_allocated = self._dead and self._fatal
        if fmu is not None and fmu.component and not leave_allocated:
            try:
                if self._initialized and not self._dead:
                    fmu.fmi2Terminate(fmu.component)
            finally:
                fmu.fmi2FreeInstance(fmu.component)
                fmu.freeLibrary()
        unzip = getattr(self, "_unzip", None)
        if unzip is not None:
            resources = str(unzip / "resources")
            sys.path[:] = [p for p in sys.path if p.rstrip("/") != resources]
        if self._own_work_dir and not leave_allocated:
            shutil.rmtree(self._work_dir, ignore_errors=True)

    def __repr__(self) -> str:
        return f"FmuHandle({self.cls.__name__}, {self.fmu_path})"


# --------------------------------------------------------------------------------------
# The transport entry point
# --------------------------------------------------------------------------------------


def fmu_paths(
    classes: Mapping[str, type[Component]],
    fmu_dir: str | Path | None = None,
    cache_dir: str | Path | None = None,
) -> dict[str, Path]:
    """``name → .fmu``: from ``fmu_dir`` (prebuilt, as written by ``edtsim build-fmus``) or the build cache."""
    if fmu_dir is None:
        return cached_fmus(classes, cache_dir=cache_dir)
    paths = {name: Path(fmu_dir) / f"{model_identifier(cls)}.fmu" for name, cls in classes.items()}
    missing = [str(p) for p in paths.values() if not p.is_file()]
    if missing:
        raise ConfigurationError(f"missing FMUs (run `edtsim build-fmus --out {fmu_dir}`): {', '.join(missing)}")
    return paths


def unpacked_fmu(fmu_path: str | Path) -> Path:
    """The FMU unpacked once into ``<name>.unpacked/`` beside it, shared by every run (read only).

    For the FMUs of the build cache (:func:`fmus.build.cached_fmus`): unpacking the five took
    ≈ 0.17 s of each run's set-up.  The folder is written under a temporary name and renamed
    into place with a stamp of the FMU's size and modification time, so a reader never sees a
    half-unpacked folder and a rebuilt FMU is unpacked again; concurrent runs race harmlessly
    (the loser's copy is discarded).
    """
    path = Path(fmu_path)
    target = path.with_name(f"{path.stem}.unpacked")
    st = path.stat()
    stamp = f"{st.st_size} {st.st_mtime_ns}\n"

    def ready() -> bool:
        try:
            return (target / _UNPACKED_STAMP).read_text() == stamp
        except OSError:
            return False

    if ready():
        return target
    tmp = Path(tempfile.mkdtemp(prefix=f".{target.name}-", dir=path.parent))
    try:
        extract(str(path), unzipdir=str(tmp))
        (tmp / _UNPACKED_STAMP).write_text(stamp)
        if not ready():  # absent, or a stale copy (the FMU was rebuilt); another run may win the race
            replace_folder(tmp, target)
    finally:
        if tmp.exists():
            shutil.rmtree(tmp, ignore_errors=True)
    return target


_UNPACKED_STAMP = ".edtsim-unpacked"


def make_handles(
    scenario: Scenario,
    classes: Mapping[str, type[Component]] | None = None,
    *,
    fmu_dir: str | Path | None = None,
    cache_dir: str | Path | None = None,
    **_options: Any,
) -> dict[str, FmuHandle]:
    """One FMU handle per scenario component, in the scenario's (dependency) order.

    Parameters
    ----------
    scenario:
        The validated scenario: every parameter of every component is set on its FMU before
        initialisation.
    classes:
        ``name → Component class`` (default: the five).
    fmu_dir:
        Use the FMUs in this folder (``edtsim build-fmus --out DIR``) instead of the cache.
    cache_dir:
        Build cache (default :func:`fmus.build.default_cache_dir`).
    """
    classes = scenario_classes(scenario, classes)
    names = list(classes)
    paths = fmu_paths(classes, fmu_dir=fmu_dir, cache_dir=cache_dir)
    handles: dict[str, FmuHandle] = {}
    try:
        for name in names:
            unpacked = unpacked_fmu(paths[name]) if fmu_dir is None else None  # the build cache's: shared
            handles[name] = FmuHandle(name, classes[name], paths[name], scenario.params_of(name), unpacked=unpacked)
    except BaseException:
        for h in handles.values():
            h.terminate()
        raise
    return handles


# --------------------------------------------------------------------------------------
# Any FMU as a component (edtsim run --fmu NAME=PATH)
# --------------------------------------------------------------------------------------


class ForeignFmuError(ConfigurationError):
    """An FMU cannot take a component's place (the message lists every mismatch)."""


def foreign_declarations(cls: type[Component], fmu_path: str | Path) -> type[Declared]:
    """What an FMU made by any tool offers in place of component ``cls``, from its model description.

    The FMU must be FMI 2.0 co-simulation and carry every declared output of ``cls`` under its
    name (a vector as ``name[1]``, ``name[2]``, ``name[3]``) with the same FMI type; the inputs
    and parameters it has must be declared ones of the same type (the others are simply not
    used); an input it has that ``cls`` does not declare cannot be connected.  Every mismatch
    is listed at once (:class:`ForeignFmuError`).
    """
    path = Path(fmu_path)
    if not path.is_file():
        raise ForeignFmuError(f"--fmu {cls.name}={path}: no such file")
    try:
        md = read_model_description(str(path), validate=False)
    except Exception as exc:  # noqa: BLE001 — fmpy raises plain exceptions for a bad zip or XML
        raise ForeignFmuError(f"--fmu {cls.name}={path}: not a readable FMU ({type(exc).__name__}: {exc})") from None
    where = f"{path.name} cannot replace component '{cls.name}'"
    if md.fmiVersion != "2.0" or md.coSimulation is None:
        raise ForeignFmuError(f"{where}: it must be an FMI 2.0 co-simulation FMU (fmiVersion {md.fmiVersion})")
    by_name = {v.name: v for v in md.modelVariables}
    problems: list[str] = []
    offered: list[Signal] = []
    for sig in cls.SIGNALS:
        names = [sig.name] if not sig.is_vector else [f"{sig.name}[{i}]" for i in (1, 2, 3)]
        present = [n for n in names if n in by_name]
        expected = f"{sig.causality.value} {fmi_type(sig)}"
        if not present:
            if sig.causality is Causality.OUTPUT:
                problems.append(f"missing output {' '.join(names)} ({fmi_type(sig)}, {sig.unit or 'no unit'})")
            continue
        if len(present) != len(names):
            problems.append(f"{sig.name}: a vector needs all of {', '.join(names)}, has {', '.join(present)}")
            continue
        wrong = [n for n in names if (by_name[n].causality, by_name[n].type) != (sig.causality.value, fmi_type(sig))]
        if wrong:
            got = ", ".join(f"{n} is {by_name[n].causality} {by_name[n].type}" for n in wrong)
            problems.append(f"{got}; expected {expected}")
            continue
        offered.append(sig)
    known = {v.name for v in scalar_variables(cls)}
    problems += [
        f"input {v.name} is not an input of {cls.name} (nothing could be connected to it)"
        for v in md.modelVariables
        if v.causality == "input" and v.name not in known
    ]
    if problems:
        raise ForeignFmuError(f"{where}:\n" + "\n".join(f"  - {p}" for p in problems))
    return declared(md.modelName or path.stem, cls.name, offered)


def foreign_handles(
    scenario: Scenario, fmus: Mapping[str, str | Path], classes: Mapping[str, type[Component]] | None = None
) -> dict[str, FmuHandle]:
    """FMU handles for the components named in ``fmus`` (``name → .fmu``), each FMU checked first.

    A handle sets the scenario's parameters that its FMU has; the others are not used (say so:
    :func:`unused_parameters`).
    """
    classes = component_classes() if classes is None else classes
    unknown = [n for n in fmus if n not in scenario.components]
    if unknown:
        raise ForeignFmuError(
            f"--fmu {', '.join(unknown)}: not a component of the scenario {list(scenario.components)}"
        )
    decls, problems = {}, []
    for name, path in fmus.items():
        try:
            decls[name] = foreign_declarations(classes[name], path)
        except ForeignFmuError as exc:
            problems.append(str(exc))
    if problems:
        raise ForeignFmuError("\n".join(problems))
    handles: dict[str, FmuHandle] = {}
    try:
        for name, path in fmus.items():
            params = {k: v for k, v in scenario.params_of(name).items() if k in decls[name].parameters()}
            handles[name] = FmuHandle(name, decls[name], path, params)
    except BaseException:
        for h in handles.values():
            h.terminate()
        raise
    return handles


def unused_parameters(scenario: Scenario, name: str, decl: type[Declared]) -> list[str]:
    """The scenario's parameters of component ``name`` that a foreign FMU does not have."""
    return [k for k in scenario.params_of(name) if k not in decl.parameters()]

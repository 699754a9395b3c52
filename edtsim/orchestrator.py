"""The master algorithm: steps component handles in lockstep on an integer-nanosecond clock.

The orchestrator talks only to :class:`~edtsim.transports.base.ComponentHandle` objects,
so the in-process, FMU and ROS 2 transports run under exactly this algorithm.

Clock
    ``t_k = t0 + k·dt`` in integer nanoseconds, computed by multiplication at every step
    (never by accumulating floats); sample ``k = 0`` is the initial state at ``t0``.

Connections
    Derived from each input's declared ``source`` (``"orbit.r_eci"``); see
    :func:`connection_graph`.  Overrides may reroute single inputs.

Initialisation (FMI style)
    In dependency order at ``t0``: each component gets the inputs available so far — the
    ``y(t0)`` of the components already initialised, and the declared ``start`` value of
    the outputs of those not yet initialised — then ``initialize(t0)``.

Gauss–Seidel (default)
    Over ``[t_k, t_k+1]`` the components step one after another in dependency order
    (orbit → environment → controller → tether → power); each reads the newest outputs:
    ``y(t_k+1)`` of those already stepped, ``y(t_k)`` of the others (the feedback paths).

Jacobi
    Every component reads ``y(t_k)`` of all the others, then all step.

Observers
    ``on_start(meta)``, ``on_step(k, t_ns, values)`` for every sample, ``t0`` included,
    with ``values`` = every output of every component keyed ``"component.signal"``, and
    ``on_end(status)``, called exactly once for every observer whose ``on_start`` ran —
    also when the run fails or is interrupted, so that recordings are finalised.  An observer
    that has ``on_row(k, t_ns, row)`` gets that instead of ``on_step`` (unless a subclass
    overrides ``on_step``): ``row`` is the tuple of
    the same values in the order of ``meta.output_keys`` (the recorder and the summary), so
    that no dict is built for it; the dict is built once per sample only when some observer
    lacks ``on_row``.  ``RunStatus.timings_s`` gives each observer's time (its ``on_start``
    and its samples) and each component's (initialisation and steps); the rest of ``total``
    is the master's own.

Wiring
    Prepared once per run (:meth:`Orchestrator._wiring`): the outputs of every component are kept
    in one flat list (the order of :attr:`Orchestrator.output_keys`, which is also the sample's
    row), every input is read from it by position, and a component's inputs are handed over as
    one sequence in declared order.  A handle that offers ``input_setter`` / ``output_getter``
    (the in-process and FMU transports) takes the values as they are, trusted: they are outputs
    of other components, which the contract found finite after their step (an integer output
    feeding a real input is converted to float, as ``set_inputs`` does; an FMU's slave checks
    what crosses FMI all the same); any other handle gets ``set_inputs(dict)`` and returns
    ``get_outputs()``, checked at its own boundary (ROS 2).  A handle that offers
    ``stepper(names, dt_ns)`` (in-process: :meth:`~components.contract.Component.stepper`) sets
    the inputs, steps and returns the outputs in one call per step, with every check of the
    contract; the Jacobi master calls the three apart for the other handles (all step, then
    all outputs are read).

Failures
    A :class:`~components.contract.StepError` or any other exception from a handle (or an
    observer) stops the run: observers are finalised with status ``"failed"``, handles are
    terminated, and :class:`RunError` (component, time, message) is raised.

Stop signals
    SIGINT (Ctrl-C), SIGTERM and SIGHUP (:data:`edtsim.runtypes.STOP`) only set a flag
    during the run; the master checks it at every step boundary, so the recording ends with
    the last complete step.  A second signal forces the stop inside the step.  Either way
    the observers are finalised with status ``"interrupted"`` (signals ignored meanwhile),
    the handles are terminated (FMU instances freed, ROS 2 node processes ended) and
    :meth:`Orchestrator.run` returns that status with the signal's name and the simulated
    time reached.

End events
    A component class may list boolean outputs in ``END_FLAGS`` (the orbit's ``reentered``).
    When one of them is true after a step — checked right after that component's step, before
    any other component reads its outputs — the run ends as an event: that step's sample is
    not delivered (the others would be evaluated outside their models' ranges), observers are
    finalised with the flag's name as status (``"reentered"``), and ``run`` returns normally
    with ``event = "orbit.reentered"`` and ``event_t_ns`` = the time of that sample.
"""

from __future__ import annotations

import contextlib
import time
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from components.contract import Component, Kind, StepError, step_in_three, tuple_getter
from edtsim.runtypes import (
    COMPLETED,
    FAILED,
    GAUSS_SEIDEL,
    INTERRUPTED,
    JACOBI,
    MASTERS,
    STOP,
    ConfigurationError,
    Connection,
    RunError,
    RunMeta,
    RunStatus,
    observer_name,
)
from edtsim.transports.base import ComponentHandle
from edtsim.transports.registry import make_handles

if TYPE_CHECKING:
    from edtsim.scenario import Scenario

# --------------------------------------------------------------------------------------
# Connection graph
# --------------------------------------------------------------------------------------


def connection_graph(
    classes: Mapping[str, type[Component]],
    overrides: Mapping[str, str] | None = None,
) -> list[Connection]:
    """Every input of every class connected to its declared (or overridden) source.

    ``overrides`` maps ``"consumer.input"`` to ``"producer.output"``.  Every problem
    (unknown source component or output, vector/scalar or type mismatch, unknown override
    target) is collected and raised as one :class:`ConfigurationError`.
    """
    overrides = dict(overrides or {})
    problems: list[str] = []
    connections: list[Connection] = []
    for consumer, cls in classes.items():
        for sig in cls.input_signals().values():
            target = f"{consumer}.{sig.name}"
            source = overrides.pop(target, sig.source)
            producer, _, output = source.partition(".")
            pcls = classes.get(producer)
            if pcls is None:
                problems.append(f"{target} ← {source}: no component '{producer}' (have {sorted(classes)})")
                continue
            out = pcls.output_signals().get(output)
            if out is None:
                problems.append(f"{target} ← {source}: '{producer}' has no output '{output}'")
                continue
            if out.size != sig.size or (out.kind is not sig.kind and not _compatible(out, sig)):
                problems.append(
                    f"{target} ← {source}: {out.kind.value}[{out.size}] cannot feed {sig.kind.value}[{sig.size}]"
                )
                continue
            connections.append(Connection(consumer, sig.name, producer, output))
    for target in overrides:
        problems.append(f"override {target}: not an input of the loaded components")
    if problems:
        raise ConfigurationError("cannot connect the components:\n" + "\n".join(f"  - {p}" for p in problems))
    return connections


def _compatible(out, inp) -> bool:
    # an integer output may feed a real input (exact), nothing else converts silently
    return out.kind.value == "integer" and inp.kind.value == "real"


# --------------------------------------------------------------------------------------
# The orchestrator
# --------------------------------------------------------------------------------------


class Orchestrator:
    """Lockstep master over component handles.

    Parameters
    ----------
    handles:
        ``name → ComponentHandle``; the mapping order is the default dependency order.
    dt_ns, n_steps, t0_ns:
        Macro step (> 0 ns), number of macro steps (≥ 0) and start time.
    master:
        ``"gauss-seidel"`` or ``"jacobi"``.
    order:
        Gauss–Seidel / initialisation order (default: the order of ``handles``).
    connections:
        Overrides ``"consumer.input" → "producer.output"`` of the declared sources.
    observers:
        Objects with ``on_start`` / ``on_step`` / ``on_end`` (see :class:`Observer`).
    transport, scenario:
        Passed to the observers in :class:`RunMeta`.
    """

    def __init__(
        self,
        handles: Mapping[str, ComponentHandle],
        *,
        dt_ns: int,
        n_steps: int,
        t0_ns: int = 0,
        master: str = GAUSS_SEIDEL,
        order: Sequence[str] | None = None,
        connections: Mapping[str, str] | None = None,
        observers: Iterable[Any] = (),
        transport: str = "inprocess",
        scenario: Scenario | None = None,
    ) -> None:
        problems = []
        if not handles:
            problems.append("no component handles")
        if int(dt_ns) != dt_ns or dt_ns <= 0:
            problems.append(f"dt_ns must be a positive integer, got {dt_ns!r}")
        if int(n_steps) != n_steps or n_steps < 0:
            problems.append(f"n_steps must be a non-negative integer, got {n_steps!r}")
        if int(t0_ns) != t0_ns:
            problems.append(f"t0_ns must be an integer, got {t0_ns!r}")
        if master not in MASTERS:
            problems.append(f"master must be one of {list(MASTERS)}, got {master!r}")
        order = tuple(handles) if order is None else tuple(order)
        if sorted(order) != sorted(handles):
            problems.append(f"order {list(order)} must list each of {list(handles)} exactly once")
        if problems:
            raise ConfigurationError("cannot build the orchestrator:\n" + "\n".join(f"  - {p}" for p in problems))
        self.handles = dict(handles)
        self.dt_ns = int(dt_ns)
        self.n_steps = int(n_steps)
        self.t0_ns = int(t0_ns)
        self.master = master
        self.order = order
        self.classes = {name: h.cls for name, h in self.handles.items()}
        self.connections = tuple(connection_graph(self.classes, connections))
        self.observers = list(observers)
        self.transport = transport
        self.scenario = scenario
        # routes[consumer] = [(input, producer, output), ...]
        self._routes: dict[str, list[tuple[str, str, str]]] = {name: [] for name in self.handles}
        for c in self.connections:
            self._routes[c.consumer].append((c.input, c.producer, c.output))
        self._out_keys: dict[str, list[tuple[str, str]]] = {
            name: [(s, f"{name}.{s}") for s in cls.output_signals()] for name, cls in self.classes.items()
        }
        self.output_keys = tuple(key for name in self.order for _, key in self._out_keys[name])
        self._end_flags = end_flags(self.classes)

    @classmethod
    def from_scenario(
        cls,
        scenario: Scenario,
        *,
        transport: str = "inprocess",
        observers: Iterable[Any] = (),
        master: str | None = None,
        **transport_options: Any,
    ) -> Orchestrator:
        """Handles from the transport registry, step and duration from the scenario."""
        handles = make_handles(transport, scenario, **transport_options)
        return cls(
            handles,
            dt_ns=scenario.dt_ns,
            n_steps=scenario.n_steps,
            master=master or scenario.master,
            observers=observers,
            transport=transport,
            scenario=scenario,
        )

    # --- clock ------------------------------------------------------------------------

    def time_of(self, k: int) -> int:
        """``t_k = t0 + k·dt`` (integer ns)."""
        return self.t0_ns + k * self.dt_ns

    @property
    def meta(self) -> RunMeta:
        return RunMeta(
            t0_ns=self.t0_ns,
            dt_ns=self.dt_ns,
            n_steps=self.n_steps,
            master=self.master,
            order=self.order,
            classes=dict(self.classes),
            connections=self.connections,
            output_keys=self.output_keys,
            transport=self.transport,
            scenario=self.scenario,
        )

    # --- wiring (prepared once per run) ------------------------------------------------------

    def _wiring(self) -> list[_Wire]:
        """One :class:`_Wire` per component, in :attr:`order` (see the module docstring)."""
        start = {}
        n = 0
        for name in self.order:
            start[name] = n
            n += len(self._out_keys[name])
        slot = {name: {s: start[name] + j for j, (s, _) in enumerate(self._out_keys[name])} for name in self.order}
        wires = []
        for name in self.order:
            h = self.handles[name]
            routes = self._routes[name]
            names = tuple(inp for inp, _, _ in routes)
            out_names = tuple(s for s, _ in self._out_keys[name])
            fast = callable(getattr(h, "input_setter", None)) and callable(getattr(h, "output_getter", None))
            setter = None
            if routes:
                setter = h.input_setter(names) if fast else _dict_setter(h.set_inputs, names)
            stepper = getattr(h, "stepper", None)
            stepped = callable(stepper)
            ins = self.classes[name].input_signals()
            to_float = tuple(  # for the handles that take the values as they are
                p
                for p, (inp, src, out) in enumerate(routes)
                if (fast or stepped)
                and ins[inp].kind is Kind.REAL
                and self.classes[src].output_signals()[out].kind is Kind.INTEGER
            )
            gather = _gatherer(tuple(slot[src][out] for _, src, out in routes), to_float)
            read = h.output_getter() if fast else _dict_reader(h.get_outputs, tuple_getter(out_names))
            advance = stepper(names, self.dt_ns) if stepped else step_in_three(setter, h.step, read, self.dt_ns)
            flags = tuple((f, out_names.index(f)) for f in self._end_flags.get(name, ()))
            span = (start[name], start[name] + len(out_names))
            wires.append(_Wire(name, h, out_names, setter, gather, read, advance, stepped, span, flags))
        return wires

    # --- the run ----------------------------------------------------------------------

    def run(self) -> RunStatus:
        """Initialise, step ``n_steps`` times, finalise; see the module docstring."""
        wall0 = time.perf_counter()
        timings: dict[str, float] = {name: 0.0 for name in self.order}
        obs_names = [f"observer:{observer_name(o)}" for o in self.observers]
        for n in obs_names:
            timings[n] = 0.0
        started: list[tuple[Any, str]] = []
        error: RunError | None = None
        cause: BaseException | None = None
        status = COMPLETED
        k_done = 0  # samples up to k_done were delivered
        t_done = self.t0_ns
        current = "orchestrator"
        t_now = self.t0_ns
        k_now = 0
        perf = time.perf_counter
        spent = [0.0] * len(self.order)  # per component, in order (added to timings at the end)
        event: str | None = None
        forced = False
        guard = contextlib.ExitStack()
        stop = guard.enter_context(STOP.deferred())
        try:
            stop.forcible = True
            try:
                meta = self.meta
                for obs, oname in zip(self.observers, obs_names):
                    current = oname
                    t = perf()
                    obs.on_start(meta)
                    timings[oname] += perf() - t  # a recorder's start (headers, schemas) is its own
                    started.append((obs, oname))

                # ---- initialisation at t0 in dependency order ----
                current = "orchestrator"
                wires = self._wiring()
                flat = [sig.start for w in wires for sig in self.classes[w.name].output_signals().values()]
                for i, w in enumerate(wires):
                    current = w.name
                    t = perf()
                    if w.setter is not None:
                        w.setter(w.gather(flat))
                    w.handle.initialize(self.t0_ns)
                    outs = w.handle.get_outputs()
                    spent[i] += perf() - t
                    missing = [s for s in w.out_names if s not in outs]
                    if missing:
                        raise RunError(w.name, self.t0_ns, f"get_outputs() lacks declared outputs {missing}", 0)
                    a, b = w.span
                    flat[a:b] = [outs[s] for s in w.out_names]
                ends = [(i, w.name, w.flags) for name in self._end_flags for i, w in enumerate(wires) if w.name == name]
                deliveries = []  # (hook, name, takes a row): in the observers' order
                for obs, oname in started:
                    on_row = _row_hook(obs)
                    deliveries.append((on_row, oname, True) if on_row is not None else (obs.on_step, oname, False))
                by_dict = not all(rows for _, _, rows in deliveries)
                keys = self.output_keys
                row = tuple(flat)
                values = dict(zip(keys, row)) if by_dict else None
                for fn, oname, rows in deliveries:
                    current = oname
                    t = perf()
                    fn(0, self.t0_ns, row if rows else values)
                    timings[oname] += perf() - t

                # ---- macro steps ----
                dt = self.dt_ns
                jacobi = self.master == JACOBI
                plan = [(i, w.name, w.advance, w.gather, *w.span, w.flags) for i, w in enumerate(wires)]
                for k in range(0 if stop.requested else self.n_steps):
                    k_now = k
                    t_now = self.t0_ns + k * dt
                    if jacobi:
                        inputs = [w.gather(flat) for w in wires]
                        # every handle steps first, then all outputs are collected: a remote
                        # transport (ROS 2) then runs the components of one Jacobi step in parallel;
                        # a handle with a stepper (in-process) is done in one call
                        new = [None] * len(wires)
                        for i, w in enumerate(wires):
                            current = w.name
                            t = perf()
                            if w.stepped:
                                new[i] = w.advance(inputs[i], t_now)
                            else:
                                if w.setter is not None:
                                    w.setter(inputs[i])
                                w.handle.step(t_now, dt)
                            spent[i] += perf() - t
                        for i, w in enumerate(wires):
                            if not w.stepped:
                                current = w.name
                                t = perf()
                                new[i] = w.read()
                                spent[i] += perf() - t
                        event = next((e for i, name, flags in ends if (e := _raised(name, flags, new[i]))), None)
                        for w, outs in zip(wires, new):
                            flat[w.span[0] : w.span[1]] = outs
                    else:
                        t = perf()
                        for i, name, advance, gather, a, b, flags in plan:
                            current = name
                            flat[a:b] = outs = advance(gather(flat), t_now)
                            spent[i] += (t1 := perf()) - t
                            t = t1
                            if flags and (event := _raised(name, flags, outs)):
                                break  # the others must not read outputs beyond the component's end
                    t_next = self.t0_ns + (k + 1) * dt
                    if event:
                        status = event.partition(".")[2]
                        break
                    row = tuple(flat)
                    if by_dict:
                        values = dict(zip(keys, row))
                    for fn, oname, rows in deliveries:
                        current = oname
                        t = perf()
                        fn(k + 1, t_next, row if rows else values)
                        timings[oname] += perf() - t
                    k_done = k + 1
                    t_done = t_next
                    if stop.requested:
                        status = INTERRUPTED
                        break
                if stop.requested and not event:
                    status = INTERRUPTED
            finally:  # from here on another signal waits: the observers are finalised whole
                stop.forcible = False
        except KeyboardInterrupt as exc:  # a second stop signal (forced), or a foreign Ctrl-C
            status = INTERRUPTED
            forced = getattr(exc, "forced", False)
        except RunError as exc:
            status, error, cause = FAILED, exc, exc
        except StepError as exc:
            status, cause = FAILED, exc
            error = RunError(exc.component, exc.t_ns, exc.reason, k_now)
        except Exception as exc:  # noqa: BLE001 — any failure of a handle or observer stops the run cleanly
            status, cause = FAILED, exc
            error = RunError(current, t_now, f"{type(exc).__name__}: {exc}", k_now)

        wall = perf() - wall0
        for name, secs in zip(self.order, spent):
            timings[name] += secs
        timings["total"] = wall
        run_status = RunStatus(
            status,
            k_done,
            t_done,
            wall,
            error,
            timings,
            signal=(stop.name or "SIGINT") if status == INTERRUPTED else None,
            forced=forced,
            event=event,
            event_t_ns=self.t0_ns + (k_done + 1) * self.dt_ns if event else None,
        )
        late: list[str] = []
        with STOP.ignored():  # another stop signal must not cut the recording short
            for obs, oname in started:
                try:
                    obs.on_end(run_status)
                except Exception as exc:  # noqa: BLE001 — finalise the others first, then report
                    late.append(f"{oname}.on_end: {type(exc).__name__}: {exc}")
            late.extend(self.close())
        guard.close()
        if error is not None:
            for note in late:
                error.add_note(note)
            raise error from (cause if cause is not error else None)
        if late:
            raise RunError("finalisation", t_done, "; ".join(late), k_done)
        return run_status

    def close(self) -> list[str]:
        """Terminate every handle (FMU instances freed, node processes ended); the problems met.

        :meth:`run` does it at its end; call it for handles that will never run.
        """
        late: list[str] = []
        for name in self.order:
            try:
                self.handles[name].terminate()
            except Exception as exc:  # noqa: BLE001 — terminate the others first, then report
                late.append(f"{name}.terminate: {type(exc).__name__}: {exc}")
        return late


def end_flags(classes: Mapping[str, type[Component]]) -> dict[str, tuple[str, ...]]:
    """``name → END_FLAGS`` of the classes that declare any; each must be a boolean output."""
    flags: dict[str, tuple[str, ...]] = {}
    problems = []
    for name, cls in classes.items():
        declared = tuple(getattr(cls, "END_FLAGS", ()))
        outs = cls.output_signals()
        for f in declared:
            if f not in outs or outs[f].kind.value != "boolean":
                problems.append(f"{name}.END_FLAGS: '{f}' is not a boolean output of {cls.__name__}")
        if declared:
            flags[name] = declared
    if problems:
        raise ConfigurationError("cannot build the orchestrator:\n" + "\n".join(f"  - {p}" for p in problems))
    return flags


def _raised(name: str, flags: tuple[tuple[str, int], ...], outputs: Sequence[Any]) -> str | None:
    """``"name.flag"`` of the first end flag that is set in ``outputs`` (flag, position in the tuple), else None."""
    for f, j in flags:
        if outputs[j]:
            return f"{name}.{f}"
    return None


@dataclass(frozen=True)
class _Wire:
    """How the master reaches one component in a run (:meth:`Orchestrator._wiring`).

    The outputs of every component are kept in one flat list, in :attr:`Orchestrator.order` and
    declared order; this component's are ``flat[span[0]:span[1]]``, named ``out_names``.
    ``gather(flat)`` picks its inputs in declared order (integer outputs that feed real inputs
    converted to float); ``setter(values)`` sets them (None: no inputs); ``read()`` returns the
    outputs as a tuple in declared order; ``advance(values, t_ns)`` does the three (set, step over
    ``[t, t + dt]``, read) in one call, the handle's own ``stepper`` when ``stepped`` (in-process);
    ``flags`` are the end flags with their positions in that tuple.
    """

    name: str
    handle: ComponentHandle
    out_names: tuple[str, ...]
    setter: Callable[[Sequence[Any]], None] | None
    gather: Callable[[Sequence[Any]], Sequence[Any]]
    read: Callable[[], tuple]
    advance: Callable[[Sequence[Any], int], tuple]
    stepped: bool
    span: tuple[int, int]
    flags: tuple[tuple[str, int], ...]


def _gatherer(positions: tuple[int, ...], to_float: tuple[int, ...]) -> Callable[[Sequence[Any]], Sequence[Any]]:
    """``flat → the values at positions`` (a tuple), those at ``to_float`` converted to float."""
    pick = tuple_getter(positions)
    if not to_float:
        return pick

    def gather(flat: Sequence[Any]) -> list[Any]:
        values = list(pick(flat))
        for p in to_float:
            values[p] = float(values[p])
        return values

    return gather


def _row_hook(observer: Any) -> Callable[[int, int, tuple], None] | None:
    """The observer's ``on_row``, unless ``on_step`` is defined below it (a subclass that overrides
    ``on_step`` of a recorder, say, gets ``on_step``), or the observer has none."""
    on_row = getattr(observer, "on_row", None)
    if not callable(on_row) or "on_step" in getattr(observer, "__dict__", {}):
        return None
    for klass in type(observer).__mro__:
        if "on_row" in klass.__dict__:
            return on_row
        if "on_step" in klass.__dict__:
            return None
    return on_row


def _dict_setter(set_inputs: Callable[[Mapping[str, Any]], None], names: tuple[str, ...]):
    """``values → set_inputs({name: value})``: a handle without the in-process fast path."""
    return lambda values: set_inputs(dict(zip(names, values)))


def _dict_reader(get_outputs: Callable[[], Mapping[str, Any]], getter: Callable[[Mapping[str, Any]], tuple]):
    """``() → the declared outputs of get_outputs() as a tuple``: a handle without the fast path."""
    return lambda: getter(get_outputs())


def step_times(t0_ns: int, dt_ns: int, n_steps: int) -> list[int]:
    """The sample times ``[t0, t0+dt, …, t0+n·dt]`` exactly as the orchestrator uses them."""
    return [t0_ns + k * dt_ns for k in range(n_steps + 1)]

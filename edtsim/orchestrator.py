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
    also when the run fails or is interrupted, so that recordings are finalised.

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
from collections.abc import Iterable, Mapping, Sequence
from typing import TYPE_CHECKING, Any

from components.contract import Component, StepError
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

    # --- helpers ----------------------------------------------------------------------

    def _inputs(self, name: str, latest: Mapping[str, Mapping[str, Any]]) -> dict[str, Any]:
        return {inp: latest[src][out] for inp, src, out in self._routes[name]}

    def _values(self, latest: Mapping[str, Mapping[str, Any]]) -> dict[str, Any]:
        values: dict[str, Any] = {}
        for name in self.order:
            outs = latest[name]
            for sig, key in self._out_keys[name]:
                values[key] = outs[sig]
        return values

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
        handles = self.handles
        order = self.order
        routes = self._routes
        ends = self._end_flags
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
                    obs.on_start(meta)
                    started.append((obs, oname))

                # ---- initialisation at t0 in dependency order ----
                latest: dict[str, dict[str, Any]] = {
                    name: {s: sig.start for s, sig in cls.output_signals().items()}
                    for name, cls in self.classes.items()
                }
                for name in order:
                    current = name
                    t = perf()
                    h = handles[name]
                    if routes[name]:
                        h.set_inputs(self._inputs(name, latest))
                    h.initialize(self.t0_ns)
                    outs = h.get_outputs()
                    timings[name] += perf() - t
                    missing = [s for s, _ in self._out_keys[name] if s not in outs]
                    if missing:
                        raise RunError(name, self.t0_ns, f"get_outputs() lacks declared outputs {missing}", 0)
                    latest[name] = outs
                values = self._values(latest)
                for obs, oname in started:
                    current = oname
                    t = perf()
                    obs.on_step(0, self.t0_ns, values)
                    timings[oname] += perf() - t

                # ---- macro steps ----
                dt = self.dt_ns
                jacobi = self.master == JACOBI
                for k in range(0 if stop.requested else self.n_steps):
                    k_now = k
                    t_now = self.t0_ns + k * dt
                    if jacobi:
                        inputs = {name: self._inputs(name, latest) for name in order}
                        new: dict[str, dict[str, Any]] = {}
                        # every handle steps first, then all outputs are collected: a remote
                        # transport (ROS 2) then runs the components of one Jacobi step in parallel
                        for name in order:
                            current = name
                            t = perf()
                            h = handles[name]
                            if inputs[name]:
                                h.set_inputs(inputs[name])
                            h.step(t_now, dt)
                            timings[name] += perf() - t
                        for name in order:
                            current = name
                            t = perf()
                            new[name] = handles[name].get_outputs()
                            timings[name] += perf() - t
                        event = next((e for name in ends if (e := _raised(name, ends[name], new[name]))), None)
                        latest = new
                    else:
                        for name in order:
                            current = name
                            t = perf()
                            h = handles[name]
                            r = routes[name]
                            if r:
                                h.set_inputs({inp: latest[src][out] for inp, src, out in r})
                            h.step(t_now, dt)
                            latest[name] = outs = h.get_outputs()
                            timings[name] += perf() - t
                            if name in ends and (event := _raised(name, ends[name], outs)):
                                break  # the others must not read outputs beyond the component's end
                    t_next = self.t0_ns + (k + 1) * dt
                    if event:
                        status = event.partition(".")[2]
                        break
                    values = self._values(latest)
                    for obs, oname in started:
                        current = oname
                        t = perf()
                        obs.on_step(k + 1, t_next, values)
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


def _raised(name: str, flags: tuple[str, ...], outputs: Mapping[str, Any]) -> str | None:
    """``"name.flag"`` of the first end flag that is set in ``outputs``, else None."""
    for f in flags:
        if outputs[f]:
            return f"{name}.{f}"
    return None


def step_times(t0_ns: int, dt_ns: int, n_steps: int) -> list[int]:
    """The sample times ``[t0, t0+dt, …, t0+n·dt]`` exactly as the orchestrator uses them."""
    return [t0_ns + k * dt_ns for k in range(n_steps + 1)]

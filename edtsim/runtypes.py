"""What a run is made of: master algorithms, run records, observers, run errors.

Shared by the orchestrator, the transports, the recorder and the runner: the run records
(:class:`RunMeta`, :class:`RunStatus`), the observer protocol, the connection record and the
run errors live here, below every module that uses them, so that none of those modules has to
import another to learn them.
"""

from __future__ import annotations

import contextlib
import signal
import threading
from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, Protocol, runtime_checkable

from components.contract import NS_PER_S, Component, EdtsimError

if TYPE_CHECKING:
    from edtsim.scenario import Scenario

#: the master algorithms (``master:`` of a scenario)
GAUSS_SEIDEL = "gauss-seidel"
JACOBI = "jacobi"
MASTERS = (GAUSS_SEIDEL, JACOBI)

COMPLETED = "completed"
FAILED = "failed"
INTERRUPTED = "interrupted"
#: the run status of a component's end event (``Component.END_FLAGS``) is the flag's name
REENTERED = "reentered"


class ConfigurationError(EdtsimError, ValueError):
    """The set of handles cannot be connected or run (missing source, bad order, …)."""


class RunError(EdtsimError, RuntimeError):
    """A run stopped on a failure: which component (or observer), when, and why."""

    def __init__(self, component: str, t_ns: int, message: str, step: int | None = None):
        self.component = component
        self.t_ns = int(t_ns)
        self.message = message
        self.step = step
        at = f"t = {self.t_ns / NS_PER_S:.3f} s" + (f" (step {step})" if step is not None else "")
        super().__init__(f"run failed in '{component}' at {at}: {message}")


@dataclass(frozen=True)
class Connection:
    """``consumer.input ← producer.output``."""

    consumer: str
    input: str
    producer: str
    output: str

    @property
    def source(self) -> str:
        return f"{self.producer}.{self.output}"

    @property
    def target(self) -> str:
        return f"{self.consumer}.{self.input}"


@dataclass(frozen=True)
class RunMeta:
    """What observers learn before the first sample."""

    t0_ns: int
    dt_ns: int
    n_steps: int
    master: str
    order: tuple[str, ...]
    classes: Mapping[str, type[Component]]
    connections: tuple[Connection, ...]
    output_keys: tuple[str, ...]
    transport: str = "inprocess"
    scenario: Scenario | None = None

    @property
    def end_ns(self) -> int:
        return self.t0_ns + self.n_steps * self.dt_ns


@dataclass(frozen=True)
class RunStatus:
    """How a run ended.

    ``steps_completed`` macro steps were completed; ``t_end_ns`` is the simulation time of
    the last sample given to the observers (``t0`` when none was completed).
    """

    status: str
    steps_completed: int
    t_end_ns: int
    wall_time_s: float
    error: RunError | None = None
    timings_s: Mapping[str, float] = field(default_factory=dict)
    #: the stop signal of an interrupted run (``"SIGTERM"``), else None
    signal: str | None = None
    #: an interrupted run whose step was cut short by a second signal (no step boundary)
    forced: bool = False
    #: the end flag that ended the run (``"orbit.reentered"``) and the time it was raised:
    #: the sample after the last delivered one (``t_end_ns + dt``), which is not delivered
    event: str | None = None
    event_t_ns: int | None = None

    @property
    def ok(self) -> bool:
        return self.status == COMPLETED

    @property
    def interrupted(self) -> bool:
        return self.status == INTERRUPTED

    @property
    def t_end_s(self) -> float:
        return self.t_end_ns / NS_PER_S

    @property
    def event_t_s(self) -> float | None:
        return None if self.event_t_ns is None else self.event_t_ns / NS_PER_S


@runtime_checkable
class ObserverProtocol(Protocol):
    def on_start(self, meta: RunMeta) -> None: ...

    def on_step(self, k: int, t_ns: int, values: Mapping[str, Any]) -> None: ...

    def on_end(self, status: RunStatus) -> None: ...


class Observer:
    """Convenience base class: every hook does nothing."""

    #: shown in timings and in errors
    name: str = "observer"

    def on_start(self, meta: RunMeta) -> None:
        """Before the first sample."""

    def on_step(self, k: int, t_ns: int, values: Mapping[str, Any]) -> None:
        """Sample ``k`` at ``t_ns``; ``values`` is a fresh dict the observer may keep."""

    def on_end(self, status: RunStatus) -> None:
        """Exactly once, whatever the outcome."""


def observer_name(obs: Any) -> str:
    return getattr(obs, "name", None) or type(obs).__name__


class CollectingObserver(Observer):
    """Keeps every sample in memory (tests, small runs): ``samples = [(k, t_ns, values)]``."""

    name = "collector"

    def __init__(self) -> None:
        self.meta: RunMeta | None = None
        self.samples: list[tuple[int, int, Mapping[str, Any]]] = []
        self.status: RunStatus | None = None

    def on_start(self, meta: RunMeta) -> None:
        self.meta = meta

    def on_step(self, k: int, t_ns: int, values: Mapping[str, Any]) -> None:
        self.samples.append((k, t_ns, values))

    def on_end(self, status: RunStatus) -> None:
        self.status = status

    def series(self, key: str) -> list[Any]:
        return [v[key] for _, _, v in self.samples]


# --------------------------------------------------------------------------------------
# Stop signals
# --------------------------------------------------------------------------------------

#: the signals that stop a run cleanly: Ctrl-C, ``kill``/``docker stop``/systemd/CI time-outs,
#: a closed terminal (the exit status is 128 + the signal number: 130, 143, 129)
STOP_SIGNALS = tuple(s for s in (getattr(signal, n, None) for n in ("SIGINT", "SIGTERM", "SIGHUP")) if s is not None)


class RunInterrupted(KeyboardInterrupt):
    """A stop signal ended the work outside a run's stepping loop, or forced the stop.

    A ``KeyboardInterrupt`` so that every ``try``/``finally`` and ``except BaseException``
    clean-up on the way (FMU instances, ROS 2 node processes, half-made run folders) runs
    exactly as for Ctrl-C.
    """

    def __init__(self, signum: int, forced: bool = False) -> None:
        self.signum = int(signum)
        self.forced = forced
        super().__init__(signal_name(signum))


def signal_name(signum: int) -> str:
    try:
        return signal.Signals(signum).name
    except ValueError:
        return f"signal {signum}"


class StopSignals:
    """SIGINT, SIGTERM and SIGHUP as one stop request (main thread; elsewhere a no-op).

    While :meth:`installed`, the first stop signal is recorded (:attr:`signum`) and

    * inside :meth:`deferred` (the orchestrator's run) only recorded: the master stops at the
      next step boundary, so that the recording ends with the last complete step;
    * outside it (scenario loading, FMU build, ROS 2 start-up, design-point solving between
      runs) raised at once as :class:`RunInterrupted`, so that the clean-up on the way runs.

    A second stop signal raises :class:`RunInterrupted` with ``forced=True`` wherever the
    program is (the forced stop) while :attr:`forcible`: the orchestrator clears it once its
    stepping is over, so that the finalisation (bounded: flush the recording, write the
    summary) is never cut short.  :meth:`ignored` holds every stop signal back meanwhile.
    One instance per process: :data:`STOP`.
    """

    def __init__(self) -> None:
        self.signum: int | None = None
        #: a second signal forces the stop (raises) rather than waiting for the first's stop
        self.forcible = True
        self._deferring = 0
        self._depth = 0
        #: the first signal arrived outside :meth:`deferred` and was raised there: if Python
        #: swallowed that exception (a signal in an at-fork hook, a ``__del__``), :meth:`deferred`
        #: raises it again instead of starting to step
        self._raised_outside = False
        self._previous: dict[int, Any] = {}

    @property
    def requested(self) -> bool:
        """A stop signal arrived while the handlers are installed (in any thread's view)."""
        return self._depth > 0 and self.signum is not None

    @property
    def name(self) -> str | None:
        return None if self.signum is None else signal_name(self.signum)

    def _handler(self, signum: int, frame: Any) -> None:
        if self.signum is not None:
            if self.forcible:
                raise RunInterrupted(signum, forced=True)
            return  # the stop is under way and bounded
        self.signum = signum
        if not self._deferring:
            self._raised_outside = True
            raise RunInterrupted(signum)

    @staticmethod
    def _main_thread() -> bool:
        return threading.current_thread() is threading.main_thread()

    @contextlib.contextmanager
    def installed(self) -> Iterator[StopSignals]:
        """Handle the stop signals for the duration (nested uses share the outer one)."""
        if self._depth or not self._main_thread():
            self._depth += 1
            try:
                yield self
            finally:
                self._depth -= 1
            return
        self.signum = None
        self.forcible = True
        self._raised_outside = False
        previous: dict[int, Any] = {}
        try:
            for s in STOP_SIGNALS:
                if signal.getsignal(s) is signal.SIG_IGN:
                    continue  # ignored when we started (nohup, a background job): it stays ignored
                previous[s] = signal.signal(s, self._handler)
        except (ValueError, OSError):  # no signal support here
            pass
        self._depth += 1
        try:
            yield self
        finally:
            self._depth -= 1
            for s, handler in previous.items():
                signal.signal(s, handler)

    @contextlib.contextmanager
    def deferred(self) -> Iterator[StopSignals]:
        """A stop signal only sets :attr:`signum`; the caller checks it at safe points."""
        if not self._main_thread():  # a worker thread: the main thread's handling stays as it is
            yield self
            return
        with self.installed():
            if self._raised_outside and not self._deferring:
                raise RunInterrupted(self.signum)  # a stop signal whose exception was lost on the way here
            self._deferring += 1
            try:
                yield self
            finally:
                self._deferring -= 1

    @contextlib.contextmanager
    def ignored(self) -> Iterator[None]:
        """Ignore every stop signal (finalising the recording must not be cut short)."""
        if not self._main_thread():
            yield
            return
        previous: dict[int, Any] = {}
        try:
            for s in STOP_SIGNALS:
                previous[s] = signal.signal(s, signal.SIG_IGN)
        except (ValueError, OSError):
            pass
        try:
            yield
        finally:
            for s, handler in previous.items():
                signal.signal(s, handler)


#: the process's stop-signal handling (``edtsim run`` installs it for the whole command)
STOP = StopSignals()

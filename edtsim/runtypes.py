"""What a run is made of: master algorithms, run records, observers, run errors.

Shared by the orchestrator, the transports, the recorder and the runner: the run records
(:class:`RunMeta`, :class:`RunStatus`), the observer protocol, the connection record and the
run errors live here, below every module that uses them, so that none of those modules has to
import another to learn them.
"""

from __future__ import annotations

from collections.abc import Mapping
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

    @property
    def ok(self) -> bool:
        return self.status == COMPLETED

    @property
    def interrupted(self) -> bool:
        return self.status == INTERRUPTED

    @property
    def t_end_s(self) -> float:
        return self.t_end_ns / NS_PER_S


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

"""Replay transport: named components are played back from a recording instead of computed.

``edtsim run SCENARIO --replay RUN.mcap --replace environment [controller …]`` runs the
co-simulation with :class:`ReplayHandle` objects for the replaced components and the handles
of the base transport (``--transport``, in-process by default) for the others.  A replay
handle follows the :class:`~edtsim.transports.base.ComponentHandle` protocol exactly: after
``initialize(t0)`` its outputs are the recorded y(t0), after ``step(t_k, dt)`` the recorded
y(t_k + dt); inputs are accepted and ignored (the recording already holds the outputs they
produced).  So a changed controller can be run against a recorded environment, and a run
that replaces a component by its own recording reproduces the original run bit for bit
(the recording stores every output as the float64 / int32 / bool the component produced).

Checks before the run starts — every problem is collected into one :class:`ReplayError`:

* the recording is readable and every replaced name is a component of the scenario;
* the log holds every declared output of each replaced component, with the message type
  of the topic map (a missing signal is named with its topic);
* the time grid: the log's macro step equals the scenario's ``dt`` (read from the
  ``edtsim`` metadata record, else from the sample spacing), the log starts at the
  scenario's t0, is sampled on ``t_k = t0 + k·dt`` without gaps, and reaches the scenario's
  end (``n_steps``); every replaced signal has the same sample times;
* the scenario ``start`` (epoch) equals the recorded one (environment outputs depend on it).

``make_handles(scenario, replay=PATH, replace=[NAMES], base="inprocess", **options)`` is the
transport entry point; the other components are built by the base transport from the
scenario with the replaced components removed, so e.g. no FMU is instantiated for them.
The run's transport is then recorded as ``replay``.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from components.contract import NS_PER_S, Component, Kind, StepError
from components.registry import component_classes
from edtsim.replay import Recording, RecordingError
from edtsim.runtypes import ConfigurationError
from edtsim.transports.registry import make_handles as make_base
from edtwire.topics import topics_for

if TYPE_CHECKING:
    from edtsim.scenario import Scenario


class ReplayError(ConfigurationError):
    """The recording cannot stand in for the named components (lists every problem)."""


def _python_values(kind: Kind, size: int, values: np.ndarray) -> list[Any]:
    if size == 3:
        return [tuple(v) for v in values.tolist()]
    if kind is Kind.BOOLEAN:
        return [bool(v) for v in values.tolist()]
    if kind is Kind.INTEGER:
        return [int(v) for v in values.tolist()]
    return [float(v) for v in values.tolist()]


class ReplayHandle:
    """A component whose outputs come from a recording, sample by sample on the grid ``t0 + k·dt``."""

    def __init__(
        self,
        name: str,
        cls: type[Component],
        columns: Mapping[str, Sequence[Any]],
        *,
        t0_ns: int,
        dt_ns: int,
        source: str = "",
    ) -> None:
        self.name = name
        self.cls = cls
        self.source = source
        self.t0_ns = int(t0_ns)
        self.dt_ns = int(dt_ns)
        self._names = tuple(cls.output_signals())
        lengths = {len(columns[s]) for s in self._names}
        if len(lengths) != 1:
            raise ReplayError(f"replay of {name}: the recorded signals have different lengths {sorted(lengths)}")
        self.n_samples = lengths.pop()
        self._rows = list(zip(*(columns[s] for s in self._names)))
        self._k: int | None = None
        self.inputs: dict[str, Any] = {}

    def _row(self, k: int, t_ns: int) -> None:
        if not 0 <= k < self.n_samples:
            end = self.t0_ns + (self.n_samples - 1) * self.dt_ns
            raise StepError(
                self.name, t_ns, f"the recording {self.source} ends at t = {end / NS_PER_S:g} s (replayed component)"
            )
        self._k = k

    def set_inputs(self, values: Mapping[str, Any]) -> None:
        self.inputs.update(values)

    def initialize(self, t0_ns: int) -> None:
        if int(t0_ns) != self.t0_ns:
            raise StepError(self.name, t0_ns, f"the recording starts at t0 = {self.t0_ns} ns, not {t0_ns} ns")
        self._row(0, t0_ns)

    def step(self, t_ns: int, dt_ns: int) -> None:
        if int(dt_ns) != self.dt_ns:
            raise StepError(self.name, t_ns, f"dt = {dt_ns} ns, but the recording is sampled every {self.dt_ns} ns")
        k, rem = divmod(int(t_ns) - self.t0_ns, self.dt_ns)
        if rem:
            raise StepError(self.name, t_ns, f"t = {t_ns} ns is not on the recorded grid t0 + k·{self.dt_ns} ns")
        self._row(k + 1, t_ns)

    def get_outputs(self) -> dict[str, Any]:
        if self._k is None:
            raise StepError(self.name, self.t0_ns, "get_outputs() before initialize()")
        return dict(zip(self._names, self._rows[self._k]))

    def get_state(self) -> int | None:
        return self._k

    def set_state(self, state: int | None) -> None:
        if state is not None and not (isinstance(state, int) and 0 <= state < self.n_samples):
            raise StepError(self.name, self.t0_ns, f"not a replay state of {self.name}: {state!r}")
        self._k = state

    def terminate(self) -> None:
        """Nothing to release (the recording was read up front)."""

    def __repr__(self) -> str:
        return f"ReplayHandle({self.name}, {self.source}, {self.n_samples} samples)"


def load_replay(
    path: str | Path,
    replace: Iterable[str],
    scenario: Scenario,
    classes: Mapping[str, type[Component]] | None = None,
    *,
    allow_partial: bool = False,
) -> dict[str, ReplayHandle]:
    """Replay handles for ``replace`` from the recording at ``path``; every check of the module docstring.

    A damaged recording is refused (naming the damage) unless ``allow_partial``: then its
    usable part is replayed (:mod:`edtsim.mcap_check`), and the time grid checks below apply to it.
    """
    if classes is None:
        classes = component_classes()
    names = list(replace)
    problems: list[str] = []
    if not names:
        problems.append("--replace names no component (give at least one of " + ", ".join(scenario.components) + ")")
    dupes = sorted({n for n in names if names.count(n) > 1})
    if dupes:
        problems.append(f"component(s) {dupes} given more than once")
    unknown = [n for n in dict.fromkeys(names) if n not in scenario.components]
    if unknown:
        problems.append(f"{unknown} not in the scenario's components {list(scenario.components)}")
    try:
        rec = Recording(path, allow_partial=allow_partial)
    except RecordingError as exc:
        raise ReplayError(f"cannot replay from {path}: {exc}") from None
    if problems:
        raise ReplayError(_message(path, problems))
    names = list(dict.fromkeys(names))

    # --- signals present, with the right type ---
    wanted: dict[str, list[tuple[str, str]]] = {}
    for name in names:
        cls = classes[name]
        wanted[name] = []
        for spec in topics_for(cls):
            info = rec.topics.get(spec.topic)
            if info is None:
                problems.append(f"the log lacks signal {spec.key} (topic {spec.topic})")
            elif info.msg_type != spec.msg_type:
                problems.append(f"{spec.topic} is recorded as {info.msg_type}, {spec.key} needs {spec.msg_type}")
            else:
                wanted[name].append((spec.signal.name, spec.topic))
    if problems:
        raise ReplayError(_message(path, problems))

    # --- time grid ---
    topics = [t for pairs in wanted.values() for _, t in pairs]
    series = rec.series(topics)
    dt = scenario.dt_ns
    t0 = 0  # the orchestrator's clock starts at 0 for scenario runs (recorder time convention)
    need = scenario.n_steps + 1
    reference = series[topics[0]].t_ns
    for t in topics[1:]:
        if not np.array_equal(series[t].t_ns, reference):
            problems.append(f"{t} is not sampled at the same times as {topics[0]}")
    log_dt = rec.dt_ns
    if log_dt is None and len(reference) > 1:
        log_dt = int(reference[1] - reference[0])
    if log_dt is not None and log_dt != dt:
        problems.append(
            f"dt differs: the log is sampled every {log_dt / NS_PER_S:g} s, the scenario steps {dt / NS_PER_S:g} s"
        )
    elif len(reference) == 0:
        problems.append("the log holds no samples of the replaced signals")
    else:
        grid = t0 + dt * np.arange(len(reference), dtype=np.int64)
        if reference[0] != t0:
            problems.append(
                f"time grid differs: the log starts at t = {reference[0] / NS_PER_S:g} s, the run at t0 = 0"
            )
        elif not np.array_equal(reference, grid):
            bad = int(np.flatnonzero(reference != grid)[0])
            problems.append(
                f"time grid differs: sample {bad} of the log is at t = {reference[bad] / NS_PER_S:g} s, "
                f"expected {grid[bad] / NS_PER_S:g} s (t0 + k·dt without gaps)"
            )
        elif len(reference) < need:
            have = (len(reference) - 1) * dt / NS_PER_S
            problems.append(
                f"time grid differs: the log ends at t = {have:g} s ({len(reference) - 1} steps), "
                f"the run needs {scenario.end_s:g} s ({scenario.n_steps} steps)"
            )
    start = rec.edtsim.get("start")
    if start is not None and start != scenario.start:
        problems.append(f"start differs: the log was recorded from {start}, the scenario starts {scenario.start}")
    if problems:
        raise ReplayError(_message(path, problems))

    handles: dict[str, ReplayHandle] = {}
    for name in names:
        cls = classes[name]
        outs = cls.output_signals()
        columns = {
            sig: _python_values(outs[sig].kind, outs[sig].size, series[topic].values[:need])
            for sig, topic in wanted[name]
        }
        handles[name] = ReplayHandle(name, cls, columns, t0_ns=t0, dt_ns=dt, source=str(path))
    return handles


def _message(path: str | Path, problems: Sequence[str]) -> str:
    return f"cannot replay from {path}:\n" + "\n".join(f"  - {p}" for p in problems)


def make_handles(
    scenario: Scenario,
    classes: Mapping[str, type[Component]] | None = None,
    *,
    replay: str | Path | None = None,
    replace: Iterable[str] | str | None = None,
    base: str = "inprocess",
    allow_partial: bool = False,
    **options: Any,
) -> dict[str, Any]:
    """Handles of ``scenario``: replay handles for ``replace`` (from ``replay``), ``base`` transport for the rest.

    Returned in the scenario's (dependency) order.  ``options`` go to the base transport;
    ``allow_partial`` replays the usable part of a damaged recording (:func:`load_replay`).
    """
    if replay is None:
        raise ReplayError(
            "the replay transport needs a recording: edtsim run SCENARIO --replay RUN.mcap --replace NAME"
        )
    if base == "replay":
        raise ReplayError("the base transport of a replay cannot be 'replay'")
    names = [replace] if isinstance(replace, str) else list(replace or ())
    replayed = load_replay(replay, names, scenario, classes, allow_partial=allow_partial)
    rest = dataclasses.replace(scenario, params=tuple((n, p) for n, p in scenario.params if n not in replayed))
    others: dict[str, Any] = {}
    if rest.params:
        if classes is not None:
            options["classes"] = classes
        others = make_base(base, rest, **options)
    return {name: replayed[name] if name in replayed else others[name] for name in scenario.components}

"""Run one scenario end to end: handles → orchestrator → observers → files.

:func:`run_scenario` is what ``edtsim run`` calls; sweeps and notebooks can call it too.
It writes into ``out_dir``:

* ``scenario.yaml`` — the canonical scenario (every parameter, SI), before the run;
* ``run.mcap`` — the recording (unless ``record`` is false), see :mod:`edtsim.recorder`;
* ``summary.json`` — :class:`edtsim.analysis.SummaryAccumulator`'s summary plus
  ``scenario`` (canonical echo), ``software.version`` and ``run`` (status,
  ``interrupted_at_s``, transport, master, wall time, …), also after a failure or Ctrl-C.
"""

from __future__ import annotations

import datetime as _dt
import json
import math
import sys
import time
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from components.contract import NS_PER_S
from edtsim import __version__
from edtsim.analysis import SummaryAccumulator
from edtsim.orchestrator import Orchestrator
from edtsim.recorder import TIME_CONVENTION, McapRecorder, summary_metadata
from edtsim.runtypes import INTERRUPTED, Observer, RunError, RunMeta, RunStatus
from edtsim.scenario import Scenario
from edtsim.transports.registry import DEFAULT_TRANSPORT

SUMMARY_FILE = "summary.json"
MCAP_FILE = "run.mcap"
SCENARIO_FILE = "scenario.yaml"


class SummaryObserver(Observer):
    """Feeds every sample to :class:`edtsim.analysis.SummaryAccumulator`."""

    name = "summary"

    def __init__(self, scenario: Scenario, factory: Callable[..., Any] | None = None) -> None:
        self.scenario = scenario
        self.factory = factory
        self.accumulator = None
        self.status: RunStatus | None = None

    def on_start(self, meta: RunMeta) -> None:
        factory = self.factory or SummaryAccumulator
        params = self.scenario.analysis_params()
        self.accumulator = factory(params, meta.dt_ns / NS_PER_S, meta.t0_ns / NS_PER_S, signals=meta.output_keys)
        self._add = self.accumulator.add

    def on_step(self, k: int, t_ns: int, values: Mapping[str, Any]) -> None:
        self._add(t_ns / NS_PER_S, values)

    def on_end(self, status: RunStatus) -> None:
        self.status = status

    def summary(self) -> dict[str, Any]:
        return dict(self.accumulator.summary()) if self.accumulator is not None else {}


class ProgressObserver(Observer):
    """tqdm progress bar on stderr: steps, simulated time and real-time factor."""

    name = "progress"

    def __init__(self, every: int = 50, file=None) -> None:
        self.every = max(1, int(every))
        self.file = file

    def on_start(self, meta: RunMeta) -> None:
        from tqdm import tqdm  # lazy: only with a progress bar

        self._clock = time.perf_counter
        self._t0 = self._clock()
        self._meta = meta
        self._last = 0
        self.bar = tqdm(total=meta.n_steps, unit="step", file=self.file or sys.stderr, dynamic_ncols=True, leave=True)

    def on_step(self, k: int, t_ns: int, values: Mapping[str, Any]) -> None:
        if k - self._last >= self.every or k == self._meta.n_steps:
            sim = (t_ns - self._meta.t0_ns) / NS_PER_S
            wall = max(self._clock() - self._t0, 1e-9)
            self.bar.set_postfix_str(f"t={format_duration(sim)}, {sim / wall:,.0f}× real time", refresh=False)
            self.bar.update(k - self._last)
            self._last = k

    def on_end(self, status: RunStatus) -> None:
        self.bar.close()


def format_duration(seconds: float) -> str:
    if seconds < 120:
        return f"{seconds:.0f} s"
    if seconds < 7200:
        return f"{seconds / 60:.1f} min"
    if seconds < 2 * 86400:
        return f"{seconds / 3600:.2f} h"
    return f"{seconds / 86400:.2f} d"


@dataclass
class RunResult:
    """What a run produced."""

    summary: dict[str, Any]
    status: RunStatus
    out_dir: Path | None

    @property
    def interrupted(self) -> bool:
        return self.status.interrupted


def default_out_dir(scenario: Scenario, root: str | Path = "runs") -> Path:
    """``runs/<scenario-name>-<UTC timestamp>/`` (a numeric suffix if it exists already)."""
    stamp = _dt.datetime.now(_dt.UTC).strftime("%Y%m%dT%H%M%SZ")
    base = Path(root) / f"{scenario.name}-{stamp}"
    path, n = base, 1
    while path.exists():
        path = Path(f"{base}-{n}")
        n += 1
    return path


def jsonable(value: Any) -> Any:
    """JSON-safe copy: tuples → lists, numpy scalars → Python, non-finite floats → null."""
    if isinstance(value, Mapping):
        return {str(k): jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [jsonable(v) for v in value]
    if isinstance(value, bool) or value is None or isinstance(value, str):
        return value
    if isinstance(value, int):
        return int(value)
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    item = getattr(value, "item", None)  # numpy scalars and 0-d arrays
    if callable(item):
        return jsonable(item())
    tolist = getattr(value, "tolist", None)
    if callable(tolist):
        return jsonable(tolist())
    return str(value)


def build_summary(
    scenario: Scenario,
    analysis: Mapping[str, Any],
    status: RunStatus,
    *,
    transport: str,
    master: str,
    recorded: bool,
    external: Mapping[str, Mapping[str, Any]] | None = None,
) -> dict[str, Any]:
    """The ``summary.json`` document; ``external`` as :func:`external_components` returns it."""
    out = jsonable(dict(analysis))
    sim_s = status.t_end_s
    run: dict[str, Any] = {
        "status": status.status,
        "interrupted_at_s": sim_s if status.status == INTERRUPTED else None,
        "transport": transport,
        "master": master,
        "wall_time_s": status.wall_time_s,
        "steps_completed": status.steps_completed,
        "steps_planned": scenario.n_steps,
        "simulated_s": sim_s,
        "real_time_factor": sim_s / status.wall_time_s if status.wall_time_s > 0 else None,
        "dt_s": scenario.dt_s,
        "start": scenario.start,
        "mcap": MCAP_FILE if recorded else None,
        "time_convention": TIME_CONVENTION if recorded else None,
        "error": None,
        "timings_s": jsonable(dict(status.timings_s)),
    }
    if status.error is not None:
        run["error"] = {
            "component": status.error.component,
            "t_s": status.error.t_ns / NS_PER_S,
            "step": status.error.step,
            "message": status.error.message,
        }
    out["scenario"] = scenario.canonical()
    out["scenario_digest"] = scenario.digest()
    out["software"] = {"name": "edtsim", "version": __version__}
    analysis_run = out.get("run") if isinstance(out.get("run"), dict) else {}
    out["run"] = {**analysis_run, **run}
    if external:  # hardware in the loop: say which components the run did not compute itself
        out["run"]["external_components"] = sorted(external)
        out["run"]["external_nodes"] = {n: e.get("node") for n, e in sorted(external.items())}
        if "controller" in external and "strategy" in out:
            declared = external["controller"].get("declared", {}).get("strategy")
            out["strategy"] = str(declared) if declared is not None else "external"
    return out


def external_components(handles: Mapping[str, Any]) -> dict[str, dict[str, Any]]:
    """``name → {"node", "declared"}`` of the handles served by external nodes (``handle.external``)."""
    return {
        n: {"node": getattr(h, "node_name", n), "declared": dict(getattr(h, "declared", {}) or {})}
        for n, h in handles.items()
        if getattr(h, "external", False)
    }


def write_summary(out_dir: str | Path, summary: Mapping[str, Any]) -> Path:
    """Write ``out_dir/summary.json`` (indented JSON, key order kept); returns its path."""
    path = Path(out_dir) / SUMMARY_FILE
    path.write_text(json.dumps(summary, indent=2, sort_keys=False) + "\n", encoding="utf-8")
    return path


def run_scenario(
    scenario: Scenario,
    out_dir: str | Path | None = None,
    *,
    transport: str = DEFAULT_TRANSPORT,
    master: str | None = None,
    record: bool | None = None,
    progress: bool = False,
    observers: Iterable[Any] = (),
    transport_options: Mapping[str, Any] | None = None,
    accumulator: Callable[..., Any] | None = None,
) -> RunResult:
    """Run ``scenario``; write the run files into ``out_dir`` (none written if it is None).

    ``master`` and ``record`` default to the scenario's.  Raises
    :class:`~edtsim.runtypes.RunError` after writing ``summary.json`` (status
    ``failed``) when a component fails; returns normally when interrupted (Ctrl-C), with
    ``result.status.status == "interrupted"``.  ``accumulator`` replaces
    ``SummaryAccumulator`` (same constructor and ``add``/``summary`` methods).
    """
    master = master or scenario.master
    record = scenario.record if record is None else bool(record)
    out = Path(out_dir) if out_dir is not None else None
    if out is not None:
        out.mkdir(parents=True, exist_ok=True)
        (out / SCENARIO_FILE).write_text(scenario.to_yaml(), encoding="utf-8")
    recorded = record and out is not None

    summary_obs = SummaryObserver(scenario, accumulator)
    final: dict[str, Any] = {}
    handles: dict[str, Any] = {}

    def finalise(status: RunStatus) -> dict[str, Any]:
        if not final:
            final.update(
                build_summary(
                    scenario,
                    summary_obs.summary(),
                    status,
                    transport=transport,
                    master=master,
                    recorded=recorded,
                    external=external_components(handles),
                )
            )
        return final

    chain: list[Any] = [summary_obs]
    if recorded:
        chain.append(McapRecorder(out / MCAP_FILE, end_metadata=lambda st: summary_metadata(finalise(st))))
    chain.extend(observers)
    if progress:
        chain.append(ProgressObserver())

    orchestrator = Orchestrator.from_scenario(
        scenario, transport=transport, observers=chain, master=master, **dict(transport_options or {})
    )
    handles.update(orchestrator.handles)
    error: RunError | None = None
    try:
        status = orchestrator.run()
    except RunError as exc:
        error = exc
        status = summary_obs.status
        if status is None:  # failed before the observers started
            raise
    summary = finalise(status)
    if out is not None:
        write_summary(out, summary)
    if error is not None:
        raise error
    return RunResult(summary, status, out)

"""Run one scenario end to end: handles → orchestrator → observers → files.

:func:`run_scenario` is what ``edtsim run`` calls; sweeps and notebooks can call it too.
It writes into ``out_dir``:

* ``scenario.yaml`` — the canonical scenario (every parameter, SI), before the run;
* ``run.mcap`` — the recording (unless ``record`` is false), see :mod:`edtsim.recorder`;
* ``summary.json`` — :class:`edtsim.analysis.SummaryAccumulator`'s summary plus
  ``scenario`` (canonical echo), ``software.version`` and ``run`` (status,
  ``interrupted_at_s``, ``signal``, ``event``, transport, master, wall time, …), also after
  a failure, a stop signal or an end event (re-entry).

The output folder (:class:`RunFolder`) is checked before anything runs (a file, below a file,
read-only, a name too long, or already holding files: one clear error, nothing created) and
created only once the run can start; a run refused before it starts leaves no folder behind.
Files are written under temporary names and renamed into place: the recording is streamed to
``.partial/run.mcap`` and becomes ``run.mcap`` once finalised (``run.mcap.incomplete`` when it
could not be, e.g. on a full disk), ``summary.json`` and ``scenario.yaml`` are replaced in one
rename.  A folder that already holds files is refused unless ``overwrite``; then the earlier
run's folder is replaced as a whole (renamed aside and removed before the new run starts), so
a folder never mixes two runs.
"""

from __future__ import annotations

import contextlib
import datetime as _dt
import errno
import json
import math
import os
import shutil
import sys
import time
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from components.contract import NS_PER_S, EdtsimError
from edtsim import __version__, gridcache
from edtsim.analysis import SummaryAccumulator
from edtsim.memory import trim_heap
from edtsim.orchestrator import Orchestrator
from edtsim.recorder import TIME_CONVENTION, McapRecorder, summary_metadata
from edtsim.runtypes import INTERRUPTED, STOP, Observer, RunError, RunMeta, RunStatus
from edtsim.scenario import Scenario
from edtsim.transports.registry import DEFAULT_TRANSPORT

gridcache.install()  # the environment's day grids persist between runs (edtsim/gridcache.py)

SUMMARY_FILE = "summary.json"
MCAP_FILE = "run.mcap"
SCENARIO_FILE = "scenario.yaml"
#: where the recording is streamed until it is finalised (then renamed to ``run.mcap``)
PARTIAL_DIR = ".partial"
#: a recording that could not be finalised (full disk): the complete chunks written before
INCOMPLETE_MCAP = "run.mcap.incomplete"
#: the files of a run folder (``metadata.yaml``: ``edtsim run --bag``)
RUN_FILES = (SCENARIO_FILE, MCAP_FILE, SUMMARY_FILE, "metadata.yaml", INCOMPLETE_MCAP, PARTIAL_DIR)
_MCAP_MAGIC = b"\x89MCAP0\r\n"
_DAY_NS = 86_400 * NS_PER_S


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
        add_row = getattr(self.accumulator, "add_row", None)  # a replacement accumulator may have only add
        keys = meta.output_keys
        self._add_row = add_row if callable(add_row) else (lambda t_s, row: self._add(t_s, dict(zip(keys, row))))

    def on_step(self, k: int, t_ns: int, values: Mapping[str, Any]) -> None:
        self._add(t_ns / NS_PER_S, values)

    def on_row(self, k: int, t_ns: int, row: tuple) -> None:
        """:meth:`on_step` with the values in the order of ``meta.output_keys`` (the orchestrator's fast path)."""
        self._add_row(t_ns / NS_PER_S, row)

    def on_end(self, status: RunStatus) -> None:
        self.status = status

    def summary(self) -> dict[str, Any]:
        return dict(self.accumulator.summary()) if self.accumulator is not None else {}


class HeapTrimObserver(Observer):
    """Once per simulated day, hands the memory freed during that day back to the system
    (:func:`edtsim.memory.trim_heap`), so that a long run's RSS stays flat; it reads no value."""

    name = "heap-trim"

    def on_start(self, meta: RunMeta) -> None:
        self._next_trim_ns = meta.t0_ns + _DAY_NS

    def on_row(self, k: int, t_ns: int, row: tuple) -> None:
        if t_ns >= self._next_trim_ns:
            while self._next_trim_ns <= t_ns:
                self._next_trim_ns += _DAY_NS
            trim_heap()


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

    def on_row(self, k: int, t_ns: int, row: tuple) -> None:
        self.on_step(k, t_ns, row)  # the values are not shown: no dict needed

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
    foreign_fmus: Mapping[str, Any] | None = None,
    external: Mapping[str, Mapping[str, Any]] | None = None,
) -> dict[str, Any]:
    """The ``summary.json`` document; ``external`` as :func:`external_components` returns it.

    ``foreign_fmus`` (``edtsim run --fmu NAME=PATH``): ``run.foreign_fmus`` names the components
    that ran as FMUs made elsewhere, and their files; their scenario sections were applied only
    where the FMU has the parameter."""
    out = jsonable(dict(analysis))
    sim_s = status.t_end_s
    run: dict[str, Any] = {
        "status": status.status,
        "interrupted_at_s": sim_s if status.status == INTERRUPTED else None,
        "signal": status.signal,
        "forced_stop": status.forced,
        "event": status.event,
        "event_at_s": status.event_t_s,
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
    if foreign_fmus:
        run["foreign_fmus"] = {name: str(path) for name, path in foreign_fmus.items()}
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
    """Write ``out_dir/summary.json`` (indented JSON, key order kept) in one rename; its path."""
    return write_atomic(Path(out_dir) / SUMMARY_FILE, json.dumps(summary, indent=2, sort_keys=False) + "\n")


#: space kept for summary.json from the start of a run, so that it is written on a full disk too
SUMMARY_RESERVE_BYTES = 256 * 1024


def write_atomic(path: Path, text: str) -> Path:
    """Write ``text`` to ``path`` through a temporary name: the old file or the new one, never half.

    A temporary file made beforehand (:meth:`RunFolder.create` reserves one for
    ``summary.json``) is written in place, in the space it already holds.
    """
    tmp = path.with_name(f".{path.name}.tmp")
    data = text.encode("utf-8")
    try:
        with open(tmp, "r+b" if tmp.is_file() else "wb") as f:
            f.write(data)
            f.truncate(len(data))
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    return path


class OutputPathError(EdtsimError, ValueError):
    """The output folder cannot hold the run (a file, read-only, a name too long, not empty…)."""


def _os_problem(exc: OSError) -> str:
    if exc.errno == errno.ENOSPC:
        return "the disk is full (no space left on the device)"
    if exc.errno == errno.EROFS:
        return "the file system is read-only"
    return exc.strerror or str(exc)


class RunFolder:
    """The output folder of one run (see the module docstring).

    :meth:`check` has no side effects and raises :class:`OutputPathError` naming the problem;
    :meth:`create` makes (or, with ``overwrite``, replaces) the folder; :meth:`discard` removes
    what :meth:`create` made when the run is refused before it starts; :meth:`place_recording`
    renames the finalised recording into place.
    """

    def __init__(self, path: str | Path, overwrite: bool = False) -> None:
        self.path = Path(path)
        self.overwrite = bool(overwrite)
        self._made: list[Path] = []

    @property
    def partial_mcap(self) -> Path:
        return self.path / PARTIAL_DIR / MCAP_FILE

    def _fail(self, problem: str) -> OutputPathError:
        return OutputPathError(f"output folder {self.path}: {problem}")

    def check(self) -> None:
        """Every problem that can be seen before writing, as one :class:`OutputPathError`."""
        full = Path(os.path.abspath(self.path))
        ancestor = full
        while not os.path.lexists(ancestor) and ancestor != ancestor.parent:
            ancestor = ancestor.parent
        if not ancestor.is_dir():
            if ancestor == full:
                raise self._fail("it is a file, not a folder")
            raise self._fail(f"{ancestor} is a file, so no folder can be made below it")
        name_max = _pathconf(ancestor, "PC_NAME_MAX", 255)
        path_max = _pathconf(ancestor, "PC_PATH_MAX", 4096)
        for part in full.parts:
            if len(os.fsencode(part)) > name_max:
                raise self._fail(
                    f"the name '{part[:40]}…' is {len(os.fsencode(part))} bytes long; "
                    f"this file system allows {name_max}"
                )
        if len(os.fsencode(str(full / PARTIAL_DIR / INCOMPLETE_MCAP))) >= path_max:
            raise self._fail(f"the path is too long for this file system (at most {path_max} bytes)")
        if ancestor == full:
            try:
                entries = sorted(os.listdir(full))
            except OSError as exc:
                raise self._fail(f"cannot read it: {_os_problem(exc)}") from None
            if entries and not self.overwrite:
                shown = ", ".join(entries[:5]) + (", …" if len(entries) > 5 else "")
                raise self._fail(
                    f"it already holds files ({shown}); choose another --out, or --overwrite to replace "
                    "the earlier run in it"
                )
            if entries and not set(entries) & set(RUN_FILES):
                raise self._fail(
                    "--overwrite replaces an earlier run folder, and this one holds no run "
                    f"({', '.join(RUN_FILES[:3])}); choose another --out"
                )
        if not os.access(ancestor, os.W_OK | os.X_OK):
            why = "the file system is read-only" if _read_only(ancestor) else "no permission to write"
            raise self._fail(f"cannot write in {ancestor}: {why}")

    def create(self) -> None:
        """Make the folder (and missing parents), or replace a non-empty one (``overwrite``)."""
        self.check()
        try:
            if self.path.is_dir():
                if any(self.path.iterdir()):
                    self._clear()
            else:
                missing = []
                p = self.path
                while not p.exists():
                    missing.append(p)
                    p = p.parent
                for d in reversed(missing):
                    d.mkdir()
                    self._made.append(d)
        except OSError as exc:
            raise self._fail(f"cannot create it: {_os_problem(exc)}") from None
        self._reserve()

    def _reserve(self) -> None:
        """Keep the space of summary.json (``SUMMARY_RESERVE_BYTES``) before the recording fills the disk."""
        try:
            with open(self.path / f".{SUMMARY_FILE}.tmp", "wb") as f:
                f.write(bytes(SUMMARY_RESERVE_BYTES))  # written, not sparse: the blocks are ours
        except OSError as exc:
            raise self._fail(f"cannot write in it: {_os_problem(exc)}") from None

    def _clear(self) -> None:
        """The earlier run goes at once: renamed aside in one step, then removed."""
        full = Path(os.path.abspath(self.path))
        aside = full.with_name(f".{full.name}.replaced-{os.getpid()}")
        try:
            if full == Path.cwd() or full in Path.cwd().parents:
                raise OSError(errno.EBUSY, "the working directory is inside it")
            os.rename(full, aside)
        except OSError:  # the working directory, a mount point, or the parent is not writable: in place
            for entry in self.path.iterdir():
                shutil.rmtree(entry) if entry.is_dir() and not entry.is_symlink() else entry.unlink()
            return
        self.path.mkdir()
        shutil.rmtree(aside, ignore_errors=True)

    def write(self, name: str, text: str) -> Path:
        try:
            return write_atomic(self.path / name, text)
        except OSError as exc:
            raise self._fail(f"cannot write {name}: {_os_problem(exc)}") from None

    def discard(self) -> None:
        """Remove what :meth:`create` made (and the files written since): no folder left behind."""
        for name in (SCENARIO_FILE, f".{SUMMARY_FILE}.tmp", f"{PARTIAL_DIR}/{MCAP_FILE}", PARTIAL_DIR):
            target = self.path / name
            with contextlib.suppress(OSError):
                target.rmdir() if target.is_dir() else target.unlink(missing_ok=True)
        for d in reversed(self._made):
            with contextlib.suppress(OSError):
                d.rmdir()

    def place_recording(self) -> str | None:
        """``.partial/run.mcap`` → ``run.mcap`` if finalised, else ``run.mcap.incomplete``; the name."""
        src = self.partial_mcap
        if not src.is_file():
            return None
        name = MCAP_FILE if _finalised(src) else INCOMPLETE_MCAP
        os.replace(src, self.path / name)
        with contextlib.suppress(OSError):
            src.parent.rmdir()
        return name


def _pathconf(path: Path, name: str, default: int) -> int:
    try:
        return int(os.pathconf(path, name))
    except (OSError, ValueError, AttributeError):
        return default


def _read_only(path: Path) -> bool:
    try:
        return bool(os.statvfs(path).f_flag & os.ST_RDONLY)
    except (OSError, AttributeError):
        return False


def _finalised(path: Path) -> bool:
    """The file ends with the MCAP magic: the writer finished (summary section and footer)."""
    try:
        with open(path, "rb") as f:
            f.seek(0, os.SEEK_END)
            if f.tell() < 2 * len(_MCAP_MAGIC):
                return False
            f.seek(-len(_MCAP_MAGIC), os.SEEK_END)
            return f.read() == _MCAP_MAGIC
    except OSError:
        return False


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
    overwrite: bool = False,
) -> RunResult:
    """Run ``scenario``; write the run files into ``out_dir`` (none written if it is None).

    ``master`` and ``record`` default to the scenario's.  Raises
    :class:`~edtsim.runtypes.RunError` after writing ``summary.json`` (status
    ``failed``) when a component fails; returns normally when interrupted (a stop signal),
    with ``result.status.status == "interrupted"``, and when a component ended the run
    (``"reentered"``).  ``accumulator`` replaces ``SummaryAccumulator`` (same constructor and
    ``add``/``summary`` methods).  ``out_dir`` must not hold files unless ``overwrite``
    (:class:`RunFolder`; :class:`OutputPathError` otherwise, before anything runs).
    """
    master = master or scenario.master
    record = scenario.record if record is None else bool(record)
    folder = RunFolder(out_dir, overwrite) if out_dir is not None else None
    if folder is not None:
        folder.check()
    out = folder.path if folder is not None else None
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
                    foreign_fmus=(transport_options or {}).get("foreign_fmus"),
                    external=external_components(handles),
                )
            )
        return final

    chain: list[Any] = [summary_obs, HeapTrimObserver()]
    if recorded:
        chain.append(McapRecorder(folder.partial_mcap, end_metadata=lambda st: summary_metadata(finalise(st))))
    chain.extend(observers)
    if progress:
        chain.append(ProgressObserver())

    orchestrator = Orchestrator.from_scenario(
        scenario, transport=transport, observers=chain, master=master, **dict(transport_options or {})
    )
    handles.update(orchestrator.handles)
    # from here a stop signal only asks the run to stop (it then ends at t0 at the latest), so
    # that the folder is never left half made and the run files are always written
    with STOP.deferred():
        try:
            if folder is not None:
                folder.create()
                folder.write(SCENARIO_FILE, scenario.to_yaml())
        except BaseException:  # refused before the run: release the handles, leave nothing behind
            orchestrator.close()
            if folder is not None:
                folder.discard()
            raise
        error: RunError | None = None
        try:
            status = orchestrator.run()
        except RunError as exc:
            error = exc
            status = summary_obs.status
            if status is None:  # failed before the observers started
                if folder is not None:
                    folder.discard()
                raise
        with STOP.ignored():  # the run files are written whole
            summary = finalise(status)
            if folder is not None:
                _write_run_files(folder, summary, status, error)
    if error is not None:
        raise error
    return RunResult(summary, status, out)


def _write_run_files(folder: RunFolder, summary: dict[str, Any], status: RunStatus, error: RunError | None) -> None:
    """The recording renamed into place and ``summary.json``; a failure to write is a :class:`RunError`
    (added as a note to the run's own error when there is one: the cause comes first)."""
    notes: list[str] = []
    cause = error.__cause__ if error is not None else None
    if isinstance(cause, OSError) and cause.errno == errno.ENOSPC:
        notes.append(
            f"the disk is full: the run stopped at t = {status.t_end_s:g} s after {status.steps_completed} steps"
        )
    try:
        placed = folder.place_recording()
    except OSError as exc:
        placed = f"{PARTIAL_DIR}/{MCAP_FILE}"
        notes.append(f"the recording stays in {folder.partial_mcap}: {_os_problem(exc)}")
    if placed is not None and isinstance(summary.get("run"), dict):
        summary["run"]["mcap"] = placed
    if placed == INCOMPLETE_MCAP:
        notes.append(
            f"the recording could not be finalised; the steps written before the failure are kept in "
            f"{folder.path / INCOMPLETE_MCAP}"
        )
    try:
        write_summary(folder.path, summary)
    except OSError as exc:
        notes.append(f"summary.json could not be written: {_os_problem(exc)}")
    if error is not None:
        for note in notes:
            error.add_note(note)
    elif notes:
        raise RunError("run files", status.t_end_ns, "; ".join(notes), status.steps_completed)

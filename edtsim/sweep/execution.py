"""Running the points of a sweep: one point on a worker (:func:`execute`), all of them on local
worker processes, on a Dask cluster or serially, with the cache (:func:`run_items`)."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import threading
import time
import traceback
from collections.abc import Callable, Iterator, Mapping, Sequence
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from edtsim import design_point as dpm
from edtsim.fixed_condition import evaluate
from edtsim.runner import run_scenario
from edtsim.sweep.cache import cache_path, read_cache, write_cache
from edtsim.sweep.spec import FAILED, FIXED, OK, Item, one_line
from edtsim.sweep.tables import row


def execute(kind: str, scenario: Any, run_dir: str | None = None) -> dict[str, Any]:
    """Run one point; never raises for a failing point (the result carries the error).

    Dynamic: :func:`edtsim.runner.run_scenario` (or the design-point solver when the scenario
    has a target); fixed condition: :func:`edtsim.fixed_condition.evaluate`.
    """
    t0 = time.perf_counter()
    try:
        summary = _execute(kind, scenario, run_dir)
        status, error, tb = OK, None, None
    except KeyboardInterrupt:
        raise
    except Exception as exc:  # noqa: BLE001 — a failing point is recorded, the sweep goes on
        summary, status = None, FAILED
        error = f"{type(exc).__name__}: {one_line(exc)}"
        tb = traceback.format_exc()
    return {
        "status": status,
        "summary": summary,
        "error": error,
        "traceback": tb,
        "wall_time_s": time.perf_counter() - t0,
    }


def _execute(kind: str, scenario: Any, run_dir: str | None) -> dict[str, Any]:
    if kind == FIXED:
        if dpm.has_target(scenario):
            dp = dpm.solve(scenario, evaluate)
            summary = dict(dp.summary)
            summary["design_point"] = dp.record()
        else:
            summary = evaluate(scenario)
        summary["scenario_digest"] = scenario.digest()
        return summary

    if dpm.has_target(scenario) and run_dir is None:  # the solving run's summary: no extra final run
        dp = dpm.solve_scenario(scenario)
        summary = dict(dp.summary)
        summary["design_point"] = dp.record()
        return summary
    if dpm.has_target(scenario):
        result = dpm.run_design_point(scenario, run_dir, log=None, overwrite=True)
    else:
        result = run_scenario(scenario, run_dir, overwrite=True)  # a point run again replaces its folder
    if result.interrupted:
        raise KeyboardInterrupt
    return dict(result.summary)


@dataclass
class RunReport:
    """What :func:`run_items` did."""

    table: Any  #: pandas.DataFrame, one row per item
    ran: int  #: points actually run now
    cached: int  #: points taken from the cache
    failed: int
    out_dir: Path
    files: list[Path] = field(default_factory=list)


def run_items(
    items: Sequence[Item],
    out_dir: str | Path,
    *,
    scheduler: str | None = None,
    workers: int | None = None,
    serial: bool = False,
    force: bool = False,
    progress: bool = True,
    executor: Callable[..., Mapping[str, Any]] = execute,
) -> RunReport:
    """Run the items not in the cache (local worker processes, the Dask cluster at ``scheduler``, or
    serially), write the cache; the table in input order."""
    import pandas as pd  # lazy: optional dependency (the sweep extra)

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    results: dict[int, tuple[dict[str, Any], bool]] = {}
    todo: dict[str, list[int]] = {}  # digest → item indices (identical points run once)
    for i, item in enumerate(items):
        if item.scenario is None:
            results[i] = ({"status": FAILED, "summary": None, "error": item.error, "wall_time_s": 0.0}, False)
            continue
        hit = None if force else read_cache(cache_path(out, item.digest))
        if hit is not None:
            results[i] = (hit, True)
        else:
            todo.setdefault(item.digest, []).append(i)

    def done(digest: str, result: Mapping[str, Any]) -> None:
        first = items[todo[digest][0]]
        if result["status"] == OK:
            write_cache(cache_path(out, digest), first, result)
        elif progress and result.get("traceback") and os.environ.get("EDTSIM_DEBUG"):
            print(result["traceback"], file=sys.stderr)
        for i in todo[digest]:
            results[i] = (dict(result), False)

    if todo:
        if serial:
            _run_serial(items, todo, done, progress, executor)
        elif scheduler:
            _run_dask(items, todo, done, progress, executor, scheduler=scheduler)
        else:
            _run_local(items, todo, done, progress, executor, workers or default_workers(len(todo)))

    rows = [row(i, items[i], *results[i]) for i in range(len(items))]
    table = pd.DataFrame(rows)
    n_failed = sum(1 for r, _ in results.values() if r["status"] != OK)
    n_cached = sum(1 for _, c in results.values() if c)
    return RunReport(table, sum(len(v) for v in todo.values()), n_cached, n_failed, out)


def _bar(total: int, progress: bool, desc: str):
    from tqdm import tqdm  # lazy: only when a sweep runs

    class Bar(tqdm):
        monitor_interval = 0  # no monitor thread: the local workers are forked from a one-thread process

    return Bar(total=total, unit="point", desc=desc, file=sys.stderr, disable=not progress, dynamic_ncols=True)


def _run_serial(items, todo, done, progress, executor) -> None:
    with _bar(len(todo), progress, "points") as bar:
        for digest, idx in todo.items():
            item = items[idx[0]]
            done(digest, executor(item.kind, item.scenario, item.run_dir))
            bar.update(1)


#: a point runs alone after it was in flight when a worker process ended abruptly: the error
#: of a point that ends its worker even then
WORKER_DIED = "the worker process running this point ended abruptly (killed, out of memory or crashed)"


def _context():
    """The start method of the local workers, decided when the pool is made.

    * ``fork`` on Linux when this process runs one thread: a worker is a copy of this process,
      which has imported the simulator already — nothing to start or import (the fork server
      below cost ≈ 0.35 s of a 16-point sweep's ≈ 1.8 s on 2 cores).  One thread: no lock can be
      held by another thread at the fork (the hazard of forking a threaded process), and
      OpenBLAS has no pool of its own (:data:`edtsim.process_env.PROCESS_ENV`).
    * ``forkserver`` with this module preloaded otherwise (another thread runs here, e.g. a
      progress bar's monitor, or another platform);
    * ``spawn`` where there is no ``forkserver`` (Windows).
    """
    import multiprocessing as mp

    methods = mp.get_all_start_methods()
    if sys.platform.startswith("linux") and "fork" in methods and threading.active_count() == 1:
        return mp.get_context("fork")
    if "forkserver" not in methods:  # pragma: no cover - Windows
        return mp.get_context("spawn")
    ctx = mp.get_context("forkserver")
    ctx.set_forkserver_preload([__name__])
    return ctx


def start_local_workers() -> None:
    """Start the server the local workers are forked from now (when they will come from one), so
    that its interpreter start-up and imports (≈ 0.4 s) overlap the caller's own work (loading
    the points, reading the cache) instead of delaying the first point.  Nothing happens where
    workers are forked from this process or spawned."""
    ctx = _context()
    if ctx.get_start_method() == "forkserver":
        from multiprocessing import forkserver

        forkserver.ensure_running()


def _pool(workers: int):
    """``workers`` local worker processes (``concurrent.futures``) that start in milliseconds:
    forked from this process or from a server that has imported this module (and with it the
    simulator) once (:func:`_context`, :func:`start_local_workers`)."""
    from concurrent.futures import ProcessPoolExecutor

    return ProcessPoolExecutor(max_workers=max(1, int(workers)), mp_context=_context())


def _failed(error: BaseException | str) -> dict[str, Any]:
    """The result of a point that did not come back from its worker: ``error`` (an exception,
    given as its type and first line, or the text itself)."""
    if isinstance(error, BaseException):
        error = f"{type(error).__name__}: {one_line(error)}"
    return {"status": FAILED, "summary": None, "error": error, "wall_time_s": None}


def _run_local(items, todo, done, progress, executor, workers: int) -> None:
    """The points on ``workers`` local processes, at most ``workers`` in flight.

    A worker that ends abruptly breaks the pool: the points then in flight run again one at a
    time on a fresh one-process pool, so that only a point that ends its worker on its own is
    recorded as failed (:data:`WORKER_DIED`); the others go on on a fresh pool.
    """
    from concurrent.futures import FIRST_COMPLETED, wait
    from concurrent.futures.process import BrokenProcessPool

    pending = list(todo)

    def submit(pool, digest):
        item = items[todo[digest][0]]
        return pool.submit(executor, item.kind, item.scenario, item.run_dir)

    def alone(digest) -> Mapping[str, Any]:
        with _pool(1) as pool:
            try:
                return submit(pool, digest).result()
            except BrokenProcessPool:
                return _failed(WORKER_DIED)

    with _bar(len(pending), progress, "points") as bar:
        while pending:
            pool = _pool(min(workers, len(pending)))
            in_flight: dict[Any, str] = {}
            broken: list[str] = []
            try:
                while pending or in_flight:
                    while pending and len(in_flight) < workers:
                        digest = pending.pop(0)
                        in_flight[submit(pool, digest)] = digest
                    finished, _ = wait(in_flight, return_when=FIRST_COMPLETED)
                    for fut in finished:
                        digest = in_flight.pop(fut)
                        try:
                            result = fut.result()
                        except BrokenProcessPool:
                            broken.append(digest)
                            continue
                        except Exception as exc:  # noqa: BLE001 — e.g. a point that cannot be pickled: record, go on
                            result = _failed(exc)
                        done(digest, result)
                        bar.update(1)
                    if broken:
                        broken.extend(in_flight.values())
                        in_flight.clear()
                        break
            finally:
                pool.shutdown(wait=not broken, cancel_futures=True)
            for digest in broken:
                done(digest, alone(digest))
                bar.update(1)


@contextmanager
def dask_processes(folder: str | Path, workers: int, timeout_s: float = 120.0) -> Iterator[str]:
    """``dask scheduler`` and ``workers`` one-thread ``dask worker`` processes on 127.0.0.1, as a
    user starts them on machines of their own; yields the scheduler's address for ``--scheduler``.

    Their logs go to ``folder``; on leaving, the processes started here are ended by their ids.
    """
    dask = Path(sys.executable).with_name("dask")
    folder = Path(folder)
    info = folder / "scheduler.json"
    procs: list[subprocess.Popen] = []

    def start(argv: list[str], log: str) -> None:
        with open(folder / log, "w") as out:
            procs.append(subprocess.Popen(argv, stdout=out, stderr=subprocess.STDOUT, start_new_session=True))

    try:
        start([str(dask), "scheduler", "--host", "127.0.0.1", "--port", "0", "--no-dashboard",
               "--scheduler-file", str(info)], "scheduler.log")  # fmt: skip
        deadline = time.monotonic() + timeout_s
        while not info.is_file() or not info.read_text().strip():
            if procs[0].poll() is not None or time.monotonic() > deadline:
                raise RuntimeError(
                    f"the dask scheduler did not start: {(folder / 'scheduler.log').read_text()[-2000:]}"
                )
            time.sleep(0.2)
        for k in range(workers):
            start([str(dask), "worker", "--scheduler-file", str(info), "--host", "127.0.0.1", "--nthreads", "1",
                   "--nworkers", "1", "--no-dashboard", "--name", f"worker-{k}"], f"worker{k}.log")  # fmt: skip
        yield json.loads(info.read_text())["address"]
    finally:
        for p in procs:
            if p.poll() is None:
                os.killpg(p.pid, signal.SIGTERM)
        for p in procs:
            try:
                p.wait(timeout=30)
            except subprocess.TimeoutExpired:
                os.killpg(p.pid, signal.SIGKILL)
                p.wait(timeout=30)


def default_workers(n_points: int) -> int:
    return max(1, min(n_points, os.cpu_count() or 1))


def _run_dask(items, todo, done, progress, executor, *, scheduler: str) -> None:
    """The points on the Dask cluster at ``scheduler``."""
    from distributed import Client, as_completed  # lazy: optional dependency (the sweep extra)

    with Client(scheduler) as client:
        futures = {}
        for digest, idx in todo.items():
            item = items[idx[0]]
            fut = client.submit(
                executor, item.kind, item.scenario, item.run_dir, key=f"edtsim-point-{digest[:24]}", pure=False
            )
            futures[fut] = digest
        with _bar(len(futures), progress, "points") as bar:
            for fut in as_completed(futures):
                digest = futures[fut]
                try:
                    result = fut.result()
                except KeyboardInterrupt:
                    raise
                except Exception as exc:  # noqa: BLE001 — e.g. KilledWorker: record and go on
                    result = _failed(exc)
                done(digest, result)
                bar.update(1)

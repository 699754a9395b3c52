"""Benchmark: the environment's day grids on any orbit, the grid cache and a long run, side by side.

Each case runs the baseline scenario (PyIRI ionosphere, dt = 10 s, recording off but in the
long case) in a fresh Python process, so its peak RSS (``VmHWM``) is its own; times are the
whole process (interpreter start, imports, run: wall and CPU — the CPU time is the steadier
figure on a shared machine) and the run alone, with the environment component's share:

* ``equator``   — the baseline (1° inclination, 300 km), one day, grid cache off;
* ``iss``       — the same at 51.6° (ISS), cache off;
* ``sso``       — the same at 97.8° (sun-synchronous), cache off;
* ``cold`` / ``warm`` — the equatorial day twice on an empty grid cache folder: the second
  run reads the PyIRI nodes from the cache (``edtsim/gridcache.py``);
* ``long``      — ``--long-days`` days (default 5; the issue asks for 30: ``--long-days 30``,
  about 30× the day) at 400 km, recording on, printing at the end of every simulated day the
  wall and CPU time, RSS, the glibc heap's used/free bytes, the size of the recording and the
  node values held by the day grids of the process-wide cache (and their altitude levels),
  then the growth of RSS from day 2 to the last day.  ``--long-trace`` (with a longer
  ``--long-dt``, tracemalloc slows the run 4–8×) lists the Python allocations that grew
  from day 2 to the last day.

Targets (issue 12): iss and sso ≤ 1.3× the equatorial day in time, peak RSS ≤ 400 MB; the
warm re-run faster than the cold one; long: time per day no worse than the first day's (the
later days' median, and the line fitted to them on the last day, at most the first day's:
:func:`day_trend`; the slowest single day is printed too), RSS growth ≤ 5 % from day 2 to the
last day.

    .venv/bin/python benchmarks/bench_environment.py [--days 1] [--long-days 5] [--cases equator,iss,...]
    .venv/bin/python benchmarks/bench_environment.py --cases long --long-days 6 --long-dt 60 --long-trace
"""

from __future__ import annotations

import argparse
import ctypes
import json
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
import tracemalloc
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
CASES = {
    "equator": [],
    "iss": ["orbit.initial_inclination_deg=51.6"],
    "sso": ["orbit.initial_inclination_deg=97.8"],
    "cold": [],
    "warm": [],
    "long": ["orbit.initial_altitude_km=400"],
}


def status_mb(field: str = "VmRSS", pid: int | str = "self") -> float:
    """``field`` of ``/proc/PID/status`` in MB: ``VmRSS`` (resident now) or ``VmHWM`` (its peak).

    ``VmHWM`` is the peak of this program only: ``ru_maxrss`` is not, for a process started
    by ``subprocess`` (Linux carries the parent's peak over the ``exec``).  NaN if unreadable.
    """
    try:
        with open(f"/proc/{pid}/status", encoding="ascii") as f:
            for line in f:
                if line.startswith(field + ":"):
                    return int(line.split()[1]) / 1e3
    except OSError:
        pass
    return float("nan")


class _MallInfo2(ctypes.Structure):
    """glibc's ``struct mallinfo2`` (every field a ``size_t``)."""

    _fields_ = [
        (n, ctypes.c_size_t)
        for n in "arena ordblks smblks hblks hblkhd usmblks fsmblks uordblks fordblks keepcost".split()
    ]


def reset_peak_rss() -> bool:
    """Start this process's ``VmHWM`` again from its RSS now (``/proc/self/clear_refs``, Linux):
    the next ``VmHWM`` is the peak since this call.  False where the kernel does not allow it."""
    try:
        with open("/proc/self/clear_refs", "w", encoding="ascii") as f:
            f.write("5")
    except OSError:
        return False
    return True


def _heap() -> dict:
    """Where the process's memory is: Python's live blocks, and glibc's heap (used, free, mmapped), MB.

    RSS growing while the used figures stay flat means freed memory the allocator keeps
    (fragmentation), not live data.  Empty where glibc's ``mallinfo2`` is missing.
    """
    out = {"py_blocks": sys.getallocatedblocks()}
    try:
        libc = ctypes.CDLL(None)
        libc.mallinfo2.restype = _MallInfo2
    except (OSError, AttributeError):
        return out
    m = libc.mallinfo2()
    return {**out, "heap_used_mb": m.uordblks / 1e6, "heap_free_mb": m.fordblks / 1e6, "mmap_mb": m.hblkhd / 1e6}


def _grids() -> dict:
    """The day grids of the process-wide cache: how many, their altitude levels, and the MB of node values they hold."""
    from components.models import daygrid

    with daygrid._CACHE_LOCK:  # noqa: SLF001 - a benchmark's look inside
        grids = [g for kind in daygrid._CACHE.values() for g in kind.values()]  # noqa: SLF001
    return {
        "grids": len(grids),
        "grid_levels": [g.n_levels for g in grids],
        "grid_mb": sum(len(g) * g.n_levels * 8 for g in grids) / 1e6,
    }


def child(overrides: list[str], days: float, record: bool = False, trace: bool = False) -> dict:
    """Run the baseline with ``overrides`` for ``days`` in this process; figures as a dict.

    At the end of every simulated day: wall and CPU time since the start, RSS and, with
    ``record``, the size the recording has reached (the streamed ``.partial/run.mcap``).
    With ``trace``, :mod:`tracemalloc` compares the Python allocations alive at the end of
    day 2 with those at the end of the last whole day (``memory_growth``: the source lines
    that gained the most; the run is 4–8× slower then: use a longer ``dt_s``).
    """
    from edtsim.runner import PARTIAL_DIR, run_scenario
    from edtsim.runtypes import Observer
    from edtsim.scenario import find_scenario, load_scenario

    class DailyMeter(Observer):
        name = "daily-meter"

        def __init__(self, mcap: Path) -> None:
            self.days: list[dict] = []
            self._next = 1
            self._mcap = mcap

            self.snapshots: list[tracemalloc.Snapshot] = []
            self._rss_max = 0.0
            # the day's true peak (VmHWM reset at every day's start), where the kernel allows it
            self._peaks = reset_peak_rss()
            self.process_peak_mb = 0.0

        def on_start(self, meta) -> None:
            self._t0_ns = meta.t0_ns
            self._wall0, self._cpu0 = time.perf_counter(), time.process_time()

        def on_step(self, k, t_ns, values) -> None:
            if k % 360 == 0:  # the day's highest RSS, sampled every 360 steps (an hour at dt = 10 s)
                self._rss_max = max(self._rss_max, status_mb())
            if (t_ns - self._t0_ns) >= self._next * 86400 * 1_000_000_000:
                mcap_mb = self._mcap.stat().st_size / 1e6 if self._mcap.exists() else 0.0
                wall_s, cpu_s = time.perf_counter() - self._wall0, time.process_time() - self._cpu0
                peak = {}
                if self._peaks:  # before anything else of the day's end allocates
                    peak = {"rss_peak_mb": status_mb("VmHWM")}
                    self.process_peak_mb = max(self.process_peak_mb, peak["rss_peak_mb"])
                self.days.append(
                    {"day": self._next, "wall_s": wall_s, "cpu_s": cpu_s, "rss_mb": status_mb(), "mcap_mb": mcap_mb}
                    | {"rss_max_mb": max(self._rss_max, status_mb())}
                    | peak
                    | _heap()
                    | _grids()
                )
                if trace and self._next in (2, int(days)):  # the last one in the run, the recorder alive
                    self.snapshots.append(tracemalloc.take_snapshot())
                self._next += 1
                self._rss_max = 0.0
                if self._peaks:
                    reset_peak_rss()

    scenario = load_scenario(find_scenario("baseline"), overrides=[f"duration_days={days!r}", *overrides])
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "run"
        meter = DailyMeter(out / PARTIAL_DIR / "run.mcap")
        if trace:
            tracemalloc.start(1)
        t0 = time.perf_counter()
        result = run_scenario(scenario, out, record=record, observers=[meter])
        run_s = time.perf_counter() - t0
        growth = _growth(*meter.snapshots) if len(meter.snapshots) == 2 else []
        mcap = out / "run.mcap"
        final_mcap_mb = mcap.stat().st_size / 1e6 if mcap.exists() else 0.0
    timings = result.summary.get("run", {}).get("timings_s", {}) if isinstance(result.summary, dict) else {}
    usage = resource.getrusage(resource.RUSAGE_SELF)
    return {
        "cpu_s": usage.ru_utime + usage.ru_stime,
        "run_s": run_s,
        "environment_s": timings.get("environment", float("nan")),
        "peak_rss_mb": max(status_mb("VmHWM"), meter.process_peak_mb),
        "days": meter.days,
        "mcap_mb": final_mcap_mb,
        **({"memory_growth": growth} if trace else {}),
    }


def _growth(before: tracemalloc.Snapshot, after: tracemalloc.Snapshot, top: int = 15) -> list[str]:
    """The ``top`` allocation sites (by source line, and by traceback for the first three) that grew most."""
    skip = (tracemalloc.Filter(False, tracemalloc.__file__), tracemalloc.Filter(False, "<frozen importlib._bootstrap*"))
    before, after = before.filter_traces(skip), after.filter_traces(skip)
    lines = [str(d) for d in after.compare_to(before, "lineno")[:top]]
    for d in after.compare_to(before, "traceback")[:3]:
        lines.append(f"{d.size_diff / 1e6:+.2f} MB in {d.count_diff:+d} blocks, allocated at:")
        lines += [f"    {frame}" for frame in d.traceback.format()]
    return lines


def run_case(name: str, days: float, env: dict[str, str], extra: list[str] = (), trace: bool = False) -> dict:
    """One case in a fresh process, ``extra`` overrides added: wall time of the process and the child's figures."""
    spec = {"overrides": [*CASES[name], *extra], "days": days, "record": name == "long", "trace": trace}
    cmd = [sys.executable, __file__, "--child", json.dumps(spec)]
    t0 = time.perf_counter()
    proc = subprocess.run(cmd, capture_output=True, text=True, env=env, cwd=ROOT, check=False)
    wall = time.perf_counter() - t0
    if proc.returncode != 0:
        raise SystemExit(f"case {name} failed:\n{proc.stderr[-2000:]}")
    out = json.loads(proc.stdout.strip().splitlines()[-1])
    out["process_s"] = wall
    return out


def measure(
    cases: list[str],
    days: float = 1.0,
    long_days: int = 5,
    repeat: int = 1,
    long_dt: float = 10.0,
    long_trace: bool = False,
) -> dict[str, dict]:
    """Run ``cases`` (names of :data:`CASES`), each in a fresh process: ``{case: figures}``.

    The orbit cases run ``repeat`` times interleaved, the run with the least CPU kept; every
    case but ``cold``/``warm`` has the grid cache off; ``long`` runs ``long_days`` at
    ``long_dt`` with recording on (and ``long_trace``: the tracemalloc comparison of :func:`child`).
    """
    unknown = sorted(set(cases) - set(CASES))
    if unknown:
        raise ValueError(f"cases: unknown {unknown}; allowed: {', '.join(CASES)}")
    from edtsim.process_env import apply

    # the cases run with the settings `edtsim run` gives its process (edtsim.process_env)
    base_env = apply({**os.environ, "PYTHONPATH": str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", "")})
    results: dict[str, dict] = {}
    orbit_cases = [c for c in cases if c in ("equator", "iss", "sso")]
    for _ in range(max(1, repeat)):
        for name in orbit_cases:
            r = run_case(name, days, {**base_env, "EDTSIM_GRID_CACHE": "off"})
            print(f"  {name}: {r['process_s']:.2f} s, {r['peak_rss_mb']:.0f} MB", file=sys.stderr, flush=True)
            if name not in results or r["cpu_s"] < results[name]["cpu_s"]:
                results[name] = r
    with tempfile.TemporaryDirectory() as cache:
        for name in [c for c in cases if c not in orbit_cases]:
            grid_cache = cache if name in ("cold", "warm") else "off"
            env = {**base_env, "EDTSIM_GRID_CACHE": grid_cache}
            if name == "long":
                results[name] = run_case(name, long_days, env, [f"dt_s={long_dt!r}"], long_trace)
            else:
                results[name] = run_case(name, days, env)
            r = results[name]
            print(f"  {name}: {r['process_s']:.2f} s, {r['peak_rss_mb']:.0f} MB", file=sys.stderr, flush=True)
    return results


def report_cases(results: dict[str, dict], days: float, repeat: int = 1) -> list[str]:
    """The table of the one-day cases (every case but ``long``), ratios to ``equator``."""
    ref = results.get("equator")
    lines = [
        f"environment grids, {days:g} simulated day(s) per case, each in a fresh process"
        f" (orbit cases: least CPU of {max(1, repeat)})",
        f"{'case':<9}{'process s':>10}{'CPU s':>8}{'run s':>8}{'env s':>8}{'peak RSS MB':>13}"
        f"{'time ×eq':>10}{'CPU ×eq':>9}{'RSS ×eq':>9}",
    ]
    for name, r in results.items():
        if name == "long":
            continue
        ratios = [r[k] / ref[k] if ref else float("nan") for k in ("process_s", "cpu_s", "peak_rss_mb")]
        lines.append(
            f"{name:<9}{r['process_s']:>10.2f}{r['cpu_s']:>8.2f}{r['run_s']:>8.2f}{r['environment_s']:>8.2f}"
            f"{r['peak_rss_mb']:>13.0f}{ratios[0]:>10.2f}{ratios[1]:>9.2f}{ratios[2]:>9.2f}"
        )
    if "cold" in results and "warm" in results:
        c, w = results["cold"], results["warm"]
        lines.append(
            f"cached re-run: process {w['process_s'] / c['process_s']:.2f}× the cold run, "
            f"environment {w['environment_s']:.2f} s against {c['environment_s']:.2f} s"
        )
    return lines


def day_trend(per_day: list[float]) -> dict:
    """How the later days' times compare with the first day's (``per_day[0]``).

    ``median``: the later days' median ÷ the first day; ``end``: the straight line fitted to
    the later days, its value on the last day ÷ the first day (a run that slows down as it
    goes ends above 1); ``growth``: that line's rise from the second day to the last ÷ the
    first day; ``worst``: the slowest later day ÷ the first day (one day's noise on a shared
    machine, ±10 %, shows here).  The target "time per day no worse than the first day's" is
    met when the median and the fitted line's end are both at most the first day's.
    """
    nan = float("nan")
    if len(per_day) < 3 or not per_day[0] > 0:
        return {"median": nan, "end": nan, "growth": nan, "worst": nan, "met": None}
    first, later = per_day[0], per_day[1:]
    x = list(range(len(later)))
    x_mean, y_mean = sum(x) / len(x), sum(later) / len(later)
    slope = sum((a - x_mean) * (b - y_mean) for a, b in zip(x, later)) / sum((a - x_mean) ** 2 for a in x)
    median = statistics.median(later) / first
    end = (y_mean + slope * (x[-1] - x_mean)) / first
    return {
        "median": median,
        "end": end,
        "growth": slope * x[-1] / first,
        "worst": max(later) / first,
        "met": median <= 1.0 and end <= 1.0,
    }


def long_figures(long: dict) -> dict:
    """Per-day wall and CPU time, RSS growth from day 2 and MCAP size per day of the ``long`` case.

    The growth compares the days' peak RSS: the true peak of each day (``VmHWM``, reset at
    the day's start: :func:`reset_peak_rss`) where the kernel allows it, else the highest of
    the hourly samples (an hour at dt = 10 s) and the day's end, else the RSS at the day's end.
    The hourly samples miss or catch the recorder's flushes (≈ 10 MB for a moment, eleven a
    day) by chance: their day-to-day spread was ±3 MB of 80.
    """
    days = long["days"]
    rss = [d.get("rss_peak_mb", d.get("rss_max_mb", d["rss_mb"])) for d in days]
    per_day = [days[0]["wall_s"], *(b["wall_s"] - a["wall_s"] for a, b in zip(days, days[1:]))] if days else []
    mcap = [d["mcap_mb"] for d in days]
    cpu = [d["cpu_s"] for d in days]
    cpu_per_day = [b - a for a, b in zip([0.0, *cpu], cpu)]
    return {
        "days": len(days),
        "s_per_day": per_day,
        "cpu_per_day": cpu_per_day,
        "wall_trend": day_trend(per_day),
        "cpu_trend": day_trend(cpu_per_day),
        "first_day_s": per_day[0] if per_day else float("nan"),
        "worst_later_day_s": max(per_day[1:]) if len(per_day) > 1 else float("nan"),
        "median_later_day_s": statistics.median(per_day[1:]) if len(per_day) > 1 else float("nan"),
        "rss_mb": rss,
        "rss_growth": rss[-1] / rss[1] - 1.0 if len(days) >= 3 else float("nan"),
        "mcap_mb_per_day": [b - a for a, b in zip([0.0, *mcap], mcap)],
        "mcap_mb": long["mcap_mb"],
    }


def report_long(long: dict) -> list[str]:
    """The per-day table of the ``long`` case and its two targets."""
    days, f = long["days"], long_figures(long)
    lines = [
        f"long run at 400 km, recording on: {len(days)} simulated day(s), run {long['run_s']:.1f} s",
        f"{'day':>4}{'wall s':>9}{'s/day':>8}{'CPU s/day':>10}{'RSS MB end':>11}{'hourly':>7}{'peak':>7}"
        f"{'heap used/free MB':>19}"
        f"{'MCAP MB':>9}{'MCAP MB/day':>12}{'grids MB (levels)':>20}",
    ]
    for d, secs, cpu, mb in zip(days, f["s_per_day"], f["cpu_per_day"], f["mcap_mb_per_day"]):
        heap = f"{d['heap_used_mb']:.1f} / {d['heap_free_mb']:.1f}" if "heap_used_mb" in d else "—"
        top = f"{d['rss_max_mb']:.1f}" if "rss_max_mb" in d else "—"
        peak = f"{d['rss_peak_mb']:.1f}" if "rss_peak_mb" in d else "—"
        grids = f"{d['grid_mb']:.1f} ({'/'.join(map(str, d['grid_levels']))})" if "grid_mb" in d else "—"
        lines.append(
            f"{d['day']:>4}{d['wall_s']:>9.1f}{secs:>8.2f}{cpu:>10.2f}{d['rss_mb']:>11.1f}{top:>7}{peak:>7}{heap:>19}"
            f"{d['mcap_mb']:>9.1f}{mb:>12.1f}{grids:>20}"
        )
    lines.append(f"finalised run.mcap: {long['mcap_mb']:.1f} MB")
    if len(days) >= 3:
        lines.append(
            f"RSS growth day 2 → day {days[-1]['day']} (the days' peaks): {100 * f['rss_growth']:+.1f} % "
            "(target ≤ +5 %); "
            f"time per day: first {f['first_day_s']:.2f} s, later median {f['median_later_day_s']:.2f} s, "
            f"worst {f['worst_later_day_s']:.2f} s, the line fitted to the later days ends at "
            f"{f['wall_trend']['end']:.2f}× the first (target: median and that end ≤ the first day's)"
        )
    return lines


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--days", type=float, default=1.0, help="simulated days of the orbit cases (default 1)")
    parser.add_argument("--long-days", type=int, default=5, help="simulated days of the long case (default 5)")
    parser.add_argument("--long-dt", type=float, default=10.0, help="macro step of the long case, s (default 10)")
    parser.add_argument(
        "--long-trace", action="store_true", help="long case: what grew between day 2 and the last day (tracemalloc)"
    )
    parser.add_argument("--cases", default=",".join(CASES), help=f"comma-separated subset of {','.join(CASES)}")
    parser.add_argument(
        "--repeat", type=int, default=1, help="runs of the orbit cases, interleaved; the least CPU is kept (default 1)"
    )
    parser.add_argument("--child", help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.child:
        spec = json.loads(args.child)
        print(json.dumps(child(spec["overrides"], spec["days"], spec.get("record", False), spec.get("trace", False))))
        return 0
    try:
        cases = [c.strip() for c in args.cases.split(",") if c.strip()]
        results = measure(cases, args.days, args.long_days, args.repeat, args.long_dt, args.long_trace)
    except ValueError as exc:
        parser.error(f"--{exc}")
    print()
    print("\n".join(report_cases(results, args.days, args.repeat)))
    if "long" in results:
        print()
        print("\n".join(report_long(results["long"])))
        if args.long_trace:
            print("Python allocations that grew from day 2 to the last day (tracemalloc):")
            print("\n".join(results["long"].get("memory_growth") or ["  (fewer than 3 days: nothing compared)"]))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

"""Benchmark: the environment's day grids on any orbit, the grid cache and a long run, side by side.

Each case runs the baseline scenario (PyIRI ionosphere, dt = 10 s, recording off) in a fresh
Python process, so its peak RSS is its own; times are the whole process (interpreter start,
imports, run: wall and CPU — the CPU time is the steadier figure on a shared machine) and
the run alone, with the environment component's share:

* ``equator``   — the baseline (1° inclination, 300 km), one day, grid cache off;
* ``iss``       — the same at 51.6° (ISS), cache off;
* ``sso``       — the same at 97.8° (sun-synchronous), cache off;
* ``cold`` / ``warm`` — the equatorial day twice on an empty grid cache folder: the second
  run reads the PyIRI nodes from the cache (``edtsim/gridcache.py``);
* ``long``      — ``--long-days`` days (default 5; the issue asks for 30: ``--long-days 30``,
  about 30× the day) at 400 km, printing time and RSS at the end of every simulated day and
  the growth of RSS from day 2 to the last day.

Targets (issue 12): iss and sso ≤ 1.3× the equatorial day in time, peak RSS ≤ 400 MB; the
warm re-run faster than the cold one; long: time per day no worse than the first day's,
RSS growth ≤ 5 % from day 2 to the last day.

    .venv/bin/python benchmarks/bench_environment.py [--days 1] [--long-days 5] [--cases equator,iss,...]
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
import tempfile
import time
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


def _rss_mb() -> float:
    """Current resident set size (MB) of this process."""
    with open("/proc/self/status", encoding="ascii") as f:
        for line in f:
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) / 1e3
    return float("nan")


def child(overrides: list[str], days: float) -> dict:
    """Run the baseline with ``overrides`` for ``days`` in this process; figures as a dict."""
    from edtsim.runner import run_scenario
    from edtsim.runtypes import Observer
    from edtsim.scenario import find_scenario, load_scenario

    class DailyMeter(Observer):
        name = "daily-meter"

        def __init__(self) -> None:
            self.days: list[dict] = []
            self._next = 1

        def on_start(self, meta) -> None:
            self._t0_ns = meta.t0_ns
            self._wall0 = time.perf_counter()

        def on_step(self, k, t_ns, values) -> None:
            if (t_ns - self._t0_ns) >= self._next * 86400 * 1_000_000_000:
                self.days.append({"day": self._next, "wall_s": time.perf_counter() - self._wall0, "rss_mb": _rss_mb()})
                self._next += 1

    scenario = load_scenario(find_scenario("baseline"), overrides=[f"duration_days={days!r}", *overrides])
    meter = DailyMeter()
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        result = run_scenario(scenario, Path(tmp) / "run", record=False, observers=[meter])
        run_s = time.perf_counter() - t0
    timings = result.summary.get("run", {}).get("timings_s", {}) if isinstance(result.summary, dict) else {}
    usage = resource.getrusage(resource.RUSAGE_SELF)
    return {
        "cpu_s": usage.ru_utime + usage.ru_stime,
        "run_s": run_s,
        "environment_s": timings.get("environment", float("nan")),
        "peak_rss_mb": usage.ru_maxrss / 1e3,
        "days": meter.days,
    }


def run_case(name: str, days: float, env: dict[str, str]) -> dict:
    """One case in a fresh process: wall time of the process and the child's figures."""
    cmd = [sys.executable, __file__, "--child", json.dumps({"overrides": CASES[name], "days": days})]
    t0 = time.perf_counter()
    proc = subprocess.run(cmd, capture_output=True, text=True, env=env, cwd=ROOT, check=False)
    wall = time.perf_counter() - t0
    if proc.returncode != 0:
        raise SystemExit(f"case {name} failed:\n{proc.stderr[-2000:]}")
    out = json.loads(proc.stdout.strip().splitlines()[-1])
    out["process_s"] = wall
    return out


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--days", type=float, default=1.0, help="simulated days of the orbit cases (default 1)")
    parser.add_argument("--long-days", type=int, default=5, help="simulated days of the long case (default 5)")
    parser.add_argument("--cases", default=",".join(CASES), help=f"comma-separated subset of {','.join(CASES)}")
    parser.add_argument(
        "--repeat", type=int, default=1, help="runs of the orbit cases, interleaved; the least CPU is kept (default 1)"
    )
    parser.add_argument("--child", help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.child:
        spec = json.loads(args.child)
        print(json.dumps(child(spec["overrides"], spec["days"])))
        return 0

    cases = [c.strip() for c in args.cases.split(",") if c.strip()]
    unknown = sorted(set(cases) - set(CASES))
    if unknown:
        parser.error(f"--cases: unknown {unknown}; allowed: {', '.join(CASES)}")
    base_env = {**os.environ, "PYTHONPATH": str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", "")}
    results: dict[str, dict] = {}
    orbit_cases = [c for c in cases if c in ("equator", "iss", "sso")]
    for _ in range(max(1, args.repeat)):
        for name in orbit_cases:
            r = run_case(name, args.days, {**base_env, "EDTSIM_GRID_CACHE": "off"})
            print(f"  {name}: {r['process_s']:.2f} s, {r['peak_rss_mb']:.0f} MB", file=sys.stderr, flush=True)
            if name not in results or r["cpu_s"] < results[name]["cpu_s"]:
                results[name] = r
    with tempfile.TemporaryDirectory() as cache:
        for name in [c for c in cases if c not in orbit_cases]:
            grid_cache = cache if name in ("cold", "warm") else "off"
            days = args.long_days if name == "long" else args.days
            results[name] = run_case(name, days, {**base_env, "EDTSIM_GRID_CACHE": grid_cache})
            r = results[name]
            print(f"  {name}: {r['process_s']:.2f} s, {r['peak_rss_mb']:.0f} MB", file=sys.stderr, flush=True)

    ref = results.get("equator")
    print(
        f"\nenvironment grids, {args.days:g} simulated day(s) per case, each in a fresh process"
        f" (orbit cases: least CPU of {max(1, args.repeat)})"
    )
    print(
        f"{'case':<9}{'process s':>10}{'CPU s':>8}{'run s':>8}{'env s':>8}{'peak RSS MB':>13}"
        f"{'time ×eq':>10}{'CPU ×eq':>9}{'RSS ×eq':>9}"
    )
    for name, r in results.items():
        if name == "long":
            continue
        ratios = [r[k] / ref[k] if ref else float("nan") for k in ("process_s", "cpu_s", "peak_rss_mb")]
        print(
            f"{name:<9}{r['process_s']:>10.2f}{r['cpu_s']:>8.2f}{r['run_s']:>8.2f}{r['environment_s']:>8.2f}"
            f"{r['peak_rss_mb']:>13.0f}{ratios[0]:>10.2f}{ratios[1]:>9.2f}{ratios[2]:>9.2f}"
        )
    if "cold" in results and "warm" in results:
        c, w = results["cold"], results["warm"]
        print(
            f"cached re-run: process {w['process_s'] / c['process_s']:.2f}× the cold run, "
            f"environment {w['environment_s']:.2f} s against {c['environment_s']:.2f} s"
        )
    if "long" in results:
        days = results["long"]["days"]
        print(f"\nlong run at 400 km: {len(days)} simulated day(s), run {results['long']['run_s']:.1f} s")
        print(f"{'day':>4}{'wall s':>9}{'s/day':>8}{'RSS MB':>9}")
        prev = 0.0
        for d in days:
            print(f"{d['day']:>4}{d['wall_s']:>9.1f}{d['wall_s'] - prev:>8.2f}{d['rss_mb']:>9.1f}")
            prev = d["wall_s"]
        if len(days) >= 3:
            growth = days[-1]["rss_mb"] / days[1]["rss_mb"] - 1.0
            per_day = [b["wall_s"] - a["wall_s"] for a, b in zip(days, days[1:])]
            print(
                f"RSS growth day 2 → day {days[-1]['day']}: {100 * growth:+.1f} % (target ≤ +5 %); "
                f"time per day: first {days[0]['wall_s']:.2f} s, worst later {max(per_day):.2f} s"
            )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

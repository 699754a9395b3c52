"""Benchmark: the baseline day over the FMU transport next to the in-process run.

Each run is a fresh interpreter (so both pay the same cold start: imports, PyIRI tables),
runs the scenario through the orchestrator without recording, and reports the set-up time
(handles: FMU extraction and instantiation for ``fmu``) and the run time.  The FMUs are
built into the cache first and the build is not timed.  Target: FMU ≤ 1.5 × in-process.

    .venv/bin/python benchmarks/bench_fmu.py                # baseline, one day, dt 10 s
    .venv/bin/python benchmarks/bench_fmu.py --days 0.1 --repeat 3
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import time


def one(transport: str, scenario_name: str, overrides: list[str]) -> dict:
    from edtsim.orchestrator import Orchestrator
    from edtsim.scenario import find_scenario, load_scenario
    from edtsim.transports.registry import make_handles

    scenario = load_scenario(find_scenario(scenario_name), overrides=overrides)
    t0 = time.perf_counter()
    handles = make_handles(transport, scenario)
    t1 = time.perf_counter()
    status = Orchestrator(handles, dt_ns=scenario.dt_ns, n_steps=scenario.n_steps, master=scenario.master).run()
    t2 = time.perf_counter()
    return {
        "transport": transport,
        "steps": status.steps_completed,
        "setup_s": t1 - t0,
        "run_s": t2 - t1,
        "per_component_s": {k: v for k, v in status.timings_s.items() if k != "total"},
    }


def measure(scenario_name: str = "baseline", days: float = 1.0, repeat: int = 1, overrides: list[str] = ()) -> dict:
    """Both transports, each in a fresh interpreter, ``repeat`` times interleaved: the fastest run of each.

    Returns ``{"inprocess": {...}, "fmu": {...}, "ratio_run": fmu/inprocess run time,
    "ratio_total": the same with the set-up, "fmu_cache_s": time to have the FMUs built}``.
    """
    from fmus.build import cached_fmus

    t = time.perf_counter()
    cached_fmus()
    cache_s = time.perf_counter() - t
    best: dict[str, dict] = {}
    for _ in range(max(1, repeat)):
        for transport in ("inprocess", "fmu"):
            cmd = [sys.executable, __file__, scenario_name, "--days", repr(days), "--one", transport]
            for o in overrides:
                cmd += ["--set", o]
            out = subprocess.run(cmd, check=True, capture_output=True, text=True).stdout
            r = json.loads(out.strip().splitlines()[-1])
            if transport not in best or r["run_s"] < best[transport]["run_s"]:
                best[transport] = r
    a, b = best["inprocess"], best["fmu"]
    return {
        **best,
        "scenario": scenario_name,
        "days": days,
        "repeat": max(1, repeat),
        "fmu_cache_s": cache_s,
        "ratio_run": b["run_s"] / a["run_s"],
        "ratio_total": (b["setup_s"] + b["run_s"]) / (a["setup_s"] + a["run_s"]),
    }


def report(m: dict) -> list[str]:
    """The lines printed for the figures of :func:`measure`."""
    a, b = m["inprocess"], m["fmu"]
    lines = [
        f"FMU cache ready in {m['fmu_cache_s']:.1f} s (not timed below)",
        f"scenario {m['scenario']}, {m['days']:g} day(s), {a['steps']} steps, best of {m['repeat']}",
        f"{'':12} {'setup s':>9} {'run s':>9} {'ms/step':>9}",
    ]
    for r in (a, b):
        lines.append(f"{r['transport']:12} {r['setup_s']:9.3f} {r['run_s']:9.3f} {1e3 * r['run_s'] / r['steps']:9.3f}")
    lines.append(f"ratio fmu/inprocess: run {m['ratio_run']:.3f}, setup+run {m['ratio_total']:.3f} (target ≤ 1.5)")
    per = {k: (round(a["per_component_s"][k], 3), round(v, 3)) for k, v in b["per_component_s"].items()}
    lines.append(f"per component (s, in-process / fmu): {per}")
    return lines


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("scenario", nargs="?", default="baseline")
    ap.add_argument("--days", type=float, default=1.0)
    ap.add_argument("--repeat", type=int, default=1, help="runs per transport (the fastest is reported)")
    ap.add_argument("--one", choices=["inprocess", "fmu"], help=argparse.SUPPRESS)
    ap.add_argument("--set", dest="overrides", action="append", default=[])
    args = ap.parse_args(argv)
    overrides = [*args.overrides, f"duration_days={args.days!r}"]
    if args.one:
        print(json.dumps(one(args.one, args.scenario, overrides)))
        return 0
    print("\n".join(report(measure(args.scenario, args.days, args.repeat, args.overrides))))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

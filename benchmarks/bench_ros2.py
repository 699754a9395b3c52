"""Benchmark: the ROS 2 transport on a fraction of the baseline day, next to in-process.

Each transport runs in a fresh interpreter (the same cold start for both), through the
orchestrator without recording.  Reported: set-up time (ROS 2: node processes, discovery),
run time, steps/s, the real-time factor (simulated s / wall s), the wall time extrapolated
to one simulated day, and for ROS 2 the cost per message (≈ 106 output samples, 5 triggers,
5 acknowledgements and one /clock per macro step).  Target: ROS 2 ≥ 1000× real time
(dt = 10 s → ≥ 100 steps/s).

    .venv/bin/python benchmarks/bench_ros2.py                 # baseline, 0.1 day, dt 10 s
    .venv/bin/python benchmarks/bench_ros2.py --days 0.25 --repeat 3 --master jacobi
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import time

DAY_S = 86400.0


def one(transport: str, scenario_name: str, overrides: list[str]) -> dict:
    from edtsim.orchestrator import Orchestrator
    from edtsim.scenario import find_scenario, load_scenario
    from edtsim.transports.registry import make_handles
    from edtwire.topics import topic_map

    scenario = load_scenario(find_scenario(scenario_name), overrides=overrides)
    t0 = time.perf_counter()
    handles = make_handles(transport, scenario)
    t1 = time.perf_counter()
    status = Orchestrator(handles, dt_ns=scenario.dt_ns, n_steps=scenario.n_steps, master=scenario.master).run()
    t2 = time.perf_counter()
    n_components = len(handles)
    return {
        "transport": transport,
        "master": scenario.master,
        "steps": status.steps_completed,
        "dt_s": scenario.dt_s,
        "setup_s": t1 - t0,
        "run_s": t2 - t1,
        "messages_per_step": len(topic_map()) + 2 * n_components + 1,
        "per_component_s": {k: round(v, 4) for k, v in status.timings_s.items() if k != "total"},
    }


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("scenario", nargs="?", default="baseline")
    ap.add_argument("--days", type=float, default=0.1, help="simulated days per run (default 0.1)")
    ap.add_argument("--repeat", type=int, default=1, help="runs per transport (the fastest is reported)")
    ap.add_argument("--master", choices=["gauss-seidel", "jacobi"], help="master algorithm (default: scenario's)")
    ap.add_argument("--json", action="store_true", help="print the results as JSON too")
    ap.add_argument("--one", choices=["inprocess", "ros2"], help=argparse.SUPPRESS)
    ap.add_argument("--set", dest="overrides", action="append", default=[])
    args = ap.parse_args(argv)
    overrides = [*args.overrides, f"duration_days={args.days!r}"]
    if args.master:
        overrides.append(f"master={args.master}")
    if args.one:
        print(json.dumps(one(args.one, args.scenario, overrides)))
        return 0
    results = {}
    for transport in ("inprocess", "ros2"):
        best = None
        for _ in range(max(1, args.repeat)):
            cmd = [sys.executable, __file__, args.scenario, "--one", transport, "--days", repr(args.days)]
            cmd += [f"--set={o}" for o in args.overrides] + (["--master", args.master] if args.master else [])
            proc = subprocess.run(cmd, capture_output=True, text=True, check=False)
            if proc.returncode != 0:
                print(proc.stderr, file=sys.stderr)
                return proc.returncode
            r = json.loads(proc.stdout.strip().splitlines()[-1])
            if best is None or r["run_s"] < best["run_s"]:
                best = r
        results[transport] = best
    print(f"scenario {args.scenario}, {args.days:g} day(s), master {results['ros2']['master']}")
    cols = ("steps", 6), ("setup s", 8), ("run s", 8), ("steps/s", 9), ("× real time", 12), ("1 day s", 9)
    print(f"{'transport':<10} " + " ".join(f"{c:>{w}}" for c, w in cols))
    for name, r in results.items():
        sim = r["steps"] * r["dt_s"]
        rtf = sim / r["run_s"]
        print(
            f"{name:<10} {r['steps']:>6} {r['setup_s']:>8.2f} {r['run_s']:>8.2f} {r['steps'] / r['run_s']:>9.1f} "
            f"{rtf:>12,.0f} {DAY_S / rtf:>9.1f}"
        )
    ros, inp = results["ros2"], results["inprocess"]
    overhead = (ros["run_s"] - inp["run_s"]) / ros["steps"]
    print(
        f"ROS 2 overhead {1e3 * overhead:.2f} ms per macro step, "
        f"{1e6 * overhead / ros['messages_per_step']:.1f} µs per message ({ros['messages_per_step']} per step)"
    )
    rtf = ros["steps"] * ros["dt_s"] / ros["run_s"]
    print(f"target ≥ 1000× real time: {'met' if rtf >= 1000 else 'NOT met'} ({rtf:,.0f}×)")
    if args.json:
        print(json.dumps(results, indent=2))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

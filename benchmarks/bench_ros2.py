"""Benchmark: the ROS 2 transport on a fraction of the baseline day, next to in-process.

Each transport runs in a fresh interpreter started from this one (the same process tree and
cold start for both), through the orchestrator without recording.  The ROS 2 graph is the
default multi-process one (one process per component node; ``--composed``: one process for
all of them), the orchestrator node in the benchmark's child interpreter; the mode is
printed.  Reported: set-up time (ROS 2: node processes, discovery, lifecycle), run time
(initialisation and macro steps), end time (ROS 2: lifecycle release, the processes' exit),
steps/s, the real-time factor (simulated s / run s), the run time extrapolated to one
simulated day, the ratio ROS 2 / in-process, and where the ROS 2 time goes per macro step:
the components' physics (measured inside the nodes), the nodes' protocol work (decode,
publish), the orchestrator's own work (triggers, states) and the rest — DDS delivery and the
wake-ups of the processes (5 triggers, 5 states, one /clock per macro step; no signal topic
has a subscriber).  Target: ROS 2 ≥ 2000× real time on a 2-core machine.  The machine's load
is printed with the result: on a loaded machine the in-process run itself may be slower than
the target, and the result says so.

    .venv/bin/python benchmarks/bench_ros2.py                 # baseline, 0.1 day, dt 10 s
    .venv/bin/python benchmarks/bench_ros2.py --days 0.25 --repeat 3 --master jacobi
    .venv/bin/python benchmarks/bench_ros2.py --composed      # one process serves every node
"""

from __future__ import annotations

import argparse
import json
import os
import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path

DAY_S = 86400.0


def one(transport: str, scenario_name: str, overrides: list[str], composed: bool = False) -> dict:
    from edtsim.orchestrator import Orchestrator
    from edtsim.scenario import find_scenario, load_scenario
    from edtsim.transports.registry import make_handles
    from edtwire.topics import topic_map

    scenario = load_scenario(find_scenario(scenario_name), overrides=overrides)
    log_dir = tempfile.mkdtemp(prefix="bench-ros2-")
    t0 = time.perf_counter()
    options = {"log_dir": log_dir, "composed": composed} if transport == "ros2" else {}
    handles = make_handles(transport, scenario, **options)
    t1 = time.perf_counter()
    status = Orchestrator(handles, dt_ns=scenario.dt_ns, n_steps=scenario.n_steps, master=scenario.master).run()
    t2 = time.perf_counter()
    run_s = status.timings_s["total"]  # initialisation and steps; the end (terminate, processes exit) follows
    n_components = len(handles)
    extra = {}
    if transport == "ros2":
        extra["orchestrator_s"] = dict(next(iter(handles.values())).graph.stats)
        extra["nodes_s"] = _node_stats(Path(log_dir))
        extra["processes"] = len(set(next(iter(handles.values())).graph.pids().values()))
        extra["composed"] = composed
    return {
        **extra,
        "transport": transport,
        "master": scenario.master,
        "steps": status.steps_completed,
        "dt_s": scenario.dt_s,
        "setup_s": t1 - t0,
        "run_s": run_s,
        "end_s": t2 - t1 - run_s,
        "messages_per_step": 2 * n_components + 1,
        "signal_topics": len(topic_map()),
        "per_component_s": {k: round(v, 4) for k, v in status.timings_s.items() if k != "total"},
    }


#: a node's stats line; rclpy names its logger [ns.C] (one log may hold several nodes: composed)
_STATS = re.compile(
    r"\[(?:[\w.]+\.)?(\w+)\]: .*stats: (\d+) triggers, init ([0-9.]+) s, component ([0-9.]+) s, protocol ([0-9.]+) s"
)


def _node_stats(log_dir: Path) -> dict:
    """``{component: {"init_s", "component_s", "protocol_s"}}`` from the nodes' last ``stats:`` log lines."""
    out = {}
    for log in sorted(log_dir.glob("*.log")):
        for name, _, init, comp, proto in _STATS.findall(log.read_text(errors="replace")):
            out[name] = {"init_s": float(init), "component_s": float(comp), "protocol_s": float(proto)}
    return out


def _where(ros: dict, inp: dict) -> list[str]:
    """Per macro step, where the ROS 2 run's wall time goes (ms)."""
    n = ros["steps"]
    nodes = ros.get("nodes_s", {})
    comp = sum(v["component_s"] for v in nodes.values())
    proto = sum(v["protocol_s"] for v in nodes.values())
    orch = ros.get("orchestrator_s", {})
    own = orch.get("trigger_s", 0.0) + orch.get("state_s", 0.0)
    init = sum(v["init_s"] for v in nodes.values())
    rest = ros["run_s"] - init - comp - proto - own
    rows = [
        ("initialisation in the nodes (day grids: built, or read from the disk cache)", init),
        ("components' physics, in the nodes", comp),
        ("nodes' protocol work (decode trigger, set inputs, get outputs, encode, publish)", proto),
        ("orchestrator: triggers (encode, publish) and states (take, decode)", own),
        ("DDS delivery, process wake-ups, master loop (the rest)", rest),
    ]
    lines = [f"where the ROS 2 time goes, per macro step ({n} steps; in-process: {1e3 * inp['run_s'] / n:.2f} ms):"]
    lines += [f"  {label:<76} {1e3 * v / n:7.2f} ms  {100 * v / ros['run_s']:5.1f} %" for label, v in rows]
    return lines


def measure(
    scenario_name: str = "baseline",
    days: float = 0.1,
    repeat: int = 1,
    master: str | None = None,
    overrides: list[str] = (),
    composed: bool = False,
) -> dict:
    """Both transports, each in fresh interpreters: ``{"inprocess": {...}, "ros2": {...}}`` (fastest of ``repeat``).

    Also ``"ratio"`` (ROS 2 / in-process run time) and ``"rtf"`` (the ROS 2 run's simulated s
    per wall s).  Raises :class:`RuntimeError` with the child's error output if a run fails.
    """
    results: dict = {}
    for transport in ("inprocess", "ros2"):
        best = None
        for _ in range(max(1, repeat)):
            cmd = [sys.executable, __file__, scenario_name, "--one", transport, "--days", repr(days)]
            cmd += [f"--set={o}" for o in overrides] + (["--master", master] if master else [])
            cmd += ["--composed"] if composed else []
            proc = subprocess.run(cmd, capture_output=True, text=True, check=False)
            if proc.returncode != 0:
                raise RuntimeError(f"the {transport} run failed (exit {proc.returncode}):\n{proc.stderr[-3000:]}")
            r = json.loads(proc.stdout.strip().splitlines()[-1])
            if best is None or r["run_s"] < best["run_s"]:
                best = r
        results[transport] = best
    ros, inp = results["ros2"], results["inprocess"]
    results.update(
        scenario=scenario_name,
        days=days,
        composed=composed,
        ratio=ros["run_s"] / inp["run_s"],
        rtf=ros["steps"] * ros["dt_s"] / ros["run_s"],
        rtf_inprocess=inp["steps"] * inp["dt_s"] / inp["run_s"],
    )
    return results


def report(results: dict) -> list[str]:
    """The lines printed for the figures of :func:`measure`."""
    ros, inp = results["ros2"], results["inprocess"]
    lines = [f"scenario {results['scenario']}, {results['days']:g} day(s), master {ros['master']}"]
    composed = results.get("composed", False)
    mode = "composed (one process serves every node)" if composed else "multi-process (one process per node)"
    lines.append(
        f"ROS 2 mode: {mode}, {ros['processes']} node process(es); the orchestrator node in a process of this benchmark"
    )
    cols = ("steps", 6), ("setup s", 8), ("run s", 8), ("end s", 6), ("steps/s", 9), ("× real time", 12), ("1 day s", 9)
    lines.append(f"{'transport':<10} " + " ".join(f"{c:>{w}}" for c, w in cols))
    for name in ("inprocess", "ros2"):
        r = results[name]
        rtf = r["steps"] * r["dt_s"] / r["run_s"]
        lines.append(
            f"{name:<10} {r['steps']:>6} {r['setup_s']:>8.2f} {r['run_s']:>8.2f} {r['end_s']:>6.2f} "
            f"{r['steps'] / r['run_s']:>9.1f} {rtf:>12,.0f} {DAY_S / rtf:>9.1f}"
        )
    overhead = (ros["run_s"] - inp["run_s"]) / ros["steps"]
    lines.append(f"ROS 2 / in-process wall time: {results['ratio']:.2f}")
    lines.append(
        f"ROS 2 overhead {1e3 * overhead:.2f} ms per macro step, "
        f"{1e6 * overhead / ros['messages_per_step']:.1f} µs per protocol message ({ros['messages_per_step']} per step)"
    )
    lines += _where(ros, inp)
    rtf, rtf_inp = results["rtf"], results["rtf_inprocess"]
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    lines.append(f"machine: {os.cpu_count()} cores, load average {load:.2f} (1 min)")
    lines.append(f"target ≥ 2000× real time: {'met' if rtf >= 2000 else 'NOT met'} ({rtf:,.0f}×)")
    if rtf < 2000 and rtf_inp < 2000:
        lines.append(
            f"  the in-process run itself reached only {rtf_inp:,.0f}× here: the machine is too loaded "
            "(or too slow) to show the target; compare the ratio to in-process instead"
        )
    return lines


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("scenario", nargs="?", default="baseline")
    ap.add_argument("--days", type=float, default=0.1, help="simulated days per run (default 0.1)")
    ap.add_argument("--repeat", type=int, default=1, help="runs per transport (the fastest is reported)")
    ap.add_argument("--master", choices=["gauss-seidel", "jacobi"], help="master algorithm (default: scenario's)")
    ap.add_argument(
        "--composed", action="store_true", help="ROS 2: one process serves every node (default: one process per node)"
    )
    ap.add_argument("--json", action="store_true", help="print the results as JSON too")
    ap.add_argument("--one", choices=["inprocess", "ros2"], help=argparse.SUPPRESS)
    ap.add_argument("--set", dest="overrides", action="append", default=[])
    args = ap.parse_args(argv)
    if args.one:
        overrides = [*args.overrides, f"duration_days={args.days!r}"]
        if args.master:
            overrides.append(f"master={args.master}")
        print(json.dumps(one(args.one, args.scenario, overrides, args.composed)))
        return 0
    try:
        results = measure(args.scenario, args.days, args.repeat, args.master, args.overrides, args.composed)
    except RuntimeError as exc:
        print(exc, file=sys.stderr)
        return 1
    print("\n".join(report(results)))
    if args.json:
        print(json.dumps(results, indent=2))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

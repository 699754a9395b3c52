"""Benchmark: one simulated day of the thesis baseline at dt = 10 s, recording on.

Prints simulated seconds per wall second, wall and CPU time, peak memory and a breakdown of the
wall time: each component's step (set_inputs + step + get_outputs, initialisation
included), each observer (recorder, summary) and the master's own overhead, with their
shares of the total.  Target: < 10 s of wall time per simulated day on a 2-core machine.

    .venv/bin/python benchmarks/bench_baseline.py [--days N] [--dt S] [--no-record] [--master jacobi]
                                                  [--out DIR] [--tracemalloc]

``--tracemalloc`` also reports the peak of Python allocations (it slows the run down 2–3×,
so the timings of that run are not representative).
"""

from __future__ import annotations

import argparse
import os
import resource
import sys
import tempfile
import time
import tracemalloc
from pathlib import Path


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--days", type=float, default=1.0)
    parser.add_argument("--dt", type=float, default=10.0)
    parser.add_argument("--master", default="gauss-seidel", choices=("gauss-seidel", "jacobi"))
    parser.add_argument("--no-record", action="store_true")
    parser.add_argument("--out", help="keep the run files here (default: a temporary directory)")
    parser.add_argument("--tracemalloc", action="store_true")
    args = parser.parse_args(argv)

    t_import = time.perf_counter()
    from components.registry import component_classes
    from edtsim.runner import run_scenario
    from edtsim.scenario import find_scenario, load_scenario

    component_classes()
    import_s = time.perf_counter() - t_import

    scenario = load_scenario(find_scenario("baseline"), overrides=[f"duration_days={args.days!r}", f"dt_s={args.dt!r}"])
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(args.out) if args.out else Path(tmp) / "run"
        rss0 = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
        if args.tracemalloc:
            tracemalloc.start()
        t0, c0 = time.perf_counter(), time.process_time()
        result = run_scenario(scenario, out, master=args.master, record=not args.no_record, overwrite=True)
        wall, cpu = time.perf_counter() - t0, time.process_time() - c0
        traced_peak = tracemalloc.get_traced_memory()[1] if args.tracemalloc else None
        rss1 = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
        mcap = out / "run.mcap"
        mcap_mb = mcap.stat().st_size / 1e6 if mcap.exists() else 0.0

    status = result.status
    sim_s = status.t_end_s
    print(
        f"edtsim baseline benchmark: {args.days:g} simulated day(s), dt = {args.dt:g} s, {args.master}, "
        f"recording {'off' if args.no_record else 'on'}"
    )
    print(f"  machine              {os.cpu_count()} cores, Python {sys.version.split()[0]}")
    print(f"  steps                {status.steps_completed} ({status.status})")
    print(f"  wall time            {wall:.2f} s (run_scenario; imports before it {import_s:.2f} s)")
    print(f"  simulated / wall     {sim_s / wall:,.0f} s/s  ({wall / max(args.days, 1e-12):.2f} s per simulated day)")
    print(f"  CPU time             {cpu:.2f} s ({cpu / wall:.0%} of the wall time; less means a busy machine)")
    print(f"  load average         {os.getloadavg()[0]:.2f} (1 min)")
    print(f"  peak RSS             {rss1 / 1024:.0f} MiB (before the run {rss0 / 1024:.0f} MiB)")
    if traced_peak is not None:
        print(f"  peak traced Python   {traced_peak / 2**20:.1f} MiB (tracemalloc)")
    if not args.no_record:
        n_msgs = (status.steps_completed + 1) * (1 + sum(1 for _ in _topics()))
        print(f"  run.mcap             {mcap_mb:.1f} MB, {n_msgs:,} messages")
    print()
    print("\n".join(breakdown(status.timings_s, status.steps_completed)))
    return 0


def breakdown(timings_s: dict[str, float], steps: int) -> list[str]:
    """Lines of the run's wall time per part: each component, each observer, the master's rest.

    ``timings_s`` is :attr:`edtsim.runtypes.RunStatus.timings_s` (also ``run.timings_s`` in
    ``summary.json``): seconds per component and per ``observer:NAME``, and ``total``.
    """
    parts = dict(timings_s)
    total = parts.pop("total")
    master = total - sum(parts.values())
    n = max(steps, 1)
    lines = [f"  {'part':<24}{'wall s':>9}{'share':>8}{'µs/step':>10}"]
    for name, secs in sorted(parts.items(), key=lambda kv: -kv[1]):
        lines.append(f"  {name:<24}{secs:9.3f}{secs / total:8.1%}{secs / n * 1e6:10.1f}")
    lines.append(f"  {'master (routing, dicts)':<24}{master:9.3f}{master / total:8.1%}{master / n * 1e6:10.1f}")
    lines.append(f"  {'total':<24}{total:9.3f}{1:8.1%}{total / n * 1e6:10.1f}")
    comps = sum(v for k, v in parts.items() if not k.startswith("observer:"))
    rec = parts.get("observer:recorder", 0.0)
    if rec:
        lines.append(f"\n  components : recorder = {comps / rec:.1f} : 1")
    return lines


def _topics():
    from edtwire.topics import topic_map

    return topic_map()


if __name__ == "__main__":
    raise SystemExit(main())

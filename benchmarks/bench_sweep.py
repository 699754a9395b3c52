"""Benchmark: how a sweep scales — serial, local worker processes, separate Dask processes.

The same sweep (``--points`` baseline points of ``--days`` each, the tether length varied) is
run three ways in one invocation, each with a cold result cache:

* ``serial``: every point in this process, one after the other;
* ``local``: ``edtsim sweep --workers N`` (N local worker processes, forked from a server);
* ``processes``: ``dask scheduler`` + N ``dask worker`` processes started here on 127.0.0.1,
  then ``edtsim sweep --scheduler ADDRESS`` — the way a user spreads a sweep over machines.

It prints the wall time of each, the speed-up against serial (target ≥ 1.8× on 2 workers for
16 one-day points), and whether the three result tables are identical (they must be).

    .venv/bin/python benchmarks/bench_sweep.py [--points 16] [--days 1] [--workers 2]

A day of the baseline takes 5–8 s here, so the defaults take about three minutes on a
2-core machine.  The machine's load matters: run it on a quiet machine for the figures.
"""

from __future__ import annotations

import argparse
import importlib
import os
import sys
import tempfile
import time
from pathlib import Path

# the serial points run in this process: the settings `edtsim` gives its own processes
# (edtsim.process_env), made before pandas loads NumPy, as the workers have them
importlib.import_module("edtsim.process_env")

import pandas as pd  # noqa: E402
import yaml  # noqa: E402

from edtsim.cli import main as cli_main  # noqa: E402
from edtsim.sweep.execution import dask_processes  # noqa: E402

REPO = Path(__file__).resolve().parent.parent
DASK = Path(sys.executable).with_name("dask")


def write_sweep(folder: Path, points: int, days: float) -> Path:
    (folder / "base.yaml").write_text((REPO / "scenarios" / "baseline.yaml").read_text(), encoding="utf-8")
    lengths = [round(10.0 + 15.0 * k / max(points - 1, 1), 6) for k in range(points)]
    spec = {
        "name": "bench",
        "base": "base.yaml",
        "set": {"duration_days": days},
        "parameters": {"tether.length_km": lengths},
    }
    path = folder / "sweep.yaml"
    path.write_text(yaml.safe_dump(spec), encoding="utf-8")
    return path


def timed(argv: list[str]) -> float:
    t0 = time.perf_counter()
    code = cli_main(argv)
    if code != 0:
        raise SystemExit(f"edtsim {' '.join(argv)} exited {code}")
    return time.perf_counter() - t0


def table(out: Path) -> pd.DataFrame:
    t = pd.read_csv(out / "results.csv")
    return t.drop(columns=[c for c in t.columns if "wall_time" in c or "real_time" in c or "timings" in c])


def measure(points: int = 16, days: float = 1.0, workers: int = 2) -> dict:
    """The sweep serial, on local workers and on separate Dask processes: wall times and identity.

    Returns ``{"points", "days", "workers", "times": {run: s}, "same": {run: bool},
    "speedup_local": serial / local}``.
    """
    with tempfile.TemporaryDirectory(prefix="edtsim-bench-sweep-") as tmp:
        folder = Path(tmp)
        sweep = write_sweep(folder, points, days)
        common = ["sweep", str(sweep), "--quiet", "--force"]
        times = {"serial": timed([*common, "--serial", "--out", str(folder / "serial")])}
        times["local"] = timed([*common, "--workers", str(workers), "--out", str(folder / "local")])
        with dask_processes(folder, workers) as address:
            times["processes"] = timed([*common, "--scheduler", address, "--out", str(folder / "processes")])
        ref = table(folder / "serial")
        same = {k: table(folder / k).equals(ref) for k in ("local", "processes")}
    return {
        "points": points,
        "days": days,
        "workers": workers,
        "times": times,
        "same": same,
        "speedup_local": times["serial"] / times["local"],
    }


def report(m: dict) -> list[str]:
    """The lines printed for the figures of :func:`measure`."""
    times, same = m["times"], m["same"]
    lines = [
        f"sweep of {m['points']} points × {m['days']:g} day, {m['workers']} workers, {os.cpu_count()} CPUs",
        f"{'run':<12}{'wall s':>10}{'speed-up':>10}  results",
    ]
    for k, t in times.items():
        verdict = "reference" if k == "serial" else "identical" if same[k] else "DIFFERENT"
        lines.append(f"{k:<12}{t:>10.1f}{times['serial'] / t:>9.2f}×  {verdict}")
    lines.append(f"target: local speed-up ≥ 1.8× with 2 workers; measured {m['speedup_local']:.2f}×")
    return lines


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--points", type=int, default=16)
    ap.add_argument("--days", type=float, default=1.0)
    ap.add_argument("--workers", type=int, default=2)
    args = ap.parse_args(argv)
    m = measure(args.points, args.days, args.workers)
    print("\n".join(report(m)))
    return 0 if all(m["same"].values()) else 1


if __name__ == "__main__":
    sys.exit(main())

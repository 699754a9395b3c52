"""Benchmark: the per-point memo tables of PyIRI's point-wise functions (``ionosphere._per_point``).

Two measures of the memo's own time (the time in ``_per_point`` less that of computing new
values), in milliseconds:

* the table alone: 6264 random points × 186 values (the polar band's geographic functions),
  a fresh table each round, best of ``--repeat`` rounds: the first fill (every point new), a
  second fill (6264 more points, the second month's modip), a lookup of all 6264 held points,
  and a lookup of 360 held points (a builder call's, mean of 100);
* ``--day INC``: a one-day run of the baseline at inclination INC (grid cache off, recording
  off) with ``_per_point`` and the computing of new values timed around them.

    .venv/bin/python benchmarks/bench_point_memo.py [--repeat 7] [--day 97.8]

Set ``NUMPY_MADVISE_HUGEPAGE=0`` (as ``docs/performance.md``'s figures) to compare like with like.
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time
from pathlib import Path

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")  # as an edtsim process runs

import numpy as np  # noqa: E402

from components.models import ionosphere as io  # noqa: E402

POINTS, WIDTH = 6264, 186


def table_round(seed: int) -> list[float]:
    """One round on a fresh table: memo time (s) of fill, second fill, full lookup, 360-point lookup."""
    rng = np.random.default_rng(seed)
    points = np.stack([rng.uniform(0, 360, POINTS), rng.uniform(-90, 90, POINTS), rng.uniform(-90, 90, POINTS)], 1)
    second = points.copy()
    second[:, 2] += 1.0
    values = rng.normal(size=(POINTS, WIDTH))
    spent = [0.0]

    def compute(new: np.ndarray) -> np.ndarray:
        t = time.perf_counter()
        out = values[new] + 0.0
        spent[0] += time.perf_counter() - t
        return out

    context = ("bench-point-memo",)
    io._POINT_MEMO.pop(context, None)  # noqa: SLF001
    times = []
    for p in (points, second, points):
        spent[0] = 0.0
        t = time.perf_counter()
        io._per_point(context, p, compute)  # noqa: SLF001
        times.append(time.perf_counter() - t - spent[0])
    sub = points[rng.choice(POINTS, 360)]
    t = time.perf_counter()
    for _ in range(100):
        io._per_point(context, sub, compute)  # noqa: SLF001
    times.append((time.perf_counter() - t) / 100)
    io._POINT_MEMO.pop(context, None)  # noqa: SLF001
    return times


def day(inclination: float) -> dict[str, float]:
    """A one-day run: CPU s, memo calls, their time and the computing's time (s)."""
    os.environ["EDTSIM_GRID_CACHE"] = "off"
    from edtsim.runner import run_scenario
    from edtsim.scenario import find_scenario, load_scenario

    acc = {"calls": 0, "per_point": 0.0, "compute": 0.0}
    per_point = io._per_point  # noqa: SLF001

    def timed_per_point(context: tuple, coordinates: np.ndarray, compute) -> np.ndarray:  # noqa: ANN001
        def timed(new: np.ndarray) -> np.ndarray:
            t = time.perf_counter()
            out = compute(new)
            acc["compute"] += time.perf_counter() - t
            return out

        t = time.perf_counter()
        out = per_point(context, coordinates, timed)
        acc["per_point"] += time.perf_counter() - t
        acc["calls"] += 1
        return out

    io._per_point = timed_per_point  # noqa: SLF001
    overrides = ["duration_days=1.0", f"orbit.initial_inclination_deg={inclination}"]
    scenario = load_scenario(find_scenario("baseline"), overrides=overrides)
    with tempfile.TemporaryDirectory() as tmp:
        t = time.process_time()
        run_scenario(scenario, Path(tmp) / "run", record=False)
        acc["cpu"] = time.process_time() - t
    io._per_point = per_point  # noqa: SLF001
    return acc


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=7, help="rounds of the table benchmark; the best is kept")
    parser.add_argument("--day", type=float, help="also a one-day run at this inclination (deg)")
    args = parser.parse_args()
    best = np.min([table_round(seed) for seed in range(max(1, args.repeat))], axis=0) * 1e3
    print(f"table of {POINTS} points x {WIDTH} values, memo ms (best of {max(1, args.repeat)}):")
    for name, ms in zip(("first fill", "second fill", f"all {POINTS} held", "360 held points"), best):
        print(f"  {name:18s} {ms:8.3f}")
    if args.day is not None:
        r = day(args.day)
        memo = (r["per_point"] - r["compute"]) * 1e3
        print(f"day at {args.day}°: CPU {r['cpu']:.3f} s, {r['calls']} memo calls, memo {memo:.1f} ms")
        spent, computing = r["per_point"] * 1e3, r["compute"] * 1e3
        print(f"  (in _per_point {spent:.1f} ms, of which computing new values {computing:.1f} ms)")


if __name__ == "__main__":
    main()

"""Benchmark: writing and reading one simulated day of recording (MCAP), edtsim vs library paths.

TODO figures
"""

from __future__ import annotations

import argparse
import math
import os
import sys
import tempfile
import time
from pathlib import Path

S = 1_000_000_000


def synthetic_stream(n_steps: int, dt_s: float = 10.0):
    """RunMeta and the per-step output dicts of the five real components (deterministic values)."""
    from components.contract import component_classes
    from edtsim.orchestrator import RunMeta
    from edtsim.topics import TYPE_BOOL, TYPE_FLOAT64, TYPE_INT32, topic_map

    classes = component_classes()
    specs = topic_map(classes)
    dt_ns = int(dt_s * S)
    meta = RunMeta(
        t0_ns=0,
        dt_ns=dt_ns,
        n_steps=n_steps,
        master="gauss-seidel",
        order=tuple(classes),
        classes=classes,
        connections=(),
        output_keys=tuple(s.key for s in specs),
    )
    steps = []
    for k in range(n_steps + 1):
        values = {}
        for i, s in enumerate(specs):
            x = math.sin(0.001 * k + i)
            if s.msg_type == TYPE_FLOAT64:
                values[s.key] = x * 10.0**i
            elif s.msg_type == TYPE_INT32:
                values[s.key] = k % 7 - 3
            elif s.msg_type == TYPE_BOOL:
                values[s.key] = x > 0
            else:
                values[s.key] = (x, 2.0 * x, -x)
        steps.append((k, k * dt_ns, values))
    return meta, steps


def write_recorder(path: Path, meta, steps) -> float:
    """edtsim's McapRecorder driven like the orchestrator drives it; wall seconds."""
    from edtsim.orchestrator import RunStatus
    from edtsim.recorder import McapRecorder

    rec = McapRecorder(path)
    t0 = time.perf_counter()
    rec.on_start(meta)
    for k, t_ns, values in steps:
        rec.on_step(k, t_ns, values)
    rec.on_end(RunStatus("completed", len(steps) - 1, steps[-1][1], 0.0))
    return time.perf_counter() - t0


def read_series(path: Path) -> tuple[float, int]:
    from edtsim.replay import Recording

    t0 = time.perf_counter()
    cols = Recording(path).series()
    return time.perf_counter() - t0, sum(len(s) for s in cols.values())


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--days", type=float, default=1.0)
    args = parser.parse_args(argv)
    n_steps = int(round(args.days * 86400 / 10.0))
    meta, steps = synthetic_stream(n_steps)
    n_msgs = (n_steps + 1) * (1 + len(meta.output_keys))
    print(f"MCAP benchmark: {args.days:g} day(s) at dt = 10 s, {n_msgs:,} messages, {os.cpu_count()} cores")
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "run.mcap"
        w = write_recorder(path, meta, steps)
        r, n = read_series(path)
        print(f"  write McapRecorder    {w:7.3f} s   {w / n_msgs * 1e6:6.2f} µs/message")
        print(f"  read  Recording.series {r:7.3f} s   {n:,} values")
    return 0


if __name__ == "__main__":
    sys.exit(main())

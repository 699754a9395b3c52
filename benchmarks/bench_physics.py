"""Benchmark: the physics of each component's step alone, without the contract around it.

Runs a scenario (the baseline by default) in-process, recording off, and times each
component's ``_step`` (its physics: no ``set_inputs`` checks, no ``get_outputs`` copy, no
observers), in CPU time, best of ``--repeat`` runs:

    .venv/bin/python benchmarks/bench_physics.py [--scenario NAME] [--days 0.25] [--repeat 3] [--ops]

``--ops`` counts instead the CPython bytecode instructions each ``_step`` executes per step
(``sys.settrace`` opcode events over a short run, 0.01 day unless ``--days`` is given): a figure
that does not depend on the machine's load, for comparing two versions of the code on a shared
machine.  The environment is timed but not counted (its day grids are built inside its steps).
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path


def _wrap_steps(classes, hook) -> None:  # noqa: ANN001
    for cls in classes:
        original = cls._step

        def step(self, t_ns, dt_ns, _original=original, _name=cls.name):  # noqa: ANN001
            hook(_name, _original, self, t_ns, dt_ns)

        cls._step = step


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenario", default="baseline")
    parser.add_argument("--days", type=float, default=None)
    parser.add_argument("--dt", type=float, default=10.0)
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--ops", action="store_true", help="count bytecode instructions per step instead of timing")
    args = parser.parse_args(argv)

    from components.registry import component_classes
    from edtsim.runner import run_scenario
    from edtsim.scenario import find_scenario, load_scenario

    classes = list(component_classes().values())
    days = args.days if args.days is not None else (0.01 if args.ops else 0.25)
    scenario = load_scenario(find_scenario(args.scenario), overrides=[f"duration_days={days!r}", f"dt_s={args.dt!r}"])
    totals: dict[str, float] = {}
    steps: dict[str, int] = {}

    if args.ops:
        current: list[str | None] = [None]

        def tracer(frame, event, arg):  # noqa: ANN001
            frame.f_trace_opcodes = True
            if event == "opcode":
                totals[current[0]] = totals.get(current[0], 0) + 1
            return tracer

        def hook(name, original, obj, t_ns, dt_ns):  # noqa: ANN001
            steps[name] = steps.get(name, 0) + 1
            if name == "environment":
                original(obj, t_ns, dt_ns)
                return
            current[0] = name
            sys.settrace(tracer)
            try:
                original(obj, t_ns, dt_ns)
            finally:
                sys.settrace(None)

        runs = 1
    else:

        def hook(name, original, obj, t_ns, dt_ns):  # noqa: ANN001
            t0 = time.process_time()
            original(obj, t_ns, dt_ns)
            totals[name] = totals.get(name, 0.0) + time.process_time() - t0
            steps[name] = steps.get(name, 0) + 1

        runs = max(1, args.repeat)

    _wrap_steps(classes, hook)
    best: dict[str, float] = {}
    with tempfile.TemporaryDirectory() as tmp:
        for k in range(runs):
            totals.clear()
            steps.clear()
            run_scenario(scenario, Path(tmp) / f"run{k}", record=False, overwrite=True)
            for name, value in totals.items():
                per_step = value / steps[name]
                best[name] = min(best.get(name, per_step), per_step)

    unit = "opcodes/step" if args.ops else f"µs/step (CPU, best of {runs})"
    print(f"edtsim physics benchmark: {args.scenario}, {days:g} day(s), dt = {args.dt:g} s — {unit}")
    for name in sorted(best, key=best.get, reverse=True):
        value = best[name] if args.ops else best[name] * 1e6
        print(f"  {name:12s} {value:10.1f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())

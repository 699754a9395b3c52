"""Benchmark: the per-step cost of the component contract and of the master's routing, physics aside.

    PYTHONPATH=$PWD .venv/bin/python benchmarks/bench_contract.py [--number 20000] [--repeat 15]

Runs the baseline in-process for 0.01 day (so that every component holds real inputs and
outputs), then replaces each component's physics (``_step``) by a no-op and times, in CPU time
(``time.process_time``: a busy machine slows the figures less), best of ``--repeat``, µs per call:

* ``stepper``: what the Gauss–Seidel master calls per component and step
  (``Component.stepper``): the inputs with a declared range or choices checked, the inputs set,
  the step's error guard, the outputs read as a tuple and found finite;
* ``three``: ``input_setter``, ``step`` and ``output_getter`` called apart (the Jacobi master; an
  FMU slave steps through ``step`` too);
* ``gather``: the master picking the component's inputs from every component's outputs.
"""

from __future__ import annotations

import argparse
import time
import timeit


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--number", type=int, default=20000, help="calls per timing")
    parser.add_argument("--repeat", type=int, default=15, help="timings per figure (the best is kept)")
    args = parser.parse_args(argv)

    from edtsim.orchestrator import Orchestrator
    from edtsim.scenario import find_scenario, load_scenario

    scenario = load_scenario(find_scenario("baseline"), overrides=["duration_days=0.01"])
    orchestrator = Orchestrator.from_scenario(scenario)
    orchestrator.run()
    wires = orchestrator._wiring()
    flat = [v for w in wires for v in w.read()]
    dt = orchestrator.dt_ns
    t_ns = orchestrator.t0_ns + 50 * dt

    def best_us(fn) -> float:  # noqa: ANN001
        runs = timeit.repeat(fn, number=args.number, repeat=args.repeat, timer=time.process_time)
        return min(runs) / args.number * 1e6

    print(f"µs per call, physics a no-op (CPU time, best of {args.repeat} × {args.number})")
    print(f"  {'component':12s} {'stepper':>8s} {'three':>8s} {'gather':>8s}")
    totals = [0.0, 0.0, 0.0]
    for w in wires:
        component = w.handle.component
        component._step = lambda t, dt: None  # the instance's no-op hides the class's physics
        values = w.gather(flat)
        advance = component.stepper([inp for inp, _, _ in orchestrator._routes[w.name]], dt)

        def three(w=w, values=values, step=component.step) -> tuple:  # noqa: ANN001
            if w.setter is not None:
                w.setter(values)
            step(t_ns, dt)
            return w.read()

        row = [
            best_us(lambda advance=advance, values=values: advance(values, t_ns)),
            best_us(three),
            best_us(lambda w=w: w.gather(flat)),
        ]
        totals = [a + b for a, b in zip(totals, row)]
        print(f"  {w.name:12s} " + " ".join(f"{v:8.2f}" for v in row))
    print(f"  {'sum':12s} " + " ".join(f"{v:8.2f}" for v in totals))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

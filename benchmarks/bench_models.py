"""Benchmark: the cost of one call of each hot model function, against its budget.

The budgets are the per-call targets the models were designed to (docs/performance.md): they
used to be asserted in timed unit tests, which fail on a loaded machine and prove nothing on a
quiet one, so they are measured here instead and printed with the ratio to the budget:

    .venv/bin/python benchmarks/bench_models.py [--repeat 5]

Each figure is the best of ``--repeat`` loops (CPU time per call), so a busy machine inflates
it less than the wall time.
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from collections.abc import Callable

#: 1990-04-15, the thesis epoch's day (UT days since 1970)
DAY = 640180800 // 86400
F107 = 110.634


def _best_cpu_per_call(fn: Callable[[int], object], number: int, repeat: int) -> float:
    best = math.inf
    for r in range(repeat):
        c0 = time.process_time()
        for i in range(number):
            fn(r * number + i)
        best = min(best, (time.process_time() - c0) / number)
    return best


def _cases():  # noqa: ANN202 - (name, budget s, calls per loop, function of the call index)
    from components.constants import E_CHARGE, K_B, M_E, MU_EARTH, R_EARTH
    from components.models import operating as op
    from components.models.atmosphere import MSISAtmosphere
    from components.models.bare import bare_generator_max_power, bare_scales, bare_thruster
    from components.models.cathode import CathodeModel
    from components.models.contactor import ContactorAnode
    from components.models.igrf import IGRF, decimal_year_to_unix
    from components.models.impedance import radiation_impedance
    from components.models.ionosphere import PyIRIIonosphere

    igrf = IGRF(decimal_year_to_unix(1990.3))
    iono = PyIRIIonosphere(F107, lat_half_width=math.radians(4.0), alt_margin=80e3)
    iono.grid.prepare(DAY, 0.0, 300e3)
    msis = MSISAtmosphere(F107, ap=4.0, lat_half_width=math.radians(6.0), alt_margin=80e3)
    msis.grid.prepare(DAY, 0.0, 300e3)
    t_day = DAY * 86400.0

    # the Fig. 21a conditions: 1 A hollow-cathode contactor, 20 km tether, 4.5 kV induced
    j, b, v_ind, r_t, length = 5e-3, 3e-5, 4500.0, 99.0, 20e3
    n_e = j / (E_CHARGE * math.sqrt(K_B * 1500.0 / (2 * math.pi * M_E)))
    circuit = op.ContactorCircuit(
        v_ind,
        r_t,
        radiation_impedance(n_e, "fit_3m").value,
        ContactorAnode(1.0, b, j, 40.0, 1.0),
        CathodeModel(n_e, 5.0),
        length,
    )

    # a 20 km bare aluminium wire of 2 mm at 200 K, n_e = 5e11 m-3 (the OML reference cases)
    def bare(v: float) -> dict:
        sigma = 1.0 / ((-0.1497 + 3.8885e-3 * 200.0 + 2.3237e-5 * 200.0**2) * 1e-8)
        i0 = E_CHARGE * math.sqrt(2.0 * 5.0 * E_CHARGE / M_E) * 4.0 * math.pi * 0.05**2 * 5e11
        return dict(
            induced_voltage=v,
            length=20e3,
            scales=bare_scales(5e11, v / 20e3, sigma, math.pi * 1e-6, 2e-3),
            cathode_drop=lambda current: max(0.0, 5.0 * math.log(current / i0)) if current > 0 else 0.0,
            impedance=0.055 - 0.168 * 0.5**-1.2 + 0.911 / 0.5,
        )

    gen, thr = bare(4500.0), bare(4000.0)
    b_perp = thr["scales"].motional_field / math.sqrt(MU_EARTH / (R_EARTH + 300e3))
    return [
        ("IGRF field at a point (field_eci)", 60e-6, 3000, lambda i: igrf.field_eci(6678e3, 0.01, 0.001 * i, 0.3)),
        (
            "PyIRI n_e interpolated from the day grid",
            30e-6,
            5000,
            lambda i: iono.electron_density(t_day + 10.0 * i, 0.001 * i, 0.01, 300e3),
        ),
        ("NRLMSIS density interpolated", 50e-6, 5000, lambda i: msis.density(t_day + 10.0 * i, 0.001 * i, 0.01, 300e3)),
        ("contactor maximum power (Fig. 21a)", 0.3e-3, 200, lambda i: op.generator_max_power(circuit)),
        ("bare generator maximum power", 1e-3, 20, lambda i: bare_generator_max_power(**gen)),
        (
            "bare thruster at a 1 N cap",
            0.3e-3,
            20,
            lambda i: bare_thruster(bare_length=2e3, magnetic_field_perp=b_perp, thrust_cap=1.0, **thr),
        ),
    ]


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=5)
    args = parser.parse_args(argv)
    if args.repeat < 1:
        parser.error(f"--repeat must be ≥ 1, got {args.repeat}")
    print("edtsim model call costs (best CPU time per call of each loop)")
    print(f"  {'call':<44} {'µs/call':>9} {'budget µs':>10} {'× budget':>9}")
    over = 0
    for name, budget, number, fn in _cases():
        cost = _best_cpu_per_call(fn, number, args.repeat)
        over += cost > budget
        print(f"  {name:<44} {cost * 1e6:>9.1f} {budget * 1e6:>10.0f} {cost / budget:>9.2f}")
    print(f"  {over} call(s) over budget")
    return 0


if __name__ == "__main__":
    sys.exit(main())

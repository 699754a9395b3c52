"""The compiled kernels (components/models/compiled.py) give the pure path's results bit for bit.

The pure functions are the reference: on many random contactor circuits the numba Brent search
returns exactly what ``maximize_scalar`` returns on the circuit's P(I) closure, and on many
random element sets and force combinations the numba RK4 returns exactly ``Orbit._rk4`` with the
``_rates_function`` closure.  Skipped when numba is off (``EDTSIM_NUMBA=0``) or not installed.
"""

from __future__ import annotations

import math
import random

import pytest

from components.constants import R_EARTH
from components.models import compiled
from components.models import equinoctial as eq
from components.models import operating as op
from components.models.cathode import CathodeModel, IdealCathode
from components.models.contactor import ContactorAnode
from components.orbit import Orbit

pytestmark = pytest.mark.skipif(not compiled.ENABLED, reason="numba off (EDTSIM_NUMBA=0) or not installed")

N_CASES = 400


def _random_circuit(rng: random.Random) -> op.ContactorCircuit:
    f = rng.choice([1.0, 0.99999, 0.999, 0.9, 0.5, 0.1, 0.01])
    ion = 10 ** rng.uniform(-2.0, 1.3)
    anode = ContactorAnode(ion, 10 ** rng.uniform(-5.5, -4.3), 10 ** rng.uniform(-5.0, -2.0), 40.0, f)
    cathode = IdealCathode() if rng.random() < 0.2 else CathodeModel(10 ** rng.uniform(9.0, 13.0), 5.0)
    r_t = 0.0 if rng.random() < 0.1 else 10 ** rng.uniform(0.0, 3.5)
    return op.ContactorCircuit(10 ** rng.uniform(0.5, 4.5), r_t, rng.uniform(0.0, 40.0), anode, cathode, 2e4)


def test_contactor_max_power_kernel_is_maximize_scalar_bit_for_bit():
    """Random circuits (eq. 24 and eq. 59a from f = 1 to 0.01, both cathode models, R_T = 0 to
    3 kΩ, V_ind 3 V to 30 kV): the same (I, P, converged) bits, so the same search path."""
    rng = random.Random(20261218)
    solved = 0
    for _ in range(N_CASES):
        c = _random_circuit(rng)
        i0 = c.ion_current
        if c.induced_voltage - c.loss_function(i0) <= 0.0:
            continue
        hi = c.upper_current(c.induced_voltage)
        for xtol, rtol in ((1e-9 * max(1.0, i0), 1e-10), (0.0, 1e-14)):
            pure = op.maximize_scalar(c.power_function, i0, hi, xtol=xtol, rtol=rtol)
            assert compiled.contactor_max_power(i0, hi, xtol, rtol, 200, *c.kernel_args) == pure
        solved += 1
    assert solved > N_CASES // 2


def test_generator_max_power_uses_the_kernel_and_the_pure_path_agrees(monkeypatch):
    """The solver behind ``generator_max_power``: the kernel's operating point equals the pure one."""
    rng = random.Random(7)
    for _ in range(100):
        c = _random_circuit(rng)
        fast = op.generator_max_power(c)
        monkeypatch.setattr(c, "kernel_args", None)
        assert op.generator_max_power(c) == fast
        monkeypatch.undo()


def _random_elements(rng: random.Random) -> tuple[float, ...]:
    e = rng.choice([0.0, 1e-4, 0.01, 0.3, 0.85])
    varpi = rng.uniform(-math.pi, math.pi)
    t = math.tan(0.5 * rng.uniform(0.0, math.radians(120.0)))
    raan = rng.uniform(0.0, 2.0 * math.pi)
    a = R_EARTH + rng.uniform(250e3, 3000e3) / (1.0 - e)
    return (
        a,
        e * math.sin(varpi),
        e * math.cos(varpi),
        t * math.sin(raan),
        t * math.cos(raan),
        rng.uniform(-50.0, 5000.0),
    )


def test_orbit_rk4_kernel_is_the_pure_rk4_bit_for_bit():
    """Random elements (e = 0 to 0.85, i up to 120°, long runs' large l) under every combination of
    J2–J4, drag and the EM force, with and without the start terms, 1–3 substeps: the same bits."""
    rng = random.Random(1980)
    o = Orbit()
    o.initialize(0)
    for case in range(N_CASES):
        o.gravity.degree = rng.choice([2, 3, 4])
        rho = rng.choice([0.0, 10 ** rng.uniform(-14.0, -9.0)])
        force = rng.choice([(0.0, 0.0, 0.0), (rng.uniform(-5, 5), rng.uniform(-5, 5), rng.uniform(-5, 5))])
        o.set_inputs({"rho_atm": rho, "f_em_eci": force})
        forces = tuple(m for m in o._active_forces() if m is not o.gravity or case % 5)  # also without gravity
        rates = o._rates_function(forces)
        y = _random_elements(rng)
        h = rng.choice([1.0, 10.0, 30.0])
        n = rng.choice([1, 1, 2, 3])
        known = (eq.true_longitude_terms(*y[:3], y[5]), eq.equinoctial_basis(y[3], y[4]))
        for start in (None, known):
            pure = o._rk4(rates, 0.0, h, y, start)
            for k in range(1, n):
                pure = o._rk4(rates, k * h, h, pure)
            first = start[0] if start is not None else (0.0, 0.0, 0.0)
            assert compiled.orbit_rk4(h, n, *y, first, o._kernel_forces(forces)) == (*pure, True)


def test_an_extra_force_model_selects_the_pure_path():
    o = Orbit()
    o.initialize(0)
    assert o._kernel_forces(o._active_forces()) is not None
    o.extra_forces.append(object())
    assert o._kernel_forces(o._active_forces()) is None

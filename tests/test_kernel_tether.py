"""The compiled tether kernel (components/kernels/tether.pyx) against the pure-Python reference, bit for bit.

Hundreds of random circuits and thermal cases, every branch: eq. 24 and eq. 59a (with the FLAG N5
guard), the eqs 82–83 cathode (inside and outside its guard) and the ideal cathode, no operating
point, the maximum at I_ia0, converged and not, the case the kernel hands back to the pure path
(no bracket end: the same error), and the temperature integration's fixed sub-steps, its
adaptive fallback and its error.  The pure path is the reference: ``_K = None`` in the modules.
"""

from __future__ import annotations

import contextlib
import dataclasses
import math
import os
import random
import struct

import pytest

from components import kernels
from components import tether as tether_module
from components.constants import OMEGA_EARTH_SIDEREAL
from components.contract import NS_PER_S, StepError
from components.models import operating as op
from components.models.cathode import CathodeModel, IdealCathode
from components.models.contactor import ContactorAnode, _eq59a
from components.modes import Mode
from components.tether import Tether

K = kernels.load("tether")


def test_kernel_is_compiled_in_ci():
    """In CI (``CI`` set) the kernel must be built: a missing build fails loudly there."""
    if not os.environ.get("CI"):
        pytest.skip("outside CI a missing build only skips the comparisons")
    assert K is not None, kernels.status()["tether"]


needs_kernel = pytest.mark.skipif(K is None, reason=f"tether kernel: {kernels.status()['tether']}")


@contextlib.contextmanager
def pure_path():
    """The pure-Python reference: no kernel in the operating-point solvers nor in the component."""
    saved = op._K, tether_module._K
    op._K = tether_module._K = None
    try:
        yield
    finally:
        op._K, tether_module._K = saved


def bits(value):
    """A value with every float replaced by its bit pattern (−0.0 ≠ 0.0, NaN == NaN)."""
    if isinstance(value, float):
        return struct.pack("<d", value)
    if isinstance(value, (tuple, list)):
        return tuple(bits(v) for v in value)
    if dataclasses.is_dataclass(value):
        return tuple((f.name, bits(getattr(value, f.name))) for f in dataclasses.fields(value))
    if isinstance(value, dict):
        return {k: bits(v) for k, v in value.items()}
    return value


FRACTIONS = (1.0, 1.0 - 1e-10, 0.99999, 0.999, 0.9, 0.5, 0.2, 0.05, 0.01, 1e-3)  # ≤ 0.02: the N5 guard


def random_circuit(rng: random.Random) -> op.ContactorCircuit:
    """A contactor circuit over wide ranges: both anode equations, both cathode models, weak and
    strong generators (V_ind from below the losses at I_ia0 to 30 kV), R_T + Z_I from 0."""
    ion = 10.0 ** rng.uniform(-2.0, 1.0)
    anode = ContactorAnode(
        ion,
        rng.uniform(1e-5, 6e-5),
        10.0 ** rng.uniform(-4.0, -1.5),
        rng.choice((4.0, 40.0, 131.0)),
        rng.choice(FRACTIONS),
    )
    if rng.random() < 0.25:
        cathode = IdealCathode()
    else:  # α from 7e-6 A to 7 A: the optimum inside and outside the cathode guard
        cathode = CathodeModel(10.0 ** rng.uniform(9.0, 15.0), rng.uniform(1.0, 10.0))
    v_ind = 10.0 ** rng.uniform(-3.0, 4.5)
    resistance = 0.0 if rng.random() < 0.1 else rng.uniform(0.0, 300.0)
    impedance = 0.0 if rng.random() < 0.1 else rng.uniform(0.0, 5.0)
    return op.ContactorCircuit(v_ind, resistance, impedance, anode, cathode, 20e3)


def pure_search(circuit):
    with pure_path():
        return op._max_power_search(circuit)


@needs_kernel
def test_max_power_search_equals_the_pure_path_on_random_circuits():
    rng = random.Random(12)
    seen = {"eq24": 0, "eq59a": 0, "ideal": 0, "eq82": 0, "none": 0, "at_i0": 0, "cathode_guard": 0, "failed": 0}
    for _ in range(600):
        c = random_circuit(rng)
        status, i_opt, p_opt, ok = K.max_power(*c.kernel_args())
        expected = pure_search(c)
        assert status in (0, 1)
        if expected is None:
            assert status == 0
            seen["none"] += 1
            continue
        assert bits((i_opt, ok)) == bits(expected)
        assert bits(p_opt) == bits(c.power_function(i_opt))
        seen["eq24" if c.anode.uses_eq24 else "eq59a"] += 1
        seen["ideal" if isinstance(c.cathode, IdealCathode) else "eq82"] += 1
        seen["at_i0"] += i_opt == c.ion_current
        seen["cathode_guard"] += c.cathode.guard_active(i_opt)
        seen["failed"] += not ok
    assert min(v for k, v in seen.items() if k != "failed") >= 5, seen


@needs_kernel
def test_maximize_power_equals_maximize_scalar_converged_or_not():
    """Brent's loop itself, on random brackets, tolerances and iteration limits (most of them
    too few: not converged)."""
    rng = random.Random(1212)
    converged = {True: 0, False: 0}
    for _ in range(400):
        c = random_circuit(rng)
        i0 = c.ion_current
        a = i0 * rng.uniform(0.5, 1.0)
        b = a + 10.0 ** rng.uniform(-6.0, 2.0)
        xtol = 10.0 ** rng.uniform(-14.0, -3.0)
        rtol = rng.choice((1e-10, 1e-14, 0.0))
        maxiter = rng.choice((0, 1, 2, 3, 5, 8, 13, 200))
        got = K.maximize_power(a, b, xtol, rtol, maxiter, *c.kernel_args())
        assert bits(got) == bits(op.maximize_scalar(c.power_function, a, b, xtol, rtol, maxiter))
        converged[got[2]] += 1
    assert min(converged.values()) >= 50, converged


@needs_kernel
def test_generator_operating_points_equal_the_pure_path():
    """Whole operating points: maximum power (the kernel's search and anode terms), the power-limited
    root and the thruster points (which use the kernel's anode terms)."""
    rng = random.Random(7)
    guards = 0
    for _ in range(300):
        c = random_circuit(rng)
        got = op.generator_max_power(c)
        limit = rng.uniform(0.0, 1.2) * got.load_power
        got_limited = op.generator_at_power(c, limit, got)
        requested = c.ion_current * rng.uniform(0.5, 20.0)
        got_thruster = op.thruster_at_current(c, requested)
        with pure_path():
            pure = op.generator_max_power(c)
            assert bits(got) == bits(pure)
            assert bits(got_limited) == bits(op.generator_at_power(c, limit, pure))
            assert bits(got_thruster) == bits(op.thruster_at_current(c, requested))
        guards += bool(got_thruster.flags & op.FLAG_ANODE_GUARD) + bool(got.flags & op.FLAG_CATHODE_GUARD)
    assert guards >= 5


@needs_kernel
def test_anode_terms_equal_drop_and_guard_and_cloud_radius():
    """Both guard branches of eq. 59a (FLAG N5), which need a low ionization fraction: r1 ≤ k (the
    log term dropped) and r1 > k with a bracket ≤ 0 (r1 within about 1 % of k: rare, searched
    for); both give φ0 = 0 (for r1 ≤ k the bracket without its log term is < 0).  Eq. 24, and
    I ≤ I_ia0."""
    rng = random.Random(24)
    seen = {"eq24": 0, "eq59a": 0, "log_dropped": 0, "bracket": 0, "below_i0": 0}
    for draw in range(300_000):
        low_f = draw >= 2000  # after the general draws: the search for the rare branch
        f = 10.0 ** rng.uniform(-4.0, -1.5) if low_f else rng.choice(FRACTIONS)
        anode = ContactorAnode(
            10.0 ** rng.uniform(-2.0, 1.5), rng.uniform(1e-5, 6e-5), 10.0 ** rng.uniform(-5.0, -1.0), 40.0, f
        )
        i0 = anode.ion_current
        current = i0 + 10.0 ** rng.uniform(-14.0, 0.0 if low_f else 2.0)
        if not low_f and rng.random() < 0.1:
            current = rng.choice((i0, i0 * rng.uniform(0.0, 1.0)))
        got = K.anode_terms(current, *anode.drop_factors())
        if low_f and not got[1]:
            continue
        drop, guard = anode.drop_and_guard(current)
        assert bits(got) == bits((drop, guard, anode.cloud_radius(current)))
        assert got[0] == anode.drop_function()(current)
        if current <= i0:
            seen["below_i0"] += 1
        elif guard:
            a = anode
            terms = _eq59a(current, i0, a.alpha_bar, a.alpha, a.exp_neg_alpha_bar, a.beta52, a.j_e_sat)
            seen["log_dropped" if math.sqrt(terms[4]) <= terms[3] else "bracket"] += 1
        elif not low_f:
            seen["eq24" if anode.uses_eq24 else "eq59a"] += 1
        if low_f and seen["bracket"] >= 10:
            break
    assert min(seen.values()) >= 10, seen


@needs_kernel
def test_no_bracket_end_gives_the_pure_path_error():
    """V_ind = ∞ with eq. 59a: no current reaches the loss voltage; the kernel hands the case back
    (status −1) and the pure path raises, as it does without the kernel."""
    c = op.ContactorCircuit(math.inf, 99.0, 0.3, ContactorAnode(1.0, 3e-5, 5e-3, 40.0, 0.5), CathodeModel(5e11), 20e3)
    assert K.max_power(*c.kernel_args())[0] == -1
    with pytest.raises(ValueError, match="no current reaches the loss voltage"):
        op.generator_max_power(c)
    with pure_path(), pytest.raises(ValueError, match="no current reaches the loss voltage"):
        op.generator_max_power(c)


def test_another_cathode_object_takes_the_pure_path():
    class Tabled:
        def drop(self, current):
            return 3.0 * math.sqrt(current)

        def guard_active(self, current):
            return False

    c = op.ContactorCircuit(4500.0, 99.0, 0.3, ContactorAnode(1.0, 3e-5, 5e-3, 40.0, 1.0), Tabled(), 20e3)
    assert c.kernel_args() is None
    got = op.generator_max_power(c)
    with pure_path():
        assert bits(got) == bits(op.generator_max_power(c))
    assert got.has_operating_point and got.cathode_drop == 3.0 * math.sqrt(got.current)


@needs_kernel
def test_geometry_equals_the_pure_path():
    """Both velocity frames, v = 0 (v̂ = 0), and inputs the kernel hands back: ints (Python's exact
    int products), r = 0 (the pure path's error), an unknown frame (its error)."""
    rng = random.Random(2)
    for _ in range(500):
        r = tuple(rng.uniform(-7e6, 7e6) for _ in range(3))
        v = (0.0, 0.0, 0.0) if rng.random() < 0.05 else tuple(rng.uniform(-8e3, 8e3) for _ in range(3))
        b = tuple(rng.uniform(-5e-5, 5e-5) for _ in range(3))
        frame = rng.choice(op.VELOCITY_FRAMES)
        length = rng.uniform(1e3, 1e5)
        w = rng.choice((OMEGA_EARTH_SIDEREAL, rng.uniform(-1e-3, 1e-3)))
        got = op.tether_geometry(r, v, b, length, frame, w)
        assert K.geometry(r, v, b, length, frame == "corotating", w) is not None
        assert bits(got) == bits(op._tether_geometry(r, v, b, length, frame, w))
    ints = ((7_000_000_123, 3, 0), (1, 7_700, 0), (0, 0, 3))
    assert K.geometry(*ints, 2e4, False, 0.0) is None
    assert bits(op.tether_geometry(*ints, 2e4)) == bits(op._tether_geometry(*ints, 2e4, "inertial", 0.0))
    assert K.geometry((0.0, 0.0, 0.0), (1.0, 0.0, 0.0), (0.0, 0.0, 1e-5), 2e4, False, 0.0) is None
    with pytest.raises(ValueError, match="zero vector"):
        op.tether_geometry((0.0, 0.0, 0.0), (1.0, 0.0, 0.0), (0.0, 0.0, 1e-5), 2e4)
    with pytest.raises(ValueError, match="velocity_frame 'plasma'"):
        op.tether_geometry((7e6, 0.0, 0.0), (1.0, 0.0, 0.0), (0.0, 0.0, 1e-5), 2e4, "plasma")


# --------------------------------------------------------------------------------------
# Temperature integration
# --------------------------------------------------------------------------------------


def random_conductor(rng: random.Random) -> dict:
    """Conductor parameters: 1–100 km, 0.1–10 mm, 1–7 tethers, fixed or computed R_T, superconducting."""
    superconducting = rng.random() < 0.1
    length = 10.0 ** rng.uniform(3.0, 5.0)
    return {
        "length": length,
        "bare_length": min(2000.0, length),
        "diameter": 10.0 ** rng.uniform(-4.0, -2.0),
        "n_tethers": rng.choice((1, 1, 2, 7)),
        "superconducting": superconducting,
        "fixed_resistance": 0.0 if superconducting or rng.random() < 0.7 else rng.uniform(1.0, 500.0),
    }


def random_tether(rng: random.Random) -> Tether:
    params = {
        **random_conductor(rng),
        "aero_heating": rng.random() < 0.8,
        "thermal_max_substep": rng.choice((10.0, 1.0, 60.0, 600.0)),
        "specific_heat": rng.uniform(300.0, 1500.0),
        "emissivity": rng.uniform(0.05, 1.0),
        "absorptivity": rng.uniform(0.05, 1.0),
        "thermal_expansion": rng.uniform(0.0, 3e-5),
    }
    return Tether(**params)


def random_thermal_case(rng: random.Random, t: Tether) -> float:
    """Random state and inputs on ``t``; returns a step dt (s)."""
    t.inputs.update(
        in_eclipse=rng.random() < 0.4,
        cos_zenith=rng.choice((rng.uniform(-1.0, 1.0), 1.0, -1.0, 0.0)),
        earth_view_factor=rng.uniform(0.0, 0.5),
        rho_atm=rng.choice((0.0, 10.0 ** rng.uniform(-13.0, -9.0))),
        r_eci=tuple(rng.uniform(-7e6, 7e6) for _ in range(3)),
        v_eci=tuple(rng.uniform(-8e3, 8e3) for _ in range(3)),
    )
    cap = t._conductor.mass_single * t.params["specific_heat"]
    # up to 20 K/s of ohmic heating: the fixed sub-steps go unstable, the adaptive ones end quickly
    fast = rng.random() < 0.15
    t._temperature = rng.uniform(150.0 if fast else 20.0, 600.0)
    t._ohmic_heat = cap * rng.uniform(2.0, 20.0) if fast else rng.choice((0.0, 10.0 ** rng.uniform(0.0, 4.0)))
    t._ohmic_resistance = rng.choice((0.0, t._resistance(t._temperature), rng.uniform(1.0, 300.0)))
    if fast:
        return rng.choice((10.0, 60.0))
    return rng.choice((0.0, 1.0, 10.0, 60.0, 600.0))


def outcome(fn, *args):
    try:
        return fn(*args)
    except (ValueError, ArithmeticError) as exc:
        return f"{type(exc).__name__}: {exc}"


@needs_kernel
def test_temperature_integration_equals_the_pure_path():
    rng = random.Random(97)
    seen = {"kernel": 0, "handed_back": 0, "error": 0}
    for _ in range(120):
        t = random_tether(rng)
        for _ in range(5):
            dt = random_thermal_case(rng, t)
            raw = t._integrate_temperature_compiled(dt)
            expected = outcome(t._integrate_temperature_pure, dt)
            assert bits(outcome(t._integrate_temperature, dt)) == bits(expected)
            if raw == raw:
                assert bits(raw) == bits(expected)
                seen["kernel"] += 1
            else:
                seen["error" if isinstance(expected, str) else "handed_back"] += 1
    assert seen["kernel"] >= 300 and seen["handed_back"] >= 5, seen


@needs_kernel
def test_temperature_cases_the_kernel_hands_back_give_the_pure_result_or_error():
    """An overflow of T³ or of V_rel² (OverflowError in Python) and T = 0 (the adaptive path's
    error): NaN from the kernel, then the pure path's own error."""
    t = Tether()
    t.initialize(0)
    v0 = t.inputs["v_eci"]
    cases = [  # (v, T, the pure path's error)
        (v0, 1e103, "OverflowError"),  # T³
        ((1e200, 0.0, 0.0), 200.0, "OverflowError"),  # V_rel²
        (v0, 0.0, "ValueError: tether temperature 0.0 K"),  # T = 0: the adaptive sub-steps refuse
    ]
    for v, temperature, error in cases:
        t.inputs["v_eci"] = v
        t._temperature = temperature
        raw = t._integrate_temperature_compiled(10.0)
        expected = outcome(t._integrate_temperature_pure, 10.0)
        assert raw != raw and expected.startswith(error)
        assert outcome(t._integrate_temperature, 10.0) == expected
    assert t._integrate_temperature_compiled(0.0) == t._temperature


# --------------------------------------------------------------------------------------
# The component: steps with and without the kernel
# --------------------------------------------------------------------------------------

MODES = (Mode.GENERATOR_MAX_POWER, Mode.GENERATOR_LIMITED, Mode.GENERATOR_FIXED_LOAD, Mode.THRUSTER_POWER, Mode.IDLE)


@needs_kernel
@pytest.mark.parametrize("anode_model", ["contactor", "bare_contactor"])
def test_component_steps_equal_the_pure_path(anode_model):
    rng = random.Random(len(anode_model))
    steps = 0
    for _ in range(12):
        params = {
            "anode_model": anode_model,
            "ionization_fraction": rng.choice(FRACTIONS),
            "cathode_model": rng.choice(("contactor", "ideal")),
            "n_tethers": rng.choice((1, 3)),
        }
        fast = Tether(**params)
        with pure_path():
            pure = Tether(**params)
        assert fast._thermal_kernel is not None and pure._thermal_kernel is None
        modes = MODES if anode_model == "contactor" else MODES[:3]
        inputs = []
        for _ in range(8):
            inputs.append(
                {
                    "mode": int(rng.choice(modes)),
                    "ion_current_cmd": rng.uniform(0.2, 3.0),
                    "ion_current_cap_cmd": rng.uniform(0.2, 6.0),
                    "power_upper_cmd": rng.uniform(1e3, 40e3),
                    "power_lower_cmd": rng.uniform(0.0, 30e3),
                    "load_resistance_cmd": rng.uniform(10.0, 2000.0),
                    "setpoint_cmd": rng.uniform(0.0, 20e3),
                    "n_e": 10.0 ** rng.uniform(10.0, 12.5),
                    "j_e_sat": 10.0 ** rng.uniform(-4.0, -2.0),
                    "in_eclipse": rng.random() < 0.4,
                    "cos_zenith": rng.uniform(-1.0, 1.0),
                    "b_eci": (rng.uniform(-1e-5, 1e-5), rng.uniform(-1e-5, 1e-5), rng.uniform(1e-5, 4e-5)),
                }
            )
        for comp, ctx in ((fast, contextlib.nullcontext), (pure, pure_path)):
            with ctx():
                comp.initialize(0)
                outs = [bits(comp.get_outputs())]
                for k, x in enumerate(inputs):
                    comp.set_inputs(x)
                    try:
                        comp.step(k * 10 * NS_PER_S, 10 * NS_PER_S)
                    except StepError as exc:  # the same error on both paths
                        outs.append(str(exc))
                        break
                    outs.append(bits(comp.get_outputs()))
            if comp is fast:
                fast_outs = outs
        assert fast_outs == outs
        steps += sum(not isinstance(o, str) for o in outs) - 1
    assert steps >= 60


# --------------------------------------------------------------------------------------
# The compiled step of a contactor tether at maximum power (ContactorStep)
# --------------------------------------------------------------------------------------


def typed_bits(outputs):
    """``bits`` of every output with its type (True ≠ 1, an int code ≠ a float)."""
    return {k: (type(v).__name__, bits(v)) for k, v in outputs.items()}


def random_step_params(rng: random.Random) -> dict:
    """A contactor tether over wide ranges: every impedance model and clamp, both cathode models
    (α from far below to far above the current: its guard), both anode equations (the N5 guard),
    fixed or computed R_T, superconducting, both velocity frames, ᾱ limits that flag."""
    return {
        **random_conductor(rng),
        "thermal_expansion": rng.uniform(0.0, 3e-5),
        "velocity_frame": rng.choice(("inertial", "corotating")),
        "gas_molecular_weight": rng.choice((4.0, 40.0, 131.0)),
        "ionization_fraction": rng.choice((*FRACTIONS, 0.01, 1e-3)),  # the N5 guard more often
        "gas_velocity": 10.0 ** rng.uniform(0.0, 3.0),
        "exit_radius": 10.0 ** rng.uniform(-3.0, 0.0),
        "sigma_en": 10.0 ** rng.uniform(-22.0, -19.0),
        "alpha_bar_limit": rng.choice((0.0, 0.3, 10.0)),
        "ion_current_step": rng.choice((0.1, 0.02, 0.5)),
        "cathode_model": rng.choice(("contactor", "contactor", "ideal")),
        "cathode_electron_temperature": rng.uniform(0.5, 20.0),
        "cathode_exit_radius": 10.0 ** rng.uniform(-3.0, 0.5),
        "cathode_mass_flow_model": rng.choice(("thesis", "acoustic")),
        "impedance_model": rng.choice(("fit_3m", "fit_1m", "fit_0_5m", "fixed")),
        "impedance_fixed": rng.choice((0.0, rng.uniform(0.0, 300.0))),
        "impedance_x_min": rng.choice((0.05, 1e-3)),
        "impedance_x_max": rng.choice((5.0, 1000.0)),
    }


#: log10 ranges of the set points: A, N, V, W
SETPOINTS = {
    Mode.GENERATOR_MAX_POWER: (0.0, 1.0),
    Mode.GENERATOR_FIXED_LOAD: (0.0, 1.0),
    Mode.THRUSTER_CURRENT: (-3.0, 1.5),
    Mode.THRUSTER_THRUST: (-3.0, 1.0),
    Mode.THRUSTER_VOLTAGE: (1.0, 4.5),
    Mode.THRUSTER_POWER: (-1.0, 5.0),
    Mode.GENERATOR_LIMITED: (0.0, 1.0),
    Mode.IDLE: (0.0, 1.0),
}


def random_step_inputs(rng: random.Random) -> dict:
    """Inputs of one step the compiled step takes (every mode of ``KINDS``, set points from ≤ 0 to
    far above I_ia0 or V_PS(I_ia0), R_L from 0, the pure path's error, up; the limited generator's
    limits and I_ia0 cap): |B| from 1e-9 T (no generator point) to 6e-5 T, or along û_r (no thrust)."""

    def direction(scale):
        v = [rng.gauss(0.0, 1.0) for _ in range(3)]
        n = math.sqrt(sum(c * c for c in v))
        return tuple(scale * c / n for c in v)

    mode = rng.choice((Mode.GENERATOR_MAX_POWER, *(Mode[name] for name in K.KINDS)))
    ion = 10.0 ** rng.uniform(-2.0, 1.0)
    r = direction(rng.uniform(6.6e6, 7.5e6))
    b = direction(1e-9 if rng.random() < 0.15 else 10.0 ** rng.uniform(-6.0, -4.2))
    if mode is Mode.THRUSTER_THRUST and rng.random() < 0.1:
        r, b = (7e6, 0.0, 0.0), (3e-5, 0.0, 0.0)  # B along the tether, B⊥ = 0: no thrust
    idle_dark = mode is Mode.IDLE and rng.random() < 0.5  # IDLE needs no plasma, field or contactor
    if idle_dark:
        b = (0.0, 0.0, 0.0)
    return {
        "mode": int(mode),
        "setpoint_cmd": rng.choice((0.0, -1.0)) if rng.random() < 0.15 else 10.0 ** rng.uniform(*SETPOINTS[mode]),
        "load_resistance_cmd": 0.0 if rng.random() < 0.1 else 10.0 ** rng.uniform(-1.0, 4.0),
        # the limited generator: UL from below P(I_ia0) up, LL from 0 (no ramp) to above P_max at the cap
        "power_upper_cmd": 10.0 ** rng.uniform(-1.0, 4.5),
        "power_lower_cmd": rng.choice((0.0, 10.0 ** rng.uniform(-1.0, 4.5))),
        "r_eci": r,
        "v_eci": direction(rng.uniform(7.0e3, 8.0e3)),
        "b_eci": b,
        "n_e": 0.0 if idle_dark else 10.0 ** rng.uniform(9.0, 14.5),
        "j_e_sat": 0.0 if idle_dark else 10.0 ** rng.uniform(-5.0, -1.5),
        "ion_current_cmd": 0.0 if idle_dark else ion,
        "ion_current_cap_cmd": rng.choice((ion, ion * rng.uniform(1.0, 3.0), ion + rng.uniform(0.0, 1.0))),
    }


def step_pair(params):
    """The same tether with the compiled step and on the pure path (no kernel at all)."""
    fast = Tether(**params)
    with pure_path():
        pure = Tether(**params)
    assert fast._contactor_step is not None and pure._contactor_step is None
    return fast, pure


def solve_both(fast, pure, inputs, temperature):
    """(compiled outputs and state, pure outputs and state, the compiled step took the case);
    an error as its message."""
    results = []
    for comp, ctx in ((fast, contextlib.nullcontext), (pure, pure_path)):
        comp.inputs.update(inputs)
        comp._temperature = temperature
        comp.outputs = {}
        with ctx():
            try:
                comp._solve(0)
            except (StepError, ValueError, ArithmeticError) as exc:
                results.append(f"{type(exc).__name__}: {exc}")
                continue
        results.append((typed_bits(comp.outputs), bits((comp._ohmic_heat, comp._ohmic_resistance))))
    fast.outputs = {}
    took = fast._contactor_step.solve(fast.inputs, fast.outputs, temperature) is not None
    return results[0], results[1], took


def test_step_flags_are_the_operating_point_flags():
    if K is None:
        pytest.skip(f"tether kernel: {kernels.status()['tether']}")
    assert K.FLAGS == {name: getattr(op, name) for name in K.FLAGS}


@needs_kernel
def test_contactor_step_equals_the_pure_path_on_random_tethers():
    rng = random.Random(2026)
    seen = dict.fromkeys(("point", "none", "b_perp_zero", "handed_back", *K.KINDS, *op.VALIDITY_BITS), 0)
    for _ in range(200):
        fast, pure = step_pair(random_step_params(rng))
        for _ in range(6):
            got, expected, took = solve_both(fast, pure, random_step_inputs(rng), rng.uniform(50.0, 700.0))
            assert got == expected
            if not took:  # R_L = 0 (the pure path's StepError), a root scipy's brentq refuses
                seen["handed_back"] += 1
                continue
            seen[Mode(fast.inputs["mode"]).name] += 1
            seen["point" if fast.outputs["has_operating_point"] else "none"] += 1
            seen["b_perp_zero"] += fast.outputs["b_perp"] == 0.0
            for name in op.decode_validity(fast.outputs["validity_code"]):
                seen[name] += 1
    needed = ("point", "none", "alpha_bar_over_limit", "impedance_clamped", "cathode_guard", "anode_guard")
    needed += ("ion_current_clipped", "thruster_off", "b_perp_zero", "power_limited", "ion_current_raised")
    needed += ("ion_current_at_cap", *K.KINDS)
    assert min(seen[k] for k in (*needed, "temperature_out_of_fit")) >= 10, str(seen)  # every branch
    assert seen["handed_back"] < 0.15 * sum(seen[k] for k in K.KINDS), str(seen)


@needs_kernel
def test_contactor_step_hands_back_what_it_does_not_take():
    """Another mode, a refused input (the pure path's StepError: R_L = 0 too), a vector of ints,
    the mode as an enum member, V_ind = ∞ (no bracket end: the pure path's error): nothing
    written, and Tether._solve gives the pure path's result or error."""
    fast, pure = step_pair({"ionization_fraction": 0.5})
    base = {**random_step_inputs(random.Random(5)), "mode": int(Mode.GENERATOR_MAX_POWER)}
    cases = [
        {"mode": int(Mode.GENERATOR_FIXED_LOAD), "load_resistance_cmd": 0.0},
        {"mode": int(Mode.BARE_THRUSTER)},
        {"mode": Mode.GENERATOR_MAX_POWER},
        {"n_e": 0.0},
        {"j_e_sat": 0.0},
        {"ion_current_cmd": -1.0},
        {"b_eci": (0.0, 0.0, 0.0)},
        {"r_eci": (0.0, 0.0, 0.0)},
        {"r_eci": (6778000, 0, 0)},
        {"v_eci": (0.0, 1e308, 0.0), "r_eci": (7e6, 0.0, 0.0), "b_eci": (0.0, 0.0, 0.1)},  # V_ind = ∞
    ]
    for change in cases:
        got, expected, took = solve_both(fast, pure, {**base, **change}, 290.0)
        assert not took and fast.outputs == {}, change
        assert got == expected, change
    assert isinstance(expected, str) and "no current reaches the loss voltage" in expected


@needs_kernel
def test_contactor_step_runs_the_baseline_steps():
    """The component's own steps (temperature and operating point, through the contract) equal the
    pure path's over 50 steps of varying inputs and modes."""
    rng = random.Random(8)
    fast, pure = step_pair({})
    for comp, ctx in ((fast, contextlib.nullcontext), (pure, pure_path)):
        with ctx():
            comp.initialize(0)
    for k in range(50):
        x = random_step_inputs(rng)
        x["b_eci"] = tuple(3e-5 * c / 1e-9 if abs(c) < 1e-8 else c for c in x["b_eci"])
        x["setpoint_cmd"] = max(x["setpoint_cmd"], 0.0)  # the contract's range
        x["load_resistance_cmd"] = x["load_resistance_cmd"] or 100.0  # R_L = 0 in FIXED_LOAD: a StepError
        outs = []
        for comp, ctx in ((fast, contextlib.nullcontext), (pure, pure_path)):
            with ctx():
                comp.set_inputs(x)
                comp.step(k * 10 * NS_PER_S, 10 * NS_PER_S)
            outs.append((typed_bits(comp.get_outputs()), bits(comp._temperature)))
        assert outs[0] == outs[1]

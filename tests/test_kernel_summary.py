"""The summary kernel (edtsim/kernels/summary.pyx) against the pure path of SummaryAccumulator: the
same summary, bit for bit, on random sample sequences, and the same errors."""

from __future__ import annotations

import functools
import math
import os
import random
import struct
from unittest import mock

import numpy as np
import pytest

from components.modes import Mode
from edtsim import analysis
from edtsim import kernels as app_kernels
from edtsim.analysis import _READ, _STATS, STRATEGY_CATEGORY, AnalysisError, SummaryAccumulator, missing_signals
from edtsim.memory import SpilledColumns

_K = app_kernels.load("summary")
IN_CI = bool(os.environ.get("CI"))
needs_kernel = pytest.mark.skipif(_K is None and not IN_CI, reason="summary kernel not built (pure path only)")
# values near the largest float overflow the summary's own sums (sizing.leveled_power): both paths alike
pytestmark = pytest.mark.filterwarnings("ignore:overflow encountered:RuntimeWarning")

BASE_TETHER = {"length0": 20e3, "diameter": 2e-3, "n_tethers": 1}
#: signals the accumulator does not read, mixed into the rows
OTHER = ("orbit.position", "environment.plasma_potential", "tether.anode_voltage")


def test_the_kernel_is_compiled_where_ci_runs():
    if not IN_CI:
        pytest.skip("outside CI a missing build takes the pure path")
    assert app_kernels.load("summary") is not None, app_kernels.status()


# --------------------------------------------------------------------------------------
# the two accumulators and their comparison
# --------------------------------------------------------------------------------------


def pair(params, signals, block=None):
    """(kernel, pure) accumulators of the same run; ``block``: SpilledColumns' block length."""
    series = SpilledColumns if block is None else functools.partial(SpilledColumns, block=block)
    with mock.patch.object(analysis, "SpilledColumns", series):
        kernel = SummaryAccumulator(params, 10.0, signals=signals)
        with mock.patch.object(analysis, "_K", None):
            pure = SummaryAccumulator(params, 10.0, signals=signals)
    assert kernel._kernel is not None and pure._kernel is None
    return kernel, pure


def bits(x):
    """A value with every float replaced by its bit pattern (−0.0 ≠ 0.0), every NaN by "nan",
    recursively.  A NaN's sign and payload are not compared: x86 hands on the first operand's NaN
    of an addition of two, and the C compiler picks the operand order of ``a + b`` (CPython's own
    ``float + float`` as well as the kernel's); the summary itself has no NaN (None instead)."""
    if isinstance(x, float):
        return "nan" if math.isnan(x) else ("float", struct.pack("<d", x))
    if isinstance(x, dict):
        return {k: bits(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return type(x)(bits(v) for v in x)
    return x


def internals(acc):
    """The pure-path state the summary is built from (after summary(): the kernel's copied in)."""
    stats = {name: [getattr(s, f) for f in s.__slots__] for name, s in acc._s.items()}
    fits = [[getattr(f, a) for a in f.__slots__] for f in (acc._fit_a, acc._fit_aop, acc._ecc)]
    angles = [[a.first, a.last, a.change] for a in (acc._inc, acc._raan, acc._aop)]
    prev = None if acc._prev is None else [(_STATS[acc._st.index(s)], v) for s, v in acc._prev]
    series = [a.tolist() for a in acc._series.arrays()]
    last = dict(sorted(acc._last.items()))
    return bits([stats, fits, angles, prev, series, last, acc._t_first, acc._t_prev, acc._has_load_power])


def outcome(fn):
    """fn()'s result as bit patterns, or its exception's type and text."""
    try:
        return ("ok", bits(fn()))
    except Exception as exc:  # noqa: BLE001 — the comparison is the point
        return ("raised", type(exc), str(exc))


def assert_same(kernel, pure):
    a, b = outcome(kernel.summary), outcome(pure.summary)
    assert a == b
    assert internals(kernel) == internals(pure)


def feed_both(kernel, pure, t, row, signals, how):
    """One sample to both (add_row with a tuple / a list, or add with a dict): the same outcome."""
    if how == "dict":
        values = dict(zip(signals, row))
        a, b = outcome(lambda: kernel.add(t, values)), outcome(lambda: pure.add(t, values))
    else:
        r = tuple(row) if how == "tuple" else list(row)
        a, b = outcome(lambda: kernel.add_row(t, r)), outcome(lambda: pure.add_row(t, r))
    assert a == b, (t, row)
    return a[0] == "ok"


# --------------------------------------------------------------------------------------
# random runs
# --------------------------------------------------------------------------------------

MODES = [int(m) for m in Mode]


def random_signals(rng, category):
    """_READ in a random order with other signals, some of the optional ones left out."""
    signals = list(_READ) + list(OTHER)
    for key in rng.sample(list(_READ), rng.randint(0, 8)):
        trial = [s for s in signals if s != key]
        if not missing_signals(category, trial):
            signals = trial
    rng.shuffle(signals)
    return signals


def number(rng, scale, special=0.12):
    """A value as a component may record it: mostly a float, sometimes None, NaN, ±inf, an int, a
    bool, a tuple (a vector: not a number for the summary), a NumPy scalar or a numeric string."""
    r = rng.random()
    if r >= special:
        return rng.uniform(-1.0, 1.0) * scale
    return rng.choice(
        [
            None,
            math.nan,
            math.inf,
            -math.inf,
            0.0,
            -0.0,
            rng.randint(-5, 5),
            True,
            False,
            (1.0, 2.0, 3.0),
            np.float64(rng.uniform(-1.0, 1.0) * scale),
            np.int32(rng.randint(-3, 3)),
            repr(rng.uniform(-1.0, 1.0) * scale),
            1e308,
        ]
    )


def random_mode(rng, category):
    r = rng.random()
    if r < 0.15:
        return None
    if r < 0.2:
        return rng.choice([Mode.GENERATOR_LIMITED, True, False, 3.7, np.int64(5), "1"])
    if category == "generator":
        return rng.choice([1, 2, 8, 0])
    if category == "thruster":
        return rng.choice([3, 4, 5, 6, 7, 0])
    return rng.choice(MODES)


class Angles:
    """Random walks of i, Ω, ω in [0, 2π) that wrap (and jump now and then)."""

    def __init__(self, rng):
        self.rng = rng
        self.v = [rng.uniform(0.0, 2 * math.pi) for _ in range(3)]

    def step(self):
        out = []
        for i, v in enumerate(self.v):
            d = self.rng.choice([self.rng.gauss(0.0, 0.3), self.rng.uniform(-7.0, 7.0)]) if i else 0.01
            self.v[i] = (v + d) % (2 * math.pi)
            out.append(self.v[i])
        return out


def random_row(rng, signals, category, angles, eccentricity):
    values = {
        "controller.mode": random_mode(rng, category),
        "environment.in_eclipse": rng.choice([True, False, True, False, None, 0, 1, 0.0, np.bool_(True)]),
        "tether.load_power": number(rng, 3e4),
        "tether.current": number(rng, 10.0),
        "tether.efficiency": number(rng, 1.0),
        "tether.thrust": number(rng, 1.0),
        "tether.supply_power": number(rng, 2e4),
        "orbit.speed": number(rng, 8e3),
        "orbit.along_track_force": number(rng, 1.0),
        "tether.force_along_track": number(rng, 1.0),
        "tether.induced_voltage": number(rng, 4e3),
        "environment.b_magnitude": abs(rng.gauss(3e-5, 1e-5)),
        "environment.n_e": number(rng, 1e12),
        "tether.ion_current": number(rng, 2.0),
        "orbit.orbital_period": 5550.0 + rng.random(),
        "orbit.semimajor_axis": number(rng, 7e6, special=0.03),
        "power.state_of_charge": number(rng, 1.0),
        "orbit.eccentricity": eccentricity * (1.0 + 0.1 * rng.random()),
        "orbit.inclination": None,
        "orbit.raan": None,
        "orbit.arg_perigee": None,
        "power.energy_unserved": number(rng, 1e6),
        "power.energy_spilled": number(rng, 1e6),
        "power.external_energy": number(rng, 1e6),
    }
    if rng.random() < 0.95:
        values["orbit.inclination"], values["orbit.raan"], values["orbit.arg_perigee"] = angles.step()
    if rng.random() < 0.03:
        values["orbit.eccentricity"] = rng.choice([None, math.nan, math.inf, 7])
    return [values.get(key, rng.random()) for key in signals]


def random_params(rng, strategy):
    params = {"controller": {"strategy": strategy}, "tether": dict(BASE_TETHER)}
    if rng.random() < 0.3:
        params["analysis"] = {"battery_model": "eta_b"}
    if rng.random() < 0.3:
        params["tether"]["anode_model"] = rng.choice(["contactor", "bare", "bare_contactor"])
    return params


def random_run(seed, n_samples, block=None, how=None):
    rng = random.Random(seed)
    strategy = rng.choice(list(STRATEGY_CATEGORY))
    category = STRATEGY_CATEGORY[strategy]
    signals = random_signals(rng, category)
    kernel, pure = pair(random_params(rng, strategy), signals, block)
    angles = Angles(rng)
    eccentricity = rng.choice([2e-4, 9.5e-4, 1e-3, 5e-3, 0.02])
    t = rng.uniform(-1e4, 1e6)
    for _ in range(n_samples):
        row = random_row(rng, signals, category, angles, eccentricity)
        way = how or rng.choice(["tuple", "tuple", "tuple", "dict"])
        assert feed_both(kernel, pure, t, row, signals, way)
        t += rng.choice([10.0, 10.0, 0.5, 1e-9 * max(abs(t), 1.0), rng.uniform(0.0, 600.0) + 1e-6])
        if rng.random() < 0.01:
            assert_same(kernel, pure)  # summary() in the middle of the run, then on
    assert_same(kernel, pure)
    return kernel


@needs_kernel
@pytest.mark.parametrize("seed", range(60))
def test_random_runs_give_the_pure_paths_summary_bit_for_bit(seed):
    n = [1, 2, 3, 17, 200, 600][seed % 6]
    kernel = random_run(seed, n, block=[None, 1, 7, 64][seed % 4])
    assert kernel._kernel is not None  # no sample was declined: the kernel did the work


@needs_kernel
def test_a_long_run_spills_the_series_and_stays_the_same():
    """Beyond SpilledColumns' block (8192): full buffers go to the temporary file."""
    kernel = random_run(1234, 20_000, how="tuple")
    assert kernel._series._spilled == 16_384


@needs_kernel
def test_no_sample_and_the_baseline_like_types():
    """No sample at all; then samples of exact floats, an int mode and a bool eclipse flag (what
    a run records), every signal present."""
    signals = list(_READ)
    kernel, pure = pair({"controller": {"strategy": "mixed"}, "tether": BASE_TETHER}, signals)
    assert_same(kernel, pure)
    rng = random.Random(5)
    for k in range(300):
        row = [float(rng.uniform(-1.0, 1.0)) for _ in signals]
        row[0] = rng.choice([1, 3, 0])
        row[1] = rng.random() < 0.4
        assert feed_both(kernel, pure, 10.0 * k, row, signals, "tuple")
    assert_same(kernel, pure)
    assert kernel._kernel is not None


@needs_kernel
@pytest.mark.parametrize("seed", range(4))
def test_signed_zeros_keep_the_pure_paths_min_max_first_and_sums(seed):
    """Values 0.0 and −0.0 only: min / max keep the first of equals (``v < lo``), sums of signed
    zeros their sign rules."""
    rng = random.Random(seed)
    signals = list(_READ)
    strategy = ["max_power", "thruster_current", "mixed", "idle"][seed]
    kernel, pure = pair({"controller": {"strategy": strategy}, "tether": BASE_TETHER}, signals)
    for k in range(50):
        row = [rng.choice([0.0, -0.0]) for _ in signals]
        row[0] = rng.choice([None, 0, 1, 3])
        row[1] = rng.random() < 0.5
        assert feed_both(kernel, pure, 10.0 * k, row, signals, "tuple")
    assert_same(kernel, pure)


# --------------------------------------------------------------------------------------
# errors and the rows the kernel leaves to the pure path
# --------------------------------------------------------------------------------------


def good_row(signals, mode=1):
    values = {key: 0.5 for key in signals}
    values["controller.mode"] = mode
    values["environment.in_eclipse"] = True
    return [values[key] for key in signals]


BAD_SAMPLES = [
    ("nan time", math.nan, {}, AnalysisError, "t_s = nan: must be finite"),
    ("inf time", math.inf, {}, AnalysisError, "t_s = inf: must be finite"),
    ("same time", 20.0, {}, AnalysisError, "t_s = 20.0: must be > the previous sample's time 20.0 s"),
    ("earlier time", 5, {}, AnalysisError, "t_s = 5.0: must be > the previous sample's time 20.0 s"),
    ("text time", "soon", {}, ValueError, "could not convert string to float: 'soon'"),
    ("unknown mode", 30.0, {"controller.mode": 9}, AnalysisError, "controller.mode = 9: must be one of"),
    ("negative mode", 30.0, {"controller.mode": -1}, AnalysisError, "controller.mode = -1: must be one of"),
    ("huge mode", 30.0, {"controller.mode": 2**70}, AnalysisError, f"controller.mode = {2**70}: must be one"),
    ("nan mode", 30.0, {"controller.mode": math.nan}, ValueError, "cannot convert float NaN to integer"),
    ("text mode", 30.0, {"controller.mode": "gen"}, ValueError, "invalid literal for int()"),
    ("list value", 30.0, {"tether.current": [1.0]}, TypeError, "float() argument must be"),
    ("text value", 30.0, {"orbit.raan": "north"}, ValueError, "could not convert string to float: 'north'"),
]


@needs_kernel
@pytest.mark.parametrize("how", ["tuple", "dict"])
@pytest.mark.parametrize(("label", "t", "change", "exc", "text"), BAD_SAMPLES, ids=[b[0] for b in BAD_SAMPLES])
def test_a_bad_sample_raises_the_pure_paths_error_and_the_run_goes_on_the_same(label, t, change, exc, text, how):
    signals = list(_READ) + list(OTHER)
    kernel, pure = pair({"controller": {"strategy": "limited"}, "tether": BASE_TETHER}, signals)
    for k in range(3):
        assert feed_both(kernel, pure, 10.0 * k, good_row(signals, mode=[1, 2, 0][k]), signals, how)
    bad = [change.get(key, v) for key, v in zip(signals, good_row(signals))]
    for acc in (kernel, pure):
        with pytest.raises(exc) as info:
            if how == "dict":
                acc.add(t, dict(zip(signals, bad)))
            else:
                acc.add_row(t, tuple(bad))
        assert text in str(info.value)
    assert not feed_both(kernel, pure, t, bad, signals, how)  # the same exception, the same text
    for k in range(3, 6):
        assert feed_both(kernel, pure, 10.0 * k + 1.0, good_row(signals), signals, how)
    assert_same(kernel, pure)


@needs_kernel
def test_rows_the_kernel_leaves_to_the_pure_path():
    """A list row and a too short tuple: the kernel declines, the pure path goes on from its state
    (the list is taken, the short tuple raises the pure path's IndexError)."""
    signals = list(_READ)
    kernel, pure = pair({"controller": {"strategy": "thruster_power"}, "tether": BASE_TETHER}, signals)
    for k in range(4):
        assert feed_both(kernel, pure, 10.0 * k, good_row(signals, mode=5), signals, "tuple")
    assert feed_both(kernel, pure, 40.0, good_row(signals, mode=5), signals, "list")
    assert kernel._kernel is None  # on the pure path from here
    assert_same(kernel, pure)

    kernel, pure = pair({"controller": {"strategy": "thruster_power"}, "tether": BASE_TETHER}, signals)
    assert feed_both(kernel, pure, 0.0, good_row(signals, mode=5), signals, "tuple")
    short = tuple(good_row(signals, mode=5))[:-3]
    a = outcome(lambda: kernel.add_row(10.0, short))
    assert a == outcome(lambda: pure.add_row(10.0, short)) and a[1] is IndexError
    assert feed_both(kernel, pure, 10.0, good_row(signals, mode=5), signals, "tuple")
    assert_same(kernel, pure)


@needs_kernel
def test_the_kernel_refuses_a_bad_set_up():
    sink = SpilledColumns("ddb").extend
    modes = {0: 0, 1: 1}
    with pytest.raises(ValueError, match="index: 3 positions, one per signal read"):
        _K.Accumulator([0, 1, 2], modes, 1, 8, sink)
    with pytest.raises(ValueError, match="block = 0: must be ≥ 1"):
        _K.Accumulator([-1] * 24, modes, 1, 0, sink)
    with pytest.raises(ValueError, match="none_phase = 5"):
        _K.Accumulator([-1] * 24, modes, 5, 8, sink)
    with pytest.raises(ValueError, match=r"index\[0\] = -2"):
        _K.Accumulator([-2] + [-1] * 23, modes, 1, 8, sink)
    with pytest.raises(ValueError, match=r"mode_phase\[99\] = 1"):
        _K.Accumulator([-1] * 24, {99: 1}, 1, 8, sink)


# --------------------------------------------------------------------------------------
# SpilledColumns.extend: the kernel's way of handing over the series
# --------------------------------------------------------------------------------------


@pytest.mark.parametrize("block", [1, 3, 8])
def test_extend_is_append_of_each_value(block):
    rng = random.Random(block)
    one, many = SpilledColumns("ddb", block=block), SpilledColumns("ddb", block=block)
    for size in (0, 1, 2, 5, 3, 11, 1):
        t = [rng.random() for _ in range(size)]
        p = [rng.uniform(-1.0, 1.0) for _ in range(size)]
        ph = [rng.randint(0, 2) for _ in range(size)]
        for row in zip(t, p, ph):
            one.append(*row)
        many.extend(np.array(t).tobytes(), np.array(p).tobytes(), np.array(ph, dtype=np.int8).tobytes())
        assert len(many) == len(one)
        assert [a.tolist() for a in many.arrays()] == [a.tolist() for a in one.arrays()]
    assert len(many._columns[0]) < block  # whole blocks went to the file


def test_extend_wants_one_column_per_type_code_of_as_many_values():
    s = SpilledColumns("db")
    with pytest.raises(ValueError, match="extend: 2 columns of as many values each wanted"):
        s.extend(np.zeros(2).tobytes())
    with pytest.raises(ValueError, match=r"extend: 2 columns of as many values each wanted, got \[2.0, 3.0\]"):
        s.extend(np.zeros(2).tobytes(), bytes(3))

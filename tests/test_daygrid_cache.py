"""Process-wide day-grid cache (components.models.daygrid): sharing, exact keys, bit-identity, LRU bound."""

from __future__ import annotations

import copy
import math
import pickle

import numpy as np
import pytest
from envtools import DEG, EPOCH, OMEGA, empty_grid_cache, orbit_inputs  # noqa: F401 (autouse fixture)

from components.contract import NS_PER_S
from components.environment import Environment
from components.models import daygrid
from components.models.daygrid import DailyGridModel, GridSpec, clear_grid_cache, grid_cache_sizes

COARSE = {"grid_ut_step": 3600.0, "grid_longitude_step": 30 * DEG, "grid_latitude_step": 5 * DEG}


def _env(**kw) -> Environment:
    params = {
        "epoch_unix": EPOCH,
        "atmosphere_model": "msis",
        "band_latitude": 0.0,
        "grid_altitude_margin": 20e3,
        **COARSE,
        **kw,
    }
    return Environment(**params)


# (t_s, lat, alpha, alt): within the band, then leaving it (latitude and altitude), then the next UT day
TRAJECTORY = [
    (600.0, 0.02, 0.3, 300e3),
    (3000.0, -0.03, 1.9, 305e3),
    (7200.0, 12 * DEG, 2.5, 300e3),
    (9000.0, 0.0, 4.0, 340e3),
    (43201.0, 0.05, 5.5, 300e3),
    (50000.0, -0.1, 0.7, 310e3),
]


def _run(env: Environment) -> list[dict]:
    """Outputs at initialize and after each step of TRAJECTORY."""
    env.set_inputs(orbit_inputs(0.0, 0.0, 0.0))
    env.initialize(0)
    outs = [dict(env.get_outputs())]
    t_prev = 0
    for t_s, lat, alpha, alt in TRAJECTORY:
        t_ns = int(t_s * NS_PER_S)
        env.set_inputs(orbit_inputs(lat, alpha, OMEGA * t_s, alt))
        env.step(t_prev, t_ns - t_prev)
        t_prev = t_ns
        outs.append(dict(env.get_outputs()))
    return outs


def _counts(env: Environment) -> dict[str, tuple[int, bool, int]]:
    """(day grids started, whether the builder ran, grids taken from the process-wide cache) per model."""
    return {k: (g.builds, g.builder_calls > 0, g.cache_hits) for k, g in env.grid_models().items()}


def test_identical_environments_build_once_and_share_the_grid_objects() -> None:
    first, second = _env(), _env()
    for env in (first, second):
        env.set_inputs(orbit_inputs(0.0, 0.0, 0.0))
        env.initialize(0)
    assert _counts(first) == {"ionosphere": (1, True, 0), "atmosphere": (1, True, 0)}
    assert _counts(second) == {"ionosphere": (0, False, 1), "atmosphere": (0, False, 1)}
    day = int(EPOCH // 86400)
    for kind in ("ionosphere", "atmosphere"):
        assert second.grid_models()[kind]._grids[day] is first.grid_models()[kind]._grids[day]
    assert second.get_outputs() == first.get_outputs()
    assert grid_cache_sizes() == {"pyiri": 1, "msis": 1}


@pytest.mark.parametrize(
    ("change", "rebuilt"),
    [
        ({"f107_override": 150.0}, {"ionosphere", "atmosphere"}),
        ({"sunspot_number": 80.0}, {"ionosphere", "atmosphere"}),
        ({"band_latitude": 10 * DEG}, {"ionosphere", "atmosphere"}),
        ({"grid_altitude_margin": 60e3}, {"ionosphere", "atmosphere"}),
        ({"grid_latitude_step": 2 * DEG}, {"ionosphere", "atmosphere"}),
        ({"epoch_unix": EPOCH + 86400.0}, {"ionosphere", "atmosphere"}),
        ({"pyiri_fof2_coefficients": "ursi"}, {"ionosphere"}),
        ({"msis_ap": 15.0}, {"atmosphere"}),
        ({"msis_version": "2.0"}, {"atmosphere"}),
        ({"grid_altitude_margin": 15e3}, set()),  # 300 km ± 15 km: the same 10 km-aligned band (280–320 km)
    ],
)
def test_any_differing_input_gets_its_own_grid(change: dict, rebuilt: set[str]) -> None:
    base = _env()
    base.set_inputs(orbit_inputs(0.0, 0.0, 0.0))
    base.initialize(0)
    other = _env(**change)
    other.set_inputs(orbit_inputs(0.0, 0.0, 0.0))
    other.initialize(0)
    for kind, grid in other.grid_models().items():
        expected = (1, True, 0) if kind in rebuilt else (0, False, 1)
        assert (grid.builds, grid.builder_calls > 0, grid.cache_hits) == expected, kind


def test_outputs_bit_identical_with_and_without_the_cache(monkeypatch: pytest.MonkeyPatch) -> None:
    """Band widening (latitude, altitude) and a new UT day included; compared with ==, not approx."""
    monkeypatch.setattr(daygrid, "GRID_CACHE_SIZE", 8)  # the trajectory's 4 grids per kind stay cached
    cold = _run(_env())
    warm_env = _env()
    warm = _run(warm_env)
    counts = _counts(warm_env)
    assert all(builds == 0 and hits >= 3 for builds, _, hits in counts.values()), counts
    clear_grid_cache()
    fresh_env = _env()
    fresh = _run(fresh_env)
    assert all(builds >= 3 and hits == 0 for builds, _, hits in _counts(fresh_env).values())
    assert warm == cold
    assert fresh == cold
    # sanity: the trajectory exercises the grids (n_e and ρ vary along it)
    assert len({o["n_e"] for o in cold}) == len(cold) and len({o["rho_atm"] for o in cold}) == len(cold)


def test_shared_grids_are_append_only() -> None:
    """Another user of a shared grid may add nodes, never change one; adding a stored node again keeps it."""
    env = _env()
    _run(env)
    cached = [g for grids in daygrid._CACHE.values() for g in grids.values()]
    assert len(cached) >= 6
    before = [g.payload() for g in cached]

    def unchanged(g, old) -> bool:  # the nodes of ``old`` first, in the same order, the same values
        now, n = g.payload(), len(old["keys"])
        return (now["keys"][:n] == old["keys"]).all() and (now["values"][:n] == old["values"]).all()

    _run(_env(grid_altitude_margin=30e3))  # the same bands, other steps: reuses and may extend the grids
    assert all(unchanged(g, old) for g, old in zip(cached, before))
    grid = cached[0]
    keys = grid.payload()["keys"][:3]
    assert grid.add(keys, np.full((3, grid.n_alt), 7.0)) == 0
    assert unchanged(grid, before[0])
    # still picklable / deep-copyable (process pools), values unchanged
    clone = pickle.loads(pickle.dumps(grid))
    assert len(clone) == len(grid) and unchanged(clone, grid.payload())
    ut, lon, lat, alt = 43800.0, 0.3 - OMEGA * 600.0, 0.02, 300e3  # the first point of TRAJECTORY
    values = [g.evaluate(ut, lon, lat, alt) for g in (clone, grid)]
    assert values[0] == values[1] and (values[0] is not None or len(cached) > 1)
    np.testing.assert_array_equal(clone.payload()["values"], grid.payload()["values"])
    assert copy.deepcopy(env).get_outputs() == env.get_outputs()


# --- the LRU cache on a cheap analytic builder -------------------------------------------------

SPEC = GridSpec(ut_step=21600.0, lon_step=math.radians(90.0), lat_step=math.radians(30.0), alt_step=50e3)


def _toy(kind: str = "toy", scale: float = 1.0) -> DailyGridModel:
    def builder(day, ut, lon, lat, alt):
        u, lo, la, al = ut[:, None, None], lon[None, :, None], lat[None, :, None], alt[None, None, :]
        return scale * (1.0 + 0.1 * day + u / 86400.0 + np.cos(lo) ** 2 + la**2 + al / 1e6)

    return DailyGridModel(kind, builder, SPEC, 0.0, 50e3, (60e3, 2000e3), cache_key=(kind, scale))


def test_lru_bound_and_eviction_order(monkeypatch: pytest.MonkeyPatch) -> None:
    assert daygrid.GRID_CACHE_SIZE == 3
    monkeypatch.setattr(daygrid, "GRID_CACHE_SIZE", 3)
    writer = _toy()
    for day in range(5):
        writer.value(day, 0.0, 0.0, 0.0, 300e3)
    assert writer.builds == 5 and grid_cache_sizes() == {"toy": 3}  # days 2, 3, 4 remain
    reader = _toy()
    reader.value(2, 0.0, 0.0, 0.0, 300e3)  # hit: day 2 becomes the most recently used
    assert (reader.builds, reader.cache_hits) == (0, 1)
    reader.value(5, 0.0, 0.0, 0.0, 300e3)  # build: evicts day 3 (least recently used), not day 2
    reader.value(1, 0.0, 0.0, 0.0, 300e3)  # evicted long ago: rebuilt, evicts day 4
    assert (reader.builds, reader.cache_hits) == (2, 1)
    third = _toy()
    for day in (2, 5, 1, 3, 4):
        third.value(day, 0.0, 0.0, 0.0, 300e3)
    assert (third.cache_hits, third.builds) == (3, 2)
    assert grid_cache_sizes() == {"toy": 3}


def test_bound_is_per_kind_and_zero_disables(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(daygrid, "GRID_CACHE_SIZE", 2)
    a, b = _toy("toy_a"), _toy("toy_b")
    for day in range(4):
        a.value(day, 0.0, 0.0, 0.0, 300e3)
    b.value(0, 0.0, 0.0, 0.0, 300e3)
    assert grid_cache_sizes() == {"toy_a": 2, "toy_b": 1}
    # same kind, different key (scale): separate grids, different values
    scaled = _toy("toy_b", scale=2.0)
    assert scaled.value(0, 0.0, 0.0, 0.0, 300e3) == pytest.approx(2.0 * b.value(0, 0.0, 0.0, 0.0, 300e3), rel=1e-12)
    assert scaled.builds == 1
    clear_grid_cache()
    monkeypatch.setattr(daygrid, "GRID_CACHE_SIZE", 0)
    c, d = _toy(), _toy()
    c.value(0, 0.0, 0.0, 0.0, 300e3)
    d.value(0, 0.0, 0.0, 0.0, 300e3)
    assert (c.builds, d.builds, d.cache_hits) == (1, 1, 0) and grid_cache_sizes() == {}


def test_no_cache_key_means_no_sharing() -> None:
    def builder(day, ut, lon, lat, alt):
        return np.ones((ut.size, lon.size, alt.size))

    models = [DailyGridModel("plain", builder, SPEC, 0.0, 50e3, (60e3, 2000e3)) for _ in range(2)]
    for m in models:
        assert m.value(0, 0.0, 0.0, 0.0, 300e3) == pytest.approx(1.0, rel=1e-15)
    assert [m.builds for m in models] == [1, 1] and grid_cache_sizes() == {}
    with pytest.raises(ValueError, match="cache_key"):
        DailyGridModel("bad", builder, SPEC, 0.0, 50e3, (60e3, 2000e3), cache_key=())
    with pytest.raises(TypeError):
        DailyGridModel("bad", builder, SPEC, 0.0, 50e3, (60e3, 2000e3), cache_key=("k", [1.0]))


def test_grid_storage_grows_keeps_first_profiles_and_rejects_foreign_keys() -> None:
    """The memory-mapped storage: capacity doubling keeps every value, a node given twice keeps
    its first profile, a key outside the lattice is an error (not a silent wrap-around)."""
    grid = daygrid.DayGrid(900.0, 97, math.radians(5.0), 72, -0.1, math.radians(2.0), 5, 2e5, 1e4, 200, log=False)
    rng = np.random.default_rng(3)
    keys = rng.permutation(grid.n_nodes)[:2000]
    values = rng.normal(size=(keys.size, grid.n_alt))
    for part in np.array_split(np.arange(keys.size), 7):  # 2000 × 200 values: the map doubles twice
        assert grid.add(keys[part], values[part]) == part.size
    payload = grid.payload()
    np.testing.assert_array_equal(payload["keys"], keys)
    np.testing.assert_array_equal(payload["values"], values)
    fresh = int(np.setdiff1d(np.arange(grid.n_nodes), keys)[0])
    assert grid.add(np.array([fresh, fresh]), np.array([np.full(grid.n_alt, 1.0), np.full(grid.n_alt, 2.0)])) == 1
    assert len(grid) == keys.size + 1 and (grid.payload()["values"][-1] == 1.0).all()
    for bad in (-1, grid.n_nodes):
        with pytest.raises(ValueError, match="outside the lattice"):
            grid.add(np.array([bad]), np.ones((1, grid.n_alt)))

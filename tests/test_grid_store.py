"""Day-grid nodes on demand, the grid-store hook of components.models.daygrid and edtsim's disk cache."""

from __future__ import annotations

import math
import multiprocessing
import os

import numpy as np
import pytest
from envtools import DEG, EPOCH, circular_state, empty_grid_cache  # noqa: F401 (autouse fixture)

from components.models import daygrid
from components.models.daygrid import DailyGridModel, GridSpec, clear_grid_cache, set_grid_store
from components.models.track import ground_track
from edtsim import gridcache
from edtsim.gridcache import DiskGridStore

SPEC = GridSpec(ut_step=900.0, lon_step=math.radians(5.0), lat_step=math.radians(2.0), alt_step=10e3)
DAY = int(EPOCH // 86400)
MU = 3.986004e14
R = 6371.2e3 + 400e3


def _builder(calls: list | None = None):
    def builder(day, ut, lon, lat, alt):
        if calls is not None:
            calls.append((day, ut.size, lon.size))
        u, lo, la, h = ut[:, None, None], lon[None, :, None], lat[None, :, None], alt[None, None, :]
        return np.exp(0.3 * np.sin(u / 7000.0 + day) + np.cos(lo) * la - h / 60e3) * (1.0 + 0.01 * np.sin(3 * lo))

    return builder


def _model(key: tuple | None = ("toy", 1.0), calls: list | None = None, inclination: float = 51.6 * DEG):
    m = DailyGridModel("toy", _builder(calls), SPEC, inclination, 100e3, (60e3, 2000e3), cache_key=key)
    return m


def _state(t: float, inc: float) -> tuple[tuple, tuple]:
    """Circular orbit at R, inclination inc, through +X at t = 0 (inertial)."""
    return circular_state(t, inc, R, MU)


OMEGA_E = 7.2921150e-5


def _positions(inc: float, hours: float, step: float = 30.0):
    """(t, state, lon, lat) along the orbit every ``step`` s (Θ = 0 at t = 0)."""
    for k in range(int(hours * 3600 / step)):
        t = k * step
        r, v = _state(t, inc)
        yield t, (r, v), math.remainder(math.atan2(r[1], r[0]) - OMEGA_E * t, 2 * math.pi), math.asin(r[2] / R)


def _fly(model: DailyGridModel, inc: float, hours: float = 6.0, use_track: bool = True) -> list[float]:
    """Values along the orbit; with ``use_track`` the model's track is predicted from the current state."""
    t0 = DAY * 86400.0
    state = {}

    def track(ta, tb):
        dt = np.arange(0.0, tb - ta + 1e-9, 5.0)
        lon, lat, r = ground_track(*state["rv"], OMEGA_E * (ta - t0), dt)
        return ta + dt, lon, lat, r - 6371.2e3

    if use_track:
        model.track = track
    out = []
    for t, rv, lon, lat in _positions(inc, hours):
        state["rv"] = rv
        out.append(model.value_at(t0 + t, lon, lat, 400e3))
    return out


def test_nodes_follow_the_track_and_equal_the_whole_band_bit_for_bit() -> None:
    inc = 51.6 * DEG
    tracked = _model(key=None)
    along = _fly(tracked, inc)
    dense = _model(key=None)
    full = _fly(dense, inc, use_track=False)  # no track: every node of the band is built
    assert along == full  # bit for bit
    grid_t, grid_d = tracked._grids[DAY], dense._grids[DAY]
    assert len(grid_d) == grid_d.n_ut * grid_d.n_lon * grid_d.n_lat
    assert len(grid_t) < 0.2 * len(grid_d)  # 6 h of an ISS-like track: a small part of the band
    # and only the altitude levels of the flight (400 km ± LEVEL_MARGIN), the band's origin kept
    assert (grid_t.alt0, grid_t.n_alt) == (grid_d.alt0, grid_d.n_alt) and grid_d.n_levels == grid_d.n_alt
    assert (grid_t.alt_lo, grid_t.alt_hi) == (380e3, 420e3) and grid_t.n_levels == 5
    p_t, p_d = grid_t.payload(), grid_d.payload()
    index = {int(k): i for i, k in enumerate(p_d["keys"])}
    rows = p_d["values"][[index[int(k)] for k in p_t["keys"]]]
    np.testing.assert_array_equal(p_t["values"], rows[:, grid_t.level0 : grid_t.level0 + grid_t.n_levels])


def test_a_wrong_prediction_costs_builds_not_accuracy() -> None:
    inc = 51.6 * DEG
    reference = _fly(_model(key=None), inc, hours=2.0)
    wrong = _model(key=None)
    # a track that always points at the other side of the Earth: every cell is a miss
    wrong.track = lambda ta, tb: (np.array([ta]), np.array([math.pi]), np.array([0.0]), np.array([400e3]))
    assert _fly(wrong, inc, hours=2.0, use_track=False) == reference
    assert wrong.builder_calls > 20  # one fill per cell entered
    # a wrong track that goes somewhere new at every call: misses shrink the horizon, so the
    # wasted nodes stay below the needed ones (with the full 3 h horizon at every miss: 2.8×)
    right = _model(key=None)
    _fly(right, inc, hours=2.0)
    other = _model(key=None)
    elsewhere = lambda ta, tb: (  # noqa: E731
        ta + np.arange(0.0, tb - ta, 5.0),
        (ta / 50.0) % 6.0 + np.linspace(0.0, 3.0, int((tb - ta) // 5.0)),
        np.full(int((tb - ta) // 5.0), -0.5),
        np.full(int((tb - ta) // 5.0), 400e3),
    )
    other.track = elsewhere
    assert _fly(other, inc, hours=2.0, use_track=False) == reference
    assert other.nodes_built < 2 * right.nodes_built


def test_builder_calls_are_chunked_to_bound_memory(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(daygrid, "MAX_BATCH_VALUES", 5000)
    calls: list = []
    model = _model(key=None, calls=calls, inclination=10 * DEG)
    model.value(DAY, 0.0, 0.0, 0.0, 400e3)  # no track: the whole band
    n_alt = model._grids[DAY].n_alt
    assert all(n_ut * n_pts * n_alt <= 5000 for _, n_ut, n_pts in calls)
    assert len(calls) > 100 and len(model._grids[DAY]) == 97 * 72 * 13  # every node of the band ±(10° + 2°)


class DictStore:
    def __init__(self) -> None:
        self.data: dict[tuple, dict] = {}
        self.gets = self.puts = 0

    def get(self, key):
        self.gets += 1
        return self.data.get(key)

    def put(self, key, payload):
        self.puts += 1
        self.data[key] = {k: np.array(v) for k, v in payload.items()}


def test_store_hook_round_trip_and_bad_payloads_are_ignored() -> None:
    store = DictStore()
    set_grid_store(store)
    inc = 51.6 * DEG
    first = _model()
    cold = _fly(first, inc, hours=3.0)
    assert store.puts == 0  # nothing handed over before a flush
    first.flush()
    assert store.puts == 1 and len(store.data) == 1
    first.flush()
    assert store.puts == 1  # nothing new since
    clear_grid_cache()
    calls: list = []
    second = _model(calls=calls)
    warm = _fly(second, inc, hours=3.0)
    assert warm == cold and calls == [] and second.store_loads == 1
    # a payload that does not fit the grid (wrong altitude rows) is ignored: the nodes are built again
    (key,) = store.data
    store.data[key] = {"keys": store.data[key]["keys"], "values": store.data[key]["values"][:, :3]}
    clear_grid_cache()
    calls.clear()
    third = _model(calls=calls)
    assert _fly(third, inc, hours=3.0) == cold and calls and third.store_loads == 0
    set_grid_store(None)
    clear_grid_cache()
    assert _fly(_model(), inc, hours=3.0) == cold  # and without a store at all


# --- the disk store --------------------------------------------------------------------------

KEY = (daygrid.GRID_FORMAT, ("toy", 1.0), (900.0, 0.1, 0.1, 10e3), True, DAY, 3, (30, 50))


def _payload(keys) -> dict:
    keys = np.asarray(keys, dtype=np.int64)
    return {"keys": keys, "values": np.outer(keys, np.ones(21)) * 0.5 + 1.0}


@pytest.fixture
def folder(tmp_path, monkeypatch: pytest.MonkeyPatch):
    monkeypatch.setenv("EDTSIM_GRID_CACHE", str(tmp_path / "grids"))
    return tmp_path / "grids"


def test_disk_store_round_trip_merge_and_off(folder, monkeypatch: pytest.MonkeyPatch) -> None:
    store = DiskGridStore()
    assert store.get(KEY) is None
    store.put(KEY, _payload([1, 2, 3]))
    store.put(KEY, _payload([3, 4]))  # merged with what is on disk
    got = store.get(KEY)
    assert sorted(got["keys"].tolist()) == [1, 2, 3, 4]
    order = np.argsort(got["keys"])
    np.testing.assert_array_equal(got["values"][order], _payload([1, 2, 3, 4])["values"])
    assert [p.name for p in folder.iterdir()] == [store.path_for(KEY, folder).name]
    assert gridcache.info()["files"] == 1
    monkeypatch.setenv("EDTSIM_GRID_CACHE", "off")
    assert gridcache.cache_dir() is None and store.get(KEY) is None
    store.put(("other",), _payload([1]))
    monkeypatch.setenv("EDTSIM_GRID_CACHE", str(folder))
    assert len(list(folder.iterdir())) == 1
    assert gridcache.clear() == 1 and not list(folder.iterdir())


def test_default_folder_follows_xdg(monkeypatch: pytest.MonkeyPatch, tmp_path) -> None:
    monkeypatch.delenv("EDTSIM_GRID_CACHE")
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    assert gridcache.cache_dir() == tmp_path / "edtsim" / "grids"
    monkeypatch.delenv("XDG_CACHE_HOME")
    assert gridcache.cache_dir() == __import__("pathlib").Path.home() / ".cache" / "edtsim" / "grids"


def test_the_key_includes_the_library_versions(folder, monkeypatch: pytest.MonkeyPatch) -> None:
    store = DiskGridStore()
    store.put(KEY, _payload([1]))
    assert "PyIRI" in gridcache.key_text(KEY) and "pymsis" in gridcache.key_text(KEY)
    path = store.path_for(KEY, folder)
    monkeypatch.setattr(gridcache, "library_versions", lambda: (("PyIRI", "9.9"), ("pymsis", "0"), ("numpy", "0")))
    assert store.path_for(KEY, folder) != path and store.get(KEY) is None


def test_library_versions_are_the_installed_distributions(tmp_path, monkeypatch: pytest.MonkeyPatch) -> None:
    """The key's versions are importlib.metadata's, read without importing it (start-up time)."""
    from importlib.metadata import version

    for name in ("PyIRI", "pymsis", "numpy", "mcap", "edtsim"):
        assert gridcache.distribution_version(name) == version(name), name
    assert gridcache.distribution_version("no-such-distribution-x") is None
    # the first dist-info on sys.path wins, its METADATA's Version header (names normalised)
    for folder, ver in (("a", "1.2.3"), ("b", "9.9")):
        meta = tmp_path / folder / "Some_Lib-0.dist-info"
        meta.mkdir(parents=True)
        (meta / "METADATA").write_text(f"Metadata-Version: 2.1\nName: some-lib\nVersion: {ver}\n\nVersion: 0\n")
    monkeypatch.setattr("sys.path", [str(tmp_path / "missing"), str(tmp_path / "a"), str(tmp_path / "b")])
    assert gridcache.distribution_version("some.lib") == "1.2.3"


def test_a_corrupted_file_is_ignored_and_rebuilt(folder) -> None:
    store = DiskGridStore()
    store.put(KEY, _payload(range(200)))
    path = store.path_for(KEY, folder)
    raw = bytearray(path.read_bytes())
    raw[len(raw) // 2] ^= 0xFF  # one flipped byte of the node values: the zip CRC and the checksum fail
    path.write_bytes(bytes(raw))
    assert store.get(KEY) is None
    path.write_bytes(b"not a zip file")
    assert store.get(KEY) is None
    store.put(KEY, _payload([5]))  # replaces the bad file
    assert store.get(KEY)["keys"].tolist() == [5]


def test_the_size_bound_deletes_the_oldest_files(folder, monkeypatch: pytest.MonkeyPatch) -> None:
    store = DiskGridStore()
    for i in range(4):
        store.put(KEY + (i,), _payload(range(200)))
        os.utime(store.path_for(KEY + (i,), folder), (1000.0 + i, 1000.0 + i))
    size = sum(p.stat().st_size for p in folder.iterdir())
    monkeypatch.setenv("EDTSIM_GRID_CACHE_MAX_MB", str(0.6 * size / 1e6))
    store.put(KEY + (9,), _payload([1]))
    names = {p.name for p in folder.iterdir()}
    assert store.path_for(KEY + (0,), folder).name not in names  # the oldest went first
    assert store.path_for(KEY + (9,), folder).name in names
    monkeypatch.setenv("EDTSIM_GRID_CACHE_MAX_MB", "-1")
    with pytest.raises(ValueError, match="EDTSIM_GRID_CACHE_MAX_MB"):
        gridcache.max_bytes()


def _writer(args) -> int:
    folder, start = args
    os.environ["EDTSIM_GRID_CACHE"] = folder
    store = DiskGridStore()
    for i in range(15):
        store.put(KEY, _payload(range(start + i * 10, start + i * 10 + 50)))
        got = store.get(KEY)
        assert got is not None  # never a partial file
    return 0


def test_concurrent_writers_leave_a_valid_file(folder) -> None:
    folder.mkdir(parents=True)
    ctx = multiprocessing.get_context("spawn")
    with ctx.Pool(3) as pool:
        assert pool.map(_writer, [(str(folder), s) for s in (0, 1000, 2000)]) == [0, 0, 0]
    got = DiskGridStore().get(KEY)
    assert got is not None and got["keys"].size >= 50
    np.testing.assert_array_equal(got["values"], _payload(got["keys"])["values"])  # every node its own value
    assert not [p for p in folder.iterdir() if p.name.startswith(".tmp-")]


# --- the real models -------------------------------------------------------------------------


def _night_points(ut_s: float, n: int) -> tuple[np.ndarray, np.ndarray]:
    """n lattice points (5° × 4°) around local midnight at UT ``ut_s``: solar zenith > 120° for all."""
    lon0 = (-15.0 * ut_s / 3600.0) % 360.0
    lon = np.radians((np.round(lon0 / 5.0) * 5.0 + 5.0 * np.arange(n)) % 360.0)
    return lon, np.radians(4.0 * (np.arange(n) % 5) - 8.0)


@pytest.mark.parametrize("model_name", ["pyiri-ccir", "pyiri-ursi", "msis", "pyiri-sh"])
def test_a_node_value_does_not_depend_on_the_call_that_builds_it(model_name: str) -> None:
    """The premise of nodes on demand, the process-wide cache and the disk cache: the same node,
    built by calls of different shapes (1 … 600 points, 1 … 8 UTs, night side only or with the
    sunlit hemisphere, memo cold or warm), has the same bits.

    PyIRI's F1 layer used to be normalised by a maximum over the whole call (45 % at 200 km for a
    call of night-side nodes) and its URSI maps went through BLAS (≤ 4e-14 with the shape). The
    ``sh`` engine (its F1 normalisation fixed the same way) still contracts with opt_einsum:
    equal within 1e-12 relative, not bit for bit."""
    from components.models.atmosphere import MSISAtmosphere
    from components.models.ionosphere import PyIRIIonosphere, clear_pyiri_memo

    if model_name == "msis":
        model = MSISAtmosphere(110.634)
    else:
        model = PyIRIIonosphere(110.634, *(("sh", "ccir") if model_name == "pyiri-sh" else ("main", model_name[6:])))
    lon = np.radians(np.arange(72) * 5.0)
    lat = np.radians(np.arange(-10, 11) * 4.0)
    lon_p, lat_p = (a.ravel() for a in np.meshgrid(lon, lat, indexing="ij"))
    alt = np.array([150e3, 200e3, 250e3, 300e3, 400e3])
    ut = np.arange(8) * 3.0 * 3600.0

    def index(lon_s, lat_s):
        return (
            np.round(np.degrees(lon_s) / 5.0).astype(int) % 72 * 21 + np.round(np.degrees(lat_s) / 4.0).astype(int) + 10
        )

    clear_pyiri_memo()
    full = model._build(DAY, ut, lon_p, lat_p, alt)
    rng = np.random.default_rng(12)
    calls = [([iu], *_night_points(ut[iu], n)) for iu, n in ((0, 1), (3, 2), (5, 3), (7, 9))]
    calls.append(([1, 2, 6], *_night_points(ut[2], 4)))  # several UTs, night side at one of them
    for n_ut, n_pt in ((1, 1), (2, 5), (8, 1), (3, 600)):
        ip = rng.choice(lon_p.size, n_pt, replace=False)
        calls.append((sorted(rng.choice(ut.size, n_ut, replace=False)), lon_p[ip], lat_p[ip]))
    for warm in (False, True):
        for iu, lon_s, lat_s in calls:
            if not warm:
                clear_pyiri_memo()  # from scratch: PyIRI's per-point memos empty
            values = model._build(DAY, ut[iu], lon_s, lat_s, alt)
            if model_name == "pyiri-sh":
                np.testing.assert_allclose(values, full[iu][:, index(lon_s, lat_s)], rtol=1e-12, atol=0.0)
            else:
                np.testing.assert_array_equal(values, full[iu][:, index(lon_s, lat_s)])


def test_shared_pyiri_nodes_are_the_same_whichever_model_built_them() -> None:
    """A day grid filled cell by cell (a track that always misses: one small call per cell entered)
    and one filled whole (no track: the band in one call per UT group) hold the same bits."""
    from components.models.ionosphere import PyIRIIonosphere

    spec = GridSpec(ut_step=3600.0, lon_step=math.radians(10.0), lat_step=math.radians(5.0), alt_step=50e3)
    inc = 20.0 * DEG
    cells, whole = (PyIRIIonosphere(110.634, spec=spec, lat_half_width=inc, alt_margin=50e3).grid for _ in range(2))
    cells.track = lambda ta, tb: (np.array([ta]), np.array([math.pi]), np.array([0.0]), np.array([400e3]))
    assert _fly(cells, inc, hours=3.0, use_track=False)[::10] == _fly(whole, inc, hours=3.0, use_track=False)[::10]
    assert cells.builder_calls > 10 * whole.builder_calls
    p_c, p_w = cells._grids[DAY].payload(), whole._grids[DAY].payload()
    position = {int(k): i for i, k in enumerate(p_w["keys"])}
    np.testing.assert_array_equal(p_c["values"], p_w["values"][[position[int(k)] for k in p_c["keys"]]])


def test_environment_outputs_bit_identical_with_and_without_the_disk_cache(folder) -> None:
    from components.contract import NS_PER_S
    from components.environment import Environment

    params = {
        "epoch_unix": EPOCH,
        "atmosphere_model": "msis",
        "band_latitude": 51.6 * DEG,
        "grid_ut_step": 3600.0,
        "grid_longitude_step": 15 * DEG,
        "grid_latitude_step": 5 * DEG,
    }

    def run() -> tuple[list, Environment]:
        env = Environment(**params)
        outs = []
        for k, (t, (r, v), lon, lat) in enumerate(_positions(51.6 * DEG, hours=100 / 60, step=150.0)):
            env.set_inputs(
                {"r_eci": r, "v_eci": v, "latitude": lat, "longitude": lon,
                 "altitude": R - 6371.2e3, "earth_rotation_angle": OMEGA_E * t}
            )  # fmt: skip
            env.initialize(0) if k == 0 else env.step(int((t - 150.0) * NS_PER_S), int(150.0 * NS_PER_S))
            outs.append(dict(env.get_outputs()))
        env.terminate()
        return outs, env

    bare, _ = run()  # no store installed (the autouse fixture)
    set_grid_store(DiskGridStore())
    clear_grid_cache()
    cold, env = run()
    assert all(g.builder_calls > 0 for g in env.grid_models().values())
    assert len(list(folder.iterdir())) == 2  # one file per model
    clear_grid_cache()
    warm, env = run()
    assert all(g.builder_calls == 0 and g.store_loads == 1 for g in env.grid_models().values())
    assert bare == cold == warm


def test_pyiri_per_point_memos_are_filled_for_the_whole_band_at_once() -> None:
    """The first build over a band computes the inclination and geographic functions of every lattice
    point of the band in one PyIRI call; later calls over the band meet no new point."""
    from components.models import ionosphere
    from components.models.ionosphere import PyIRIIonosphere, clear_pyiri_memo

    clear_pyiri_memo()
    model = PyIRIIonosphere(110.634, spec=SPEC, lat_half_width=20 * DEG)
    lon, lat = model.grid.band_points()
    assert lon.size == 72 * 23 and np.isclose(np.degrees(lat).max(), 22.0)
    model._build(DAY, np.array([0.0]), lon[:1], lat[:1], np.array([300e3]))
    counts = {context: len(table) for context, table in ionosphere._POINT_MEMO.items()}
    inclination = [n for context, n in counts.items() if context[0] == "inclination"]
    assert inclination == [lon.size] * len(inclination) and inclination  # each month's epoch: every band point
    model._build(DAY, np.array([3600.0]), lon[5::7], lat[5::7], np.array([300e3]))
    assert {context: len(table) for context, table in ionosphere._POINT_MEMO.items()} == counts


def test_a_descending_vehicle_gets_grids_of_its_levels_with_the_whole_band_s_bits() -> None:
    """A day grid holds the altitude levels the vehicle needs (LEVEL_MARGIN around the predicted and
    flown altitudes), not the whole band covered since the start, and gives the bits of a grid
    holding every level: the band's origin is kept. Leaving the levels (a descent the two-body
    prediction does not know) replaces the day's grid by one holding both."""
    inc, sink = 10.0 * DEG, 75e3 / 86400.0  # 400 km → 250 km in two days: the band widens down
    tracked, dense = _model(key=None, inclination=inc), _model(key=None, inclination=inc)
    t0, state = DAY * 86400.0, {}

    def track(ta, tb):
        dt = np.arange(0.0, tb - ta + 1e-9, 5.0)
        lon, lat, _ = ground_track(*state["rv"], OMEGA_E * (ta - t0), dt)
        return ta + dt, lon, lat, np.full(dt.size, state["alt"])  # the altitude now: no descent predicted

    tracked.track = track
    flown: dict[int, list[float]] = {}
    for t, rv, lon, lat in _positions(inc, 48.0, step=60.0):
        state["rv"], state["alt"] = rv, 400e3 - sink * t
        assert tracked.value_at(t0 + t, lon, lat, state["alt"]) == dense.value_at(t0 + t, lon, lat, state["alt"])
        flown.setdefault(int((t0 + t) // 86400), []).append(state["alt"])
    assert tracked.band() == dense.band() and tracked.band()[2] == 190e3  # widened below 300 km
    assert tracked.level_widenings >= 2
    step = SPEC.alt_step
    for day, grid in tracked._grids.items():  # noqa: SLF001
        full = dense._grids[day]  # noqa: SLF001
        assert (grid.alt0, grid.n_alt) == (full.alt0, full.n_alt) and full.n_levels == full.n_alt
        # no more than the day's flown altitudes (since the grid started) ± LEVEL_MARGIN, lattice-aligned
        assert grid.alt_lo >= min(flown[day]) - daygrid.LEVEL_MARGIN - step
        assert grid.alt_hi <= max(flown[day]) + daygrid.LEVEL_MARGIN + step
        assert grid.n_levels < full.n_levels


def test_a_grid_of_some_levels_covers_exactly_where_its_cell_is_stored() -> None:
    """DayGrid with levels (l0, n): the interpolation of the whole band (same origin, cell and weight)
    where the two levels of the cell are stored; covers() is False elsewhere and evaluate() refuses."""
    rng = np.random.default_rng(3)
    args = (900.0, 5, math.radians(5.0), 72, -0.1, math.radians(2.0), 4, 150e3, 10e3, 30)
    whole = daygrid.DayGrid(*args, log=False)
    part = daygrid.DayGrid(*args, log=False, levels=(10, 6))  # 250 … 300 km
    keys = np.arange(whole.n_nodes)
    values = rng.normal(size=(keys.size, 30))
    whole.add(keys, values)
    part.add(keys, values[:, 10:16])
    assert (part.alt_lo, part.alt_hi) == (250e3, 300e3)
    for alt in np.concatenate([np.linspace(240e3, 310e3, 701), [250e3, 300e3, np.nextafter(250e3, 0.0)]]):
        alt = float(alt)
        fh = (alt - 150e3) / 10e3
        stored = 10 <= min(int(fh), 28) <= 14  # the cell's two levels among 10 … 15
        assert part.covers(0.0, alt) is stored and whole.covers(0.0, alt)
        if stored:
            assert part.evaluate(3000.0, 0.3, 0.0, alt) == whole.evaluate(3000.0, 0.3, 0.0, alt)
        else:
            with pytest.raises(daygrid.ModelRangeError, match="stored levels"):
                part.evaluate(3000.0, 0.3, 0.0, alt)
    with pytest.raises(ValueError, match="levels"):
        daygrid.DayGrid(*args, levels=(25, 6))
    with pytest.raises(ValueError, match="shape"):
        part.add(keys[:1], values[:1])  # a profile of every level: not this grid's

"""The first run of new dates (no day grid cached): what it pays beyond a cached run, cut without
changing a bit — the node selection of the day grids, the track's geodetic conversion, PyIRI's
solar-zenith computations and its import (docs/performance.md, "The cold-only part of a run")."""

from __future__ import annotations

import math
import os
import subprocess
import sys

import numpy as np
import pytest
from envtools import circular_state

from components.models import daygrid, geodesy
from components.models import ionosphere as io
from components.models.daygrid import DailyGridModel, GridSpec
from components.models.track import ground_track

DAY = 3757  # 1980-04-15, the baseline's start
MU = 3.986004418e14
OMEGA_E = 7.2921150e-5
R = 6371.2e3 + 300e3
INCLINATIONS_DEG = (1.0, 51.6, 97.8)  # the baseline and two other orbits


def _bits(a: np.ndarray) -> bytes:
    return np.ascontiguousarray(a).tobytes()


def _state(t: float, inc: float) -> tuple[tuple, tuple]:
    return circular_state(t, inc, R, MU)


def _track(t0: float, rv: tuple, hours: float) -> tuple[np.ndarray, ...]:
    dt = np.arange(0.0, hours * 3600.0 + 1e-9, 5.0)
    lon, lat, r = ground_track(*rv, OMEGA_E * (t0 - DAY * 86400.0), dt)
    return t0 + dt, lon, lat, r - 6371.2e3


# --- node selection ---------------------------------------------------------------------------


def _track_nodes_sorted(grid, day, t, lon, lat, alt) -> np.ndarray:  # noqa: ANN001
    """The previous ``DailyGridModel._track_nodes``: the 72 corner keys of every predicted position."""
    t, lon, lat = DailyGridModel._on_grid(grid, t, lon, lat, alt)
    iu = np.clip(np.floor((t - day * 86400.0) / grid.ut_step), 0, grid.n_ut_cells - 1).astype(np.int64)
    margin = daygrid.TRACK_MARGIN + daygrid.TRACK_MARGIN_RATE * (t - t[0]) if t.size else t
    d_lat = np.minimum(margin, grid.lat_step)
    d_lon = np.minimum(margin / np.maximum(np.cos(lat), 0.1), grid.lon_step)
    out = []
    for s_lat in (-1.0, 0.0, 1.0):
        ia = np.clip(np.floor((lat + s_lat * d_lat - grid.lat0) / grid.lat_step), 0, grid.n_lat_cells - 1)
        ia = ia.astype(np.int64)
        for s_lon in (-1.0, 0.0, 1.0):
            il = np.floor(np.mod(lon + s_lon * d_lon, 2.0 * math.pi) / grid.lon_step).astype(np.int64)
            il = np.minimum(il, grid.n_lon - 1)
            il1 = np.where(il + 1 < grid.n_lon, il + 1, 0)
            for u in (iu, iu + 1):
                for lo in (il, il1):
                    out.extend((grid.node_key(u, lo, ia), grid.node_key(u, lo, ia + 1)))
    return np.concatenate(out) if out else np.zeros(0, dtype=np.int64)


def _missing_sorted(grid, keys: np.ndarray) -> np.ndarray:  # noqa: ANN001
    """The previous ``DayGrid.missing`` (np.unique)."""
    keys = np.unique(np.asarray(keys, dtype=np.int64))
    return keys[grid._index_np[keys] == 0] if keys.size else keys


def _toy(day, ut, lon, lat, alt):  # noqa: ANN001, ANN202
    return np.exp(np.sin(ut[:, None, None] / 7e3) + np.cos(lon)[None, :, None] * lat[None, :, None] - alt / 6e4)


@pytest.mark.parametrize("inclination_deg", INCLINATIONS_DEG)
def test_track_nodes_and_missing_are_the_sorted_selection(inclination_deg: float) -> None:
    """The boolean map of the lattice selects the very keys the per-position list and np.unique did,
    for tracks of 5 min … 3 h from many states (longitude wrap, band edges, partial altitude levels)."""
    inc = math.radians(inclination_deg)
    model = DailyGridModel("toy", _toy, GridSpec(), inc, 100e3, (60e3, 2000e3))
    rng = np.random.default_rng(int(inclination_deg * 10))
    t_day = DAY * 86400.0
    grid = model.prepare(DAY, 0.0, 300e3)
    checked = 0
    for _ in range(40):
        t0 = t_day + rng.uniform(0.0, 80000.0)
        rv = _state(t0 - t_day, inc)
        t, lon, lat, alt = _track(t0, rv, rng.choice([0.1, 1.0, 3.0]))
        alt = alt + rng.uniform(-120e3, 120e3)  # some positions outside the grid's levels
        new = model._track_nodes(grid, DAY, t, lon, lat, alt)
        old = _track_nodes_sorted(grid, DAY, t, lon, lat, alt)
        assert new.dtype == np.int64 and _bits(new) == _bits(np.unique(old))
        if rng.uniform() < 0.5 and new.size:  # store some nodes: missing() must skip them
            keys = rng.choice(new, size=max(1, new.size // 3), replace=False)
            grid.add(keys, np.ones((keys.size, grid.n_levels)))
        corners = np.asarray(grid.cell_corners(0, 0, 0), dtype=np.int64)
        for keys in (np.concatenate([corners, old]), old[:0], corners, np.concatenate([old, old[::-1]])):
            got, want = grid.missing(keys), _missing_sorted(grid, keys)
            assert got.dtype == want.dtype == np.int64 and _bits(got) == _bits(want)
        checked += new.size
    assert checked > 1000


# --- the track's geodetic conversion -----------------------------------------------------------


@pytest.mark.parametrize("kernel", [True, False])
def test_geodetic_conversion_of_arrays_is_the_scalar_conversion(kernel: bool, monkeypatch) -> None:
    """geocentric_to_geodetic_arrays gives the bits of geocentric_to_geodetic point by point, with the
    kernel, without it, and where the kernel declines a point (NaN, the polar axis, the centre)."""
    if not kernel:
        monkeypatch.setattr(geodesy, "_K", None)
    elif geodesy._K is None or not hasattr(geodesy._K, "geocentric_to_geodetic_many"):
        if os.environ.get("CI"):
            raise AssertionError("the igrf kernel (geocentric_to_geodetic_many) must be built in CI")
        pytest.skip("the igrf kernel is not built")
    rng = np.random.default_rng(7)
    lat = rng.uniform(-0.5 * math.pi, 0.5 * math.pi, 3000)
    r = rng.uniform(6.3e6, 4.5e7, 3000)
    lat[:4] = [0.5 * math.pi, -0.5 * math.pi, 0.0, -0.0]
    for extra_lat, extra_r in (([], []), ([0.3, float("nan")], [7e6, 7e6]), ([0.2], [0.0])):
        la, ra = np.concatenate([lat, extra_lat]), np.concatenate([r, extra_r])
        got_lat, got_h = geodesy.geocentric_to_geodetic_arrays(la, ra)
        want = np.array([geodesy.geocentric_to_geodetic(a, b) for a, b in zip(la.tolist(), ra.tolist())])
        assert _bits(got_lat) == _bits(want[:, 0]) and _bits(got_h) == _bits(want[:, 1])


# --- PyIRI's solar zenith angles ---------------------------------------------------------------


def _band(inclination_deg: float) -> tuple[np.ndarray, np.ndarray]:
    """(lon, lat) in degrees of the lattice points of an orbit's band (5° × 2°)."""
    half = min(90.0, 2.0 * math.ceil(inclination_deg / 2.0) + 2.0)
    lon, lat = np.meshgrid(np.arange(72) * 5.0, np.arange(-half, half + 1.0, 2.0), indexing="ij")
    return lon.ravel(), lat.ravel()


@pytest.fixture()
def pyiri_originals(monkeypatch):  # noqa: ANN201
    """A function that makes main_library's gammaE, solzen_timearray_grid and EDP_builder PyIRI's own again."""
    ml = io.pyiri_main_library()

    def restore() -> None:
        for wrapper in ("_shared_solar_zenith", "_broadcast_edp_builder"):  # pyiri_main_library() keeps them
            monkeypatch.setattr(io, wrapper, lambda ml: None)
        for name in ("gammaE", "solzen_timearray_grid", "EDP_builder"):
            monkeypatch.setattr(ml, name, io.PYIRI_ORIGINALS[name])

    return ml, restore


@pytest.mark.parametrize("inclination_deg", INCLINATIONS_DEG)
def test_gamma_e_and_the_f1_probability_are_pyiris_bit_for_bit(inclination_deg: float, pyiri_originals) -> None:
    """gammaE without its unused noon call, and Probability_F1 taking gammaE's angles, give PyIRI's
    arrays bit for bit (every output, both months, random subsets of the band and of the UTs)."""
    ml, restore = pyiri_originals
    lon, lat = _band(inclination_deg)
    rng = np.random.default_rng(3)
    aig = np.array([0.0, 100.0])
    cases = []
    for mth, n_ut, n_pt in ((4, 13, lon.size), (5, 1, 1), (4, 3, 40), (12, 7, 150)):
        ut = np.sort(rng.choice(96, n_ut, replace=False)) * 0.25
        ip = np.sort(rng.choice(lon.size, n_pt, replace=False))
        mdl = np.degrees(np.arctan(0.5 * np.tan(np.radians(lat[ip]))))
        cases.append((1980, mth, ut, lon[ip], lat[ip], mdl))

    def evaluate() -> list:
        out = []
        for year, mth, ut, lo, la, mdl in cases:
            e = ml.gammaE(year, mth, ut, lo, la, aig)
            out.append((e, ml.Probability_F1(year, mth, ut, lo, la, mdl, aig, e[0])))
        return out

    ours = evaluate()
    restore()
    theirs = evaluate()
    for (e1, f1), (e2, f2) in zip(ours, theirs):
        for a, b in zip((*e1, *f1), (*e2, *f2)):
            assert np.asarray(a).shape == np.asarray(b).shape and _bits(a) == _bits(b)


@pytest.mark.parametrize("inclination_deg", INCLINATIONS_DEG)
def test_grid_nodes_along_an_orbit_are_those_of_pyiris_own_functions(inclination_deg: float, pyiri_originals) -> None:
    """The day grid PyIRI builds along 6 h of an orbit (the node selection, grouping and prefetch of a
    run) holds the same nodes with the same bits with edtsim's gammaE/solar-zenith/EDP wrappers as
    with PyIRI's own functions — the baseline's orbit and two others."""
    ml, restore = pyiri_originals
    inc = math.radians(inclination_deg)

    def fly() -> dict[str, np.ndarray]:
        io.clear_pyiri_memo()
        iono = io.PyIRIIonosphere(110.634, lat_half_width=inc)
        t_day = DAY * 86400.0
        state = {}
        iono.grid.track = lambda ta, tb: _track(ta, state["rv"], (tb - ta) / 3600.0)
        for k in range(0, 6 * 3600, 60):
            r, v = _state(float(k), inc)
            state["rv"] = (r, v)
            lon = math.atan2(r[1], r[0]) - OMEGA_E * k
            iono.electron_density(t_day + k, math.remainder(lon, 2 * math.pi), math.asin(r[2] / R), 300e3)
        (grid,) = iono.grid._grids.values()
        return grid.payload()

    ours = fly()
    restore()
    theirs = fly()
    assert ours["keys"].size > 1000
    assert _bits(ours["keys"]) == _bits(theirs["keys"]) and _bits(ours["values"]) == _bits(theirs["values"])


def test_the_broadcast_edp_builder_is_pyiris_bit_for_bit(pyiri_originals) -> None:
    """EDP_builder without its copies gives PyIRI's profile bit for bit on parameters that reach every
    branch: altitudes below hmE, between the layers, above hmF2; F1 layers absent (NaN) or
    present; thicknesses ≤ 0 (PyIRI's defaults); one UT or one point (the reshapes' views)."""
    ml, _ = pyiri_originals
    original = io.PYIRI_ORIGINALS["EDP_builder"]
    rng = np.random.default_rng(5)
    for n_ut, n_hor in ((5, 37), (1, 9), (4, 1), (13, 190)):
        x = np.empty((11, n_ut, n_hor))
        x[0:3] = 10.0 ** rng.uniform(9.0, 12.5, (3, n_ut, n_hor))  # NmF2, NmF1, NmE
        x[3] = rng.uniform(200.0, 450.0, (n_ut, n_hor))  # hmF2
        x[4] = rng.uniform(140.0, 220.0, (n_ut, n_hor))  # hmF1
        x[5] = rng.uniform(100.0, 130.0, (n_ut, n_hor))  # hmE
        x[6:11] = rng.uniform(-5.0, 60.0, (5, n_ut, n_hor))  # thicknesses, some ≤ 0
        night = rng.uniform(size=(n_ut, n_hor)) < 0.4
        for row in (1, 4, 8):  # no F1 layer at night: NmF1, hmF1 or B_F1_bot NaN
            x[row][night & (rng.uniform(size=night.shape) < 0.7)] = np.nan
        alt = np.concatenate([np.arange(60.0, 1000.0, 37.0), [100.0, 130.0, 200.0]])
        ours, theirs = ml.EDP_builder(x.copy(), alt), original(x.copy(), alt)
        assert ours.shape == theirs.shape and _bits(ours) == _bits(theirs)


def test_the_compiled_field_synthesis_is_pyiris_bit_for_bit(pyiri_originals) -> None:
    """The IGRF synthesis with its accumulation loop compiled gives PyIRI's three components bit for
    bit: random points, both poles (its L'Hôpital branches), one point; its errors stay PyIRI's."""
    from components import kernels

    ml, _ = pyiri_originals
    if kernels.load("pyiri") is None:
        if os.environ.get("CI"):
            raise AssertionError("the pyiri kernel must be built in CI")
        pytest.skip("the pyiri kernel is not built")
    rng = np.random.default_rng(13)
    coeffs = rng.normal(0.0, 3e3, 195)
    theta = rng.uniform(0.0, 180.0, 400)
    theta[:4] = [0.0, 180.0, 90.0, 1e-300]
    radius = rng.uniform(6500.0, 7500.0, 400)
    phi = rng.uniform(-180.0, 360.0, 400)
    for n in (400, 1):
        ours = io._synth_values(ml.igrf, coeffs, radius[:n], theta[:n], phi[:n], 13)
        theirs = ml.igrf.synth_values(coeffs, radius[:n], theta[:n], phi[:n], 13)
        assert all(_bits(a) == _bits(b) for a, b in zip(ours, theirs, strict=True))
    with pytest.raises(ValueError, match="Colatitude"):
        io._synth_values(ml.igrf, coeffs, radius, theta + 1.0, phi, 13)


def test_the_inclination_with_the_igrf_file_read_once_is_pyiris(pyiri_originals) -> None:
    """igrf_library.inclination with its coefficient file read once gives PyIRI's bits (dates inside
    and beyond the table's epochs, the poles, one point or many); a missing file is PyIRI's error."""
    ml, _ = pyiri_originals
    original = io.PYIRI_ORIGINALS["inclination"]
    rng = np.random.default_rng(11)
    lon, lat = rng.uniform(0.0, 360.0, 500), rng.uniform(-90.0, 90.0, 500)
    lat[:3] = [90.0, -90.0, 0.0]
    for date in (1980.29, 1995.5, 2024.9, 2031.0):
        for n in (1, 500):
            ours = io._igrf_inclination(ml.igrf, original, ml.PyIRI.coeff_dir, date, lon[:n], lat[:n], 300.0)
            theirs = original(ml.PyIRI.coeff_dir, date, lon[:n], lat[:n], 300.0, True)
            assert _bits(ours) == _bits(theirs)
    with pytest.raises(IOError, match="IGRF"):
        io._igrf_inclination(ml.igrf, original, "/nonexistent", 2000.0, lon, lat, 300.0)


# --- PyIRI's import ------------------------------------------------------------------------------


def _python(code: str) -> list[str]:
    """The words a fresh interpreter prints running ``code`` from the repository's root."""
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    return subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True, cwd=root
    ).stdout.split()


def test_pyiri_is_imported_without_running_scipys_package_nor_fortranformat() -> None:
    """``from scipy import interpolate`` in PyIRI's IGRF module gets the stand-in without running
    ``scipy/__init__``, and fortranformat loads only when PyIRI's own coefficient reader runs;
    scipy, its subpackages and PyIRI's reader work normally afterwards."""
    code = (
        "import sys; from components.models import ionosphere as io; ml = io.pyiri_main_library();"
        "print('scipy' in sys.modules, 'fortranformat' in sys.modules, ml.igrf.interpolate is io._INTERPOLATE);"
        "import scipy, scipy.special; print(type(scipy).__name__, hasattr(scipy, '__version__'),"
        " hasattr(scipy.special, 'gamma'));"
        "out = io.PYIRI_ORIGINALS['read_ccir_ursi_coeff'](3, ml.PyIRI.coeff_dir);"
        "print('fortranformat' in sys.modules, out[0].shape == (13, 76, 2))"
    )
    assert _python(code) == ["False", "False", "True", "module", "True", "True", "True", "True"]


def test_a_cold_run_does_not_import_numpy_ma() -> None:
    """Building a day grid along a track does not make NumPy import numpy.ma (≈ 8 ms: its first
    plain ``np.unique``/``np.union1d`` does)."""
    code = (
        "import sys, math; import numpy as np;"
        "from components.models.daygrid import DailyGridModel, GridSpec;"
        "f = lambda d, u, lo, la, al: np.ones((u.size, lo.size, al.size));"
        "m = DailyGridModel('toy', f, GridSpec(), 0.1, 100e3, (60e3, 2000e3));"
        "m.track = lambda a, b: (np.linspace(a, b, 50), np.linspace(0, 6, 50), np.zeros(50), np.full(50, 3e5));"
        "m.value_at(3757 * 86400.0 + 100.0, 0.1, 0.0, 3e5); print(m.builder_calls > 0, 'numpy.ma' in sys.modules)"
    )
    assert _python(code) == ["True", "False"]


# --- PyIRI's coefficient files -------------------------------------------------------------------


@pytest.mark.parametrize("variant", ["crlf", "blank-field", "short-line-inside"])
def test_coefficient_lines_outside_the_fast_layout_are_read_as_pyiri_reads_them(variant: str, tmp_path) -> None:
    """The complete lines are converted at once, any other line field by field: files with CRLF
    endings, a blank field among complete lines (an object array, as PyIRI's) or a short line
    before the end give PyIRI's own arrays (its reader on the same files)."""
    from components.models import pyiri_coefficients

    ml = io.pyiri_main_library()
    src = ml.PyIRI.coeff_dir
    for sub, name in (("CCIR", "ccir16.asc"), ("URSI", "ursi16.asc"), ("Es", "Es16.asc")):
        (tmp_path / sub).mkdir()
        text = open(os.path.join(src, sub, name), encoding="ascii").read()
        if sub == "URSI":
            lines = text.split("\n")
            if variant == "blank-field":
                lines[7] = lines[7][:16] + " " * 15 + lines[7][31:]
            elif variant == "short-line-inside":
                lines[9] = lines[9][:31]
            text = "\n".join(lines)
        if variant == "crlf":
            text = text.replace("\n", "\r\n")
        (tmp_path / sub / name).write_bytes(text.encode("ascii"))
    ours = pyiri_coefficients.read_ccir_ursi_coeff(ml, 6, str(tmp_path), fallback=None)
    theirs = io.PYIRI_ORIGINALS["read_ccir_ursi_coeff"](6, str(tmp_path))
    for a, b in zip(ours, theirs, strict=True):
        assert a.dtype == b.dtype and a.shape == b.shape and a.strides == b.strides
        assert _bits(np.asarray(a, dtype=float)) == _bits(np.asarray(b, dtype=float))


# --- PyIRI's Legendre functions ------------------------------------------------------------------


@pytest.mark.parametrize("nmax", [1, 2, 3, 13])
def test_the_legendre_functions_are_pyiris_bit_for_bit(nmax: int) -> None:
    """_legendre_poly (the recursions compiled) gives PyIRI's legendre_poly array, every value,
    the poles and the equator included; without the kernel it is PyIRI's function itself."""
    igrf = pytest.importorskip("PyIRI.igrf_library")
    kernel = getattr(io._KERNEL, "legendre_fill", None)
    if kernel is None:
        if os.environ.get("CI"):
            raise AssertionError("the pyiri kernel (legendre_fill) must be built in CI")
        pytest.skip("the pyiri kernel is not built")
    rng = np.random.default_rng(nmax)
    for n in (1, 7, 500, 6552):
        theta = rng.uniform(0.0, 180.0, n)
        theta[: min(n, 3)] = [0.0, 90.0, 180.0][: min(n, 3)]
        want = igrf.legendre_poly(nmax, theta)
        got = io._legendre_poly(igrf, nmax, theta)
        assert got.shape == want.shape and _bits(got) == _bits(want)
    assert kernel(0, np.zeros(2), np.zeros(2), np.zeros(1)) is None  # nmax < 1: PyIRI's (an IndexError)

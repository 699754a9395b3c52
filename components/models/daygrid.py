"""Daily 4-D lookup grids for the empirical environment models (PyIRI, NRLMSIS).

PyIRI and NRLMSIS are fast on many points per call but slow per call (PyIRI ≈ 2 ms of fixed
cost per call against ≈ 3 µs per UT × point, pymsis ≈ 60 µs per single point), so the environment evaluates them on the
nodes of a regular (UT, longitude, latitude, altitude) lattice, a UT day per grid, and
interpolates per step in plain Python floats (quadrilinear; on log values for densities,
i.e. exponential in altitude between nodes).

* UT nodes cover the closed UT day [0 h, 24 h] every ΔUT. The nodes 0 … 24 h − ΔUT are the
  model on the day's date; the 24 h node is the model's true value at 00:00 UT of the NEXT
  date (a builder call on that date — PyIRI rejects UT = 24 h and its monthly-mean weights
  change with the date). The 24 h node of day d is therefore the 0 h node of day d + 1 (same
  date, UT and lattice point): the interpolated value is continuous across 0 UT in multi-day
  runs. Longitude is periodic.
* Day selection (:meth:`DailyGridModel.value_at`): a time exactly at a day boundary (to
  :data:`BOUNDARY_TOLERANCE`, the rounding of Unix seconds) uses the earlier day's grid when
  that one is held (its 24 h node), otherwise the later day's (its 0 h node) — the same value
  either way; the next day's grid is started only when t is strictly beyond the end of the
  current day.
* The band. Latitude and altitude nodes lie on a fixed lattice (multiples of Δlat and Δalt);
  a day grid spans a band |lat| ≤ k Δlat, j0 Δalt ≤ alt ≤ j1 Δalt, widened (lattice-aligned,
  with a margin) when the vehicle leaves it — never extrapolated; outside the model's own
  validity range a :class:`~components.models.errors.ModelRangeError`. The band fixes the
  interpolation origin (lat0 = −k Δlat, alt0 = j0 Δalt), so it is kept exactly as it evolves
  with the vehicle. A day grid's profiles hold only the band's altitude levels the vehicle
  needs (:data:`LEVEL_MARGIN` around its altitude and the track's predicted altitudes; the
  whole band without a track), interpolated as the whole band's — the same origin, cell and
  weight — so the values are the same bits; leaving them replaces the day's grid by one
  holding both the old levels and the new ones.
* Nodes on demand. A grid holds only the nodes that were asked for (:class:`DayGrid` is an
  append-only store of altitude profiles, one per (UT node, lon node, lat node)). A node value
  is the model at that node's date, UT, longitude, latitude and altitudes — it does not depend
  on which other nodes were evaluated in the same builder call (PyIRI, as
  :mod:`components.models.ionosphere` calls it, evaluates every UT and point independently;
  NRLMSIS every point; checked bit for bit with calls of every shape in the tests), so the
  order and grouping of the builds never changes a result — the premise of the caches below.
  When a step needs a node that is not there, the model builds, in as few builder calls as
  pays off (:attr:`DailyGridModel.call_overhead`), the nodes along the vehicle's predicted
  track for the next :data:`TRACK_HORIZON` (the ``track`` hook, given by the environment: a
  two-body propagation of the current state) plus the current cell's corners (a miss inside
  the last prediction's window shortens the next horizon); without a track it builds the
  whole band of the day (memory bounded by :data:`MAX_BATCH_VALUES` per call). Cost and
  memory then scale with the length of
  the ground track, not with the latitude band.
* Sharing. A :class:`DailyGridModel` given a ``cache_key`` (the model kind and every model
  input that is not the lattice, e.g. ("pyiri", F10.7, engine, foF2 map)) shares its day grids
  with every model of the process with the same key, lattice, log flag, day and band (bounded
  in-memory LRU cache, :data:`GRID_CACHE_SIZE` grids per kind): a second model fills the same
  store. With a grid store installed (:func:`set_grid_store`, e.g. edtsim's disk cache) a new
  grid starts from the nodes stored under its key, and :meth:`DailyGridModel.flush` hands the
  nodes built since back to the store. Exact keys only, so values are bit-identical with and
  without either cache. The physics layer does no I/O: the store is an object with ``get(key)``
  and ``put(key, payload)`` installed by the application.
"""

from __future__ import annotations

import dataclasses
import math
import mmap
import threading
from collections import OrderedDict
from collections.abc import Callable, Hashable
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np

from components import kernels
from components.models.errors import ModelRangeError

#: the compiled kernel (components/kernels/igrf.pyx, the environment's), or None: the pure path
_K = kernels.load("igrf")

_TWO_PI = 2.0 * math.pi
SECONDS_PER_DAY = 86400.0
#: a time within this (s) of a UT day boundary is at the boundary: Unix seconds near 2e9 carry
#: ≈ 0.24 µs of rounding (one ulp), and ``epoch + t_ns·1e-9`` is not always exact
BOUNDARY_TOLERANCE = 1e-6

#: builder(day, ut_s, lon_rad, lat_rad, alt_m) → values of shape (n_ut, n_points, n_alt):
#: UT in [0, 24 h) of UT day ``day`` (days since 1970-01-01), at the points (lon[i], lat[i])
GridBuilder = Callable[[int, np.ndarray, np.ndarray, np.ndarray, np.ndarray], np.ndarray]

#: track(t0, t1) → (t, lon, lat, alt) arrays: predicted positions (model coordinates) at
#: times from t0 to t1 (Unix s); used only to choose which nodes to build ahead
TrackPredictor = Callable[[float, float], tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]]

#: day grids kept per model kind (``cache_key[0]``) in the process-wide LRU cache; 0 disables
#: sharing. Read at every insertion, so it can be changed at run time (e.g. a test's monkeypatch).
GRID_CACHE_SIZE = 3
#: how far ahead (s) the predicted track decides which nodes to build when one is missing
TRACK_HORIZON = 3.0 * 3600.0
#: half-width (rad) of the box around each predicted position whose cells are built: this
#: plus :data:`TRACK_MARGIN_RATE` × lead time (absorbs the sampling and the error of the
#: prediction, which grows with the lead time; capped at one lattice step)
TRACK_MARGIN = math.radians(0.2)
#: growth of the box half-width with the lead time of the prediction (rad/s): 0.25°/h
TRACK_MARGIN_RATE = math.radians(0.25) / 3600.0
#: a day grid of a model with a track holds the altitude levels the vehicle is predicted to
#: cover over the next :data:`TRACK_HORIZON` (the two-body altitude range: more than an orbit
#: below 2000 km) from the moment the grid is started, this much (m, at least one level) below
#: and above; leaving them (drag, thrust) widens the day's grid by the same rule
LEVEL_MARGIN = 20e3
#: at most this many values (n_ut × n_points × max(n_levels, MIN_BATCH_LEVELS)) per builder call
#: (bounds PyIRI's memory, most of which is per UT and point whatever the number of altitudes)
MAX_BATCH_VALUES = 250_000
#: the levels a builder call is sized for at least (the default band's: 400 ± 100 km every 10 km)
MIN_BATCH_LEVELS = 21
#: layout version of :meth:`DayGrid.payload` (part of every store key)
GRID_FORMAT = 3

_CACHE: dict[Hashable, OrderedDict[tuple, DayGrid]] = {}
_CACHE_LOCK = threading.Lock()


class GridStore(Protocol):
    """Persistent store of day-grid nodes (installed by the application, see :func:`set_grid_store`)."""

    def get(self, key: tuple) -> dict[str, np.ndarray] | None: ...

    def put(self, key: tuple, payload: dict[str, np.ndarray]) -> None: ...


_STORE: GridStore | None = None


def set_grid_store(store: GridStore | None) -> GridStore | None:
    """Install the grid store used by every shared model (None: none); returns the previous one."""
    global _STORE
    previous, _STORE = _STORE, store
    return previous


def grid_store() -> GridStore | None:
    """The installed grid store (None if none)."""
    return _STORE


def clear_grid_cache() -> None:
    """Empty the process-wide day-grid cache (models keep the grids they already hold)."""
    with _CACHE_LOCK:
        _CACHE.clear()


def grid_cache_sizes() -> dict[Hashable, int]:
    """Number of cached day grids per model kind (diagnostics, tests)."""
    with _CACHE_LOCK:
        return {kind: len(grids) for kind, grids in _CACHE.items()}


def _cache_get(kind: Hashable, key: tuple) -> DayGrid | None:
    with _CACHE_LOCK:
        grids = _CACHE.get(kind)
        grid = None if grids is None else grids.get(key)
        if grid is not None:
            grids.move_to_end(key)  # most recently used
        return grid


def _cache_find(kind: Hashable, key: tuple) -> DayGrid | None:
    """A cached grid of the same day and band as ``key`` whose levels (the key's last item,
    (lowest, highest) lattice index) include those of ``key`` (e.g. built ahead by
    ``Environment.prepare`` from an earlier prediction); None if there is none."""
    (lo, hi), head = key[-1], key[:-1]
    with _CACHE_LOCK:
        for k, grid in (_CACHE.get(kind) or {}).items():
            if k[:-1] == head and k[-1][0] <= lo and k[-1][1] >= hi:
                _CACHE[kind].move_to_end(k)
                return grid
    return None


def _cache_put(kind: Hashable, key: tuple, grid: DayGrid) -> DayGrid:
    """Insert ``grid`` (evicting the grids of the same day and band whose levels it includes, and
    the least recently used beyond the bound); returns the cached object."""
    limit = int(GRID_CACHE_SIZE)
    if limit <= 0:
        return grid
    (lo, hi), head = key[-1], key[:-1]
    with _CACHE_LOCK:
        grids = _CACHE.setdefault(kind, OrderedDict())
        existing = grids.get(key)  # another thread made the same grid meanwhile: keep one object
        if existing is not None:
            grids.move_to_end(key)
            return existing
        for k in [k for k in grids if k[:-1] == head and lo <= k[-1][0] and k[-1][1] <= hi]:
            del grids[k]  # superseded (the vehicle left its levels): the models holding it keep it
        grids[key] = grid
        while len(grids) > limit:
            grids.popitem(last=False)
        return grid


@dataclass(frozen=True)
class GridSpec:
    """Lattice steps of a daily grid (SI: s, rad, m)."""

    ut_step: float = 900.0
    lon_step: float = math.radians(5.0)
    lat_step: float = math.radians(2.0)
    alt_step: float = 10e3

    def problems(self) -> list[str]:
        """Divisibility problems (empty if the lattice closes on itself)."""
        out = []
        for name, total, step in (
            ("ut_step", SECONDS_PER_DAY, self.ut_step),
            ("lon_step", _TWO_PI, self.lon_step),
            ("lat_step", 0.5 * math.pi, self.lat_step),
        ):
            n = total / step
            if step <= 0.0 or abs(n - round(n)) > 1e-9 * max(1.0, n):
                out.append(f"{name} = {step!r} must divide {total!r} exactly")
        if self.alt_step <= 0.0:
            out.append(f"alt_step = {self.alt_step!r} must be > 0")
        return out


class DayGrid:
    """Node values of one UT day on a regular lattice, with quadrilinear interpolation.

    The lattice: ut = i ΔUT (0 ≤ i < n_ut, the closed interval [0, (n_ut − 1) ΔUT]),
    lon = j Δlon (0 ≤ j < n_lon, periodic), lat = lat0 + k Δlat (k < n_lat), alt = alt0 + l Δalt
    (l < n_alt). The grid stores an altitude profile (their log if ``log``) for any subset of the
    (i, j, k) nodes (:meth:`add`); :meth:`evaluate` returns None when a corner it needs is missing.
    A profile holds the levels ``levels = (l0, n)``: l0 ≤ l < l0 + n (default the whole band);
    the interpolation is that of the whole band — the same origin alt0, the same cell index and
    weight ((alt − alt0)/Δalt, clamped to the band's cells) — and :meth:`covers` is True only
    where the two levels of the cell are stored, so a grid holding a part of the band gives the
    bits of one holding all of it. Nodes are append-only (a stored value never changes), so one object may
    serve several models through the process-wide cache. :meth:`from_values` makes a complete
    grid from a dense array.
    """

    def __init__(
        self,
        ut_step: float,
        n_ut: int,
        lon_step: float,
        n_lon: int,
        lat0: float,
        lat_step: float,
        n_lat: int,
        alt0: float,
        alt_step: float,
        n_alt: int,
        log: bool = True,
        levels: tuple[int, int] | None = None,
    ) -> None:
        if min(n_ut, n_lat, n_alt) < 2 or n_lon < 1:
            raise ValueError(f"a day grid needs ≥ 2 nodes in UT, latitude and altitude, got {(n_ut, n_lat, n_alt)}")
        level0, n_levels = (0, int(n_alt)) if levels is None else (int(levels[0]), int(levels[1]))
        if not (level0 >= 0 and n_levels >= 2 and level0 + n_levels <= n_alt):
            raise ValueError(
                f"levels = {levels!r}: (first level, count) must lie in the band's {n_alt} levels, count ≥ 2"
            )
        self.log = log
        self.ut_step = float(ut_step)
        self.n_ut = int(n_ut)
        self.n_ut_cells = self.n_ut - 1
        self.ut_max = self.n_ut_cells * self.ut_step
        self._fu_max = self.n_ut_cells + 1e-9
        self.n_lon = int(n_lon)
        self.lon_step = float(lon_step)
        self.lat0 = float(lat0)
        self.lat_step = float(lat_step)
        self.n_lat = int(n_lat)
        self.lat_max = self.lat0 + (self.n_lat - 1) * self.lat_step
        self.n_lat_cells = self.n_lat - 1
        self.alt0 = float(alt0)
        self.alt_step = float(alt_step)
        self.n_alt = int(n_alt)
        self.alt_max = self.alt0 + (self.n_alt - 1) * self.alt_step
        self.n_alt_cells = self.n_alt - 1
        self.level0 = level0  # the profiles hold the levels level0 … level0 + n_levels − 1 of the band
        self.n_levels = n_levels
        self._partial = n_levels < self.n_alt
        self.alt_lo = self.alt0 + level0 * self.alt_step  # lowest and highest stored level (m)
        self.alt_hi = self.alt0 + (level0 + n_levels - 1) * self.alt_step
        self._allocate()
        self._last: tuple[int, tuple[int, ...]] = (-1, ())  # (cell key, its 8 corner offsets)
        self._lock = threading.Lock()
        self.dirty = False  # nodes added since the last payload() taken by a store
        self.key: tuple | None = None  # store key (set by the model that made it; None: not shared)

    @classmethod
    def from_values(
        cls,
        values: np.ndarray,
        ut_step: float,
        lon_step: float,
        lat0: float,
        lat_step: float,
        alt0: float,
        alt_step: float,
        log: bool = True,
    ) -> DayGrid:
        """A complete grid from an array (n_ut, n_lon, n_lat, n_alt); a single node in UT,
        latitude or altitude is a constant along that axis."""
        v = np.asarray(values, dtype=float)
        if v.ndim != 4 or min(v.shape) < 1:
            raise ValueError(f"grid values must be 4-D (ut, lon, lat, alt), got shape {v.shape}")
        for axis in (0, 2, 3):
            if v.shape[axis] == 1:
                v = np.concatenate([v, v], axis=axis)
        n_ut, n_lon, n_lat, n_alt = v.shape
        grid = cls(ut_step, n_ut, lon_step, n_lon, lat0, lat_step, n_lat, alt0, alt_step, n_alt, log)
        grid.add(np.arange(n_ut * n_lon * n_lat), v.reshape(-1, n_alt))
        return grid

    # --- storage ------------------------------------------------------------------------

    def node_key(self, i_ut: Any, i_lon: Any, i_lat: Any) -> Any:
        """Key of node (UT i, lon j, lat k) (ints or integer arrays)."""
        return (i_ut * self.n_lon + i_lon) * self.n_lat + i_lat

    def node_indices(self, keys: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(i_ut, i_lon, i_lat) of node keys (inverse of :meth:`node_key`)."""
        rest, i_lat = np.divmod(np.asarray(keys, dtype=np.int64), self.n_lat)
        i_ut, i_lon = np.divmod(rest, self.n_lon)
        return i_ut, i_lon, i_lat

    def missing(self, keys: np.ndarray) -> np.ndarray:
        """The keys (unique, sorted) that are not stored yet.

        Marked in a boolean map of the lattice rather than sorted (``np.unique``): a track's
        prediction gives ≈ 150 000 keys, mostly repeats, for a lattice of 20 000–650 000 nodes
        (≈ 0.5 ms instead of ≈ 4 ms); the same keys in the same order."""
        keys = np.asarray(keys, dtype=np.int64).ravel()
        if not keys.size or keys.min() < 0 or keys.max() >= self.n_nodes:
            keys = np.unique(keys)
            return keys[self._index_np[keys] == 0] if keys.size else keys
        wanted = np.zeros(self.n_nodes, dtype=bool)
        wanted[keys] = True
        wanted &= self._index_np[: self.n_nodes] == 0
        return np.flatnonzero(wanted).astype(np.int64, copy=False)

    def add(self, keys: np.ndarray, values: np.ndarray) -> int:
        """Store the profiles ``values`` (n, n_levels) of nodes ``keys`` (n,); nodes already stored are
        kept as they are. Returns the number of nodes added."""
        keys = np.asarray(keys, dtype=np.int64).ravel()
        v = np.asarray(values, dtype=float)
        if v.shape != (keys.size, self.n_levels):
            raise ValueError(f"node values of shape {v.shape}, expected {(keys.size, self.n_levels)}")
        if not np.all(np.isfinite(v)):
            raise ModelRangeError("daily grid: the model returned non-finite values")
        if self.log:
            if np.any(v <= 0.0):
                raise ModelRangeError("daily grid: the model returned values <= 0 where a positive density is needed")
            v = np.log(v)
        return self._append(keys, v)

    # Storage. Every buffer is an anonymous memory map taken straight from the system, not
    # through malloc: its pages become resident when first written, and they go back to the
    # system as a whole when the grid is freed. (A dict of Python ints and a grown array, as
    # before, left ≈ 100 000 small blocks and a grown buffer in the allocator's heap and arenas
    # for every evicted grid; glibc kept the pieces, and a 30-day run's RSS grew by a fifth:
    # docs/performance.md, "Thirty days at 400 km".)
    #
    # * ``_index`` (n_ut n_lon n_lat,): node key → offset of its profile in ``_data``, 0 if
    #   the node is not stored (the maps are zero-filled; the profiles start at offset 1).
    # * ``_data``: the profiles in the order they were added, after one unused leading value;
    #   its capacity doubles as nodes arrive (a new map, the values copied), up to every node.

    def _allocate(self) -> None:
        self.n_nodes = n_nodes = self.n_ut * self.n_lon * self.n_lat
        self._full = 1 + n_nodes * self.n_levels  # values held when every node is stored
        wide = self._full >= 2**31
        buf = _anonymous(n_nodes * (8 if wide else 4))
        self._index = memoryview(buf).cast("q" if wide else "i")  # fast item access (Python ints)
        self._index_np = np.frombuffer(buf, dtype=np.int64 if wide else np.int32)
        self._n = 0  # nodes stored
        self._data = memoryview(b"").cast("d")
        self._values = np.zeros(0)  # the same memory as _data, as an array
        self._kernel = _K.GridCell(self) if _K is not None else None  # evaluate() on these buffers
        self._reserve(min(self._full, 1 << 17))  # 1 MiB to start with

    def _reserve(self, size: int) -> None:
        """Make ``_data`` hold at least ``size`` values."""
        if size <= len(self._values):
            return
        size = min(max(size, 2 * len(self._values)), self._full)
        buf = _anonymous(8 * size)
        values = np.frombuffer(buf, dtype=float)
        used = 1 + self._n * self.n_levels
        values[:used] = self._values[:used] if self._n else 0.0
        self._values, self._data = values, memoryview(buf).cast("d")
        if self._kernel is not None:
            self._kernel.set_buffers(self._index, self._data)

    def _append(self, keys: np.ndarray, stored: np.ndarray) -> int:
        if keys.size and (keys.min() < 0 or keys.max() >= self.n_nodes):
            raise ValueError(f"daily grid: node keys outside the lattice [0, {self.n_nodes})")
        with self._lock:
            new = np.flatnonzero(self._index_np[keys] == 0)
            if not new.size:
                return 0
            unique, first = np.unique(keys[new], return_index=True)
            if unique.size < new.size:  # a node given twice: its first profile
                new = new[np.sort(first)]
            n, n_alt = new.size, self.n_levels
            base = 1 + self._n * n_alt
            self._reserve(base + n * n_alt)
            self._values[base : base + n * n_alt] = stored[new].ravel()
            self._index_np[keys[new]] = base + n_alt * np.arange(n)
            self._n += n
            self.dirty = True
            return n

    def __len__(self) -> int:
        return self._n

    def payload(self) -> dict[str, np.ndarray]:
        """The stored nodes: ``keys`` (n,) int64 and ``values`` (n, n_levels) float64 as stored (log if log)."""
        with self._lock:
            keys = np.flatnonzero(self._index_np)
            keys = keys[np.argsort(self._index_np[keys], kind="stable")].astype(np.int64)  # the order they came in
            values = self._values[1 : 1 + self._n * self.n_levels].reshape(-1, self.n_levels).copy()
            self.dirty = False
        return {"keys": keys, "values": values}

    def load(self, payload: dict[str, np.ndarray]) -> int:
        """Add the nodes of a :meth:`payload` (values as stored); ValueError if it does not fit this grid."""
        keys = np.asarray(payload["keys"])
        values = np.asarray(payload["values"])
        n_nodes = self.n_nodes
        if keys.dtype.kind not in "iu" or keys.ndim != 1 or values.shape != (keys.size, self.n_levels):
            raise ValueError("grid payload: keys/values of the wrong type or shape")
        if keys.size and (keys.min() < 0 or keys.max() >= n_nodes) or not np.all(np.isfinite(values)):
            raise ValueError("grid payload: node keys outside the lattice or non-finite values")
        added = self._append(keys.astype(np.int64), values.astype(float))
        self.dirty = False
        return added

    def __getstate__(self) -> dict:
        state = {k: v for k, v in self.__dict__.items() if k not in _BUFFERS}  # maps and locks do not pickle
        state["_nodes"] = self.payload()
        state["dirty"] = self.dirty
        return state

    def __setstate__(self, state: dict) -> None:
        nodes = state.pop("_nodes")
        self.__dict__.update(state)
        self._lock = threading.Lock()
        self._allocate()
        self._append(nodes["keys"], nodes["values"])  # the same order: the same offsets
        self.dirty = state["dirty"]

    # --- interpolation ------------------------------------------------------------------

    def covers(self, lat: float, alt: float) -> bool:
        """True if (lat, alt) is inside the band (no extrapolation needed) and, for a grid holding a
        part of the band's levels, the two levels of its altitude cell (as :meth:`cell` finds it) are stored."""
        eps_lat = 1e-9 * self.lat_step
        eps_alt = 1e-9 * self.alt_step
        inside = (self.lat0 - eps_lat <= lat <= self.lat_max + eps_lat) and (
            self.alt0 - eps_alt <= alt <= self.alt_max + eps_alt
        )
        if not (inside and self._partial):
            return inside
        fh = (alt - self.alt0) / self.alt_step
        ih = min(int(fh) if fh > 0.0 else 0, self.n_alt_cells - 1)
        return self.level0 <= ih <= self.level0 + self.n_levels - 2

    def cell(self, ut: float, lon: float, lat: float, alt: float) -> tuple:
        """(i, w) pairs of the cell containing the point along UT, lon, lat, alt (index, weight of the upper node)."""
        fu = ut / self.ut_step
        if not -1e-9 <= fu <= self._fu_max:
            raise ModelRangeError(f"daily grid: UT {ut!r} s outside the grid's [0, {self.ut_max!r}] s")
        iu = int(fu) if fu > 0.0 else 0
        if iu >= self.n_ut_cells:
            iu = self.n_ut_cells - 1
        fl = (lon % _TWO_PI) / self.lon_step
        il = int(fl)
        if il >= self.n_lon:
            il = self.n_lon - 1
        fa = (lat - self.lat0) / self.lat_step
        ia = int(fa) if fa > 0.0 else 0
        if ia >= self.n_lat_cells:
            ia = self.n_lat_cells - 1
        fh = (alt - self.alt0) / self.alt_step
        ih = int(fh) if fh > 0.0 else 0
        if ih >= self.n_alt_cells:
            ih = self.n_alt_cells - 1
        return iu, fu - iu, il, fl - il, ia, fa - ia, ih, fh - ih

    def cell_corners(self, iu: int, il: int, ia: int) -> list[int]:
        """Keys of the 8 (UT, lon, lat) corners of cell (iu, il, ia), UT-major then lon then lat."""
        il1 = il + 1 if il + 1 < self.n_lon else 0  # periodic in longitude
        return [self.node_key(u, lo, la) for u in (iu, iu + 1) for lo in (il, il1) for la in (ia, ia + 1)]

    def evaluate(self, ut: float, lon: float, lat: float, alt: float) -> float | None:
        """Interpolated value at UT ``ut`` (s of the day, in [0, ut_max]), ``lon``, ``lat`` (rad),
        ``alt`` (m); None if a corner node is not stored.

        (lat, alt) must be covered (:meth:`covers`); longitude wraps; UT does not (a day grid
        is closed at both ends, 0 h and 24 h).

        The compiled kernel when built (bit-identical), else :meth:`evaluate_pure`, which also
        runs where the kernel declines (a missing corner, the errors).
        """
        kernel = self._kernel
        if kernel is not None:
            value = kernel.evaluate(ut, lon, lat, alt)
            if value is not None:
                return value
        return self.evaluate_pure(ut, lon, lat, alt)

    def evaluate_pure(self, ut: float, lon: float, lat: float, alt: float) -> float | None:
        """:meth:`evaluate` in Python: the reference of the kernel."""
        iu, wu, il, wl, ia, wa, ih, wh = self.cell(ut, lon, lat, alt)
        key = self.node_key(iu, il, ia)
        last_key, corners = self._last
        if key != last_key:
            index = self._index
            corners = tuple([index[k] for k in self.cell_corners(iu, il, ia)])
            if 0 in corners:  # a corner not stored
                return None
            self._last = (key, corners)
        d = self._data
        ih -= self.level0  # the cell's lower level in the stored profile
        if self._partial and not 0 <= ih <= self.n_levels - 2:
            raise ModelRangeError(
                f"daily grid: altitude {alt!r} m outside the stored levels [{self.alt_lo}, {self.alt_hi}] m"
            )
        # blend altitude (x), then latitude (y), then longitude (z), then UT, corners in the
        # order of cell_corners (UT-major, then lon, then lat), written out
        x0, x1, x2, x3, x4, x5, x6, x7 = [d[o + ih] + wh * (d[o + ih + 1] - d[o + ih]) for o in corners]
        wl0 = 1.0 - wl
        z0 = wl0 * (x0 + wa * (x1 - x0)) + wl * (x2 + wa * (x3 - x2))
        z1 = wl0 * (x4 + wa * (x5 - x4)) + wl * (x6 + wa * (x7 - x6))
        value = (1.0 - wu) * z0 + wu * z1
        return math.exp(value) if self.log else value

    def __call__(self, ut: float, lon: float, lat: float, alt: float) -> float:
        """As :meth:`evaluate`; ModelRangeError if a corner node is not stored."""
        value = self.evaluate(ut, lon, lat, alt)
        if value is None:
            raise ModelRangeError(f"daily grid: no node values around UT {ut!r} s, lon {lon!r}, lat {lat!r} rad")
        return value


#: DayGrid attributes that are (views of) its memory maps, or its lock: rebuilt when unpickled
_BUFFERS = frozenset({"_index", "_index_np", "_data", "_values", "_n", "_lock", "_kernel"})


def _anonymous(nbytes: int) -> mmap.mmap:
    """``nbytes`` of zero-filled memory mapped from the system (not from malloc's heap)."""
    return mmap.mmap(-1, max(int(nbytes), mmap.PAGESIZE))


def _flush_grid(grid: DayGrid) -> None:
    store = _STORE
    if store is not None and grid.key is not None and grid.dirty:
        store.put(grid.key, grid.payload())


class DailyGridModel:
    """A model evaluated on daily grids over a latitude/altitude band, nodes built on demand.

    Parameters
    ----------
    name:
        Model name for error messages.
    builder:
        Evaluates the model at UT nodes × points × altitudes of one date (see :data:`GridBuilder`);
        the 24 h node of a day is built as UT 0 of the next day.
    spec:
        Lattice steps.
    lat_half_width:
        Initial band |lat| ≤ this (rad), widened by one lattice step of margin.
    alt_margin:
        Initial altitude band = first altitude ± this (m); also the margin when widening.
    alt_limits:
        (min, max) altitude (m) where the model may be evaluated at all.
    log:
        Interpolate in log (densities).
    max_days:
        Number of day grids kept in the model's own cache.
    cache_key:
        None (default): no sharing. Otherwise a hashable tuple, first element the model kind,
        holding every input of ``builder`` other than the lattice (day, UT/lon/lat/alt nodes):
        the day grids are then shared with every model of the process with the same key,
        lattice steps, ``log`` and band (process-wide LRU cache, :data:`GRID_CACHE_SIZE`) and
        with the grid store (:func:`set_grid_store`). The caller guarantees that ``builder`` is a
        deterministic function of the key and the node.
    call_overhead:
        Fixed cost of one builder call, in node evaluations (UT × point): consecutive UT nodes
        are built in one call over the union of their points when that costs less.

    ``track`` (attribute, default None): a :data:`TrackPredictor`; with it, a missing node makes
    the model build the nodes along the predicted track, otherwise the whole band of the day.
    """

    def __init__(
        self,
        name: str,
        builder: GridBuilder,
        spec: GridSpec,
        lat_half_width: float,
        alt_margin: float,
        alt_limits: tuple[float, float],
        log: bool = True,
        max_days: int = 2,
        cache_key: tuple | None = None,
        call_overhead: float = 0.0,
    ) -> None:
        problems = spec.problems()
        if problems:
            raise ModelRangeError(f"{name}: " + "; ".join(problems))
        self.name = name
        self.builder = builder
        self.spec = spec
        self.alt_margin = float(alt_margin)
        self.alt_limits = (float(alt_limits[0]), float(alt_limits[1]))
        self.log = log
        self.max_days = int(max_days)
        self.call_overhead = float(call_overhead)
        if cache_key is not None:
            if not isinstance(cache_key, tuple) or not cache_key:
                raise ValueError(f"{name}: cache_key must be a non-empty tuple (kind, inputs…), got {cache_key!r}")
            hash(cache_key)  # TypeError now (unhashable input) rather than at the first build
        self.cache_key = cache_key
        self.track: TrackPredictor | None = None
        self._horizon = TRACK_HORIZON  # shrinks while predictions miss (e.g. a state that is not the orbit's)
        self._predicted_until = -math.inf
        self.n_lat_max = int(round(0.5 * math.pi / spec.lat_step))
        self.n_lon = int(round(_TWO_PI / spec.lon_step))
        self.n_ut = int(round(SECONDS_PER_DAY / spec.ut_step)) + 1  # closed day: 0 … 24 h
        self._lat_k = self._lat_index_for(lat_half_width)  # band: k Δlat, |k| ≤ _lat_k
        self._alt_j: tuple[int, int] | None = None  # band: j Δalt, j0 ≤ j ≤ j1
        self._grids: dict[int, DayGrid] = {}
        self.builds = 0  # day grids started here (not taken from the process-wide cache)
        self.builder_calls = 0  # builder calls made by this model
        self.nodes_built = 0  # (UT, lon, lat) nodes evaluated by this model's builder calls
        self.cache_hits = 0  # day grids taken from the process-wide cache instead of started
        self.store_loads = 0  # day grids that started from nodes of the grid store
        self.level_widenings = 0  # day grids replaced by one with more altitude levels (the vehicle left them)

    # --- band bookkeeping ---------------------------------------------------------------

    def _lat_index_for(self, half_width: float) -> int:
        k = int(math.ceil(abs(half_width) / self.spec.lat_step - 1e-9)) + 1
        return min(k, self.n_lat_max)

    def _alt_indices_for(self, lo: float, hi: float) -> tuple[int, int]:
        amin, amax = self.alt_limits
        step = self.spec.alt_step
        j0 = int(math.floor(max(lo, amin) / step + 1e-9))
        j1 = int(math.ceil(min(hi, amax) / step - 1e-9))
        if j1 <= j0:
            j1 = j0 + 1
        return j0, j1

    def _check_altitude(self, alt: float) -> None:
        amin, amax = self.alt_limits
        if not amin <= alt <= amax:
            raise ModelRangeError(
                f"{self.name}: altitude {alt / 1e3:.3f} km outside the model range "
                f"[{amin / 1e3:.1f}, {amax / 1e3:.1f}] km"
            )

    def band(self) -> tuple[float, float, float, float] | None:
        """Current band (lat_min, lat_max, alt_min, alt_max) in rad and m, or None before the first call."""
        if self._alt_j is None:
            return None
        k, (j0, j1) = self._lat_k, self._alt_j
        s = self.spec
        return -k * s.lat_step, k * s.lat_step, j0 * s.alt_step, j1 * s.alt_step

    # --- grids ----------------------------------------------------------------------------

    def _new_grid(self, levels: tuple[int, int]) -> DayGrid:
        s = self.spec
        k = self._lat_k
        j0, j1 = self._alt_j  # type: ignore[misc]
        lat0 = max(-k * s.lat_step, -0.5 * math.pi)
        self.builds += 1
        return DayGrid(
            s.ut_step, self.n_ut, s.lon_step, self.n_lon, lat0, s.lat_step, 2 * k + 1, j0 * s.alt_step, s.alt_step,
            j1 - j0 + 1, self.log, (levels[0] - j0, levels[1] - levels[0] + 1),
        )  # fmt: skip

    def _levels_for(self, day: int, alt: float, t_unix: float | None) -> tuple[int, int]:
        """(lowest, highest) lattice index of the altitude levels a grid of ``day`` started now holds.

        Without a track, the whole band. With one, the band's levels within :data:`LEVEL_MARGIN`
        of ``alt`` and of the altitudes predicted from ``t_unix`` (from the day's start when None,
        e.g. a day built ahead) for :data:`TRACK_HORIZON`, within the day.
        """
        j0, j1 = self._alt_j  # type: ignore[misc]
        if self.track is None:
            return j0, j1
        lo = hi = alt
        t0 = day * SECONDS_PER_DAY if t_unix is None else max(t_unix, day * SECONDS_PER_DAY)
        t1 = min(t0 + TRACK_HORIZON, (day + 1) * SECONDS_PER_DAY)
        if t1 > t0:
            predicted = np.asarray(self.track(t0, t1)[3], dtype=float)
            predicted = predicted[np.isfinite(predicted)]
            if predicted.size:
                lo, hi = min(lo, float(predicted.min())), max(hi, float(predicted.max()))
        step = self.spec.alt_step
        margin = max(LEVEL_MARGIN, step)
        jlo = max(j0, int(math.floor((lo - margin) / step + 1e-9)))
        jhi = min(j1, int(math.ceil((hi + margin) / step - 1e-9)))
        return (jlo, max(jhi, jlo + 1)) if jlo + 1 <= j1 else (j1 - 1, j1)

    def store_key(self, day: int, levels: tuple[int, int]) -> tuple | None:
        """Key of the grid of ``day`` over the current band holding the altitude levels ``levels``
        ((lowest, highest) lattice index) — the process-wide cache's and the grid store's (None: not shared)."""
        if self.cache_key is None:
            return None
        spec = dataclasses.astuple(self.spec)
        levels = (int(levels[0]), int(levels[1]))
        return (GRID_FORMAT, self.cache_key, spec, self.log, int(day), self._lat_k, self._alt_j, levels)

    def _obtain(self, day: int, levels: tuple[int, int]) -> DayGrid:
        """The grid of ``day`` over the current band holding (at least) ``levels``: from the
        process-wide cache, else a new one (starting from the grid store's nodes, if any)."""
        key = self.store_key(day, levels)
        if key is None:
            return self._new_grid(levels)
        kind = self.cache_key[0]  # type: ignore[index]
        grid = _cache_get(kind, key) or _cache_find(kind, key)
        if grid is not None:
            self.cache_hits += 1
            return grid
        grid = self._new_grid(levels)
        grid.key = key
        store = _STORE
        payload = store.get(key) if store is not None else None
        if payload is not None:
            try:
                grid.load(payload)
                self.store_loads += 1
            except (KeyError, ValueError, TypeError):
                pass  # a payload that does not fit: ignored, the nodes are built again
        return _cache_put(kind, key, grid)

    def flush(self) -> None:
        """Hand the nodes built since the last flush to the grid store (no-op without store or key)."""
        for grid in self._grids.values():
            _flush_grid(grid)

    def _drop(self, day: int) -> None:
        _flush_grid(self._grids.pop(day))

    def prepare(self, day: int, lat: float, alt: float, t_unix: float | None = None) -> DayGrid:
        """The grid of ``day`` covering (lat, alt), started or widened if needed (``t_unix``: the
        time (lat, alt) is needed, from which the altitude levels of a new grid are predicted;
        None: from the day's start)."""
        self._check_altitude(alt)
        if abs(lat) > 0.5 * math.pi + 1e-12:
            raise ModelRangeError(f"{self.name}: latitude {lat} rad outside [−π/2, π/2]")
        widened = False
        if self._alt_j is None:
            self._alt_j = self._alt_indices_for(alt - self.alt_margin, alt + self.alt_margin)
            widened = True
        grid = self._grids.get(day)
        if grid is not None and grid.covers(lat, alt):
            return grid
        s = self.spec
        j0, j1 = self._alt_j
        if alt < j0 * s.alt_step or alt > j1 * s.alt_step:
            lo = min(j0 * s.alt_step, alt - self.alt_margin)
            hi = max(j1 * s.alt_step, alt + self.alt_margin)
            self._alt_j = self._alt_indices_for(lo, hi)
            widened = True
        if abs(lat) > self._lat_k * s.lat_step:
            self._lat_k = self._lat_index_for(abs(lat))
            widened = True
        if widened:
            for d in list(self._grids):
                self._drop(d)
        grid = self._grids.get(day)
        if grid is None or not grid.covers(lat, alt):
            levels = self._levels_for(day, alt, t_unix)
            if grid is not None:  # the vehicle left the levels of the day's grid: one holding both
                held = self._alt_j[0] + grid.level0  # type: ignore[index]
                levels = (min(levels[0], held), max(levels[1], held + grid.n_levels - 1))
                self._drop(day)
                self.level_widenings += 1
            grid = self._obtain(day, levels)
            while len(self._grids) >= self.max_days:
                self._drop(next(iter(self._grids)))  # the oldest day
            self._grids[day] = grid
        return grid

    # --- building nodes ---------------------------------------------------------------------

    def _fill(self, grid: DayGrid, day: int, ut: float, lon: float, lat: float, alt: float) -> None:
        """Build the missing nodes around (ut, lon, lat) and, ahead, along the track (or the whole band)."""
        iu, _, il, _, ia, _, _, _ = grid.cell(ut, lon, lat, alt)
        keys = [np.asarray(grid.cell_corners(iu, il, ia), dtype=np.int64)]
        if self.track is None:
            keys.append(np.arange(grid.n_ut * grid.n_lon * grid.n_lat, dtype=np.int64))
        else:
            t0 = day * SECONDS_PER_DAY + ut
            # a miss inside the last prediction's window: trust the track less (¼ the horizon, at
            # least one UT step); a prediction that held to its end restores the full horizon
            if t0 < self._predicted_until:
                self._horizon = max(0.25 * self._horizon, self.spec.ut_step)
            else:
                self._horizon = TRACK_HORIZON
            t1 = min(t0 + self._horizon, (day + 1) * SECONDS_PER_DAY)
            self._predicted_until = t1
            if t1 > t0:
                keys.append(self._track_nodes(grid, day, *self.track(t0, t1)))
        self._build(grid, day, grid.missing(np.concatenate(keys)))

    @staticmethod
    def _on_grid(
        grid: DayGrid, t: np.ndarray, lon: np.ndarray, lat: np.ndarray, alt: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(t, lon, lat) of the predicted positions within the grid's latitudes and stored levels."""
        t, lon, lat, alt = (np.asarray(a, dtype=float).ravel() for a in (t, lon, lat, alt))
        eps_lat, eps_alt = 1e-9 * grid.lat_step, 1e-9 * grid.alt_step
        inside = (
            (lat >= grid.lat0 - eps_lat)
            & (lat <= grid.lat_max + eps_lat)
            & (alt >= grid.alt_lo - eps_alt)
            & (alt <= grid.alt_hi + eps_alt)
            & np.isfinite(lon)
        )
        return t[inside], lon[inside], lat[inside]

    def _track_nodes(
        self, grid: DayGrid, day: int, t: np.ndarray, lon: np.ndarray, lat: np.ndarray, alt: np.ndarray
    ) -> np.ndarray:
        """Keys (unique, sorted) of the corners of every cell within :data:`TRACK_MARGIN` of the
        predicted positions.

        The cells are marked in a boolean map of the lattice by the key of their lowest corner
        (UT i, lon j, lat k); the other corners are that key + 1 (k + 1), + n_lon n_lat (i + 1)
        and both, a cell's (j + 1) being marked as the lowest corner of the same cell from its
        wrapped longitude index — the nodes the per-point list of 72 keys gave (≈ 150 000 keys for
        a 3 h track), without it."""
        t, lon, lat = self._on_grid(grid, t, lon, lat, alt)
        if not t.size:
            return np.zeros(0, dtype=np.int64)
        iu = np.clip(np.floor((t - day * SECONDS_PER_DAY) / grid.ut_step), 0, grid.n_ut_cells - 1).astype(np.int64)
        margin = TRACK_MARGIN + TRACK_MARGIN_RATE * (t - t[0])
        d_lat = np.minimum(margin, grid.lat_step)
        d_lon = np.minimum(margin / np.maximum(np.cos(lat), 0.1), grid.lon_step)
        lons = []
        for s_lon in (-1.0, 0.0, 1.0):
            il = np.floor(np.mod(lon + s_lon * d_lon, _TWO_PI) / grid.lon_step).astype(np.int64)
            il = np.minimum(il, grid.n_lon - 1)
            lons += [il, np.where(il + 1 < grid.n_lon, il + 1, 0)]
        lowest = np.zeros(grid.n_nodes, dtype=bool)  # the cells' (i, j or j + 1, k) corners
        for s_lat in (-1.0, 0.0, 1.0):
            ia = np.floor((lat + s_lat * d_lat - grid.lat0) / grid.lat_step)
            ia = np.clip(ia, 0, grid.n_lat_cells - 1).astype(np.int64)
            for lo in lons:
                lowest[grid.node_key(iu, lo, ia)] = True
        corners = lowest.copy()
        corners[1:] |= lowest[:-1]  # k + 1
        plane = grid.n_lon * grid.n_lat
        corners[plane:] |= corners[:-plane].copy()  # i + 1 (of both)
        return np.flatnonzero(corners).astype(np.int64, copy=False)

    def _build(self, grid: DayGrid, day: int, keys: np.ndarray) -> None:
        """Evaluate the nodes ``keys`` (sorted, missing) with as few builder calls as pays off."""
        if keys.size == 0:
            return
        i_ut, i_lon, i_lat = grid.node_indices(keys)
        points = i_lon * grid.n_lat + i_lat
        groups: list[tuple[list[int], np.ndarray]] = []
        # distinct UTs and unions of points by counts and maps rather than np.unique/np.union1d (the
        # same sorted arrays): NumPy's unique imports numpy.ma on its first plain call, ≈ 8 ms of a cold run
        for u in np.flatnonzero(np.bincount(i_ut, minlength=grid.n_ut)).tolist():
            pts = points[i_ut == u]
            if groups and u != grid.n_ut - 1 and groups[-1][0][-1] != grid.n_ut - 1:
                uts, union = groups[-1]
                merged = np.zeros(grid.n_lon * grid.n_lat, dtype=bool)
                merged[union] = True
                merged[pts] = True
                merged = np.flatnonzero(merged).astype(np.int64, copy=False)
                c0 = self.call_overhead
                if c0 + (len(uts) + 1) * merged.size <= 2 * c0 + len(uts) * union.size + pts.size:
                    groups[-1] = (uts + [u], merged)
                    continue
            groups.append(([u], pts))
        for uts, pts in groups:
            self._call(grid, day, np.asarray(uts, dtype=np.int64), pts)

    def _lon_lat(self, i_lon: np.ndarray, i_lat: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Longitude and latitude (rad) of lattice points (lon index, lat index within the current band)."""
        s = self.spec
        return i_lon * s.lon_step, np.clip((i_lat - self._lat_k) * s.lat_step, -0.5 * math.pi, 0.5 * math.pi)

    def band_points(self) -> tuple[np.ndarray, np.ndarray]:
        """(lon, lat) in rad of every lattice point of the current band, exactly as the builder gets
        them (for a builder that prepares per-point work ahead, e.g. PyIRI's per-point memos)."""
        i_lon, i_lat = np.divmod(np.arange(self.n_lon * (2 * self._lat_k + 1), dtype=np.int64), 2 * self._lat_k + 1)
        return self._lon_lat(i_lon, i_lat)

    def _call(self, grid: DayGrid, day: int, uts: np.ndarray, points: np.ndarray) -> None:
        """Builder calls for UT nodes ``uts`` × lattice points ``points``, chunked to :data:`MAX_BATCH_VALUES`."""
        s = self.spec  # the band of ``grid`` is the current one (widening drops every grid of the old band)
        j = self._alt_j[0] + grid.level0  # type: ignore[index]
        alt = np.arange(j, j + grid.n_levels) * s.alt_step  # the grid's levels, exactly as the band's
        per_point = uts.size * max(alt.size, MIN_BATCH_LEVELS)
        chunk = max(1, MAX_BATCH_VALUES // per_point)
        if uts[0] == grid.n_ut - 1:  # the 24 h node: 00:00 UT of the next date
            d, ut = day + 1, np.zeros(1)
        else:
            d, ut = day, uts * s.ut_step
        for start in range(0, points.size, chunk):
            pts = points[start : start + chunk]
            i_lon, i_lat = np.divmod(pts, grid.n_lat)
            lon, lat = self._lon_lat(i_lon, i_lat)
            values = np.asarray(self.builder(d, ut, lon, lat, alt), dtype=float)
            expected = (ut.size, pts.size, alt.size)
            if values.shape != expected:
                raise ValueError(f"{self.name}: grid builder returned shape {values.shape}, expected {expected}")
            self.builder_calls += 1
            self.nodes_built += ut.size * pts.size
            keys = grid.node_key(uts[:, None], i_lon[None, :], i_lat[None, :])
            grid.add(keys.ravel(), values.reshape(-1, alt.size))

    # --- values -------------------------------------------------------------------------

    def _evaluate(self, grid: DayGrid, day: int, ut: float, lon: float, lat: float, alt: float) -> float:
        value = grid.evaluate(ut, lon, lat, alt)
        if value is None:
            self._fill(grid, day, ut, lon, lat, alt)
            value = grid(ut, lon, lat, alt)
        return value

    def value(self, day: int, ut: float, lon: float, lat: float, alt: float) -> float:
        """Model value from the grid of UT day ``day`` (days since 1970) at UT ``ut`` (s of that day, 0 … 86400).

        ``ut = 86400`` is 00:00 UT of ``day + 1`` (the grid's closing node). lon, lat in rad, alt in m.
        """
        amin, amax = self.alt_limits
        grid = self._grids.get(day)
        if grid is None or not (amin <= alt <= amax and grid.covers(lat, alt)):
            grid = self.prepare(day, lat, alt, day * SECONDS_PER_DAY + ut)
        return self._evaluate(grid, day, ut, lon, lat, alt)

    def value_at(self, t_unix: float, lon: float, lat: float, alt: float) -> float:
        """Model value at Unix time ``t_unix`` (s), lon, lat (rad), alt (m), choosing the day's grid.

        Day d covers the closed interval [d, d + 1] days. A time at a day boundary (within
        :data:`BOUNDARY_TOLERANCE`) uses the earlier day's grid (its 24 h node) if that grid is
        held and covers the point, else the later day's (its 0 h node): both nodes are the
        model at the same date, UT and lattice point, so the value does not depend on which
        grid is used. A new day's grid is started only when t is strictly beyond the end of
        the current day.
        """
        day = math.floor(t_unix / SECONDS_PER_DAY)
        ut = t_unix - day * SECONDS_PER_DAY
        if ut >= SECONDS_PER_DAY - BOUNDARY_TOLERANCE:  # just below a boundary (rounding): at it
            day += 1
            ut = 0.0
        amin, amax = self.alt_limits
        if ut <= BOUNDARY_TOLERANCE:
            ut = 0.0
            prev = self._grids.get(day - 1)
            if prev is not None and amin <= alt <= amax and prev.covers(lat, alt):
                return self._evaluate(prev, day - 1, SECONDS_PER_DAY, lon, lat, alt)
        grid = self._grids.get(day)  # as value(), inlined (this runs every step)
        if grid is None or not (amin <= alt <= amax and grid.covers(lat, alt)):
            grid = self.prepare(day, lat, alt, t_unix)
        return self._evaluate(grid, day, ut, lon, lat, alt)

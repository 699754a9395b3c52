"""The per-point memo tables of PyIRI's point-wise functions (``ionosphere._PointTable``, ``_per_point``).

A point's value here is a function of the exact bits of its coordinates (:func:`_value_of`), so a
lookup that returned another point's row (−0.0 for 0.0, another NaN payload, a hash collision)
fails the comparison; the memo's results are compared with the function evaluated directly.
"""

from __future__ import annotations

import os
import threading

import numpy as np
import pytest

from components.models import ionosphere as io

WIDTH = 5
#: the compiled lookups (``pyiri.point_hash``, ``pyiri.point_rows``) when built
KERNEL = io._KERNEL if hasattr(io._KERNEL, "point_rows") else None  # noqa: SLF001
needs_kernel = pytest.mark.skipif(KERNEL is None, reason="the pyiri kernel (point_rows) is not built")


@pytest.fixture(autouse=True, params=["compiled", "pure"])
def lookup_path(request, monkeypatch):  # noqa: ANN001, ANN201
    """Every test with the compiled lookups (when built) and with the pure NumPy path."""
    if request.param == "compiled" and KERNEL is None:
        pytest.skip("the pyiri kernel (point_rows) is not built")
    if request.param == "pure":
        monkeypatch.setattr(io, "_KERNEL", None)
    return request.param


def _value_of(points: np.ndarray) -> np.ndarray:
    """A row of WIDTH floats per point, distinct for points of distinct bits (each coordinate's top
    and bottom 32 bits as exact floats, and their sum)."""
    bits = np.ascontiguousarray(points, dtype=float).view(np.uint64)
    high, low = (bits >> np.uint64(32)).astype(float), (bits & np.uint64(0xFFFFFFFF)).astype(float)
    return np.concatenate([high, low, (high + 3.0 * low).sum(axis=1, keepdims=True)], axis=1)[:, :WIDTH]


def _bits(a: np.ndarray) -> np.ndarray:
    return np.ascontiguousarray(a, dtype=float).view(np.uint64)


class _Memo:
    """One memo table (its own context) and the points its ``compute`` was asked for."""

    def __init__(self, name: str) -> None:
        self.context = ("test-point-memo", name)
        io._POINT_MEMO.pop(self.context, None)  # noqa: SLF001
        self.computed: list[np.ndarray] = []

    def __call__(self, points: np.ndarray) -> np.ndarray:
        def compute(new: np.ndarray) -> np.ndarray:
            self.computed.append(points[new].copy())
            return _value_of(points[new])

        values = io._per_point(self.context, points, compute)  # noqa: SLF001
        assert values.dtype == np.float64 and values.shape == (len(points), WIDTH) and values.flags.c_contiguous
        assert np.array_equal(_bits(values), _bits(_value_of(points)))
        return values

    def __len__(self) -> int:
        return len(io._POINT_MEMO[self.context])  # noqa: SLF001

    def close(self) -> None:
        io._POINT_MEMO.pop(self.context, None)  # noqa: SLF001


@pytest.fixture
def memo():  # noqa: ANN201
    tables = []

    def make(name: str = "t") -> _Memo:
        tables.append(_Memo(name))
        return tables[-1]

    yield make
    for t in tables:
        t.close()


def _special_points() -> np.ndarray:
    """Points that differ only in a zero's sign or a NaN's payload, and ordinary ones."""
    nan_a = np.array([0x7FF8000000000001], dtype=np.uint64).view(float)[0]
    nan_b = np.array([0x7FF8000000000002], dtype=np.uint64).view(float)[0]
    return np.array(
        [[0.0, 0.0], [-0.0, 0.0], [0.0, -0.0], [-0.0, -0.0], [nan_a, 1.0], [nan_b, 1.0], [np.inf, -np.inf],
         [1.0, 2.0], [2.0, 1.0], [5e-324, 0.0], [-5e-324, 0.0]]
    )  # fmt: skip


def _weak_hash(bits: np.ndarray) -> np.ndarray:
    """Four hash values in all: most distinct points collide."""
    return (bits[:, 0] ^ bits[:, -1]) & np.uint64(3)


@pytest.fixture(params=["splitmix", "constant", "weak"])
def hash_kind(request, monkeypatch):  # noqa: ANN001, ANN201
    """The table's own hash, one hash for every point, or four for all points."""
    if request.param == "constant":
        monkeypatch.setattr(io, "_point_hash", lambda bits: np.zeros(bits.shape[0], dtype=np.uint64))
    elif request.param == "weak":
        monkeypatch.setattr(io, "_point_hash", _weak_hash)
    return request.param


def test_points_are_told_apart_by_their_exact_bits(memo, hash_kind) -> None:  # noqa: ANN001
    """−0.0 and 0.0, and NaNs of different payloads, are different points: each gets its own row,
    also when every point has the same hash."""
    m = memo()
    points = _special_points()
    m(points[::2])
    m(points)  # partly held, partly new
    m(points[::-1])
    m(np.concatenate([points, points])[np.random.default_rng(1).permutation(2 * len(points))])
    assert len(m) == len(points)
    assert sum(len(c) for c in m.computed) == len(points)


def test_random_calls_give_each_point_its_value_and_compute_each_point_once(memo, hash_kind) -> None:  # noqa: ANN001
    """Calls of random subsets (repeats within a call, held and new points mixed, any order):
    every result is the function's value at its points, and each distinct point is computed
    exactly once over all the calls."""
    rng = np.random.default_rng(2)
    m = memo()
    pool = np.concatenate([rng.normal(size=(150, 3)), np.round(rng.normal(size=(50, 3)), 1)])
    pool[::17, 1] = -0.0
    pool[1::17, 1] = 0.0
    for size in (1, 7, 40, 3, 120, 64, 200, 90):
        m(pool[rng.integers(0, len(pool), size)])
    m(pool)
    computed = np.concatenate(m.computed)
    assert len(np.unique(_bits(computed), axis=0)) == len(computed) == len(m) == len(np.unique(_bits(pool), axis=0))


def test_repeated_points_within_one_call_are_computed_once(memo, hash_kind) -> None:  # noqa: ANN001
    """A call whose points repeat computes each distinct point once, in the order of first occurrence."""
    m = memo()
    points = np.array([[3.0, 1.0], [-0.0, 2.0], [3.0, 1.0], [0.0, 2.0], [-0.0, 2.0], [3.0, 1.0]])
    m(points)
    assert [np.array_equal(_bits(c), _bits(points[[0, 1, 3]])) for c in m.computed] == [True]
    m(points[[5, 4, 3]])
    assert len(m.computed) == 1 and len(m) == 3


def test_first_of_each_groups_points_by_bits_when_hashes_collide() -> None:
    """``_first_of_each``: first occurrences ascending and the inverse, with the real hash, with
    a hash shared by distinct points, and for no points at all."""
    rng = np.random.default_rng(3)
    points = np.round(rng.normal(size=(300, 2)), 0)
    points[::5, 0] = -0.0
    points[1::5, 0] = 0.0
    bits = _bits(points)
    _, want_first = np.unique(bits, axis=0, return_index=True)
    for hashes in (io._point_hash(bits), _weak_hash(bits), np.zeros(len(bits), dtype=np.uint64)):  # noqa: SLF001
        first, inverse = io._first_of_each(bits, hashes)  # noqa: SLF001
        assert np.array_equal(first, np.sort(want_first))
        assert np.array_equal(bits[first][inverse], bits)
    first, inverse = io._first_of_each(bits[:0], io._point_hash(bits[:0]))  # noqa: SLF001
    assert first.size == inverse.size == 0


def test_the_hash_keeps_lattice_points_apart() -> None:
    """The band lattices the memo holds (lon × lat steps, and a third coordinate) get distinct
    hashes: collisions stay the rare case, not the lookup's usual path."""
    lon, lat = np.meshgrid(np.arange(0.0, 360.0, 5.0), np.arange(-90.0, 90.5, 2.5))
    points = np.stack([lon.ravel(), lat.ravel()], axis=1)
    for p in (points, np.concatenate([points, -points]), np.column_stack([points, np.sin(points[:, 1])])):
        assert len(np.unique(io._point_hash(_bits(p)))) == len(p)  # noqa: SLF001


def test_results_are_copies_that_never_alias_the_table(memo) -> None:  # noqa: ANN001
    """A caller may write into its result (PyIRI's ``verify_inclination`` clips its argument in
    place): the held values do not change."""
    m = memo()
    points = np.random.default_rng(4).normal(size=(30, 2))
    for call in (points[:20], points, points[5:25]):  # all new, mixed, all held
        values = m(call)
        values[:] = np.nan
    m(points)


def test_the_table_grows_by_appending_rows(memo) -> None:  # noqa: ANN001
    """Many adds of every size (the buffers grow several times): earlier points keep their values."""
    rng = np.random.default_rng(5)
    m = memo()
    pool = rng.normal(size=(3000, 2))
    start = 0
    for size in (1, 2, 5, 40, 3, 400, 1, 900, 1600):
        m(pool[start : start + size])
        start += size
        m(pool[rng.integers(0, start, 50)])
    assert len(m) == 2952
    m(pool)
    assert len(m) == 3000


def test_an_empty_call_and_a_wrong_width_are_handled(memo) -> None:  # noqa: ANN001
    """No points: an empty result; a later add of another row width is refused."""
    m = memo()
    assert io._per_point(m.context, np.empty((0, 2)), lambda new: 1 / 0).shape[0] == 0  # noqa: SLF001
    m(np.ones((3, 2)))
    with pytest.raises(ValueError):
        io._per_point(m.context, np.zeros((2, 2)), lambda new: np.zeros((new.size, WIDTH + 1)))  # noqa: SLF001


def test_two_threads_adding_at_once_each_get_their_values(memo, hash_kind) -> None:  # noqa: ANN001
    """Two threads that meet overlapping new points at the same moment (a barrier inside ``compute``,
    so both have computed before either adds) each get their own points' values; the table holds
    every point once, and lookups during the adds read consistent states."""
    rng = np.random.default_rng(6)
    pool = rng.normal(size=(600, 2))
    m = memo()
    barrier = threading.Barrier(2)
    errors: list[BaseException] = []

    def worker(seed: int) -> None:
        r = np.random.default_rng(seed)
        try:
            for round_ in range(12):
                points = pool[r.integers(0, 50 * (round_ + 1), 80)]

                def compute(new: np.ndarray, points=points) -> np.ndarray:
                    barrier.wait(timeout=10)
                    return _value_of(points[new])

                values = io._per_point(m.context, points, compute)  # noqa: SLF001
                assert np.array_equal(_bits(values), _bits(_value_of(points)))
        except BaseException as exc:  # noqa: BLE001 - reported by the main thread
            errors.append(exc)
            barrier.abort()

    first = np.random.default_rng(10)
    second = np.random.default_rng(11)
    # both threads must meet new points in every round (or one would wait at the barrier alone)
    rounds = [(first.integers(0, 50 * (k + 1), 80), second.integers(0, 50 * (k + 1), 80)) for k in range(12)]
    for k, pair in enumerate(rounds):
        before = np.concatenate([np.empty(0, dtype=int), *(x for p in rounds[:k] for x in p)])
        assert all(len(np.setdiff1d(picks, before)) for picks in pair), k
    threads = [threading.Thread(target=worker, args=(seed,)) for seed in (10, 11)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert not errors, errors
    seen = np.unique(np.concatenate([np.concatenate(p) for p in rounds]))
    assert len(m) == len(seen)


def test_the_memo_limit_empties_the_memo_and_values_stay_right(memo, monkeypatch) -> None:  # noqa: ANN001
    """Past POINT_MEMO_LIMIT points the memo is emptied before the next call, which then computes
    its points again (the same values)."""
    monkeypatch.setattr(io, "POINT_MEMO_LIMIT", 100)
    monkeypatch.setattr(io, "_POINT_MEMO", {})  # only this test's table counts
    monkeypatch.setattr(io, "_PREFETCHED", set())
    rng = np.random.default_rng(7)
    m = memo()
    points = rng.normal(size=(150, 2))
    m(points[:90])
    m(points[:90])
    assert len(m.computed) == 1
    m(points[90:])  # 150 points held: over the limit
    assert len(m) == 150
    m(points[:10])  # the memo was emptied first: computed again
    assert len(m) == 10 and len(m.computed) == 3


def test_the_lookup_kernel_is_compiled_in_ci() -> None:
    if os.environ.get("CI"):
        assert KERNEL is not None, "pyiri kernel without point_hash / point_rows"


def _random_bits(rng: np.random.Generator, n: int, c: int) -> np.ndarray:
    """Bits of every kind: random words, floats, zeros of both signs, NaN payloads, all ones."""
    bits = rng.integers(0, 2**64, size=(n, c), dtype=np.uint64, endpoint=False)
    kind = rng.integers(0, 6, size=(n, c))
    bits[kind == 1] = rng.normal(size=(n, c)).view(np.uint64)[kind == 1]
    bits[kind == 2] = 0
    bits[kind == 3] = np.uint64(1 << 63)
    bits[kind == 4] = np.uint64(0x7FF8000000000000) | rng.integers(1, 2**20, size=(n, c), dtype=np.uint64)[kind == 4]
    bits[kind == 5] = np.uint64(2**64 - 1)
    return bits


@needs_kernel
def test_the_compiled_hash_is_the_pure_one() -> None:
    rng = np.random.default_rng(20)
    for n, c in [(0, 2), (1, 1), (7, 2), (391, 2), (391, 3), (6264, 3), (50, 4), (9, 8)]:
        bits = _random_bits(rng, n, c)
        assert np.array_equal(KERNEL.point_hash(bits), io._point_hash_pure(bits)), (n, c)  # noqa: SLF001


@needs_kernel
@pytest.mark.parametrize("hash_name", ["splitmix", "weak", "constant"])
def test_the_compiled_lookup_is_the_pure_one(hash_name: str) -> None:
    """``point_rows`` against ``_PointTable._rows_pure`` on tables filled by several adds (spare
    rows in the buffers), for points held and not, with the table's hash and with colliding ones."""
    rng = np.random.default_rng(21)
    hash_of = {
        "splitmix": io._point_hash_pure,  # noqa: SLF001
        "weak": _weak_hash,
        "constant": lambda b: np.zeros(b.shape[0], dtype=np.uint64),
    }[hash_name]
    for c in (1, 2, 3):
        table = io._PointTable()  # noqa: SLF001
        pool = _random_bits(rng, 2000, c)
        pool = pool[np.sort(np.unique(pool, axis=0, return_index=True)[1])]
        start = 0
        for size in (0, 1, 9, 120, 300):
            query = pool[rng.integers(0, len(pool), 250)]
            hashes = hash_of(query)
            want = io._PointTable._rows_pure(table._state, query, hashes)  # noqa: SLF001
            assert np.array_equal(KERNEL.point_rows(*table._state[:3], table._state[4], query, hashes), want)  # noqa: SLF001
            assert ((want >= 0) == (np.isin(query.view(f"V{8 * c}"), pool[:start].view(f"V{8 * c}")).ravel())).all()
            add = pool[start : start + size]
            table.add(add, hash_of(add), rng.normal(size=(size, 2)))
            start += size

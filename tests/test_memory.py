"""edtsim.memory: the freed memory of a long run handed back once per simulated day; per-step series kept in a file."""

from __future__ import annotations

import numpy as np
import pytest

import edtsim.runner as runner
from edtsim.memory import SpilledColumns, trim_heap
from edtsim.scenario import find_scenario, load_scenario


def test_trim_heap_runs_anywhere() -> None:
    assert trim_heap() in (True, False)  # False where the C library has no malloc_trim


def test_a_run_trims_the_heap_once_per_simulated_day(monkeypatch) -> None:
    calls: list[int] = []
    monkeypatch.setattr(runner, "trim_heap", lambda: calls.append(1) or trim_heap())
    scenario = load_scenario(find_scenario("baseline"), overrides=["duration_days=2.1", "dt_s=600"])
    trimmed = runner.run_scenario(scenario, record=False).summary
    assert len(calls) == 2  # at the ends of days 1 and 2, not at the start nor at 2.1 days
    monkeypatch.setattr(runner, "trim_heap", lambda: False)
    untrimmed = runner.run_scenario(scenario, record=False).summary
    assert {k: v for k, v in trimmed.items() if k != "run"} == {k: v for k, v in untrimmed.items() if k != "run"}


def test_spilled_columns_give_back_every_value_in_order_with_one_block_in_memory() -> None:
    rng = np.random.default_rng(7)
    n = 2 * 64 + 17  # two whole blocks in the file, a partial one in memory
    t, p, ph = np.cumsum(rng.uniform(1.0, 2.0, n)), rng.normal(size=n), rng.integers(-3, 4, n).astype(np.int8)
    p[5], p[70] = -0.0, np.nextafter(0.0, 1.0)  # bits, not just values
    cols = SpilledColumns("ddb", block=64)
    assert [a.size for a in cols.arrays()] == [0, 0, 0] and len(cols) == 0
    for k in range(n):
        cols.append(float(t[k]), float(p[k]), int(ph[k]))
        assert len(cols._columns[0]) < 64  # noqa: SLF001 - at most a block held
    assert len(cols) == n and cols._file is not None  # noqa: SLF001
    got = cols.arrays()
    assert [a.dtype for a in got] == [np.float64, np.float64, np.int8]
    for a, b in zip(got, (t, p, ph)):
        assert a.tobytes() == b.tobytes()
    cols.append(1e9, 1.0, 1)
    assert len(cols) == n + 1 and cols.arrays()[0][-1] == 1e9 and cols.arrays()[0][:n].tobytes() == t.tobytes()


def test_spilled_columns_refuse_bad_layouts() -> None:
    with pytest.raises(ValueError, match="typecodes"):
        SpilledColumns("dx")
    with pytest.raises(ValueError, match="block"):
        SpilledColumns("d", block=0)
    with pytest.raises(ValueError):
        SpilledColumns("dd").append(1.0)  # one value per column


def test_a_summary_is_the_same_whether_its_series_went_to_the_file_or_not(monkeypatch) -> None:
    scenario = load_scenario(find_scenario("baseline"), overrides=["duration_days=0.3", "dt_s=10"])  # 2593 samples
    init, files = SpilledColumns.__init__, []

    def with_block(block):
        def patched(self, typecodes, block_=8192):
            init(self, typecodes, block)
            files.append(self)

        return patched

    monkeypatch.setattr(SpilledColumns, "__init__", with_block(100))
    spilled = runner.run_scenario(scenario, record=False).summary
    assert files[-1]._file is not None and len(files[-1]) == 2593  # noqa: SLF001 - 25 blocks went to the file
    monkeypatch.setattr(SpilledColumns, "__init__", with_block(10**9))
    held = runner.run_scenario(scenario, record=False).summary
    assert files[-1]._file is None  # noqa: SLF001
    for summary in (spilled, held):  # the clocks aside
        for clock in ("timings_s", "wall_time_s", "real_time_factor"):
            summary["run"].pop(clock)
    assert spilled == held

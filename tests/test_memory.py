"""edtsim.memory: the freed memory of a long run handed back once per simulated day."""

from __future__ import annotations

import edtsim.runner as runner
from edtsim.memory import trim_heap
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

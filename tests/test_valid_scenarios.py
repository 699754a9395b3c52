"""Every scenario drawn from the declared parameter ranges is refused by validation with a clear
message, or runs to its end with finite outputs — none fails mid-run (issue 15, item 2).

Hypothesis draws a few parameters of any components (from their declarations: choices,
booleans, integer and real ranges, edges included) on top of the defaults, a macro step and a
start date, for short runs (0.01 day, no recording).  Most draws keep the constant ionosphere
and the thesis atmosphere (milliseconds per run); about one in eight uses PyIRI or NRLMSIS
(a day grid, about a second), so that the whole test stays well under three minutes.

A run that reaches the models' altitude floor by drag is the re-entry event (``status =
reentered`` once the run lifecycle reports it as an event); it is accepted only when the
validation predicted it (:func:`edtsim.scenario.model.model_notes`).
"""

from __future__ import annotations

import math
from collections import Counter
from typing import Any

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from components.contract import Kind, Signal
from components.registry import component_classes
from edtsim.runner import run_scenario
from edtsim.runtypes import RunError
from edtsim.scenario import ScenarioError, scenario_from_dict
from edtsim.scenario.model import model_notes

CLASSES = component_classes()
#: parameters drawn (every declared one but the epoch, which follows ``start``)
PARAMETERS = [
    (comp, sig) for comp, cls in CLASSES.items() for sig in cls.parameters().values() if sig.name != "epoch_unix"
]
#: the environment's model choices are drawn separately (weighted toward the fast ones)
MODEL_CHOICES = {"ionosphere_model", "atmosphere_model"}
DRAWN = [(c, s) for c, s in PARAMETERS if s.name not in MODEL_CHOICES]
EXAMPLES = 220
#: the run lifecycle's status of a run ended by re-entry
REENTERED = "reentered"


def _value(sig: Signal) -> st.SearchStrategy[Any]:
    """A value inside the declared range of one parameter (edges and the default included)."""
    if sig.kind is Kind.STRING or sig.choices is not None:
        return st.sampled_from(list(sig.choices))
    if sig.kind is Kind.BOOLEAN:
        return st.booleans()
    lo = 0.0 if sig.min is None else float(sig.min)
    hi = float(sig.max) if sig.max is not None else max(10.0 * abs(float(sig.start)), lo + 1.0)
    if sig.kind is Kind.INTEGER:
        return st.integers(int(lo), min(int(hi), int(lo) + 2000))
    edges = st.sampled_from([lo, hi, float(sig.start)])
    linear = st.floats(lo, hi, allow_nan=False, allow_infinity=False)
    if lo > 0.0 and hi / lo > 100.0:  # wide positive ranges: uniform in the logarithm
        logs = st.floats(math.log(lo), math.log(hi)).map(lambda x: min(max(math.exp(x), lo), hi))
        return st.one_of(edges, linear, logs)
    return st.one_of(edges, linear)


@st.composite
def drawn_scenarios(draw) -> dict[str, Any]:
    raw: dict[str, Any] = {
        "name": "drawn",
        "duration_days": 0.01,
        "record": False,
        "dt_s": draw(st.sampled_from([0.5, 1, 5, 10, 30, 60, 300, 864])),
        "start": draw(st.sampled_from(["1980-04-15T00:00:00Z", "1905-06-01T06:00:00Z", "2029-12-31T18:00:00Z"])),
        "master": draw(st.sampled_from(["gauss-seidel", "jacobi"])),
        "environment": {
            "ionosphere_model": draw(st.sampled_from(["constant"] * 7 + ["pyiri"])),
            "atmosphere_model": draw(st.sampled_from(["thesis"] * 7 + ["msis"])),
        },
    }
    for comp, sig in draw(st.lists(st.sampled_from(DRAWN), min_size=1, max_size=10, unique=True)):
        raw.setdefault(comp, {})[sig.name] = draw(_value(sig))
    return raw


def _non_finite(value: Any, path: str = "") -> list[str]:
    """Paths of the non-finite numbers of a summary (None means 'does not apply')."""
    if isinstance(value, dict):
        return [p for k, v in value.items() for p in _non_finite(v, f"{path}.{k}" if path else str(k))]
    if isinstance(value, (list, tuple)):
        return [p for i, v in enumerate(value) for p in _non_finite(v, f"{path}[{i}]")]
    if isinstance(value, float) and not math.isfinite(value):
        return [path]
    return []


def test_drawn_scenarios_are_refused_or_run_to_the_end():
    outcomes: Counter[str] = Counter()

    @settings(
        max_examples=EXAMPLES,
        deadline=None,
        derandomize=True,
        database=None,
        suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
    )
    @given(drawn_scenarios())
    def check(raw: dict[str, Any]) -> None:
        try:
            scenario = scenario_from_dict(raw)
        except ScenarioError as exc:
            assert exc.problems, raw
            for p in exc.problems:  # every refusal names the field and says what is allowed
                assert p.field and p.allowed and len(p.allowed) > 10, (p, raw)
            outcomes["refused"] += 1
            return
        reentry_expected = any("re-entry" in note for note in model_notes(scenario))
        try:
            result = run_scenario(scenario, None, record=False)
        except RunError as exc:
            floor = "floor" in str(exc) or "re-entered" in str(exc)
            assert reentry_expected and floor, f"mid-run failure of a valid scenario: {exc}\n{raw}"
            outcomes["re-entry (reported as a failure until the run lifecycle makes it an event)"] += 1
            return
        status = result.status.status
        assert status == "completed" or (status == REENTERED and reentry_expected), (status, raw)
        assert not _non_finite(result.summary), (_non_finite(result.summary), raw)
        outcomes[status] += 1

    check()
    print(dict(outcomes))
    assert sum(outcomes.values()) >= 200, outcomes
    assert outcomes["refused"] >= 20 and outcomes["completed"] >= 50, outcomes

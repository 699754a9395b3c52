"""The one schema mechanism of the input files (edtsim/schema.py): pydantic models → FieldProblems."""

from __future__ import annotations

from typing import Any, ClassVar

from pydantic import field_validator

from components.contract import FieldProblem
from edtsim.scenario.schema import AnalysisFigures, scenario_schema
from edtsim.schema import FileModel, problem, validate
from edtsim.sweep.spec import SweepFile
from edtsim.target import TargetSection


class Inner(FileModel):
    unknown_key: ClassVar[str] = "unknown inner key"
    not_a_mapping: ClassVar[str] = "must be an inner mapping"

    size: Any = 1

    @field_validator("size")
    @classmethod
    def _size(cls, v: Any) -> int:
        if not isinstance(v, int) or v < 0:
            raise problem("must be an integer ≥ 0")
        return v


class Outer(FileModel):
    count: Any = 0
    inner: Inner | None = None
    items: list[Inner] | None = None

    @classmethod
    def cross_problems(cls, raw, prefix):
        if raw.get("count") == 3 and "inner" not in raw:
            return [FieldProblem(f"{prefix}.count" if prefix else "count", 3, "needs inner")]
        return []


def fields(problems):
    return sorted((p.field, p.allowed) for p in problems)


def test_every_problem_at_once_with_paths_of_nested_sections_and_list_items():
    raw = {"count": 3, "inner": {"size": -1, "sise": 2}, "items": [{"size": 1}, 5, {"bogus": 1}], 7: "x"}
    model, problems = validate(Outer, raw)
    assert model is None
    assert fields(problems) == [
        ("7", "unknown field"),
        ("inner.sise", "unknown inner key; did you mean 'size'?"),
        ("inner.size", "must be an integer ≥ 0"),
        ("items[1]", "must be an inner mapping"),
        ("items[2].bogus", "unknown inner key"),
    ]
    by_field = {p.field: p for p in problems}
    assert by_field["inner.size"].value == -1 and by_field["7"].value == "x" and by_field["items[1]"].value == 5


def test_a_valid_section_gives_the_converted_model_and_a_prefix_names_the_section():
    model, problems = validate(Outer, {"count": 1, "items": [{"size": 2}]})
    assert problems == [] and model.items[0].size == 2
    _, problems = validate(Outer, {"count": 3}, "study")
    assert fields(problems) == [("study.count", "needs inner")]
    _, problems = validate(Outer, [1, 2], "study")
    assert [(p.field, p.value, p.allowed) for p in problems] == [("study", [1, 2], "must be a mapping of field: value")]


def test_the_file_schemas_are_generated_from_the_declarations():
    model = scenario_schema(("orbit", "tether"))
    assert {"orbit", "tether", "dt_s", "analysis", "target"} <= set(model.model_fields)
    assert scenario_schema(("orbit", "tether")) is model  # generated once per component set
    from edtsim.sizing import ANALYSIS_PARAMETERS

    assert set(AnalysisFigures.model_fields) == set(ANALYSIS_PARAMETERS)
    assert set(TargetSection.model_fields) >= {"mean_thrust_N", "hold_semimajor_axis", "field", "value"}


def test_scenario_sweep_and_target_problems_keep_their_words():
    _, problems = validate(scenario_schema(("tether",)), {"name": "s", "tethr": {}, "dt_s": 0, "analysis": {"ips": 1}})
    assert fields(problems) == [
        ("analysis.ips", "unknown analysis figure; did you mean 'isp'?"),
        ("dt_s", "must be in [0.001, 3600] s"),
        ("tethr", "unknown field; did you mean 'tether'?"),
    ]
    _, problems = validate(
        SweepFile, {"name": "s", "base": "b", "figures": [{"name": "p", "x": "a", "y": "b", "kindd": "line"}]}
    )
    assert fields(problems) == [("figures[0].kindd", "unknown figure key; did you mean 'kind'?")]
    _, problems = validate(TargetSection, {"mean_thrust_N": 4, "bogus": 1}, "target")
    assert fields(problems) == [("target.bogus", "unknown target key; allowed: " + ", ".join(TargetSection.keys()))]

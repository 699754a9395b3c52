"""Scenarios: the validated, frozen :class:`Scenario` model, its YAML files and its generated reference.

``model`` (the dataclass and ``scenario_from_dict``, which validates every field at once),
``loader`` (YAML files, ``scenarios/`` lookup) and ``docs`` (``docs/scenarios.md``); unit
suffixes are in :mod:`edtsim.units`, the ``target:`` section in :mod:`edtsim.target`.
"""

from __future__ import annotations

from edtsim.runtypes import GAUSS_SEIDEL, JACOBI, MASTERS
from edtsim.scenario.docs import DESCRIBE_HEADER, describe_markdown, describe_page
from edtsim.scenario.loader import (
    BASELINE,
    find_scenario,
    library_scenarios,
    load_scenario,
    read_yaml,
    scenarios_dir,
)
from edtsim.scenario.model import (
    DERIVED_DEFAULTS,
    EPOCH_PARAMETER,
    DerivedDefault,
    Scenario,
    ScenarioError,
    epoch_of,
    format_start,
    parse_override,
    scenario_from_dict,
)
from edtsim.scenario.schema import (
    ANALYSIS_SECTION,
    DEFAULT_DT_S,
    DEFAULT_DURATION_S,
    DEFAULT_START,
    DT_MAX_S,
    DT_MIN_S,
    DURATION_MAX_S,
    START_MAX,
    START_MIN,
)
from edtsim.schema import NAME_PATTERN

__all__ = [
    "ANALYSIS_SECTION",
    "BASELINE",
    "DEFAULT_DT_S",
    "DEFAULT_DURATION_S",
    "DEFAULT_START",
    "DERIVED_DEFAULTS",
    "DESCRIBE_HEADER",
    "DT_MAX_S",
    "DT_MIN_S",
    "DURATION_MAX_S",
    "EPOCH_PARAMETER",
    "GAUSS_SEIDEL",
    "JACOBI",
    "MASTERS",
    "NAME_PATTERN",
    "START_MAX",
    "START_MIN",
    "DerivedDefault",
    "Scenario",
    "ScenarioError",
    "describe_markdown",
    "describe_page",
    "epoch_of",
    "find_scenario",
    "format_start",
    "library_scenarios",
    "load_scenario",
    "parse_override",
    "read_yaml",
    "scenario_from_dict",
    "scenarios_dir",
]

"""Scenario files: YAML reading (duplicate keys rejected), ``scenarios/`` lookup, load + validate."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import yaml

from components.contract import Component, FieldProblem
from edtsim.scenario.model import Scenario, ScenarioError, scenario_from_dict


class _UniqueKeyLoader(yaml.SafeLoader):
    """SafeLoader that rejects duplicate mapping keys (YAML silently keeps the last one)."""


def _construct_mapping(loader: _UniqueKeyLoader, node: yaml.MappingNode, deep: bool = False):
    seen = set()
    for key_node, _ in node.value:
        key = loader.construct_object(key_node, deep=deep)
        if key in seen:
            raise yaml.constructor.ConstructorError(None, None, f"duplicate key {key!r}", key_node.start_mark)
        seen.add(key)
    return yaml.SafeLoader.construct_mapping(loader, node, deep=deep)


_UniqueKeyLoader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG, _construct_mapping)


def read_yaml(path: str | Path) -> Any:
    """Parse a YAML file (duplicate keys rejected; empty → ``{}``); :class:`ScenarioError` naming the file."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as exc:
        raise ScenarioError([FieldProblem("file", str(path), f"cannot be read: {exc.strerror or exc}")]) from None
    try:
        raw = yaml.load(text, Loader=_UniqueKeyLoader)  # noqa: S506 (a SafeLoader subclass)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" (line {mark.line + 1}, column {mark.column + 1})" if mark else ""
        problem = getattr(exc, "problem", None) or str(exc)
        raise ScenarioError([FieldProblem("file", str(path), f"is not valid YAML{where}: {problem}")]) from None
    return {} if raw is None else raw


def load_scenario(
    path: str | Path,
    overrides: Sequence[str] = (),
    classes: Mapping[str, type[Component]] | None = None,
) -> Scenario:
    """Load and validate a scenario file; raise :class:`ScenarioError` listing every problem."""
    return scenario_from_dict(read_yaml(path), overrides=overrides, classes=classes, source=str(path))


def scenarios_dir() -> Path:
    """``scenarios/`` of the source tree (the package is installed editable from the repo)."""
    return Path(__file__).resolve().parents[2] / "scenarios"


BASELINE = "baseline"


def find_scenario(name_or_path: str | Path | None = None) -> Path:
    """A scenario file from a path, or a name in ``scenarios/`` or ``scenarios/examples/``.

    ``None`` means the thesis baseline, ``scenarios/baseline.yaml``.
    """
    if name_or_path is None:
        name_or_path = BASELINE
    path = Path(name_or_path)
    if path.is_file():
        return path
    root = scenarios_dir()
    stem = path.name if path.suffix in (".yaml", ".yml") else f"{path.name}.yaml"
    for candidate in (root / path, root / stem, root / "examples" / stem):
        if candidate.is_file():
            return candidate
    known = sorted(p.stem for p in [*root.glob("*.yaml"), *root.glob("examples/*.yaml")]) if root.is_dir() else []
    allowed = "no such file"
    allowed += f"; known scenario names: {', '.join(known)}" if known else f" (and no scenarios in {root})"
    raise ScenarioError([FieldProblem("scenario", str(name_or_path), allowed)])

"""Input files: one reader for every YAML file the CLI reads, the scenario library, load + validate.

:func:`read_yaml` reads a scenario, sweep, fixed-condition or SSP-export input file with
limits, so that no input can make it fail with anything but a :class:`ScenarioError` that
names the file and the problem:

* at most :data:`MAX_FILE_BYTES` bytes, decoded strictly as UTF-8 (a UTF-8 byte-order mark is
  accepted; UTF-16/32 and other encodings are refused with the byte offset);
* an empty file (or only comments) is refused;
* YAML parsed by :class:`~edtsim.scenario.yamltext.LimitedLoader` (PyYAML's safe loader): nesting at most
  :data:`MAX_DEPTH` levels, at most :data:`MAX_ALIASES` aliases and :data:`MAX_NODES` nodes
  once aliases are expanded (an "alias bomb" is refused while composing, in milliseconds);
  duplicate and non-scalar mapping keys refused; an impossible date (``1980-02-30``, hour 25)
  or an integer too long to convert is kept as the text written (the field's validator then
  reports it with the field's name).

:func:`find_scenario` resolves a scenario argument: a path (relative to the current folder,
like any command-line tool) or a name of the shipped library (``baseline``,
``thesis/contactor-1A-max``, ``short`` for ``examples/short``), from any folder.
"""

from __future__ import annotations

import sys
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

import yaml

from components.contract import Component, FieldProblem
from edtsim.scenario.model import Scenario, ScenarioError, scenario_from_dict
from edtsim.scenario.yamltext import MAX_FILE_BYTES, decode_utf8, parse_yaml_text
from edtsim.units import did_you_mean


def _file_problem(path: Path, allowed: str) -> ScenarioError:
    return ScenarioError([FieldProblem("file", str(path), allowed)])


def read_yaml(path: str | Path) -> Any:
    """Parse an input file with the limits of the module docstring; :class:`ScenarioError` naming the file."""
    path = Path(path)
    try:
        with path.open("rb") as f:
            data = f.read(MAX_FILE_BYTES + 1)
    except (OSError, ValueError) as exc:  # ValueError: a NUL byte in the path
        raise _file_problem(path, f"cannot be read: {getattr(exc, 'strerror', None) or exc}") from None
    if len(data) > MAX_FILE_BYTES:
        raise _file_problem(path, f"is larger than {MAX_FILE_BYTES} bytes (the limit of an input file)")
    text, why = decode_utf8(data)
    if why:
        raise _file_problem(path, why)
    if not text.strip():
        raise _file_problem(path, "is empty: give at least one field (e.g. name: my-run)")
    try:
        raw = parse_yaml_text(text)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" (line {mark.line + 1}, column {mark.column + 1})" if mark else ""
        problem = getattr(exc, "problem", None) or str(exc)
        raise _file_problem(path, f"is not valid YAML{where}: {problem}") from None
    if raw is None:
        raise _file_problem(path, "is empty (only comments): give at least one field (e.g. name: my-run)")
    return raw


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
#: library folders that hold no runnable scenarios (sweep and fixed-condition files)
_NOT_SCENARIOS = ("sweeps", "fixed")
#: library folder whose scenarios are also addressable by their bare name (``short``)
_SHORT_NAMES = "examples"


def library_scenarios(root: Path | None = None) -> dict[str, Path]:
    """The shipped scenarios by name: the path below ``scenarios/`` without ``.yaml``, sorted."""
    root = scenarios_dir() if root is None else root
    if not root.is_dir():
        return {}
    found = {}
    for path in sorted(root.rglob("*.yaml")):
        rel = path.relative_to(root)
        if any(part in _NOT_SCENARIOS for part in rel.parts[:-1]):
            continue
        found[rel.with_suffix("").as_posix()] = path
    return found


def _library_entry(name: str, library: Mapping[str, Path]) -> Path | None:
    name = name[: -len(".yaml")] if name.endswith(".yaml") else name
    return library.get(name) or library.get(f"{_SHORT_NAMES}/{name}")


def _stderr_note(text: str) -> None:
    print(f"edtsim: note: {text}", file=sys.stderr)


def find_scenario(name_or_path: str | Path | None = None, note: Callable[[str], None] = _stderr_note) -> Path:
    """A scenario file from a path (relative to the current folder) or a library name.

    ``None`` means the thesis baseline.  An existing file wins over a library entry of the
    same name (``note`` says so); a path that is not a file and no library name is a
    :class:`ScenarioError` with the closest library names.
    """
    if name_or_path is None:
        name_or_path = BASELINE
    text = str(name_or_path)
    path = Path(text).expanduser()
    library = library_scenarios()
    entry = _library_entry(text, library) if not path.is_absolute() else None
    try:
        is_file, exists = path.is_file(), path.exists()
    except (OSError, ValueError) as exc:  # a name too long for the file system, a NUL byte
        raise ScenarioError([FieldProblem("scenario", text, f"is not a usable path: {exc}")]) from None
    if is_file:
        if entry is not None and entry.resolve() != path.resolve():
            note(f"{text} is a file in {Path.cwd()}; it is used instead of the library scenario '{text}' ({entry})")
        return path
    if entry is not None:
        return entry
    if exists:
        raise ScenarioError([FieldProblem("scenario", text, "is not a file")])
    names = list(library)
    short = [n.split("/", 1)[1] for n in names if n.startswith(f"{_SHORT_NAMES}/")]
    stem = path.with_suffix("").as_posix() if path.suffix in (".yaml", ".yml") else path.as_posix()
    hint = did_you_mean(stem, [*names, *short]) or did_you_mean(path.stem, [*names, *short])
    allowed = f"no such file (relative to {Path.cwd()}) and no library scenario of that name{hint}"
    allowed += "; `edtsim scenarios` lists the library"
    raise ScenarioError([FieldProblem("scenario", text, allowed)])

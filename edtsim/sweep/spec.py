"""Sweep files: their validation into a :class:`Sweep`, and the points (:class:`Item`) to run.

Also the study library's files (``scenarios/thesis/``) as items.  See :mod:`edtsim.sweep` for
the file format.
"""

from __future__ import annotations

import datetime as _dt
import fnmatch
import itertools
import json
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from components.contract import EdtsimError, FieldProblem
from edtsim.fixed_condition import is_fixed_condition, load_fixed_condition
from edtsim.scenario import NAME_PATTERN, ScenarioError, find_scenario, load_scenario, read_yaml, scenarios_dir
from edtsim.units import did_you_mean

DYNAMIC = "dynamic"
FIXED = "fixed_condition"
OK = "ok"
FAILED = "failed"
LABEL_PREFIX = "label."
RESULTS_CSV = "results.csv"
RESULTS_PARQUET = "results.parquet"
CACHE_DIR = "cache"
RUNS_DIR = "runs"
_SWEEP_KEYS = ("name", "description", "base", "set", "parameters", "points", "figures", "columns", "record")
_FIGURE_KEYS = ("name", "x", "y", "series", "title", "xlabel", "ylabel", "logx", "logy", "kind")
_FIGURE_KINDS = ("line", "scatter")
#: table columns that describe the point rather than its result
META_COLUMNS = ("point", "status", "error", "cached", "scenario_digest", "wall_time_s")


class SweepError(EdtsimError, ValueError):
    """An invalid sweep file; :attr:`problems` lists every problem at once."""

    def __init__(self, problems: Sequence[FieldProblem], source: str | None = None):
        self.problems = list(problems)
        where = f" {source}" if source else ""
        lines = "\n".join(f"  - {p}" for p in self.problems)
        n = len(self.problems)
        super().__init__(f"invalid sweep{where} ({n} problem{'s' if n != 1 else ''}):\n{lines}")


def plain(value: Any) -> Any:
    """A table/JSON value for what YAML gave (datetimes → ISO 8601 UTC text)."""
    if isinstance(value, _dt.datetime):
        if value.tzinfo is None:
            value = value.replace(tzinfo=_dt.UTC)
        return value.astimezone(_dt.UTC).strftime("%Y-%m-%dT%H:%M:%SZ")
    if isinstance(value, _dt.date):
        return value.isoformat()
    if isinstance(value, (list, tuple)):
        return [plain(v) for v in value]
    if isinstance(value, Mapping):
        return {str(k): plain(v) for k, v in value.items()}
    return value


def override_text(key: str, value: Any) -> str:
    """``--set`` text for one point value (JSON is YAML flow: exact and unambiguous)."""
    return f"{key}={json.dumps(plain(value))}"


@dataclass(frozen=True)
class FigureSpec:
    """One requested plot of a sweep's table."""

    name: str
    x: str
    ys: tuple[str, ...]
    series: str | None = None
    title: str = ""
    xlabel: str = ""
    ylabel: str = ""
    logx: bool = False
    logy: bool = False
    kind: str = "line"


@dataclass
class Sweep:
    """A loaded sweep: the base, the common overrides, the points and the figures."""

    name: str
    description: str
    path: Path | None
    base: Path
    kind: str
    overrides: tuple[str, ...]  #: the sweep's ``set:``, as --set texts
    points: list[dict[str, Any]]
    figures: list[FigureSpec] = field(default_factory=list)
    columns: tuple[str, ...] = ()
    record: bool = False
    cli_overrides: tuple[str, ...] = ()  #: --set of the command line, applied last

    @property
    def keys(self) -> list[str]:
        """The point keys, in first-seen order (the table's parameter columns)."""
        seen: dict[str, None] = {}
        for p in self.points:
            for k in p:
                seen.setdefault(k, None)
        return list(seen)


def _base_path(base: Any, directory: Path) -> Path:
    candidate = (directory / str(base)).resolve()
    if candidate.is_file():
        return candidate
    return find_scenario(str(base))


def _check_key(path: str, key: Any, problems: list[FieldProblem]) -> bool:
    if not isinstance(key, str) or not key or key.count(".") > 1 or any(not part for part in key.split(".")):
        problems.append(
            FieldProblem(path, key, "must be a top-level field, component.parameter or label.<name> (dotted)")
        )
        return False
    return True


def _axis_values(name: str, values: Any, problems: list[FieldProblem]) -> list[dict[str, Any]]:
    path = f"parameters.{name}"
    if not isinstance(values, list) or not values:
        problems.append(FieldProblem(path, values, "must be a non-empty list of values (or of mappings: zipped axis)"))
        return []
    if all(isinstance(v, Mapping) for v in values):  # zipped axis
        out = []
        for i, entry in enumerate(values):
            ok = all(_check_key(f"{path}[{i}]", k, problems) for k in entry)
            if ok:
                out.append(dict(entry))
        return out
    if any(isinstance(v, Mapping) for v in values):
        problems.append(FieldProblem(path, values, "mix of values and mappings: use one or the other"))
        return []
    if not _check_key(path, name, problems):
        return []
    return [{name: v} for v in values]


def _parse_figures(raw: Any, problems: list[FieldProblem]) -> list[FigureSpec]:
    if raw is None:
        return []
    if not isinstance(raw, list):
        problems.append(FieldProblem("figures", raw, "must be a list of {name, x, y, series?}"))
        return []
    figures = []
    names: set[str] = set()
    for i, spec in enumerate(raw):
        path = f"figures[{i}]"
        if not isinstance(spec, Mapping):
            problems.append(FieldProblem(path, spec, "must be a mapping {name, x, y, series?}"))
            continue
        for key in spec:
            if key not in _FIGURE_KEYS:
                hint = did_you_mean(key, _FIGURE_KEYS)
                problems.append(FieldProblem(f"{path}.{key}", spec[key], "unknown figure key" + hint))
        name, x, y = spec.get("name"), spec.get("x"), spec.get("y")
        ys = [y] if isinstance(y, str) else y
        bad = False
        if not isinstance(name, str) or not name or "/" in name or name in names:
            problems.append(FieldProblem(f"{path}.name", name, "must be a unique file-name-safe text"))
            bad = True
        if not isinstance(x, str) or not x:
            problems.append(FieldProblem(f"{path}.x", x, "must be a table column name"))
            bad = True
        if not isinstance(ys, list) or not ys or not all(isinstance(v, str) and v for v in ys):
            problems.append(FieldProblem(f"{path}.y", y, "must be a column name or a list of them"))
            bad = True
        series = spec.get("series")
        if series is not None and not isinstance(series, str):
            problems.append(FieldProblem(f"{path}.series", series, "must be a column name"))
            bad = True
        kind = spec.get("kind", "line")
        if kind not in _FIGURE_KINDS:
            problems.append(FieldProblem(f"{path}.kind", kind, f"must be one of {list(_FIGURE_KINDS)}"))
            bad = True
        for flag in ("logx", "logy"):
            if not isinstance(spec.get(flag, False), bool):
                problems.append(FieldProblem(f"{path}.{flag}", spec[flag], "must be true or false"))
                bad = True
        if bad:
            continue
        names.add(name)
        figures.append(
            FigureSpec(
                name=name,
                x=x,
                ys=tuple(ys),
                series=series,
                title=str(spec.get("title", "")),
                xlabel=str(spec.get("xlabel", "")),
                ylabel=str(spec.get("ylabel", "")),
                logx=bool(spec.get("logx", False)),
                logy=bool(spec.get("logy", False)),
                kind=kind,
            )
        )
    return figures


def sweep_from_dict(
    raw: Mapping[str, Any], directory: str | Path = ".", overrides: Sequence[str] = (), source: str | None = None
) -> Sweep:
    """Validate a parsed sweep file; the base (with ``set`` and ``overrides``) is loaded once to check it."""

    problems: list[FieldProblem] = []
    if not isinstance(raw, Mapping):
        raise SweepError([FieldProblem("sweep", raw, "must be a mapping of field: value")], source)
    for key in raw:
        if key not in _SWEEP_KEYS:
            problems.append(FieldProblem(str(key), raw[key], "unknown sweep field" + did_you_mean(key, _SWEEP_KEYS)))
    default_name = Path(source).stem if source else "sweep"
    name = raw.get("name", default_name)
    if not isinstance(name, str) or not NAME_PATTERN.match(name):
        problems.append(FieldProblem("name", name, "must be 1–64 characters of letters, digits, '_', '-', '.'"))
    description = raw.get("description") or ""
    record = raw.get("record", False)
    if not isinstance(record, bool):
        problems.append(FieldProblem("record", record, "must be true or false"))

    base_path: Path | None = None
    kind = DYNAMIC
    if "base" not in raw:
        problems.append(FieldProblem("base", None, "required: the base scenario (path relative to the sweep file)"))
    else:
        try:
            base_path = _base_path(raw["base"], Path(directory))
        except ScenarioError as exc:
            problems.append(FieldProblem("base", raw["base"], "; ".join(p.allowed for p in exc.problems)))
        else:
            try:
                kind = FIXED if is_fixed_condition(read_yaml(base_path)) else DYNAMIC
            except ScenarioError as exc:
                problems.extend(exc.problems)
                base_path = None

    common: list[str] = []
    set_section = raw.get("set") or {}
    if not isinstance(set_section, Mapping):
        problems.append(FieldProblem("set", set_section, "must be a mapping of dotted key: value"))
    else:
        for key, value in set_section.items():
            if _check_key(f"set.{key}", key, problems):
                common.append(override_text(str(key), value))

    axes: list[list[dict[str, Any]]] = []
    params = raw.get("parameters") or {}
    if not isinstance(params, Mapping):
        problems.append(FieldProblem("parameters", params, "must be a mapping of key: [values]"))
    else:
        for axis_name, values in params.items():
            axes.append(_axis_values(str(axis_name), values, problems))
    explicit = raw.get("points")
    if explicit is not None:
        if not isinstance(explicit, list) or not explicit or not all(isinstance(p, Mapping) for p in explicit):
            problems.append(FieldProblem("points", explicit, "must be a non-empty list of mappings {key: value}"))
        else:
            entries = []
            for i, p in enumerate(explicit):
                if all(_check_key(f"points[{i}]", k, problems) for k in p):
                    entries.append(dict(p))
            axes.append(entries)
    points: list[dict[str, Any]] = []
    for combo in itertools.product(*axes) if axes else [()]:
        merged: dict[str, Any] = {}
        for part in combo:
            merged.update(part)
        points.append(merged)

    figures = _parse_figures(raw.get("figures"), problems)
    columns = raw.get("columns") or []
    if not isinstance(columns, list) or not all(isinstance(c, str) for c in columns):
        problems.append(FieldProblem("columns", columns, "must be a list of column names"))
        columns = []
    if problems:
        raise SweepError(problems, source)

    sweep = Sweep(
        name=name,
        description=str(description),
        path=Path(source) if source else None,
        base=base_path,
        kind=kind,
        overrides=tuple(common),
        points=points,
        figures=figures,
        columns=tuple(columns),
        record=record,
        cli_overrides=tuple(overrides),
    )
    _load_point_scenario(sweep, {})  # the base itself (with set/overrides) must be valid: ScenarioError
    return sweep


def load_sweep(path: str | Path, overrides: Sequence[str] = ()) -> Sweep:
    """Load and validate a sweep file (see the module docstring)."""
    path = Path(path)
    return sweep_from_dict(read_yaml(path), directory=path.parent, overrides=overrides, source=str(path))


def _load_point_scenario(sweep: Sweep, point: Mapping[str, Any]):

    applied = [override_text(k, v) for k, v in point.items() if not k.startswith(LABEL_PREFIX)]
    # order: the sweep's set, then the point's values, then the command line (last wins)
    ov = [*sweep.overrides, *applied, *sweep.cli_overrides, f"record={json.dumps(sweep.record)}"]
    loader = load_fixed_condition if sweep.kind == FIXED else load_scenario
    return loader(sweep.base, overrides=ov)


@dataclass
class Item:
    """One point to run: its table columns and its validated scenario (or the load error)."""

    columns: dict[str, Any]
    kind: str
    scenario: Any = None
    error: str | None = None
    run_dir: str | None = None

    @property
    def digest(self) -> str | None:
        return self.scenario.digest() if self.scenario is not None else None


def sweep_items(sweep: Sweep, out_dir: str | Path | None = None) -> list[Item]:
    """The sweep's points as :class:`Item` (an invalid point carries its error instead of a scenario)."""
    items = []
    for point in sweep.points:
        cols = {k: plain(v) for k, v in point.items()}
        try:
            sc = _load_point_scenario(sweep, point)
        except ScenarioError as exc:
            items.append(Item(cols, sweep.kind, None, one_line(exc)))
            continue
        run_dir = None
        if sweep.record and out_dir is not None and sweep.kind == DYNAMIC:
            run_dir = str(Path(out_dir) / RUNS_DIR / f"{sc.name}-{sc.digest()[:12]}")
        items.append(Item(cols, sweep.kind, sc, None, run_dir))
    return items


def one_line(exc: BaseException) -> str:
    text = str(exc).strip()
    return " | ".join(line.strip() for line in text.splitlines() if line.strip())


def library_dir() -> Path:
    return scenarios_dir() / "thesis"


def library_files(directory: str | Path | None = None, only: Sequence[str] = ()) -> list[Path]:
    """The scenario files of the library (``scenarios/thesis/*.yaml``), optionally filtered by globs."""
    root = Path(directory) if directory is not None else library_dir()
    files = sorted(root.glob("*.yaml"))
    if only:
        files = [f for f in files if any(fnmatch.fnmatch(f.stem, pat) for pat in only)]
    return files


def sweep_files(directory: str | Path | None = None) -> list[Path]:
    """The shipped sweeps, ``scenarios/thesis/sweeps/*.yaml``."""
    root = Path(directory) if directory is not None else library_dir() / "sweeps"
    return sorted(root.glob("*.yaml"))


def library_items(files: Sequence[Path], overrides: Sequence[str] = (), record: bool = False) -> list[Item]:
    """One item per library scenario (columns ``scenario``, ``description``)."""
    items = []
    for path in files:
        cols: dict[str, Any] = {"scenario": path.stem}
        try:
            sc = load_scenario(path, overrides=[*overrides, f"record={json.dumps(record)}"])
        except ScenarioError as exc:
            items.append(Item({**cols, "description": ""}, DYNAMIC, None, one_line(exc)))
            continue
        items.append(Item({**cols, "description": sc.description}, DYNAMIC, sc))
    return items

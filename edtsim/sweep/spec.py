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
from typing import Any, ClassVar

from pydantic import field_validator

from components.contract import EdtsimError, FieldProblem
from components.registry import component_classes
from edtsim.analysis import SummaryAccumulator
from edtsim.fixed_condition import CLASSES as FIXED_CLASSES
from edtsim.fixed_condition import evaluate, is_fixed_condition, load_fixed_condition
from edtsim.runner import build_summary
from edtsim.runtypes import RunStatus
from edtsim.scenario import ScenarioError, find_scenario, load_scenario, read_yaml, scenarios_dir
from edtsim.scenario.model import override_key_problem
from edtsim.schema import FileModel, check_flag, check_name, problem, validate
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
_FIGURE_KINDS = ("line", "scatter")
#: table columns that describe the point rather than its result
META_COLUMNS = ("point", "status", "error", "cached", "scenario_digest", "wall_time_s")
#: most points of a sweep unless ``--max-points`` says otherwise
DEFAULT_MAX_POINTS = 10_000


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


def flatten(summary: Mapping[str, Any], prefix: str = "") -> dict[str, Any]:
    """Nested summary → ``{"a.b": value}``; lists become JSON text; the scenario echo is dropped."""
    out: dict[str, Any] = {}
    for key, value in summary.items():
        if not prefix and key == "scenario":
            continue
        name = f"{prefix}{key}"
        if isinstance(value, Mapping):
            out.update(flatten(value, f"{name}."))
        elif isinstance(value, (list, tuple)):
            out[name] = json.dumps(plain(value))
        else:
            out[name] = value
    return out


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
    """The base: a path relative to the sweep file, else a path or library name (:func:`find_scenario`)."""
    try:
        candidate = (directory / str(base)).resolve()
        if candidate.is_file():
            return candidate
    except (OSError, ValueError):
        pass  # not a usable path here: find_scenario says why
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


class FigureEntry(FileModel):
    """One entry of ``figures:`` (a :class:`FigureSpec` once valid)."""

    model_config = {**FileModel.model_config, "validate_default": True}
    unknown_key: ClassVar[str] = "unknown figure key"
    not_a_mapping: ClassVar[str] = "must be a mapping {name, x, y, series?}"

    name: Any = None
    x: Any = None
    y: Any = None
    series: Any = None
    title: Any = ""
    xlabel: Any = ""
    ylabel: Any = ""
    logx: Any = False
    logy: Any = False
    kind: Any = "line"

    @field_validator("name", mode="before")
    @classmethod
    def _name(cls, name: Any) -> str:
        if not isinstance(name, str) or not name or "/" in name:
            raise problem("must be a unique file-name-safe text")
        return name

    @field_validator("x", mode="before")
    @classmethod
    def _x(cls, x: Any) -> str:
        if not isinstance(x, str) or not x:
            raise problem("must be a table column name")
        return x

    @field_validator("y", mode="before")
    @classmethod
    def _y(cls, y: Any) -> tuple[str, ...]:
        ys = [y] if isinstance(y, str) else y
        if not isinstance(ys, list) or not ys or not all(isinstance(v, str) and v for v in ys):
            raise problem("must be a column name or a list of them")
        return tuple(ys)

    @field_validator("series")
    @classmethod
    def _series(cls, series: Any) -> str | None:
        if series is not None and not isinstance(series, str):
            raise problem("must be a column name")
        return series

    @field_validator("kind")
    @classmethod
    def _kind(cls, kind: Any) -> str:
        if kind not in _FIGURE_KINDS:
            raise problem(f"must be one of {list(_FIGURE_KINDS)}")
        return kind

    _flags = field_validator("logx", "logy")(check_flag)

    @field_validator("title", "xlabel", "ylabel")
    @classmethod
    def _text(cls, text: Any) -> str:
        return str(text)

    def spec(self) -> FigureSpec:
        return FigureSpec(
            name=self.name,
            x=self.x,
            ys=self.y,
            series=self.series,
            title=self.title,
            xlabel=self.xlabel,
            ylabel=self.ylabel,
            logx=self.logx,
            logy=self.logy,
            kind=self.kind,
        )


class SweepFile(FileModel):
    """A sweep file's schema; the base is resolved and the points expanded by :func:`sweep_from_dict`."""

    model_config = {**FileModel.model_config, "validate_default": True}
    unknown_key: ClassVar[str] = "unknown sweep field"

    name: Any = None
    description: Any = None
    base: Any = None
    set: Any = None
    parameters: Any = None
    points: Any = None
    figures: list[FigureEntry] | None = None
    columns: Any = None
    record: Any = False

    _name = field_validator("name")(check_name)

    @field_validator("description")
    @classmethod
    def _description(cls, text: Any) -> str:
        return str(text or "")

    _record = field_validator("record")(check_flag)

    @field_validator("figures", mode="before")
    @classmethod
    def _figures(cls, figures: Any) -> Any:
        if figures is not None and not isinstance(figures, list):
            raise problem("must be a list of {name, x, y, series?}")
        return figures

    @field_validator("columns")
    @classmethod
    def _columns(cls, columns: Any) -> tuple[str, ...]:
        columns = columns or []
        if not isinstance(columns, list) or not all(isinstance(c, str) for c in columns):
            raise problem("must be a list of column names")
        return tuple(columns)

    @classmethod
    def cross_problems(cls, raw: Mapping[str, Any], prefix: str) -> list[FieldProblem]:
        problems: list[FieldProblem] = []
        if "base" not in raw:
            problems.append(FieldProblem("base", None, "required: the base scenario (path relative to the sweep file)"))
        set_section = raw.get("set") or {}
        if not isinstance(set_section, Mapping):
            problems.append(FieldProblem("set", set_section, "must be a mapping of dotted key: value"))
        else:
            for key in set_section:
                _check_key(f"set.{key}", key, problems)
        params = raw.get("parameters") or {}
        if not isinstance(params, Mapping):
            problems.append(FieldProblem("parameters", params, "must be a mapping of key: [values]"))
        else:
            for axis_name, values in params.items():
                _axis_values(str(axis_name), values, problems)
        explicit = raw.get("points")
        if explicit is not None:
            if not isinstance(explicit, list) or not explicit or not all(isinstance(p, Mapping) for p in explicit):
                problems.append(FieldProblem("points", explicit, "must be a non-empty list of mappings {key: value}"))
            else:
                for i, p in enumerate(explicit):
                    all(_check_key(f"points[{i}]", k, problems) for k in p)
        figures = raw.get("figures")
        names: set[str] = set()
        for i, entry in enumerate(figures if isinstance(figures, list) else []):
            if isinstance(entry, Mapping):  # unknown keys (reported already) do not make the name invalid
                entry = {k: v for k, v in entry.items() if k in FigureEntry.keys()}
            fig, _ = validate(FigureEntry, entry)
            if fig is None:
                continue
            if fig.name in names:
                problems.append(FieldProblem(f"figures[{i}].name", fig.name, "must be a unique file-name-safe text"))
            names.add(fig.name)
        return problems


def sweep_from_dict(
    raw: Mapping[str, Any],
    directory: str | Path = ".",
    overrides: Sequence[str] = (),
    source: str | None = None,
    max_points: int = DEFAULT_MAX_POINTS,
) -> Sweep:
    """Validate a parsed sweep file before any point runs: the schema, every key against the base
    scenario's fields, the number of points against ``max_points`` (counted, not built), the base
    (with ``set`` and ``overrides``) loaded once, every figure column against the table's columns."""

    if not isinstance(raw, Mapping):
        raise SweepError([FieldProblem("sweep", raw, "must be a mapping of field: value")], source)
    default_name = Path(source).stem if source else "sweep"
    top, problems = validate(SweepFile, {"name": default_name, **raw})

    base_path: Path | None = None
    kind = DYNAMIC
    if "base" in raw:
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

    if problems:
        raise SweepError(problems, source)
    problems = _key_problems(raw, FIXED_CLASSES if kind == FIXED else None)
    count = point_count(raw)
    if count > max_points:
        sizes = [str(len(v)) for v in (raw.get("parameters") or {}).values()]
        sizes += [str(len(raw["points"]))] if raw.get("points") is not None else []
        allowed = f"the sweep has {count} points ({' × '.join(sizes)}), more than the limit of {max_points}"
        problems.append(FieldProblem("parameters", f"{count} points", allowed + ": split it, or raise --max-points"))
    if problems:  # the points are not built, the base is not loaded with unknown keys
        raise SweepError(problems, source)

    common = [override_text(str(key), value) for key, value in (raw.get("set") or {}).items()]
    axes = [_axis_values(str(axis), values, []) for axis, values in (raw.get("parameters") or {}).items()]
    if raw.get("points") is not None:
        axes.append([dict(p) for p in raw["points"]])
    points: list[dict[str, Any]] = []
    for combo in itertools.product(*axes) if axes else [()]:
        merged: dict[str, Any] = {}
        for part in combo:
            merged.update(part)
        points.append(merged)
    sweep = Sweep(
        name=top.name,
        description=top.description,
        path=Path(source) if source else None,
        base=base_path,
        kind=kind,
        overrides=tuple(common),
        points=points,
        figures=[f.spec() for f in top.figures or ()],
        columns=top.columns,
        record=top.record,
        cli_overrides=tuple(overrides),
    )
    base = _load_point_scenario(sweep, {})  # the base itself (with set/overrides) must be valid: ScenarioError
    problems = _column_problems(sweep, base)
    if problems:
        raise SweepError(problems, source)
    return sweep


def point_count(raw: Mapping[str, Any]) -> int:
    """The number of points of a (schema-valid) sweep mapping, computed without building them."""
    count = 1
    for values in (raw.get("parameters") or {}).values():
        count *= len(values)
    if raw.get("points") is not None:
        count *= len(raw["points"])
    return count


def _key_problems(raw: Mapping[str, Any], classes) -> list[FieldProblem]:  # noqa: ANN001
    """Every ``set``, axis and point key must name a field of the base scenario (did you mean …)."""
    keys: list[tuple[str, str]] = [(f"set.{k}", k) for k in raw.get("set") or {}]
    for axis, values in (raw.get("parameters") or {}).items():
        if all(isinstance(v, Mapping) for v in values):
            keys += [(f"parameters.{axis}[{i}]", k) for i, v in enumerate(values) for k in v]
        else:
            keys.append((f"parameters.{axis}", str(axis)))
    keys += [(f"points[{i}]", k) for i, p in enumerate(raw.get("points") or []) for k in p]
    problems, seen = [], set()
    for where, key in keys:
        if key.startswith(LABEL_PREFIX) or (where, key) in seen:
            continue
        seen.add((where, key))
        why = override_key_problem(key, classes)
        if why:
            problems.append(FieldProblem(where, key, why))
    return problems


def summary_columns(scenario: Any, kind: str = DYNAMIC) -> list[str]:
    """The table columns a point of ``scenario`` gives (its summary flattened), without running it.

    Dynamic: the summary document of a run with no step yet (every field is present, None when
    it does not apply); fixed condition: the result of :func:`evaluate` at the base (one
    operating point, milliseconds).
    """
    if kind == FIXED:
        return list(flatten(evaluate(scenario)))
    classes = component_classes()
    signals = [f"{c}.{s}" for c, cls in classes.items() for s in cls.output_signals()]
    analysis = SummaryAccumulator(scenario.analysis_params(), scenario.dt_s, signals=signals).summary()
    status = RunStatus("completed", 0, 0, 0.0)
    return list(
        flatten(
            build_summary(scenario, analysis, status, transport="inprocess", master=scenario.master, recorded=False)
        )
    )


def _column_problems(sweep: Sweep, base: Any) -> list[FieldProblem]:
    """Every figure column and ``columns:`` entry must be a column of the table (did you mean …)."""
    wanted = [(f"figures[{i}].x", f.x) for i, f in enumerate(sweep.figures)]
    wanted += [(f"figures[{i}].y", y) for i, f in enumerate(sweep.figures) for y in f.ys]
    wanted += [(f"figures[{i}].series", f.series) for i, f in enumerate(sweep.figures) if f.series]
    wanted += [(f"columns[{i}]", c) for i, c in enumerate(sweep.columns)]
    if not wanted:
        return []
    try:
        known = [*META_COLUMNS, *sweep.keys, *summary_columns(base, sweep.kind)]
    except EdtsimError:
        return []  # the base point itself fails: reported when it runs
    targeted = bool(base.target) or any(k.startswith("target.") for k in (*sweep.keys, *_set_keys(sweep)))
    return [
        FieldProblem(
            where, column, "not a column of the table (point keys, summary fields)" + did_you_mean(column, known)
        )
        for where, column in wanted
        if column not in known and not (targeted and column.startswith("design_point."))
    ]


def _set_keys(sweep: Sweep) -> list[str]:
    return [text.partition("=")[0] for text in sweep.overrides]


def load_sweep(path: str | Path, overrides: Sequence[str] = (), max_points: int = DEFAULT_MAX_POINTS) -> Sweep:
    """Load and validate a sweep file (see :func:`sweep_from_dict`)."""
    path = Path(path)
    raw = read_yaml(path)
    return sweep_from_dict(raw, directory=path.parent, overrides=overrides, source=str(path), max_points=max_points)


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

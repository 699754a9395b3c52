"""Parameter sweeps and the study library on Dask (``edtsim sweep``, ``edtsim studies``).

A **sweep file** varies parameters over a base scenario (dynamic) or a base fixed-condition
file (:mod:`edtsim.fixed_condition`, no orbit)::

    # Fig. 23: tether diameter
    name: fig23-tether-diameter
    description: Contactor generator at maximum power against the tether diameter.
    base: ../contactor-1A-max.yaml     # relative to this file, or a scenario name
    set:                               # applied to every point (dotted keys, like --set)
      duration_days: 1
    parameters:                        # axes of a cartesian product (the last varies fastest)
      tether.diameter_mm: [1, 1.5, 2, 3, 4, 5]
      controller.ion_current: [1, 2]
      hollow:                          # a zipped axis: each entry sets several keys together
        - {tether.diameter_mm: 3, tether.hollow_inner_diameter_mm: 2.236, label.d_ratio: 1.5}
    points:                            # and/or an explicit list (product with the axes if both)
      - {tether.length_km: 15, tether.bare_length_km: 2}
    figures:                           # one PNG per entry
      - name: power
        x: tether.diameter_mm          # any table column: a point key or a summary field
        y: [power.mean_load_W, specific_power_W_per_kg]   # one subplot per y
        series: controller.ion_current # optional: one line per value
        title: "Fig. 23"
        logx: false
    columns: [mass.total_kg]           # extra columns printed (default: keys, status, figure ys)
    record: false                      # true: run.mcap etc. per point under OUT/runs/

Point keys are top-level scenario fields (``start``, ``duration_days``), ``component.parameter``
with the scenario's unit suffixes, or ``label.<name>`` (a table column only, not applied).
A point with a ``target:`` (design point) is solved on its worker.

**Execution** (:func:`run_items`): every point not in the cache is submitted to Dask
``dask.distributed`` — a ``LocalCluster`` (worker processes, one thread each, bound to
127.0.0.1, no dashboard) with ``--workers N`` workers by default, or the existing cluster at
``--scheduler ADDRESS`` (its workers need edtsim installed) — and collected with
``as_completed`` under a tqdm progress bar.  ``serial=True`` runs them in this process.

**Cache**: every successful point is stored as ``OUT/cache/<scenario digest>.json``
(:meth:`edtsim.scenario.Scenario.digest`: SHA-256 of the canonical scenario, every parameter in
SI).  A re-run of the same sweep skips those points (column ``cached`` true); failed points
are not cached and run again; ``force=True`` ignores the cache.

**Failures**: a point whose scenario is invalid, whose run fails (a component raises) or
whose design point cannot be solved is recorded with ``status = failed`` and its ``error``;
the other points go on.

**Table**: ``OUT/results.csv`` and ``OUT/results.parquet``, one row per point: ``point``, the
point keys as written, ``status``, ``error``, ``cached``, ``scenario_digest``,
``wall_time_s`` and every summary field flattened with dots (``power.mean_load_W``; the
scenario echo is left out, lists are JSON text).  Fixed-condition points give the fields of
:func:`edtsim.fixed_condition.evaluate` (``operating_point.load_power`` …).

**Studies** (:func:`run_studies`): every scenario of ``scenarios/thesis/`` as one point each,
into ``OUT/studies.csv``, ``studies.parquet`` and ``studies.md`` (the headline figures).
"""

from __future__ import annotations

import datetime as _dt
import itertools
import json
import math
import os
import sys
import time
import traceback
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from components.contract import EdtsimError, FieldProblem
from edtsim import design_point as dpm
from edtsim.fixed_condition import evaluate, is_fixed_condition, load_fixed_condition
from edtsim.runner import jsonable, run_scenario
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


# --------------------------------------------------------------------------------------
# Values and override text
# --------------------------------------------------------------------------------------


def _plain(value: Any) -> Any:
    """A table/JSON value for what YAML gave (datetimes → ISO 8601 UTC text)."""
    if isinstance(value, _dt.datetime):
        if value.tzinfo is None:
            value = value.replace(tzinfo=_dt.UTC)
        return value.astimezone(_dt.UTC).strftime("%Y-%m-%dT%H:%M:%SZ")
    if isinstance(value, _dt.date):
        return value.isoformat()
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    if isinstance(value, Mapping):
        return {str(k): _plain(v) for k, v in value.items()}
    return value


def override_text(key: str, value: Any) -> str:
    """``--set`` text for one point value (JSON is YAML flow: exact and unambiguous)."""
    return f"{key}={json.dumps(_plain(value))}"


# --------------------------------------------------------------------------------------
# Sweep files
# --------------------------------------------------------------------------------------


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


# --------------------------------------------------------------------------------------
# Items: what runs
# --------------------------------------------------------------------------------------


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
        cols = {k: _plain(v) for k, v in point.items()}
        try:
            sc = _load_point_scenario(sweep, point)
        except ScenarioError as exc:
            items.append(Item(cols, sweep.kind, None, _one_line(exc)))
            continue
        run_dir = None
        if sweep.record and out_dir is not None and sweep.kind == DYNAMIC:
            run_dir = str(Path(out_dir) / RUNS_DIR / f"{sc.name}-{sc.digest()[:12]}")
        items.append(Item(cols, sweep.kind, sc, None, run_dir))
    return items


def _one_line(exc: BaseException) -> str:
    text = str(exc).strip()
    return " | ".join(line.strip() for line in text.splitlines() if line.strip())


# --------------------------------------------------------------------------------------
# Running one point (on a worker)
# --------------------------------------------------------------------------------------


def execute(kind: str, scenario: Any, run_dir: str | None = None) -> dict[str, Any]:
    """Run one point; never raises for a failing point (the result carries the error).

    Dynamic: :func:`edtsim.runner.run_scenario` (or the design-point solver when the scenario
    has a target); fixed condition: :func:`edtsim.fixed_condition.evaluate`.
    """
    t0 = time.perf_counter()
    try:
        summary = _execute(kind, scenario, run_dir)
        status, error, tb = OK, None, None
    except KeyboardInterrupt:
        raise
    except Exception as exc:  # noqa: BLE001 — a failing point is recorded, the sweep goes on
        summary, status = None, FAILED
        error = f"{type(exc).__name__}: {_one_line(exc)}"
        tb = traceback.format_exc()
    return {
        "status": status,
        "summary": summary,
        "error": error,
        "traceback": tb,
        "wall_time_s": time.perf_counter() - t0,
    }


def _execute(kind: str, scenario: Any, run_dir: str | None) -> dict[str, Any]:
    if kind == FIXED:
        if dpm.has_target(scenario):
            dp = dpm.solve(scenario, evaluate)
            summary = dict(dp.summary)
            summary["design_point"] = dp.record()
        else:
            summary = evaluate(scenario)
        summary["scenario_digest"] = scenario.digest()
        return summary

    if dpm.has_target(scenario) and run_dir is None:  # the solving run's summary: no extra final run
        dp = dpm.solve_scenario(scenario)
        summary = dict(dp.summary)
        summary["design_point"] = dp.record()
        return summary
    if dpm.has_target(scenario):
        result = dpm.run_design_point(scenario, run_dir, log=None)
    else:
        result = run_scenario(scenario, run_dir)
    if result.interrupted:
        raise KeyboardInterrupt
    return dict(result.summary)


# --------------------------------------------------------------------------------------
# The table
# --------------------------------------------------------------------------------------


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
            out[name] = json.dumps(_plain(value))
        else:
            out[name] = value
    return out


def _row(index: int, item: Item, result: Mapping[str, Any], cached: bool) -> dict[str, Any]:
    row: dict[str, Any] = {"point": index}
    row.update(item.columns)
    row.update(
        {
            "status": result["status"],
            "error": result.get("error"),
            "cached": cached,
            "scenario_digest": item.digest,
            "wall_time_s": result.get("wall_time_s"),
        }
    )
    summary = result.get("summary") or {}
    for key, value in flatten(summary).items():
        if key in row and key not in ("scenario_digest",):
            key = f"summary.{key}"  # a summary field named like a point key
        row[key] = value
    return row


def _parquet_safe(df):
    """Object columns holding mixed Python types → text (Parquet needs one type per column)."""
    import pandas as pd

    out = df.copy()
    for col in out.columns:
        if out[col].dtype != object:
            continue
        kinds = {type(v) for v in out[col] if v is not None and not (isinstance(v, float) and math.isnan(v))}
        if len(kinds) > 1 and not kinds <= {int, float}:
            out[col] = out[col].map(lambda v: None if v is None or (isinstance(v, float) and math.isnan(v)) else str(v))
        elif kinds <= {int, float} and kinds:
            out[col] = pd.to_numeric(out[col])
    return out


def write_table(df, out_dir: str | Path, stem: str = "results") -> tuple[Path, Path]:
    """``OUT/<stem>.csv`` and ``OUT/<stem>.parquet``."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    csv_path = out / f"{stem}.csv"
    pq_path = out / f"{stem}.parquet"
    df.to_csv(csv_path, index=False)
    _parquet_safe(df).to_parquet(pq_path, index=False)
    return csv_path, pq_path


# --------------------------------------------------------------------------------------
# Execution on Dask
# --------------------------------------------------------------------------------------


@dataclass
class RunReport:
    """What :func:`run_items` did."""

    table: Any  #: pandas.DataFrame, one row per item
    ran: int  #: points actually run now
    cached: int  #: points taken from the cache
    failed: int
    out_dir: Path
    files: list[Path] = field(default_factory=list)


def _cache_path(out_dir: Path, digest: str) -> Path:
    return out_dir / CACHE_DIR / f"{digest}.json"


def _read_cache(path: Path) -> dict[str, Any] | None:
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    return data if isinstance(data, dict) and data.get("status") == OK else None


def _write_cache(path: Path, item: Item, result: Mapping[str, Any]) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    doc = {
        "status": result["status"],
        "digest": item.digest,
        "kind": item.kind,
        "columns": _plain(item.columns),
        "wall_time_s": result.get("wall_time_s"),
        "summary": jsonable(result.get("summary")),
        "scenario": item.scenario.canonical() if item.scenario is not None else None,
    }
    tmp = path.with_suffix(".tmp")
    tmp.write_text(json.dumps(_plain(doc), indent=1) + "\n", encoding="utf-8")
    os.replace(tmp, path)


def run_items(
    items: Sequence[Item],
    out_dir: str | Path,
    *,
    scheduler: str | None = None,
    workers: int | None = None,
    serial: bool = False,
    force: bool = False,
    progress: bool = True,
    executor: Callable[..., Mapping[str, Any]] = execute,
) -> RunReport:
    """Run the items not in the cache (Dask, or serially), write the cache; the table in input order."""
    import pandas as pd

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    results: dict[int, tuple[dict[str, Any], bool]] = {}
    todo: dict[str, list[int]] = {}  # digest → item indices (identical points run once)
    for i, item in enumerate(items):
        if item.scenario is None:
            results[i] = ({"status": FAILED, "summary": None, "error": item.error, "wall_time_s": 0.0}, False)
            continue
        hit = None if force else _read_cache(_cache_path(out, item.digest))
        if hit is not None:
            results[i] = (hit, True)
        else:
            todo.setdefault(item.digest, []).append(i)

    def done(digest: str, result: Mapping[str, Any]) -> None:
        first = items[todo[digest][0]]
        if result["status"] == OK:
            _write_cache(_cache_path(out, digest), first, result)
        elif progress and result.get("traceback") and os.environ.get("EDTSIM_DEBUG"):
            print(result["traceback"], file=sys.stderr)
        for i in todo[digest]:
            results[i] = (dict(result), False)

    if todo:
        if serial:
            _run_serial(items, todo, done, progress, executor)
        else:
            _run_dask(items, todo, done, progress, executor, scheduler=scheduler, workers=workers)

    rows = [_row(i, items[i], *results[i]) for i in range(len(items))]
    table = pd.DataFrame(rows)
    n_failed = sum(1 for r, _ in results.values() if r["status"] != OK)
    n_cached = sum(1 for _, c in results.values() if c)
    return RunReport(table, sum(len(v) for v in todo.values()), n_cached, n_failed, out)


def _bar(total: int, progress: bool, desc: str):
    from tqdm import tqdm

    return tqdm(total=total, unit="point", desc=desc, file=sys.stderr, disable=not progress, dynamic_ncols=True)


def _run_serial(items, todo, done, progress, executor) -> None:
    with _bar(len(todo), progress, "points") as bar:
        for digest, idx in todo.items():
            item = items[idx[0]]
            done(digest, executor(item.kind, item.scenario, item.run_dir))
            bar.update(1)


def local_cluster(workers: int):
    """A LocalCluster of ``workers`` processes, one thread each, on 127.0.0.1, no dashboard."""
    import logging

    from distributed import LocalCluster

    return LocalCluster(
        n_workers=max(1, int(workers)),
        threads_per_worker=1,
        processes=True,
        host="127.0.0.1",
        scheduler_port=0,
        dashboard_address=None,
        silence_logs=logging.CRITICAL,  # worker heartbeats racing the close are benign
    )


def default_workers(n_points: int) -> int:
    return max(1, min(n_points, os.cpu_count() or 1))


def _run_dask(items, todo, done, progress, executor, *, scheduler: str | None, workers: int | None) -> None:
    from contextlib import ExitStack

    from distributed import Client, as_completed

    with ExitStack() as stack:
        if scheduler:
            client = stack.enter_context(Client(scheduler))
        else:
            cluster = stack.enter_context(local_cluster(workers or default_workers(len(todo))))
            client = stack.enter_context(Client(cluster))
        futures = {}
        for digest, idx in todo.items():
            item = items[idx[0]]
            fut = client.submit(
                executor, item.kind, item.scenario, item.run_dir, key=f"edtsim-point-{digest[:24]}", pure=False
            )
            futures[fut] = digest
        with _bar(len(futures), progress, "points") as bar:
            for fut in as_completed(futures):
                digest = futures[fut]
                try:
                    result = fut.result()
                except KeyboardInterrupt:
                    raise
                except Exception as exc:  # noqa: BLE001 — e.g. KilledWorker: record and go on
                    result = {
                        "status": FAILED,
                        "summary": None,
                        "error": f"{type(exc).__name__}: {_one_line(exc)}",
                        "wall_time_s": None,
                    }
                done(digest, result)
                bar.update(1)


# --------------------------------------------------------------------------------------
# Figures and printed tables
# --------------------------------------------------------------------------------------


def _is_number(v: Any) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(float(v))


def plot_figures(table, figures: Iterable[FigureSpec], out_dir: str | Path, title: str = "") -> list[Path]:
    """One PNG per figure (failed points and missing values skipped); the paths written."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out = Path(out_dir)
    paths = []
    ok = table[table["status"] == OK] if "status" in table else table
    for spec in figures:
        missing = [c for c in (spec.x, *spec.ys, *([spec.series] if spec.series else [])) if c not in table.columns]
        fig, axes = plt.subplots(len(spec.ys), 1, figsize=(7.0, 3.2 * len(spec.ys)), sharex=True, squeeze=False)
        groups = [(None, ok)] if not spec.series or spec.series not in ok.columns else list(ok.groupby(spec.series))
        for ax, y in zip(axes[:, 0], spec.ys):
            if y in missing or spec.x in missing:
                ax.text(0.5, 0.5, f"no column {y if y in missing else spec.x}", ha="center", transform=ax.transAxes)
            else:
                for key, group in groups:
                    pts = [(a, b) for a, b in zip(group[spec.x], group[y]) if b is not None and _is_number(b)]
                    if all(_is_number(a) for a, _ in pts):
                        pts.sort(key=lambda p: float(p[0]))
                    if not pts:
                        continue
                    xs, ys = zip(*pts)
                    label = None if key is None else f"{spec.series} = {key}"
                    if spec.kind == "scatter":
                        ax.scatter(xs, ys, label=label)
                    else:
                        ax.plot(xs, ys, marker="o", label=label)
                if spec.series and len(groups) > 1:
                    ax.legend(fontsize="small")
            ax.set_ylabel(spec.ylabel if (spec.ylabel and len(spec.ys) == 1) else y)
            ax.grid(True, alpha=0.3)
            if spec.logx:
                ax.set_xscale("log")
            if spec.logy:
                ax.set_yscale("log")
        axes[-1, 0].set_xlabel(spec.xlabel or spec.x)
        fig.suptitle(spec.title or f"{title} {spec.name}".strip(), fontsize="medium")
        fig.tight_layout()
        path = out / f"{spec.name}.png"
        fig.savefig(path, dpi=110)
        plt.close(fig)
        paths.append(path)
    return paths


def _fmt_cell(v: Any) -> str:
    if v is None or (isinstance(v, float) and math.isnan(v)):
        return ""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return f"{v:.5g}"
    text = str(v)
    return text if len(text) <= 60 else text[:57] + "..."


def format_table(table, columns: Sequence[str], markdown: bool = False) -> str:
    """A plain (aligned) or Markdown table of the given columns (those present)."""
    cols = [c for c in columns if c in table.columns]
    cells = [[_fmt_cell(v) for v in row] for row in table[cols].itertuples(index=False, name=None)]
    if markdown:
        esc = [[c.replace("|", "\\|") for c in row] for row in cells]
        lines = ["| " + " | ".join(cols) + " |", "| " + " | ".join("---" for _ in cols) + " |"]
        lines += ["| " + " | ".join(row) + " |" for row in esc]
        return "\n".join(lines) + "\n"
    widths = [max([len(c)] + [len(row[j]) for row in cells]) for j, c in enumerate(cols)]
    lines = ["  ".join(c.ljust(w) for c, w in zip(cols, widths)).rstrip()]
    lines += ["  ".join(v.ljust(w) for v, w in zip(row, widths)).rstrip() for row in cells]
    return "\n".join(lines)


def print_columns(sweep: Sweep) -> list[str]:
    cols = ["point", *sweep.keys, "status"]
    for spec in sweep.figures:
        for c in (*spec.ys,):
            if c not in cols:
                cols.append(c)
    cols += [c for c in sweep.columns if c not in cols]
    return cols


@dataclass
class SweepResult:
    sweep: Sweep
    report: RunReport
    files: list[Path]

    @property
    def table(self):
        return self.report.table


def default_sweep_out(sweep: Sweep, root: str | Path = "runs") -> Path:
    return Path(root) / f"sweep-{sweep.name}"


def run_sweep(
    sweep: Sweep,
    out_dir: str | Path | None = None,
    *,
    scheduler: str | None = None,
    workers: int | None = None,
    serial: bool = False,
    force: bool = False,
    progress: bool = True,
    executor: Callable[..., Mapping[str, Any]] = execute,
) -> SweepResult:
    """Run a sweep: points (cached ones skipped), table (CSV, Parquet), figures."""
    out = Path(out_dir) if out_dir is not None else default_sweep_out(sweep)
    items = sweep_items(sweep, out)
    report = run_items(
        items,
        out,
        scheduler=scheduler,
        workers=workers,
        serial=serial,
        force=force,
        progress=progress,
        executor=executor,
    )
    files = list(write_table(report.table, out, "results"))
    files += plot_figures(report.table, sweep.figures, out, title=sweep.name)
    report.files = files
    return SweepResult(sweep, report, files)


# --------------------------------------------------------------------------------------
# The study library
# --------------------------------------------------------------------------------------

#: headline columns of studies.md (those present in the table)
STUDY_COLUMNS = (
    "scenario",
    "status",
    "strategy",
    "power.mean_load_W",
    "power.max_load_W",
    "power.delivered_W",
    "specific_power_W_per_kg",
    "battery.capacity_Wh",
    "mass.total_kg",
    "current.mean_A",
    "ion_current.mean_A",
    "thrust.mean_N",
    "supply_power.mean_W",
    "power_per_thrust_W_per_N",
    "mass_per_thrust_kg_per_N",
    "thruster_efficiency",
    "semimajor_axis_rate_km_per_day",
    "orbit.eccentricity_change",
    "design_point.parameter",
    "design_point.value",
    "design_point.residual",
    "error",
)


def library_dir() -> Path:
    return scenarios_dir() / "thesis"


def library_files(directory: str | Path | None = None, only: Sequence[str] = ()) -> list[Path]:
    """The scenario files of the library (``scenarios/thesis/*.yaml``), optionally filtered by globs."""
    import fnmatch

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
            items.append(Item({**cols, "description": ""}, DYNAMIC, None, _one_line(exc)))
            continue
        items.append(Item({**cols, "description": sc.description}, DYNAMIC, sc))
    return items


def run_studies(
    out_dir: str | Path,
    *,
    only: Sequence[str] = (),
    overrides: Sequence[str] = (),
    scheduler: str | None = None,
    workers: int | None = None,
    serial: bool = False,
    force: bool = False,
    progress: bool = True,
    sweeps: bool = False,
) -> tuple[RunReport, list[SweepResult]]:
    """Run the whole library (and with ``sweeps`` every sweep of ``scenarios/thesis/sweeps/``)."""
    out = Path(out_dir)
    items = library_items(library_files(only=only), overrides)
    report = run_items(items, out, scheduler=scheduler, workers=workers, serial=serial, force=force, progress=progress)
    files = list(write_table(report.table, out, "studies"))
    md = out / "studies.md"
    md.write_text(
        "# edtsim studies: the thesis scenario library\n\n"
        "Generated by `edtsim studies`; every column of every run is in studies.csv / studies.parquet.\n\n"
        + format_table(report.table, STUDY_COLUMNS, markdown=True),
        encoding="utf-8",
    )
    files.append(md)
    report.files = files
    results = []
    if sweeps:
        for path in sweep_files():
            sw = load_sweep(path, overrides)
            results.append(
                run_sweep(
                    sw,
                    out / "sweeps" / sw.name,
                    scheduler=scheduler,
                    workers=workers,
                    serial=serial,
                    force=force,
                    progress=progress,
                )
            )
    return report, results

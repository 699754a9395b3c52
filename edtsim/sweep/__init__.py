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

**Execution** (:func:`~edtsim.sweep.execution.run_items`): every point not in the cache runs
on ``--workers N`` local worker processes by default (``concurrent.futures``, forked from a
server process that has imported the simulator once, at most N points in flight; a point whose
worker dies is run again alone and recorded as failed only if it ends its worker on its own),
or on the existing Dask cluster at ``--scheduler ADDRESS`` (``dask.distributed``; its workers
need edtsim installed; collected with ``as_completed``), under a tqdm progress bar.
``serial=True`` runs them in this process.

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

Modules: :mod:`~edtsim.sweep.spec` (the file, its points, the library's files),
:mod:`~edtsim.sweep.cache`, :mod:`~edtsim.sweep.execution` (one point; all of them on Dask),
:mod:`~edtsim.sweep.tables` (tables and figures), :mod:`~edtsim.sweep.run` (a sweep, the studies).
"""

from __future__ import annotations

from edtsim.sweep.cache import cache_path, read_cache, write_cache
from edtsim.sweep.execution import RunReport, default_workers, execute, run_items
from edtsim.sweep.run import STUDY_COLUMNS, SweepResult, default_sweep_out, run_studies, run_sweep
from edtsim.sweep.spec import (
    DEFAULT_MAX_POINTS,
    DYNAMIC,
    FAILED,
    FIXED,
    LABEL_PREFIX,
    META_COLUMNS,
    OK,
    FigureSpec,
    Item,
    Sweep,
    SweepError,
    library_dir,
    library_files,
    library_items,
    load_sweep,
    override_text,
    point_count,
    summary_columns,
    sweep_files,
    sweep_from_dict,
    sweep_items,
)
from edtsim.sweep.tables import flatten, format_table, plot_figures, print_columns, write_table

__all__ = [
    "DEFAULT_MAX_POINTS",
    "DYNAMIC",
    "FAILED",
    "FIXED",
    "LABEL_PREFIX",
    "META_COLUMNS",
    "OK",
    "STUDY_COLUMNS",
    "FigureSpec",
    "Item",
    "RunReport",
    "Sweep",
    "SweepError",
    "SweepResult",
    "cache_path",
    "default_sweep_out",
    "default_workers",
    "execute",
    "flatten",
    "format_table",
    "library_dir",
    "library_files",
    "library_items",
    "load_sweep",
    "override_text",
    "plot_figures",
    "point_count",
    "print_columns",
    "read_cache",
    "run_items",
    "run_studies",
    "run_sweep",
    "sweep_files",
    "sweep_from_dict",
    "summary_columns",
    "sweep_items",
    "write_cache",
    "write_table",
]

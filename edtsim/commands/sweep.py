"""``edtsim sweep``: run a parameter sweep on Dask, write the table and the figures."""

from __future__ import annotations

import argparse
import sys

from edtsim.commands._dask_options import add_dask_arguments, bad_workers, print_failures
from edtsim.exitcodes import EXIT_BAD_INPUT, EXIT_OK, EXIT_RUN_FAILED

DESCRIPTION = """Run the points of a sweep file (cartesian product of parameter values, or a list, over a base
scenario or a base fixed-condition file) on --workers local processes by default, or on the
existing Dask cluster at --scheduler.  Writes OUT/results.csv, OUT/results.parquet
(one row per point: the point's keys, status, error and every summary field), one PNG per
figure of the sweep file, and caches every finished point in OUT/cache/<scenario digest>.json:
re-running the same sweep skips them.  Prints the table of the point keys and the figure
columns.  The format is in docs/studies.md; the thesis's sweeps are in scenarios/thesis/sweeps/."""

EPILOG = """examples:
  edtsim sweep scenarios/thesis/sweeps/fig21-ion-current-ionization-fixed.yaml --serial
  edtsim sweep scenarios/thesis/sweeps/fig23-tether-diameter.yaml --workers 4
  edtsim sweep scenarios/thesis/sweeps/fig44-tether-length.yaml --set duration_days=0.1 --out /tmp/quick
  edtsim sweep SWEEP.yaml --scheduler tcp://10.0.0.5:8786      # an existing Dask cluster
  edtsim sweep SWEEP.yaml --list                                # show the points only"""


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "sweep",
        help="run a parameter sweep on Dask (table + figures, cached)",
        description=DESCRIPTION,
        epilog=EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("sweep", metavar="SWEEP.yaml", help="sweep file")
    p.add_argument("--out", metavar="DIR", help="output directory (default: runs/sweep-<name>/)")
    p.add_argument("--list", action="store_true", help="print the points and exit")
    p.add_argument(
        "--max-points",
        type=int,
        metavar="N",
        help="refuse a sweep of more points (default 10000, counted before any runs)",
    )
    add_dask_arguments(
        p, "points", "override applied to every point, after the sweep's own (e.g. duration_days=0.1); repeatable"
    )
    p.set_defaults(func=main)


def main(args) -> int:
    from edtsim.sweep import (
        DEFAULT_MAX_POINTS,
        format_table,
        load_sweep,
        print_columns,
        run_sweep,
    )  # lazy: CLI start-up

    if bad_workers(args):
        return EXIT_BAD_INPUT
    if args.max_points is None:
        args.max_points = DEFAULT_MAX_POINTS
    if args.max_points < 1:
        print(f"edtsim sweep: --max-points {args.max_points}: must be ≥ 1", file=sys.stderr)
        return EXIT_BAD_INPUT
    sweep = load_sweep(args.sweep, overrides=args.overrides, max_points=args.max_points)
    if args.list:
        import pandas as pd  # lazy: optional dependency (the sweep extra)

        rows = [{"point": i, **p} for i, p in enumerate(sweep.points)]
        print(f"{sweep.name}: {len(rows)} points over {sweep.base} ({sweep.kind})")
        print(format_table(pd.DataFrame(rows), ["point", *sweep.keys]))
        return EXIT_OK
    result = run_sweep(
        sweep,
        args.out,
        scheduler=args.scheduler,
        workers=args.workers,
        serial=args.serial,
        force=args.force,
        progress=not args.quiet,
    )
    rep = result.report
    if not args.quiet:
        print(format_table(rep.table, print_columns(sweep)))
    print(
        f"{sweep.name}: {len(rep.table)} points, {rep.ran} run, {rep.cached} from the cache, {rep.failed} failed",
        file=sys.stderr,
    )
    for path in result.files:
        print(f"  {path}", file=sys.stderr)
    if rep.failed:
        print_failures(rep.table, "point ", "point")
        return EXIT_RUN_FAILED
    return EXIT_OK

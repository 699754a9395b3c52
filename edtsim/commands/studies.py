"""``edtsim studies``: run the whole thesis scenario library (``make studies``) into one table."""

from __future__ import annotations

import argparse
import sys

from edtsim.commands._dask_options import add_dask_arguments, bad_workers, print_failures
from edtsim.exitcodes import EXIT_BAD_INPUT, EXIT_OK, EXIT_RUN_FAILED

DESCRIPTION = """Run every scenario of scenarios/thesis/ (design points solved) on Dask and write one combined
table: OUT/studies.csv, OUT/studies.parquet (every summary field) and OUT/studies.md (the
headline figures: power, specific power, masses, thrust, power and mass per thrust, orbit
decay, design point).  With --sweeps, also every sweep of scenarios/thesis/sweeps/ into
OUT/sweeps/<name>/.  Finished runs are cached (OUT/cache/): an interrupted or repeated call
only runs what is missing.  This is long (about 40 one-day runs, design points several runs
each, plus the sweeps): not for CI."""

EPILOG = """examples:
  edtsim studies                                  # the library, runs/studies/
  edtsim studies --sweeps --workers 8             # and every sweep
  edtsim studies --only 'thruster-*' --set duration_days=0.1 --out /tmp/quick"""


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "studies",
        help="run the thesis scenario library (and sweeps) into one table",
        description=DESCRIPTION,
        epilog=EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("--out", metavar="DIR", default="runs/studies", help="output directory (default: runs/studies)")
    p.add_argument("--only", action="append", default=[], metavar="GLOB", help="scenario names to run; repeatable")
    p.add_argument("--sweeps", action="store_true", help="also run every sweep of scenarios/thesis/sweeps/")
    add_dask_arguments(p, "scenarios", "override applied to every scenario and sweep point; repeatable")
    p.set_defaults(func=main)


def main(args) -> int:
    from edtsim.sweep import STUDY_COLUMNS, format_table, run_studies  # lazy: CLI start-up (edtsim --help)

    if bad_workers(args):
        return EXIT_BAD_INPUT
    report, sweeps = run_studies(
        args.out,
        only=args.only,
        overrides=args.overrides,
        scheduler=args.scheduler,
        workers=args.workers,
        serial=args.serial,
        force=args.force,
        progress=not args.quiet,
        sweeps=args.sweeps,
    )
    if not args.quiet:
        cols = [c for c in STUDY_COLUMNS if c not in ("error",)]
        print(format_table(report.table, cols))
    failed = report.failed + sum(r.report.failed for r in sweeps)
    print(
        f"studies: {len(report.table)} scenarios ({report.ran} run, {report.cached} cached, {report.failed} failed)"
        + (f", {len(sweeps)} sweeps" if sweeps else ""),
        file=sys.stderr,
    )
    for path in report.files + [p for r in sweeps for p in r.files]:
        print(f"  {path}", file=sys.stderr)
    if failed:
        print_failures(report.table, "", "scenario")
        return EXIT_RUN_FAILED
    return EXIT_OK

"""``edtsim report RUN.mcap``: PNG plots and a one-page HTML report from a recording alone."""

from __future__ import annotations

import argparse
import json
import sys

from edtsim.commands._recording_options import add_allow_partial
from edtsim.exitcodes import EXIT_OK

DESCRIPTION = """Write PNG plots (time histories like the thesis figures, the mass breakdown) and
a one-page HTML report (index.html, with the summary table) for a recorded run.  Everything
is read from RUN.mcap: the signals from its channels, the summary and the scenario from its
metadata records.  OUT defaults to report/ beside RUN.mcap.  report.json lists every figure
with its axes and the number of plotted series."""

EPILOG = """examples:
  edtsim report runs/baseline-20250101T000000Z/run.mcap
  edtsim report /tmp/run1/run.mcap --out /tmp/run1-report --dpi 150"""


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "report",
        help="plots and an HTML report of a recorded run",
        description=DESCRIPTION,
        epilog=EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("mcap", metavar="RUN.mcap", help="recording written by edtsim run")
    p.add_argument("--out", metavar="DIR", help="output directory (default: report/ beside RUN.mcap)")
    p.add_argument("--dpi", type=int, default=100, metavar="N", help="resolution of the PNG files (default 100)")
    add_allow_partial(p, "report")
    p.add_argument("--quiet", action="store_true", help="print nothing but errors")
    p.set_defaults(func=main)


def main(args) -> int:
    from edtsim.report import ReportError, make_report  # lazy: CLI start-up (edtsim --help)

    if not 20 <= args.dpi <= 600:
        raise ReportError(f"--dpi {args.dpi}: must be in [20, 600]")
    report = make_report(args.mcap, args.out, dpi=args.dpi, allow_partial=args.allow_partial)
    damage = json.loads(report.manifest.read_text(encoding="utf-8")).get("damage")
    if damage:
        print(f"warning: {damage}", file=sys.stderr)  # even with --quiet: never a silent report of a damaged file
    if not args.quiet:
        for f in report.figures:
            print(f"  {f.file:<16} {f.title}", file=sys.stderr)
        for name, why in report.skipped.items():
            print(f"  (no {name}: {why})", file=sys.stderr)
        print(report.html)
    return EXIT_OK

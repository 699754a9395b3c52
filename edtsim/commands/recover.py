"""``edtsim recover RUN.mcap``: rewrite a damaged recording into a valid one with its summary and indexes."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from edtsim.exitcodes import EXIT_OK

DESCRIPTION = """Check a recording (magic, record framing, chunk CRCs and message indexes, data
and summary CRCs, the summary as the mcap library reads it) and, if it is damaged — a run
killed with SIGKILL, a full disk, a flipped byte — write its usable part (every intact chunk
with its messages, the metadata and attachments) as a valid MCAP file with a new summary,
chunk and message indexes and footer, readable by mcap, rosbags, Foxglove and edtsim.  OUT
defaults to RUN.recovered.mcap beside RUN.mcap; the damaged file is left as it is.  --check
only reports.  Exit status 0 if the file is intact or was recovered, 2 if nothing is usable."""

EPILOG = """examples:
  edtsim recover runs/killed/run.mcap
  edtsim recover run.mcap --out fixed.mcap
  edtsim recover run.mcap --check"""


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "recover",
        help="rewrite a damaged recording into a valid one",
        description=DESCRIPTION,
        epilog=EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("mcap", metavar="RUN.mcap", help="the recording to check and recover")
    p.add_argument("--out", metavar="OUT.mcap", help="recovered file (default: RUN.recovered.mcap)")
    p.add_argument("--check", action="store_true", help="only report the damage, write nothing")
    p.set_defaults(func=main)


def main(args) -> int:
    from edtsim import mcap_check  # lazy: CLI start-up (edtsim --help)
    from edtsim.replay import RecordingError, offset_of  # lazy: CLI start-up (edtsim --help)

    path = Path(args.mcap)
    if not path.is_file():
        raise RecordingError(f"{path}: no such recording")
    info = mcap_check.check(path)
    offset = offset_of(info)
    print(info.describe(offset), file=sys.stderr)
    if info.ok or args.check:
        if not info.ok and info.usable_time_ns is None:
            raise RecordingError(f"{path}: nothing in it can be used")
        return EXIT_OK
    if info.usable_time_ns is None:
        raise RecordingError(f"{path}: nothing in it can be recovered ({info.problems[0]})")
    out = Path(args.out) if args.out else path.with_name(path.stem + ".recovered.mcap")
    if out.resolve() == path.resolve():
        raise RecordingError(f"--out {out}: give another file than the damaged recording")
    try:
        mcap_check.recover(path, out, info)
    except OSError as exc:
        raise RecordingError(f"--out {out}: cannot write the recovered file ({exc.strerror or exc})") from None
    print(f"recovered {info.usable(offset)} into {out}", file=sys.stderr)
    return EXIT_OK

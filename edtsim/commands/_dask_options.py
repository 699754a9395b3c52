"""Options and checks shared by the Dask-running subcommands (``edtsim sweep``, ``edtsim studies``).

Not a subcommand itself: :func:`edtsim.cli.command_modules` skips modules whose name starts with ``_``.
"""

from __future__ import annotations

import argparse
import sys


def add_dask_arguments(p: argparse.ArgumentParser, what: str, set_help: str) -> None:
    """``--scheduler``, ``--workers``, ``--set``, ``--serial``, ``--force`` and ``--quiet``.

    ``what`` names the unit of work in the help texts (``points``, ``runs``); ``set_help`` says
    where the ``--set`` overrides apply.
    """
    p.add_argument("--scheduler", metavar="ADDRESS", help="address of an existing Dask scheduler (default: local)")
    p.add_argument("--workers", type=int, metavar="N", help=f"local worker processes (default: min({what}, CPUs))")
    p.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE", help=set_help)
    p.add_argument("--serial", action="store_true", help=f"run the {what} in this process, without Dask")
    p.add_argument("--force", action="store_true", help=f"ignore the cache: run all {what} again")
    p.add_argument("--quiet", action="store_true", help="no progress bar, no table")


def bad_workers(args: argparse.Namespace) -> bool:
    """True (after printing the error) if ``--workers`` is given and below 1."""
    if args.workers is not None and args.workers < 1:
        print("edtsim: error: --workers must be ≥ 1", file=sys.stderr)
        return True
    return False


def print_failures(table, label: str, key: str) -> None:
    """One ``edtsim: <label> <row[key]> failed: <error>`` line on stderr per row of ``table`` not ``ok``."""
    for _, row in table[table["status"] != "ok"].iterrows():
        print(f"edtsim: {label}{row[key]} failed: {row['error']}", file=sys.stderr)

"""Options shared by the subcommands that read or serve recordings (``run``, ``replay``, ``report``).

Not a subcommand itself: :func:`edtsim.cli.command_modules` skips modules whose name starts with ``_``.
"""

from __future__ import annotations

import argparse

#: the --live port without a value (Foxglove's default)
LIVE_PORT = 8765


def add_allow_partial(p: argparse.ArgumentParser, what: str) -> None:
    """``--allow-partial``: use the usable part of a damaged recording (``what``: the verb)."""
    p.add_argument(
        "--allow-partial",
        action="store_true",
        help=f"{what} the usable part of a damaged (truncated, corrupt) recording instead of refusing it",
    )


def add_live(p: argparse.ArgumentParser, what: str) -> None:
    """``--live [PORT]``: serve ``what`` over the Foxglove WebSocket protocol on 127.0.0.1."""
    p.add_argument(
        "--live",
        nargs="?",
        type=int,
        const=LIVE_PORT,
        metavar="PORT",
        help=f"serve {what} over the Foxglove WebSocket protocol on 127.0.0.1:PORT (default {LIVE_PORT})",
    )

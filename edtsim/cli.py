"""The ``edtsim`` command line: one parser, subcommands discovered in :mod:`edtsim.commands`.

Every module ``edtsim/commands/<name>.py`` that defines ``register(subparsers)`` adds its
subcommand; adding a module is all it takes (nobody edits this file).  ``register`` adds a
parser with ``subparsers.add_parser(...)`` and sets ``func=handler`` with
``parser.set_defaults``; ``handler(args) -> int`` returns the exit code.  Keep module-level
imports light (import rclpy, fmpy, dask … inside the handler): every module is imported
to build the whole parser (``edtsim --help``; ``edtsim COMMAND …`` imports only the module of
that name when there is one, :func:`build_parser`).  A module that fails to import is still
listed; running it reports the import error.

Exit codes: 0 success (also a run that ended as an event, e.g. re-entry: status
``reentered``); 1 the run failed (a component raised, or the run files could not be written);
2 invalid input (scenario, arguments, output folder); 128 + N stopped by signal N: 130 SIGINT
(Ctrl-C), 143 SIGTERM, 129 SIGHUP (``edtsim run`` stops at a step boundary with the
recording finalised; a second signal forces the stop).  Errors are printed as one readable
message, never as a traceback (``EDTSIM_DEBUG=1`` shows the traceback).
"""

from __future__ import annotations

import argparse
import gc
import importlib
import io
import os
import pkgutil
import signal
import sys
import traceback
from collections.abc import Sequence
from typing import NoReturn

# first: the process settings (BLAS threads, NumPy's huge pages, pydantic plugins), before
# anything loads NumPy or pydantic
import edtsim.process_env  # noqa: F401 — imported for its settings

# isort: split
import edtsim.commands as _commands
from components.contract import EdtsimError
from edtsim import __version__
from edtsim.exitcodes import EXIT_BAD_INPUT, EXIT_OK, EXIT_RUN_FAILED, exit_status_for_signal
from edtsim.kernels import all_status as kernel_status
from edtsim.runtypes import STOP, RunError, signal_name

EPILOG = """examples:
  edtsim run                                   # the thesis baseline, one day, dt = 10 s
  edtsim run scenarios/examples/short.yaml --days 0.1 --set tether.length_km=15
  edtsim run --master jacobi --no-record --quiet
  edtsim validate scenarios/baseline.yaml
  edtsim topics --markdown > docs/topics.md
"""


def _broken_command(name: str, error: BaseException):
    def register(subparsers) -> None:
        parser = subparsers.add_parser(name, help=f"(unavailable: {type(error).__name__})", add_help=False)
        parser.add_argument("rest", nargs=argparse.REMAINDER)

        def handler(args) -> int:
            print(f"edtsim {name}: this command cannot be loaded: {type(error).__name__}: {error}", file=sys.stderr)
            return EXIT_BAD_INPUT

        parser.set_defaults(func=handler)

    return register


def command_modules() -> list[str]:
    """Names of the subcommand modules, in alphabetical order."""
    return sorted(m.name for m in pkgutil.iter_modules(_commands.__path__) if not m.name.startswith("_"))


class _VersionAction(argparse.Action):
    """``--version``: the version and, per compiled kernel, whether it is in use (:func:`kernel_status`)."""

    def __init__(self, option_strings, dest=argparse.SUPPRESS, default=argparse.SUPPRESS, help=None):  # noqa: A002
        super().__init__(option_strings, dest=dest, default=default, nargs=0, help=help)

    def __call__(self, parser, namespace, values, option_string=None):
        lines = [f"edtsim {__version__}"] + [f"  kernel {n}: {why}" for n, why in kernel_status().items()]
        print("\n".join(lines))
        parser.exit()


def build_parser(argv: Sequence[str] | None = None) -> argparse.ArgumentParser:
    """The parser of every command; with ``argv`` naming a command module's own command
    (``edtsim run …``), of that command only: importing and registering all of them costs
    ≈ 25 ms of every start, and a run's start counts (``docs/performance.md``)."""
    parser = argparse.ArgumentParser(
        prog="edtsim",
        description="Dynamic simulation of electrodynamic space tethers (after a 1990 MIT thesis).",
        epilog=EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument(
        "--version", action=_VersionAction, help="show the version and the compiled kernels in use, and exit"
    )
    subparsers = parser.add_subparsers(dest="command", metavar="COMMAND")
    names = command_modules()
    word = next((a for a in argv or () if not a.startswith("-")), None)
    if word in names:  # only that module: the others' commands cannot be the one asked for
        _register(subparsers, word)
        if word in subparsers.choices:
            return parser
        names = [n for n in names if n != word]
    for name in names:
        _register(subparsers, name)
    return parser


def _register(subparsers, name: str) -> None:
    """Add the commands of module ``edtsim.commands.<name>`` (a broken one: a command that says why)."""
    try:
        module = importlib.import_module(f"{_commands.__name__}.{name}")
    except Exception as exc:  # noqa: BLE001 — one broken command must not break the others
        _broken_command(name.replace("_", "-"), exc)(subparsers)
        return
    register = getattr(module, "register", None)
    if callable(register):
        register(subparsers)


def _print_error(message: str, notes: Sequence[str] = ()) -> None:
    print(f"edtsim: error: {message}", file=sys.stderr)
    for note in notes:
        print(f"  {note}", file=sys.stderr)
    if os.environ.get("EDTSIM_DEBUG"):
        traceback.print_exc()


def main(argv: Sequence[str] | None = None) -> int:
    """The ``edtsim`` command line with ``argv`` (default ``sys.argv[1:]``); returns the exit code
    (the console script runs it through :func:`entry`)."""
    argv = sys.argv[1:] if argv is None else list(argv)
    parser = build_parser(argv)
    try:
        args = parser.parse_args(argv)
    except BrokenPipeError:  # `edtsim --version | head -1`
        return _stdout_closed()
    func = getattr(args, "func", None)
    if func is None:
        parser.print_help(sys.stderr)
        return EXIT_BAD_INPUT

    try:
        return int(func(args) or 0)
    except RunError as exc:
        _print_error(str(exc), getattr(exc, "__notes__", ()))
        return EXIT_RUN_FAILED
    except EdtsimError as exc:
        _print_error(str(exc))
        return EXIT_BAD_INPUT
    except KeyboardInterrupt as exc:  # a stop signal outside a run's stepping loop
        signum = getattr(exc, "signum", None) or STOP.signum or signal.SIGINT
        print(f"edtsim: interrupted by {signal_name(signum)}", file=sys.stderr)
        return exit_status_for_signal(signum)
    except BrokenPipeError:  # `edtsim topics | head`
        return _stdout_closed()


def entry() -> NoReturn:
    """The ``edtsim`` console script and ``python -m edtsim``: :func:`main`, then the process exits.

    The interpreter's teardown collects the reference cycles of every module, class and
    function it loaded (NumPy, pydantic, PyIRI, the components…): ≈ 40 ms of a process that
    only imports them; leaving them saves ≈ 20 ms of a 0.55 s cached one-day run
    (``docs/performance.md``, "Process settings").  Once the command is done, the
    garbage there is is collected (its finalizers run), every file still open is flushed, and
    the objects left are frozen (:func:`gc.freeze`): the teardown still clears every module,
    runs the ``atexit`` handlers and flushes the standard streams, but leaves the frozen cycles
    to the system — a file kept open by one of them keeps what was written to it (flushed
    here), not its close.  :func:`main` itself (called by tests and by other programs) does
    none of this.
    """
    code = main()
    gc.collect()
    for obj in gc.get_objects():
        if isinstance(obj, io.IOBase):
            try:
                if not obj.closed and obj.writable():
                    obj.flush()
            except (OSError, ValueError):  # a stream that cannot flush now: as the teardown would
                pass
    gc.freeze()
    raise SystemExit(code)


def _stdout_closed() -> int:
    """The reader of stdout went away (a pipe into ``head``): silence the flush at exit, exit 0."""
    devnull = os.open(os.devnull, os.O_WRONLY)
    os.dup2(devnull, sys.stdout.fileno())
    return EXIT_OK


if __name__ == "__main__":
    entry()

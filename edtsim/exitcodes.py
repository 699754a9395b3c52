"""Exit status of the ``edtsim`` command line (shared by :mod:`edtsim.cli` and every command).

0 success (also a run that ended as an event: re-entry); 1 the run failed (a component
raised, or the run files could not be written); 2 invalid input (scenario, arguments, output
folder); 128 + N stopped by signal N: 130 SIGINT (Ctrl-C), 143 SIGTERM, 129 SIGHUP.
"""

EXIT_OK = 0
EXIT_RUN_FAILED = 1
EXIT_BAD_INPUT = 2
EXIT_INTERRUPTED = 130  # SIGINT


def exit_status_for_signal(signum: int | None) -> int:
    """128 + the signal number (the shell's convention); SIGINT's 130 when unknown."""
    return EXIT_INTERRUPTED if signum is None else 128 + int(signum)

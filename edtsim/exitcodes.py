"""Exit status of the ``edtsim`` command line (shared by :mod:`edtsim.cli` and every command)."""

EXIT_OK = 0
EXIT_RUN_FAILED = 1
EXIT_BAD_INPUT = 2
EXIT_INTERRUPTED = 130

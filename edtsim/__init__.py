"""The application: scenarios, runner and orchestrator, transports, MCAP recorder, systems
analysis, reports, sweeps and the ``edtsim`` command line (physics: :mod:`components`).
"""

#: the version (the one place it is written: ``pyproject.toml`` reads it from here)
__version__ = "0.1.0"

__all__ = ["__version__"]

"""The application: scenarios, runner and orchestrator, transports, MCAP recorder, systems
analysis, reports, sweeps and the ``edtsim`` command line (physics: :mod:`components`).
"""

from importlib.metadata import PackageNotFoundError, version

try:
    __version__ = version("edtsim")
except PackageNotFoundError:  # running from a source tree that is not installed
    __version__ = "0+unknown"

__all__ = ["__version__"]

"""Compiled kernels (Cython) of the application's per-step work, behind pure-Python code.

The same scheme as :mod:`components.kernels` (built by ``setup.py`` at install, optional,
``EDTSIM_KERNELS=0`` for the pure path, bit for bit the pure code's results; see
``docs/performance.md``, "Compiled kernels"), for what :mod:`edtsim` does at every step
beside the physics: the run summary's streaming statistics (:mod:`edtsim.analysis`) and the
recorder's message records (:mod:`edtsim.recorder`).
"""

from __future__ import annotations

from components import kernels as _components
from components.kernels import KernelSet

__all__ = ["NAMES", "all_status", "load", "status"]

#: every kernel of the package (one ``.pyx`` each)
NAMES: tuple[str, ...] = ("summary", "records")

_KERNELS = KernelSet(__name__, NAMES)
load = _KERNELS.load
status = _KERNELS.status


def all_status() -> dict[str, str]:
    """Every kernel of edtsim, the physics' (:mod:`components.kernels`) then these: name → status."""
    return {**_components.status(), **status()}

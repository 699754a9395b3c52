"""Compiled kernels (Cython) of the hottest loops, behind the pure-Python functions.

Each ``components/kernels/<name>.pyx`` is compiled at install time (``setup.py``) into the
extension module ``components.kernels.<name>``.  A kernel performs the same floating-point
operations, in the same order and with the same C library calls (``sqrt``, ``log``, ``sin``,
``pow`` …), as the pure-Python function it stands behind, so its results are bit-identical;
``tests/test_kernel_<name>.py`` checks that on many random inputs against the pure function,
which stays the reference, and ``tests/test_kernels.py`` that a whole run gives the same
summary bit for bit with and without the kernels.  A kernel declines (returns nothing) where
it cannot reproduce the pure function exactly — another model, an error case — and the pure
function then runs, with its own result or error.

The pure path runs when

* ``EDTSIM_KERNELS=0`` is set in the environment (read once, at import), or
* the kernel was not built: no C compiler at install time (the build is optional), a Python
  the extension was not built for, or a copy of ``components`` without it.

:func:`status` tells which kernels are in use; the benchmarks print it.
"""

from __future__ import annotations

import importlib
import os
from types import ModuleType

__all__ = ["ENABLED", "NAMES", "KernelSet", "load", "status"]

#: the kernels are wanted (``EDTSIM_KERNELS`` is not "0")
ENABLED = os.environ.get("EDTSIM_KERNELS", "1") != "0"

#: every kernel of the package (one ``.pyx`` each)
NAMES = ("contract", "environment", "igrf", "orbit", "power", "pyiri", "tether")


class KernelSet:
    """The compiled kernels of one package (``package.<name>`` extension modules, one ``.pyx``
    each): :meth:`load` and :meth:`status`.  ``components.kernels`` holds the physics kernels;
    ``edtsim.kernels`` those of the application (summary, recording), with the same switch."""

    def __init__(self, package: str, names: tuple[str, ...]) -> None:
        self.package = package
        self.names = tuple(names)
        self._loaded: dict[str, ModuleType | None] = {}
        self._why: dict[str, str] = {}

    def load(self, name: str) -> ModuleType | None:
        """The compiled kernel module ``name``, or None when the pure path must run."""
        if name not in self.names:
            raise ValueError(f"kernel name: {name!r} is not one of {', '.join(self.names)}")
        if name in self._loaded:
            return self._loaded[name]
        module = None
        if not ENABLED:
            self._why[name] = "pure path (EDTSIM_KERNELS=0)"
        else:
            try:
                module = importlib.import_module(f"{self.package}.{name}")
            except ImportError as exc:
                self._why[name] = f"pure path (not built: {exc})"
            else:
                self._why[name] = f"compiled ({os.path.basename(module.__file__ or '?')})"
        self._loaded[name] = module
        return module

    def status(self) -> dict[str, str]:
        """Kernel name → "compiled (file)" or "pure path (why)"."""
        return {name: (self.load(name), self._why[name])[1] for name in self.names}


_KERNELS = KernelSet(__name__, NAMES)
load = _KERNELS.load
status = _KERNELS.status

"""The environment an edtsim process runs with, set before anything loads NumPy or pydantic.

Importing this module (``edtsim.cli`` does it first) sets each variable of :data:`PROCESS_ENV`
that the environment does not set already: a value the user gives is kept.  The processes
edtsim starts (sweep workers, ROS 2 nodes, FMU hosts) inherit them.  None changes a result:
the scenario digests (``tests/test_digests.py``), one-day summaries and the day-grid files at 1°
and 97.8° are the same bits with and without them (``docs/performance.md``, "Process settings").

* ``OPENBLAS_NUM_THREADS=1`` — edtsim's matrix products are small (PyIRI's day grids, a few
  hundred points a call) and OpenBLAS's pool of one thread per core only spun beside them: a
  one-day run spent ≈ 0.2 s more CPU with it, and the 97.8° day varied by 2× from run to run.
* ``NUMPY_MADVISE_HUGEPAGE=0`` — NumPy asks the kernel for transparent huge pages for every
  array of 4 MB or more.  Where the kernel then compacts memory to find them
  (``/sys/kernel/mm/transparent_hugepage/defrag`` = ``madvise``, a common default), the first
  touch of such an array waits for it: the day grids' 9–19 MB tables of PyIRI's per-point
  functions took 12 ms to fill one run and 147 ms the next, and a 97.8° day's CPU varied from
  0.42 to 0.70 s.  Without the advice it is 0.44–0.45 s every run.
* ``PYDANTIC_DISABLE_PLUGINS=__all__`` — on its first model, pydantic looks for plugins among
  the entry points of every installed distribution (≈ 13 ms here, more in a large
  environment); edtsim's input files use none.
"""

from __future__ import annotations

import os
from collections.abc import MutableMapping

#: variable → value an edtsim process gets unless its environment sets the variable
PROCESS_ENV = {
    "OPENBLAS_NUM_THREADS": "1",
    "NUMPY_MADVISE_HUGEPAGE": "0",
    "PYDANTIC_DISABLE_PLUGINS": "__all__",
}


def apply(environ: MutableMapping[str, str] = os.environ) -> MutableMapping[str, str]:
    """Set every variable of :data:`PROCESS_ENV` that ``environ`` lacks; returns ``environ``."""
    for name, value in PROCESS_ENV.items():
        environ.setdefault(name, value)
    return environ


apply()

"""Handing memory freed during a long run back to the system (glibc's ``malloc_trim``).

A run frees and allocates megabytes every simulated day — the environment's day grids are
built along the track and evicted from their bounded cache, the recorder's chunks come and
go — and glibc's allocator keeps most of what is freed inside its heap, in pieces between
live blocks, instead of returning it: over 30 simulated days the process's RSS grew by
≈ 43 MB, ≈ 22 MB of it free heap (``docs/performance.md``, *Thirty days at 400 km*).
``malloc_trim(0)`` releases every whole free page of the heap (``madvise``) and costs
milliseconds; :class:`edtsim.runner.SummaryObserver` calls :func:`trim_heap` once per
simulated day (RSS at the day's end then grew +15 % instead of +27 % over 30 days; the
fragments between live blocks stay).  It changes no value.  Elsewhere than glibc it does
nothing.
"""

from __future__ import annotations

import ctypes
import functools


@functools.cache
def _malloc_trim():
    try:
        fn = ctypes.CDLL(None).malloc_trim
    except (OSError, AttributeError, TypeError):  # not glibc (musl, macOS, Windows)
        return None
    fn.argtypes = [ctypes.c_size_t]
    fn.restype = ctypes.c_int
    return fn


def trim_heap() -> bool:
    """Return the allocator's free pages to the system; True if some memory was released."""
    fn = _malloc_trim()
    return bool(fn(0)) if fn is not None else False

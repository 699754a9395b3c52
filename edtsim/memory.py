"""Handing memory freed during a long run back to the system (glibc's ``malloc_trim``).

A run frees and allocates megabytes every simulated day — the recorder's chunks come and go,
model calls make and drop temporary arrays — and glibc's allocator keeps part of what is freed
inside its heap instead of returning it. (The environment's day grids, the largest part, are
anonymous memory maps that go back to the system when a grid is evicted:
:mod:`components.models.daygrid`.) ``malloc_trim(0)`` releases every whole free page of the
heap (``madvise``) and costs milliseconds; :class:`edtsim.runner.HeapTrimObserver` calls
:func:`trim_heap` once per simulated day (``docs/performance.md``, *Thirty days at 400 km*).
It changes no value.  Elsewhere than glibc it does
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

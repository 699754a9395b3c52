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

:class:`SpilledColumns` keeps a run's long per-step series (the summary's, for eq. 137) in a
temporary file instead of the heap, read back once at the end.
"""

from __future__ import annotations

import ctypes
import functools
import os
import tempfile
import weakref
from array import array

import numpy as np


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


class SpilledColumns:
    """Append-only columns of per-step numbers kept out of the process's memory but for one block.

    A run's summary needs a few series whole at its end (eq. 137's leveled power: time, load
    power, phase — :class:`edtsim.analysis.SummaryAccumulator`), 17 bytes a step, 4.4 MB for 30
    days at dt = 10 s.  The last ``block`` values of each column are held in :class:`array.array`
    objects (``typecodes``: one :mod:`array` type code per column); each full block goes, as its
    bytes, to an unnamed temporary file (:func:`tempfile.TemporaryFile`, created at the first full
    block: a run shorter than a block writes nothing), and :meth:`arrays` reads everything back.
    The values and their order are exactly those appended.  Where no temporary file can be made
    (a read-only or full disk) the columns stay in memory.
    """

    def __init__(self, typecodes: str, block: int = 8192) -> None:
        if not typecodes or any(c not in "bBhHiIlLqQfd" for c in typecodes):
            raise ValueError(f"typecodes = {typecodes!r}: one array type code per column, from 'bBhHiIlLqQfd'")
        if int(block) < 1:
            raise ValueError(f"block = {block!r}: must be ≥ 1 values")
        self.block = int(block)
        self._columns = [array(c) for c in typecodes]
        self._dtypes = [np.dtype(a.typecode) for a in self._columns]
        self._file = None
        self._in_memory = False  # no temporary file could be made: every value stays in the arrays
        self._spilled = 0  # values per column in the file

    def append(self, *values) -> None:
        """Add one value to every column (in the order of ``typecodes``)."""
        for column, v in zip(self._columns, values, strict=True):
            column.append(v)
        if len(self._columns[0]) >= self.block and not self._in_memory:
            self._spill()

    def extend(self, *columns) -> None:
        """Add many values to every column: one bytes-like object per column, the values' machine
        bytes of its type code (all of the same length in values), as :meth:`append` of each in turn."""
        sizes = [memoryview(c).nbytes / d.itemsize for c, d in zip(columns, self._dtypes)]
        if len(columns) != len(self._columns) or len(set(sizes)) > 1:
            raise ValueError(f"extend: {len(self._columns)} columns of as many values each wanted, got {sizes}")
        for column, data in zip(self._columns, columns):
            column.frombytes(data)
        while len(self._columns[0]) >= self.block and not self._in_memory:
            self._spill()

    def _spill(self) -> None:
        """Write the first block of every column to the file."""
        if self._file is None:
            try:
                self._file = tempfile.TemporaryFile(prefix="edtsim-series-")
            except OSError:
                self._in_memory = True
                return
            weakref.finalize(self, self._file.close)
        self._file.seek(0, os.SEEK_END)
        for column in self._columns:
            self._file.write(column[: self.block].tobytes())
            del column[: self.block]
        self._spilled += self.block

    def __len__(self) -> int:
        return self._spilled + len(self._columns[0])

    def arrays(self) -> list[np.ndarray]:
        """Every column as a NumPy array (a copy: the columns can still grow)."""
        spilled: list[np.ndarray] = [np.zeros(0, dtype=d) for d in self._dtypes]
        if self._spilled:
            self._file.seek(0)
            layout = np.dtype([(f"c{i}", d, (self.block,)) for i, d in enumerate(self._dtypes)])
            blocks = np.frombuffer(self._file.read(), dtype=layout)
            spilled = [blocks[f"c{i}"].ravel() for i in range(len(self._dtypes))]
        return [np.concatenate([s, np.frombuffer(c, dtype=d)]) for s, c, d in zip(spilled, self._columns, self._dtypes)]

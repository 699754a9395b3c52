"""Compiled kernel of the run summary's per-sample work (:meth:`edtsim.analysis.SummaryAccumulator._add`).

:class:`Accumulator` holds, in C arrays, what the pure path keeps in Python objects: per
time-weighted statistic (in the order of ``edtsim.analysis._STATS``) the trapezoid
sums ``wsum`` and ``w``, the count, the plain sum, min, max, first and last value; the previous
sample's statistics and values (the first half of the next interval's trapezoid); the two
least-squares fits (semimajor axis, unwrapped argument of perigee), the eccentricity's
statistic, the three unwrapped angles, the last values of the battery's energy sums and state of
charge; and eq. 137's per-sample series (time, load power, phase), in a buffer of one block that
is handed, full, to ``sink`` (``edtsim.memory.SpilledColumns.extend``) — the memory stays one
block whatever the run's length.  :meth:`Accumulator.state` gives all of it back as Python
values; the SummaryAccumulator copies them into its own objects before it builds the summary,
so the summary's fields come from one code path.

Bit-identical to the pure path: the same floating-point operations in the same order
(``wsum += h * v``, ``h = 0.5 * (t - t_prev)``, the previous sample's half before this one's),
the min / max comparisons the pure code makes (``if v < lo: lo = v``; ``min(lo, v)`` is the
same), Python's float ``%`` for the angle unwrap (:func:`py_mod`), ``math.isfinite`` as C's
``isfinite``.  The values of a sample are converted as the pure path converts them: ``None`` and
tuples are "not recorded", an exact ``float`` is read as it is, anything else goes through
Python's own ``float()`` (ints, bools, NumPy scalars, strings — with ``float()``'s own error);
the mode through Python's ``int()``.  Conversions come before any change of the state, in the
pure path's order, so an error leaves the state as the pure path leaves it.

:meth:`Accumulator.add_row` and :meth:`Accumulator.add_values` decline (return False, change
nothing) where the pure path raises its own :class:`~edtsim.sizing.AnalysisError` (a time that is
not finite or not after the previous sample's, a mode that is not one of
``components.modes.Mode``) or the row is not a tuple long enough for the signals read; the
caller then copies the state back (:meth:`state`) and goes on on the pure path.
"""

import builtins

from cpython.bytes cimport PyBytes_FromStringAndSize
from cpython.float cimport PyFloat_AS_DOUBLE, PyFloat_CheckExact
from cpython.list cimport PyList_GET_ITEM, PyList_GET_SIZE
from cpython.long cimport PyLong_AsLongAndOverflow, PyLong_CheckExact
from cpython.mem cimport PyMem_Free, PyMem_Malloc
from cpython.ref cimport PyObject
from cpython.tuple cimport PyTuple_Check, PyTuple_CheckExact, PyTuple_GET_ITEM, PyTuple_GET_SIZE
from libc.math cimport INFINITY, copysign, fabs, fmod, isfinite

# the layout: the signals read (edtsim.analysis._READ), the statistics (edtsim.analysis._STATS)
cdef enum:
    NREAD = 24  # len(_READ)
    NNUM = 22  # the numbers of a sample: _READ[2:]
    NSTAT = 28  # len(_STATS)
    NMODE = 64  # mode values looked up in a table (components.modes.Mode: 0 … 8)

# the phases (edtsim.analysis._PHASE_*), the table's "not a mode", the category mixed's "by eclipse"
cdef enum:
    PHASE_IDLE = 0
    PHASE_GEN = 1
    PHASE_THR = 2
    NO_MODE = -1
    BY_ECLIPSE = -2

# the numbers of a sample (_READ[2:]) by position
cdef enum:
    P, CUR, EFF, THRUST, SUPPLY, SPEED, AT, EM_AT, VIND, BMAG, N_E, ION,
    PERIOD, A, SOC, ECC, INC, RAAN, AOP, UNSERVED, SPILLED, EXTERNAL

#: the numbers whose last value is kept (the pure path's last-values dict), in the order of state()["last"]
cdef int LAST_OF[4]
LAST_OF[:] = [UNSERVED, SPILLED, EXTERNAL, SOC]
#: the numbers of statistics 2 … 13 (_STATS), each taken as it is whenever it is there
cdef enum:
    NPLAIN = 12
cdef int PLAIN_OF[NPLAIN]
PLAIN_OF[:] = [VIND, BMAG, N_E, ION, AT, EM_AT, PERIOD, A, SPEED, SOC, THRUST, SUPPLY]

cdef object _float = builtins.float  # Python's own float() and int(), called for the other types
cdef object _int = builtins.int
cdef double PI = 3.141592653589793  # math.pi
cdef double TWO_PI = 2.0 * PI


cdef inline double py_mod(double x, double y):
    """Python's float ``x % y`` for y ≠ 0 (CPython's float_rem)."""
    cdef double m = fmod(x, y)
    if m != 0.0 or m != m:  # NaN is true, as C's ``if (mod)``
        if (y < 0.0) != (m < 0.0):
            m += y
    else:
        m = copysign(0.0, y)
    return m


cdef inline int number(PyObject* p, double* out) except -1:
    """0 for "not recorded" (None or a tuple), else 1 and the value as the pure path's ``float(v)``."""
    cdef object v
    out[0] = 0.0
    if p == <PyObject*>None:
        return 0
    v = <object>p
    if PyFloat_CheckExact(v):
        out[0] = PyFloat_AS_DOUBLE(v)
        return 1
    if PyTuple_Check(v):
        return 0
    out[0] = PyFloat_AS_DOUBLE(_float(v))
    return 1


cdef struct Fit:  # edtsim.analysis._LinearFit
    long long n
    double st, sy, stt, sty, t0


cdef struct Unwrap:  # edtsim.analysis._Unwrap
    bint has_first
    double first, last, change


cdef inline void fit_add(Fit* f, double t, double y):
    cdef double x
    if f.n == 0:
        f.t0 = t
    x = t - f.t0
    f.n += 1
    f.st += x
    f.sy += y
    f.stt += x * x
    f.sty += x * y


cdef inline void unwrap_add(Unwrap* u, double v):
    cdef double d
    if not u.has_first:
        u.first = v
        u.has_first = True
    else:
        d = v - u.last
        u.change += py_mod(d + PI, TWO_PI) - PI
    u.last = v


cdef inline object opt(bint has, double v):
    return v if has else None


cdef tuple fit_state(Fit* f):
    return (f.n, f.st, f.sy, f.stt, f.sty, opt(f.n > 0, f.t0))


cdef tuple unwrap_state(Unwrap* u):
    return (opt(u.has_first, u.first), opt(u.has_first, u.last), u.change)


cdef class Accumulator:
    """The per-sample state of one SummaryAccumulator (see the module's docstring).

    ``index``: for each signal of ``edtsim.analysis._READ``, its position in the rows given to
    :meth:`add_row` (−1: not recorded, read as None); ``mode_phase``: mode value → phase for every
    mode; ``none_phase``: the phase of a sample without a mode (the run's category:
    ``PHASE_*``, or −2 for "generating in eclipse, thrusting in sunlight"); ``block``: the
    series buffer's length; ``sink(t, p, phase)``: takes a full buffer, as three ``bytes``
    (float64, float64, int8 values).
    """

    cdef double wsum[NSTAT]
    cdef double w[NSTAT]
    cdef long long n[NSTAT]
    cdef double total[NSTAT]
    cdef double lo[NSTAT]
    cdef double hi[NSTAT]
    cdef double first[NSTAT]
    cdef double last[NSTAT]
    cdef bint prev_has[NSTAT]
    cdef double prev_v[NSTAT]
    cdef bint started
    cdef double t_first, t_prev
    cdef bint has_load_power
    cdef Fit fit_a, fit_aop
    cdef long long ecc_n
    cdef double ecc_total, ecc_lo, ecc_hi, ecc_first, ecc_last
    cdef Unwrap inc, raan, aop
    cdef bint last_has[4]
    cdef double last_v[4]
    cdef Py_ssize_t index[NREAD]
    cdef Py_ssize_t row_len  # a row must have more items than the largest index
    cdef signed char mode_phase[NMODE]
    cdef int none_phase
    cdef double* buf_t
    cdef double* buf_p
    cdef signed char* buf_phase
    cdef Py_ssize_t nbuf, block
    cdef object sink

    def __cinit__(self, index, mode_phase, int none_phase, Py_ssize_t block, sink):
        cdef Py_ssize_t j, i
        if len(index) != NREAD:
            raise ValueError(f"index: {len(index)} positions, one per signal read ({NREAD}) wanted")
        if block < 1:
            raise ValueError(f"block = {block}: must be ≥ 1 samples")
        if none_phase not in (PHASE_IDLE, PHASE_GEN, PHASE_THR, BY_ECLIPSE):
            raise ValueError(f"none_phase = {none_phase}: must be 0, 1, 2 or -2")
        self.row_len = 0
        for j in range(NREAD):
            self.index[j] = index[j]
            if self.index[j] < -1:
                raise ValueError(f"index[{j}] = {self.index[j]}: must be a position ≥ 0 or -1")
            if self.index[j] + 1 > self.row_len:
                self.row_len = self.index[j] + 1
        for i in range(NMODE):
            self.mode_phase[i] = NO_MODE
        for m, phase in dict(mode_phase).items():
            if not 0 <= m < NMODE or phase not in (PHASE_IDLE, PHASE_GEN, PHASE_THR):
                raise ValueError(f"mode_phase[{m!r}] = {phase!r}: a mode in [0, {NMODE}) → a phase 0, 1 or 2")
            self.mode_phase[m] = phase
        self.none_phase = none_phase
        for i in range(NSTAT):
            self.wsum[i] = 0.0
            self.w[i] = 0.0
            self.n[i] = 0
            self.total[i] = 0.0
            self.lo[i] = INFINITY
            self.hi[i] = -INFINITY
            self.first[i] = 0.0
            self.last[i] = 0.0
            self.prev_has[i] = False
            self.prev_v[i] = 0.0
        self.started = False
        self.t_first = self.t_prev = 0.0
        self.has_load_power = False
        self.fit_a = Fit(0, 0.0, 0.0, 0.0, 0.0, 0.0)
        self.fit_aop = Fit(0, 0.0, 0.0, 0.0, 0.0, 0.0)
        self.ecc_n = 0
        self.ecc_total = 0.0
        self.ecc_lo = INFINITY
        self.ecc_hi = -INFINITY
        self.ecc_first = self.ecc_last = 0.0
        self.inc = Unwrap(False, 0.0, 0.0, 0.0)
        self.raan = Unwrap(False, 0.0, 0.0, 0.0)
        self.aop = Unwrap(False, 0.0, 0.0, 0.0)
        for i in range(4):
            self.last_has[i] = False
            self.last_v[i] = 0.0
        self.block = block
        self.nbuf = 0
        self.sink = sink
        self.buf_t = <double*>PyMem_Malloc(block * sizeof(double))
        self.buf_p = <double*>PyMem_Malloc(block * sizeof(double))
        self.buf_phase = <signed char*>PyMem_Malloc(block * sizeof(signed char))
        if self.buf_t == NULL or self.buf_p == NULL or self.buf_phase == NULL:
            raise MemoryError(f"series buffer of {block} samples")

    def __dealloc__(self):
        PyMem_Free(self.buf_t)
        PyMem_Free(self.buf_p)
        PyMem_Free(self.buf_phase)

    def add_row(self, t_s, row):
        """One sample, its values at the positions ``index`` of ``row`` (a tuple); False: declined."""
        cdef PyObject* vals[NREAD]
        cdef Py_ssize_t j, i
        if not PyTuple_CheckExact(row) or PyTuple_GET_SIZE(row) < self.row_len:
            return False
        for j in range(NREAD):
            i = self.index[j]
            vals[j] = PyTuple_GET_ITEM(row, i) if i >= 0 else <PyObject*>None
        return self._add(t_s, vals) == 1

    def add_values(self, t_s, list raw):
        """One sample, the values of ``edtsim.analysis._READ`` in that order (a list); False: declined."""
        cdef PyObject* vals[NREAD]
        cdef Py_ssize_t j
        if raw is None or PyList_GET_SIZE(raw) != NREAD:
            return False
        for j in range(NREAD):
            vals[j] = PyList_GET_ITEM(raw, j)
        return self._add(t_s, vals) == 1

    cdef int _add(self, object t_s, PyObject** vals) except -1:
        cdef double t, h, v
        cdef double x[NNUM]
        cdef bint has[NNUM]
        cdef double c[NSTAT]
        cdef bint on[NSTAT]
        cdef int phase, j, i, overflow = 0
        cdef long m
        cdef bint gen, thr, thrusting, operating
        cdef object mode

        # ---- the pure path's checks and conversions, in its order, before any change ----------
        t = PyFloat_AS_DOUBLE(t_s) if PyFloat_CheckExact(t_s) else PyFloat_AS_DOUBLE(_float(t_s))
        if not isfinite(t) or (self.started and not t > self.t_prev):
            return 0  # the pure path raises its error
        if vals[0] != <PyObject*>None:
            mode = <object>vals[0]
            if not PyLong_CheckExact(mode):
                mode = _int(mode)
            m = PyLong_AsLongAndOverflow(mode, &overflow)
            if overflow or m < 0 or m >= NMODE or self.mode_phase[m] == NO_MODE:
                return 0  # not a mode: the pure path raises its error
            phase = self.mode_phase[m]
        elif self.none_phase == BY_ECLIPSE:
            phase = PHASE_GEN if <object>vals[1] else PHASE_THR
        else:
            phase = self.none_phase
        for j in range(NNUM):
            has[j] = number(vals[j + 2], &x[j])

        # ---- the statistics of this sample (the order of _STATS; on: applies, finite) ----
        if has[P]:
            self.has_load_power = True
        gen = phase == PHASE_GEN
        thr = phase == PHASE_THR
        thrusting = thr and has[THRUST] and x[THRUST] > 0.0
        operating = has[CUR] and x[CUR] != 0.0
        on[0] = has[CUR]; c[0] = x[CUR]
        on[1] = has[CUR]; c[1] = fabs(x[CUR])
        for j in range(NPLAIN):  # statistics 2 … 13: a number as it is
            on[2 + j] = has[PLAIN_OF[j]]; c[2 + j] = x[PLAIN_OF[j]]
        on[14] = True; c[14] = 1.0 if gen else 0.0
        on[15] = True; c[15] = 1.0 if thr else 0.0
        on[16] = True; c[16] = 1.0 if thrusting else 0.0
        on[17] = gen and has[P]; c[17] = x[P]
        on[18] = gen and has[EFF]; c[18] = x[EFF]
        on[19] = gen and has[AT] and has[SPEED]
        c[19] = x[AT] * x[SPEED] if on[19] else 0.0
        on[20] = thr and has[THRUST]; c[20] = x[THRUST]
        on[21] = thr and has[SUPPLY]; c[21] = x[SUPPLY]
        on[22] = thr and has[AT] and has[SPEED]
        c[22] = x[AT] * x[SPEED] if on[22] else 0.0
        on[23] = thrusting and has[THRUST]; c[23] = x[THRUST]
        on[24] = thrusting and has[SUPPLY]; c[24] = x[SUPPLY]
        on[25] = thrusting and has[EFF]; c[25] = x[EFF]
        on[26] = thrusting and has[EM_AT] and has[SPEED]
        c[26] = x[EM_AT] * x[SPEED] if on[26] else 0.0
        on[27] = operating and (gen or thrusting) and has[EFF]; c[27] = x[EFF]

        # ---- trapezoid: the previous sample's half, then this one's (h = 0 at the first) -----
        h = 0.5 * (t - self.t_prev) if self.started else 0.0
        for i in range(NSTAT):
            if self.prev_has[i]:
                self.wsum[i] += h * self.prev_v[i]
                self.w[i] += h
            on[i] = on[i] and isfinite(c[i])
            if on[i]:
                v = c[i]
                self.wsum[i] += h * v
                self.w[i] += h
                if self.n[i] == 0:
                    self.first[i] = v
                self.n[i] += 1
                self.total[i] += v
                if v < self.lo[i]:
                    self.lo[i] = v
                if v > self.hi[i]:
                    self.hi[i] = v
                self.last[i] = v
            self.prev_has[i] = on[i]
            self.prev_v[i] = c[i]
        if not self.started:
            self.t_first = t
            self.started = True
        self.t_prev = t

        # ---- fits, eccentricity, angles, last values -----------------------------------------
        if has[A]:
            fit_add(&self.fit_a, t, x[A])
        if has[ECC]:
            v = x[ECC]
            if self.ecc_n == 0:
                self.ecc_first = v
            self.ecc_n += 1
            self.ecc_total += v
            if v < self.ecc_lo:  # min(lo, v)
                self.ecc_lo = v
            if v > self.ecc_hi:  # max(hi, v)
                self.ecc_hi = v
            self.ecc_last = v
        if has[INC]:
            unwrap_add(&self.inc, x[INC])
        if has[RAAN]:
            unwrap_add(&self.raan, x[RAAN])
        if has[AOP]:
            unwrap_add(&self.aop, x[AOP])
            fit_add(&self.fit_aop, t, self.aop.first + self.aop.change)
        for j in range(4):
            if has[LAST_OF[j]]:
                self.last_has[j] = True
                self.last_v[j] = x[LAST_OF[j]]

        # ---- eq. 137's series ---------------------------------------------------------------
        self.buf_t[self.nbuf] = t
        self.buf_p[self.nbuf] = x[P] if has[P] and isfinite(x[P]) else 0.0
        self.buf_phase[self.nbuf] = <signed char>phase
        self.nbuf += 1
        if self.nbuf == self.block:
            self.flush()
        return 1

    cpdef flush(self):
        """Hand the buffered series to ``sink`` (nothing when it is empty)."""
        cdef Py_ssize_t k = self.nbuf
        if k == 0:
            return
        self.nbuf = 0
        self.sink(
            PyBytes_FromStringAndSize(<char*>self.buf_t, k * <Py_ssize_t>sizeof(double)),
            PyBytes_FromStringAndSize(<char*>self.buf_p, k * <Py_ssize_t>sizeof(double)),
            PyBytes_FromStringAndSize(<char*>self.buf_phase, k),
        )

    def state(self):
        """Everything but the series (:meth:`flush` hands that over), as the pure path's values.

        A dict: ``stats`` — per statistic of ``_STATS`` (wsum, w, n, total, lo, hi, first,
        last), first / last None before the first value; ``prev`` — (statistic's position,
        value) of the last sample; ``t_first`` / ``t_prev`` (None before the first sample);
        ``has_load_power``; ``fit_a`` / ``fit_aop`` — (n, st, sy, stt, sty, t0); ``ecc`` — as a
        statistic; ``inc`` / ``raan`` / ``aop`` — (first, last, change); ``last`` — the last
        energy unserved, spilled, external and state of charge (None: never recorded).
        """
        cdef Py_ssize_t i
        stats = [
            (
                self.wsum[i], self.w[i], self.n[i], self.total[i], self.lo[i], self.hi[i],
                opt(self.n[i] > 0, self.first[i]), opt(self.n[i] > 0, self.last[i]),
            )
            for i in range(NSTAT)
        ]
        has_ecc = self.ecc_n > 0
        return {
            "stats": stats,
            "prev": [(i, self.prev_v[i]) for i in range(NSTAT) if self.prev_has[i]],
            "t_first": opt(self.started, self.t_first),
            "t_prev": opt(self.started, self.t_prev),
            "has_load_power": self.has_load_power,
            "fit_a": fit_state(&self.fit_a),
            "fit_aop": fit_state(&self.fit_aop),
            "ecc": (
                0.0, 0.0, self.ecc_n, self.ecc_total, self.ecc_lo, self.ecc_hi,
                opt(has_ecc, self.ecc_first), opt(has_ecc, self.ecc_last),
            ),
            "inc": unwrap_state(&self.inc),
            "raan": unwrap_state(&self.raan),
            "aop": unwrap_state(&self.aop),
            "last": tuple([opt(self.last_has[j], self.last_v[j]) for j in range(4)]),
        }

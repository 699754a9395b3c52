# cython: language_level=3
"""The FMU transport's per-step host path in C: set the inputs, fmi2DoStep, read the outputs.

:class:`Advance` does what :meth:`edtsim.transports.fmu.FmuHandle.stepper`'s Python
``advance`` does, with the same FMI calls in the same order and the same values: one
``fmi2Set<Type>`` per FMI type of the inputs (Real, then Integer, then Boolean; an Integer or
Boolean call that carries what it carried last is not made again), ``fmi2DoStep(t, h)`` with
``t = t_ns / 1e9`` computed by Python, one ``fmi2Get<Type>`` per type of the outputs, and the
tuple of every declared output in declared order (a vector as a 3-tuple, a Boolean as
``True``/``False``).  The functions are called through the pointers of the library fmpy loaded,
with the GIL released around each call, as ctypes releases it.  It serves handles whose inputs
and outputs are all Real, Integer or Boolean (the Python path serves the others: Enumerations,
Strings).  A status above ``fmi2Warning`` goes to the handle's ``_raise``, as in Python.

Built by ``setup.py`` (optional, like the kernels); without it, or with ``EDTSIM_KERNELS=0``,
the Python ``advance`` runs (docs/fmu.md, "Speed").
"""

from cpython.float cimport PyFloat_FromDouble
from cpython.long cimport PyLong_FromLong
from cpython.ref cimport Py_INCREF
from cpython.tuple cimport PyTuple_New, PyTuple_SET_ITEM
from libc.stdlib cimport calloc, free
from libc.string cimport memcmp, memcpy

ctypedef unsigned int fmi2ValueReference
ctypedef int (*set_real_t)(void *, const fmi2ValueReference *, size_t, const double *) noexcept nogil
ctypedef int (*set_int_t)(void *, const fmi2ValueReference *, size_t, const int *) noexcept nogil
ctypedef int (*get_real_t)(void *, const fmi2ValueReference *, size_t, double *) noexcept nogil
ctypedef int (*get_int_t)(void *, const fmi2ValueReference *, size_t, int *) noexcept nogil
ctypedef int (*do_step_t)(void *, double, double, int) noexcept nogil

#: the FMI types served, by their index in the per-type arrays
TYPES = ("Real", "Integer", "Boolean")
cdef enum:
    REAL = 0
    INTEGER = 1
    BOOLEAN = 2
    FMI2_WARNING = 1

cdef class Advance:
    """``advance(values, t_ns) -> outputs`` of one FMU handle (see the module docstring).

    Parameters
    ----------
    handle:
        The :class:`~edtsim.transports.fmu.FmuHandle` (its ``_dead``, ``_terminated``,
        ``_writer``, ``_t_ns``, ``_alive`` and ``_raise`` are used as its Python path uses them).
    component:
        The instance (``fmi2Component``) as an address.
    functions:
        Addresses of ``fmi2SetReal``, ``fmi2SetInteger``, ``fmi2SetBoolean``, ``fmi2DoStep``,
        ``fmi2GetReal``, ``fmi2GetInteger``, ``fmi2GetBoolean``.
    set_vrs, get_vrs:
        Per type (Real, Integer, Boolean), the value references of its one call (empty: none).
    inputs, outputs:
        Per value given / returned, in order: ``(type, slot, is_vector)``, the slot its first
        element takes in its type's call.
    dt_ns, h:
        The step size in ns and in seconds (``dt_ns / 1e9``).
    """

    cdef object handle
    cdef void *c
    cdef set_real_t set_real
    cdef set_int_t set_int[3]
    cdef do_step_t do_step
    cdef get_real_t get_real
    cdef get_int_t get_int[3]
    cdef size_t n_set[3]
    cdef size_t n_get[3]
    cdef fmi2ValueReference *set_vr[3]
    cdef fmi2ValueReference *get_vr[3]
    cdef double *set_real_buf
    cdef double *get_real_buf
    cdef int *set_int_buf[3]
    cdef int *held[3]
    cdef bint held_valid[3]
    cdef int *get_int_buf[3]
    cdef Py_ssize_t n_in, n_out
    cdef int *in_spec
    cdef int *out_spec
    cdef object dt_ns
    cdef double h

    def __cinit__(self, handle, size_t component, functions, set_vrs, get_vrs, inputs, outputs, dt_ns, double h):
        cdef size_t t, i, n
        self.handle = handle
        self.c = <void *>component
        f = [int(x) for x in functions]
        self.set_real = <set_real_t><size_t>f[0]
        self.set_int[INTEGER] = <set_int_t><size_t>f[1]
        self.set_int[BOOLEAN] = <set_int_t><size_t>f[2]
        self.do_step = <do_step_t><size_t>f[3]
        self.get_real = <get_real_t><size_t>f[4]
        self.get_int[INTEGER] = <get_int_t><size_t>f[5]
        self.get_int[BOOLEAN] = <get_int_t><size_t>f[6]
        for t in range(3):
            n = self.n_set[t] = len(set_vrs[t])
            self.set_vr[t] = <fmi2ValueReference *>calloc(n + 1, sizeof(fmi2ValueReference))
            for i in range(n):
                self.set_vr[t][i] = set_vrs[t][i]
            n = self.n_get[t] = len(get_vrs[t])
            self.get_vr[t] = <fmi2ValueReference *>calloc(n + 1, sizeof(fmi2ValueReference))
            for i in range(n):
                self.get_vr[t][i] = get_vrs[t][i]
            if t != REAL:
                self.set_int_buf[t] = <int *>calloc(self.n_set[t] + 1, sizeof(int))
                self.held[t] = <int *>calloc(self.n_set[t] + 1, sizeof(int))
                self.get_int_buf[t] = <int *>calloc(self.n_get[t] + 1, sizeof(int))
        self.set_real_buf = <double *>calloc(self.n_set[REAL] + 1, sizeof(double))
        self.get_real_buf = <double *>calloc(self.n_get[REAL] + 1, sizeof(double))
        self.n_in, self.n_out = len(inputs), len(outputs)
        self.in_spec = <int *>calloc(3 * self.n_in + 1, sizeof(int))
        self.out_spec = <int *>calloc(3 * self.n_out + 1, sizeof(int))
        for i, (t, slot, vec) in enumerate(inputs):
            self.in_spec[3 * i], self.in_spec[3 * i + 1], self.in_spec[3 * i + 2] = t, slot, vec
        for i, (t, slot, vec) in enumerate(outputs):
            self.out_spec[3 * i], self.out_spec[3 * i + 1], self.out_spec[3 * i + 2] = t, slot, vec
        self.dt_ns = dt_ns
        self.h = h

    def __dealloc__(self):
        for t in range(3):
            free(self.set_vr[t])
            free(self.get_vr[t])
            free(self.set_int_buf[t])
            free(self.held[t])
            free(self.get_int_buf[t])
        free(self.set_real_buf)
        free(self.get_real_buf)
        free(self.in_spec)
        free(self.out_spec)

    def forget(self):
        """Send every Integer and Boolean again at the next call (another writer, a restored state)."""
        self.held_valid[INTEGER] = self.held_valid[BOOLEAN] = False

    cdef int _fill(self, values) except -1:
        cdef Py_ssize_t i, k
        cdef int t, slot
        for i in range(self.n_in):
            t, slot = self.in_spec[3 * i], self.in_spec[3 * i + 1]
            x = values[i]
            if self.in_spec[3 * i + 2]:
                for k in range(3):
                    self.set_real_buf[slot + k] = x[k]
            elif t == REAL:
                self.set_real_buf[slot] = x
            else:
                self.set_int_buf[t][slot] = x
        return 0

    cdef int _set(self, values) except -1:
        cdef int status = 0
        cdef int t
        cdef size_t n
        handle = self.handle
        if handle._writer is not self:
            self.forget()
            handle._writer = self
        try:
            self._fill(values)
        except (TypeError, IndexError, ValueError, OverflowError) as exc:
            from components.contract import StepError

            raise StepError(handle.name, handle._t_ns, f"bad input value: {exc}") from exc
        if self.n_set[REAL]:
            with nogil:
                status = self.set_real(self.c, self.set_vr[REAL], self.n_set[REAL], self.set_real_buf)
            if status > FMI2_WARNING:
                handle._raise("fmi2SetReal", status)
        for t in range(INTEGER, BOOLEAN + 1):
            n = self.n_set[t]
            if n == 0 or (self.held_valid[t] and memcmp(self.held[t], self.set_int_buf[t], n * sizeof(int)) == 0):
                continue
            self.held_valid[t] = False
            with nogil:
                status = self.set_int[t](self.c, self.set_vr[t], n, self.set_int_buf[t])
            if status > FMI2_WARNING:
                self.forget()
                handle._raise("fmi2SetInteger" if t == INTEGER else "fmi2SetBoolean", status)
            memcpy(self.held[t], self.set_int_buf[t], n * sizeof(int))
            self.held_valid[t] = True
        return 0

    cdef tuple _read(self):
        cdef int status = 0
        cdef int t, slot
        cdef Py_ssize_t i
        cdef double *r = self.get_real_buf
        if self.n_get[REAL]:
            with nogil:
                status = self.get_real(self.c, self.get_vr[REAL], self.n_get[REAL], r)
            if status > FMI2_WARNING:
                self.handle._raise("fmi2GetReal", status)
        for t in range(INTEGER, BOOLEAN + 1):
            if self.n_get[t]:
                with nogil:
                    status = self.get_int[t](self.c, self.get_vr[t], self.n_get[t], self.get_int_buf[t])
                if status > FMI2_WARNING:
                    self.handle._raise("fmi2GetInteger" if t == INTEGER else "fmi2GetBoolean", status)
        out = PyTuple_New(self.n_out)
        for i in range(self.n_out):
            t, slot = self.out_spec[3 * i], self.out_spec[3 * i + 1]
            if self.out_spec[3 * i + 2]:
                x = (PyFloat_FromDouble(r[slot]), PyFloat_FromDouble(r[slot + 1]), PyFloat_FromDouble(r[slot + 2]))
            elif t == REAL:
                x = PyFloat_FromDouble(r[slot])
            elif t == INTEGER:
                x = PyLong_FromLong(self.get_int_buf[INTEGER][slot])
            else:
                x = self.get_int_buf[BOOLEAN][slot] != 0
            Py_INCREF(x)
            PyTuple_SET_ITEM(out, i, x)
        return out

    def __call__(self, values, t_ns):
        cdef int status = 0
        cdef double t
        handle = self.handle
        if handle._dead or handle._terminated:
            handle._alive("step")
        if self.n_in:
            self._set(values)
        handle._t_ns = t_ns
        t = t_ns / 1000000000  # Python's true division of the int, as the Python path computes it
        with nogil:
            status = self.do_step(self.c, t, self.h, 1)
        if status > FMI2_WARNING:
            handle._raise("fmi2DoStep", status)
        handle._t_ns = t_ns + self.dt_ns
        return self._read()

# cython: language_level=3
"""Compiled per-step wrapper of the in-process master (``Component.stepper`` in
components/contract.py): the same contract, every check included, as the pure-Python closure
``advance`` it stands behind, in one C call:

* the inputs with a declared range checked (exact floats compared in C) and those with choices
  (``value in choices``, as the closure tests it); anything else, or a value outside, goes to the
  pure ``check``, which raises :meth:`Component.set_inputs`' error or lets it pass exactly as the
  closure does;
* the values stored in ``inputs`` (``inputs.update(zip(names, values))``);
* the physics ``_step(t_ns, dt_ns)``, an ``EdtsimError`` re-raised as it is and the failures of
  ``_STEP_FAILURES`` turned into the ``StepError`` naming the component and ``t_ns``;
* the outputs read in declared order into a tuple (a missing one: the pure reader, which raises
  its KeyError after ``_refuse_non_finite``);
* every number of them checked finite (floats, and the floats of 3-vectors, in C; a value of any
  other type through the pure ``finite``); a non-finite output raises the ``StepError`` of
  ``_refuse_non_finite``;
* ``time_ns`` advanced.

Nothing here changes a value: the physics runs as it does under the closure.
"""

from cpython.dict cimport PyDict_GetItem, PyDict_SetItem
from cpython.float cimport PyFloat_AS_DOUBLE, PyFloat_CheckExact
from cpython.list cimport PyList_CheckExact, PyList_GET_ITEM, PyList_GET_SIZE
from cpython.object cimport PyObject
from cpython.tuple cimport PyTuple_CheckExact, PyTuple_GET_ITEM, PyTuple_GET_SIZE, PyTuple_New, PyTuple_SET_ITEM
from cpython.ref cimport Py_INCREF
from libc.math cimport isfinite
from libc.stdlib cimport free, malloc


cdef inline object _item(object values, Py_ssize_t i):
    """values[i] of an exact tuple or list (borrowed → new reference), else values[i]."""
    if PyTuple_CheckExact(values):
        return <object> PyTuple_GET_ITEM(values, i)
    if PyList_CheckExact(values):
        return <object> PyList_GET_ITEM(values, i)
    return values[i]


cdef inline int _number_finite(object v) noexcept:
    """1: a finite float, a bool or an int; 0: a non-finite float; -1: another type."""
    if PyFloat_CheckExact(v):
        return 1 if isfinite(PyFloat_AS_DOUBLE(v)) else 0
    if type(v) is bool or type(v) is int:
        return 1
    return -1


cdef class Advance:
    """``(values, t_ns) → outputs`` of one component (see the module docstring)."""

    cdef object component, check, get, finite, physics, name, dt_ns
    cdef object edtsim_error, failures, step_error
    cdef tuple names, out_names, choices
    cdef Py_ssize_t n_in, n_out, n_bounds
    cdef Py_ssize_t *bound_index
    cdef double *lo
    cdef double *hi

    def __cinit__(
        self, component, tuple names, check, tuple bounds, tuple choices, tuple out_names, get, finite, physics,
        name, dt_ns, edtsim_error, failures, step_error,
    ):
        """``bounds``: ((position, min, max), …) of the ranged inputs, ``choices``: ((position,
        allowed values), …) — what ``check`` tests."""
        cdef Py_ssize_t j
        self.component = component
        self.names = names
        self.n_in = len(names)
        self.check = check
        self.choices = choices
        self.n_bounds = len(bounds)
        self.bound_index = <Py_ssize_t *> malloc(max(self.n_bounds, 1) * sizeof(Py_ssize_t))
        self.lo = <double *> malloc(max(self.n_bounds, 1) * sizeof(double))
        self.hi = <double *> malloc(max(self.n_bounds, 1) * sizeof(double))
        if self.bound_index == NULL or self.lo == NULL or self.hi == NULL:
            raise MemoryError()
        for j in range(self.n_bounds):
            self.bound_index[j] = bounds[j][0]
            self.lo[j] = bounds[j][1]
            self.hi[j] = bounds[j][2]
        self.out_names = out_names
        self.n_out = len(out_names)
        self.get = get
        self.finite = finite
        self.physics = physics
        self.name = name
        self.dt_ns = dt_ns
        self.edtsim_error = edtsim_error
        self.failures = failures
        self.step_error = step_error

    def __dealloc__(self):
        free(self.bound_index)
        free(self.lo)
        free(self.hi)

    cdef void _check(self, object values) except *:
        cdef Py_ssize_t j
        cdef object v
        cdef double x
        for j in range(self.n_bounds):
            v = values[self.bound_index[j]]
            if not PyFloat_CheckExact(v):
                self.check(values)  # the pure check decides (an int, a bool, another number type)
                return
            x = PyFloat_AS_DOUBLE(v)
            if not (self.lo[j] <= x <= self.hi[j]):
                self.check(values)  # raises, naming each bad value
                return
        for i, allowed in self.choices:
            if values[i] not in allowed:
                self.check(values)
                return

    cdef void _store(self, object values) except *:
        inputs = self.component.inputs
        cdef Py_ssize_t i
        if (
            type(inputs) is dict
            and (PyTuple_CheckExact(values) or PyList_CheckExact(values))
            and len(values) == self.n_in
        ):
            for i in range(self.n_in):
                PyDict_SetItem(inputs, <object> PyTuple_GET_ITEM(self.names, i), _item(values, i))
        else:
            inputs.update(zip(self.names, values))

    cdef object _read(self, dict outputs):
        """The outputs in declared order as a tuple; None if one is missing."""
        cdef tuple outs = PyTuple_New(self.n_out)
        cdef Py_ssize_t i
        cdef PyObject *v
        for i in range(self.n_out):
            v = PyDict_GetItem(outputs, <object> PyTuple_GET_ITEM(self.out_names, i))
            if v == NULL:
                return None
            Py_INCREF(<object> v)
            PyTuple_SET_ITEM(outs, i, <object> v)
        return outs

    cdef int _finite(self, tuple outs) except -2:
        """1 finite, 0 not, -1 undecided here (the pure ``finite`` decides)."""
        cdef Py_ssize_t i, j
        cdef object v
        cdef int f
        for i in range(self.n_out):
            v = <object> PyTuple_GET_ITEM(outs, i)
            if PyTuple_CheckExact(v):
                for j in range(PyTuple_GET_SIZE(v)):
                    f = _number_finite(<object> PyTuple_GET_ITEM(v, j))
                    if f != 1:
                        return f
            else:
                f = _number_finite(v)
                if f != 1:
                    return f
        return 1

    def __call__(self, values, t_ns):
        cdef object outs
        cdef int f
        if self.check is not None:
            self._check(values)
        self._store(values)
        try:
            self.physics(t_ns, self.dt_ns)
        except BaseException as exc:
            if isinstance(exc, self.edtsim_error) or not isinstance(exc, self.failures):
                raise
            raise self.step_error(self.name, t_ns, f"{type(exc).__name__}: {exc}") from exc
        component = self.component
        outputs = component.outputs
        outs = self._read(outputs) if type(outputs) is dict else None
        if outs is None:
            try:
                outs = self.get(outputs)
            except KeyError:  # an output missing: what is there is checked first, as in step
                component._refuse_non_finite(t_ns)
                raise
        f = self._finite(outs) if type(outs) is tuple else -1
        if f == -1:
            f = 1 if self.finite(outs) else 0
        if f == 0:
            component._refuse_non_finite(t_ns)
        component.time_ns = t_ns + self.dt_ns
        return outs

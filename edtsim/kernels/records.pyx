# cython: language_level=3
"""Compiled kernel of the MCAP recorder: the message records of a chunk's steps, written into
the chunk image as the run delivers them (:class:`Encoder`, :meth:`edtsim.recorder.McapRecorder.on_row`),
and the payloads of the scene messages (:func:`fill_payload`, :func:`edtsim.scene.encode_fast`).

The pure reference is :meth:`edtsim.recorder.McapRecorder._block_records` (a NumPy structured
array: ``np.repeat`` of the step template, one column per field, ``tobytes``); this kernel
writes the same bytes step by step, into a buffer that already holds the template of every
step (the constant fields: opcode, record length, channel id, encapsulation, frame ids).  Per record it writes the sequence (``k & 0xFFFFFFFF``), the log and publish time
(``t + offset``, int64 as NumPy adds them), and the payload by type code:

* ``CLOCK``: ``sec, nanosec = divmod(log time, 1e9)`` (floor division, as ``np.divmod``),
  stored as int32 / uint32 (wrapping, as NumPy's assignment casts);
* ``SIM_TIME``: ``float64(t) / 1e9`` (NumPy's int64 / int true division);
* ``FLOAT64``: a float (its bits, NaN, ±inf and −0.0 included), a bool (1.0 / 0.0) or an
  int of magnitude ≤ 2**53 (converted exactly) — what ``np.asarray(col, float64)`` gives;
* ``INT32``: an int or bool within the int32 range;
* ``BOOL``: a bool;
* ``VECTOR3``: the stamp (as ``CLOCK``) and a tuple or list of three numbers (as ``FLOAT64``).

Any other value (an int out of range, a string, a NumPy scalar or array, a row of the wrong
length, a time beyond int64) makes :meth:`Encoder.row` decline (return False): the recorder
keeps that row and the rest of the chunk as they are and runs the pure path on the chunk
(the steps already written read back from the image), which writes the same chunk or raises
its own error (``tests/test_kernel_records.py``).  Little-endian machines only (the caller checks).
"""

from cpython.bool cimport PyBool_Check
from cpython.bytes cimport PyBytes_AS_STRING, PyBytes_FromStringAndSize
from cpython.float cimport PyFloat_AS_DOUBLE, PyFloat_CheckExact
from cpython.list cimport PyList_CheckExact, PyList_GET_ITEM, PyList_GET_SIZE
from cpython.long cimport PyLong_AsLongLongAndOverflow, PyLong_CheckExact
from cpython.object cimport PyObject
from cpython.sequence cimport PySequence_Fast_GET_ITEM
from cpython.tuple cimport PyTuple_CheckExact, PyTuple_GET_ITEM, PyTuple_GET_SIZE
from libc.stdint cimport int32_t, int64_t, uint8_t, uint32_t, uint64_t
from collections import deque

from cpython.mem cimport PyMem_Free, PyMem_Malloc
from libc.math cimport M_PI, asin, atan2, copysign, cos, fabs, fmod, isfinite, isinf, sin, sqrt
from libc.string cimport memcpy

cdef enum:
    K_CLOCK = 0
    K_SIM_TIME = 1
    K_FLOAT64 = 2
    K_INT32 = 3
    K_BOOL = 4
    K_VECTOR3 = 5

#: type codes of the records (edtsim.recorder passes them per channel)
CLOCK, SIM_TIME, FLOAT64, INT32, BOOL, VECTOR3 = K_CLOCK, K_SIM_TIME, K_FLOAT64, K_INT32, K_BOOL, K_VECTOR3

cdef int64_t NS = 1000000000
#: offsets in a Message record (edtsim.mcap_fast.MESSAGE_HEAD_FIELDS): sequence, log time, publish time
cdef Py_ssize_t SEQ = 1 + 8 + 2, LOG = SEQ + 4, PUB = LOG + 8
#: 2**53: every int of at most this magnitude is a double exactly
cdef long long EXACT = 9007199254740992


cdef inline bint as_int(object v, long long* out):
    """An exact int or a bool as a C long long; False if it is neither or does not fit."""
    cdef int overflow = 0
    if PyBool_Check(v):
        out[0] = 1 if v is True else 0
        return True
    if not PyLong_CheckExact(v):
        return False
    out[0] = PyLong_AsLongLongAndOverflow(v, &overflow)
    return overflow == 0


cdef inline bint as_double(object v, double* out):
    """A float, a bool or an int of magnitude ≤ 2**53 as the double NumPy makes of it; else False."""
    cdef long long n = 0
    if PyFloat_CheckExact(v):
        out[0] = PyFloat_AS_DOUBLE(v)
        return True
    if not as_int(v, &n) or n > EXACT or n < -EXACT:
        return False
    out[0] = <double>n
    return True


cdef inline void put_stamp(uint8_t* p, int64_t t):
    """builtin_interfaces/Time of log time ``t``: np.divmod's floor quotient and remainder, cast to int32 / uint32."""
    cdef int64_t q = t // NS
    cdef int64_t r = t - q * NS
    cdef int32_t sec = <int32_t>q
    cdef uint32_t nanosec = <uint32_t>r
    memcpy(p, &sec, 4)
    memcpy(p + 4, &nanosec, 4)


cdef inline bint three(object v, double* out, bint floats_only):
    """A tuple or list of three numbers as doubles — exact floats only, or what :func:`as_double`
    takes; False otherwise (``out`` partly written)."""
    cdef Py_ssize_t i
    cdef object c
    if not (PyTuple_CheckExact(v) and PyTuple_GET_SIZE(v) == 3 or PyList_CheckExact(v) and PyList_GET_SIZE(v) == 3):
        return False
    for i in range(3):
        c = <object>PySequence_Fast_GET_ITEM(v, i)
        if floats_only:
            if not PyFloat_CheckExact(c):
                return False
            out[i] = PyFloat_AS_DOUBLE(c)
        elif not as_double(c, &out[i]):
            return False
    return True


cdef inline bint put_vector(uint8_t* p, object v):
    """x, y, z of a tuple or list of three numbers; False (nothing written) otherwise."""
    cdef double xyz[3]
    if not three(v, xyz, False):
        return False
    memcpy(p, xyz, 24)
    return True


cdef bint encode_row(
    uint8_t* base, object k_obj, object t_obj, object row, int64_t* log_time, long long offset_ns,
    const int* code, const Py_ssize_t* head, const Py_ssize_t* field, const Py_ssize_t* vector,
    Py_ssize_t plans, Py_ssize_t n_values,
):
    """The records of one step (``k``, ``t``, ``row``) into the step image at ``base``, its log time
    into ``log_time``; False (declined; the image partly written) for what the pure path must do."""
    cdef long long k = 0, t_sim = 0, n_int = 0
    cdef int64_t ts
    cdef uint64_t lt
    cdef uint32_t seq
    cdef double x = 0.0
    cdef int32_t i32
    cdef Py_ssize_t j, value = 0
    cdef int c
    cdef uint8_t* rec
    cdef object v
    if not PyLong_CheckExact(k_obj) or not PyLong_CheckExact(t_obj):  # not a bool either
        return False
    if not as_int(k_obj, &k) or not as_int(t_obj, &t_sim):  # beyond int64, as np.fromiter refuses
        return False
    if not PyTuple_CheckExact(row) or PyTuple_GET_SIZE(row) != n_values:
        return False
    ts = <int64_t>(<uint64_t>t_sim + <uint64_t>offset_ns)  # int64 wrap-around, as NumPy's add
    lt = <uint64_t>ts
    seq = <uint32_t><uint64_t>k  # k & 0xFFFFFFFF
    for j in range(plans):
        rec = base + head[j]
        memcpy(rec + SEQ, &seq, 4)
        memcpy(rec + LOG, &lt, 8)
        memcpy(rec + PUB, &lt, 8)
        c = code[j]
        if c == K_CLOCK:
            put_stamp(base + field[j], ts)
            continue
        if c == K_SIM_TIME:
            x = <double>(<int64_t>(<uint64_t>ts - <uint64_t>offset_ns)) / 1e9
            memcpy(base + field[j], &x, 8)
            continue
        v = <object>PyTuple_GET_ITEM(row, value)
        value += 1
        if c == K_FLOAT64:
            if not as_double(v, &x):
                return False
            memcpy(base + field[j], &x, 8)
        elif c == K_INT32:
            if not as_int(v, &n_int) or n_int < -2147483648 or n_int > 2147483647:
                return False
            i32 = <int32_t>n_int
            memcpy(base + field[j], &i32, 4)
        elif c == K_BOOL:
            if not PyBool_Check(v):
                return False
            base[field[j]] = 1 if v is True else 0
        else:  # VECTOR3
            if not put_vector(base + vector[j], v):
                return False
            put_stamp(base + field[j], ts)
    log_time[0] = ts
    return True


cdef class Encoder:
    """The records of a chunk's steps, written step by step as the run delivers them (``row``)
    into the chunk image, their log times into ``times``; the scene samples' values kept aside.

    ``image``: a uint8 array of at least ``capacity`` step images of ``step_size`` bytes, the
    template in each; ``times``: an int64 array of ``capacity``.  Per channel ``j`` (the
    recorder's plans: ``/clock``, the simulation time, then one per value of a row):
    ``code[j]`` (the type codes above), ``head[j]`` the offset of its record in the step,
    ``field[j]`` that of its ``data`` (or ``sec``) field, ``vector[j]`` that of ``x``
    (Vector3Stamped).  ``every`` and ``scene_index``: the steps whose ``k % every == 0`` carry a
    scene sample, whose values are ``row[i] for i in scene_index`` (``every`` 0: no scene).
    """

    cdef object image_obj, times_obj
    cdef uint8_t* image
    cdef int64_t* times
    cdef Py_ssize_t capacity, step_size, plans, n_values, n
    cdef long long offset_ns, every
    cdef int* code
    cdef Py_ssize_t* head
    cdef Py_ssize_t* field
    cdef Py_ssize_t* vector
    cdef object code_obj, head_obj, field_obj, vector_obj
    cdef tuple scene_index
    cdef list scene

    def __init__(
        self, image, times, long long offset_ns, Py_ssize_t step_size, Py_ssize_t capacity,
        code, head, field, vector, long long every, scene_index,
    ):
        cdef uint8_t[::1] image_mv = image
        cdef int64_t[::1] times_mv = times
        cdef int[::1] code_mv = code
        cdef Py_ssize_t[::1] head_mv = head, field_mv = field, vector_mv = vector
        cdef Py_ssize_t j
        self.plans = code_mv.shape[0]
        if image_mv.shape[0] < capacity * step_size or times_mv.shape[0] < capacity or capacity < 1:
            raise ValueError("records.Encoder: the image or the times do not hold the capacity")
        if head_mv.shape[0] != self.plans or field_mv.shape[0] != self.plans or vector_mv.shape[0] != self.plans:
            raise ValueError("records.Encoder: the channel tables differ in length")
        self.image_obj, self.times_obj = image, times
        self.code_obj, self.head_obj, self.field_obj, self.vector_obj = code, head, field, vector
        self.image = &image_mv[0]
        self.times = &times_mv[0]
        self.code = &code_mv[0]
        self.head = &head_mv[0]
        self.field = &field_mv[0]
        self.vector = &vector_mv[0]
        self.offset_ns = offset_ns
        self.step_size = step_size
        self.capacity = capacity
        self.n_values = 0
        for j in range(self.plans):
            if self.code[j] >= K_FLOAT64:
                self.n_values += 1
        self.every = every
        self.scene_index = tuple(scene_index)
        self.n = 0
        self.scene = []

    @property
    def count(self):
        """The steps written since the last :meth:`reset`."""
        return self.n

    def row(self, k, t_ns, row):
        """Write step ``k`` (``t_ns``, the values ``row``) after the others: the steps written
        since :meth:`reset`, or 0 (declined, nothing counted) for a value the pure path must
        encode, or a full image."""
        cdef Py_ssize_t i
        if self.n >= self.capacity:
            return 0
        if not encode_row(
            self.image + self.n * self.step_size, k, t_ns, row, &self.times[self.n], self.offset_ns,
            self.code, self.head, self.field, self.vector, self.plans, self.n_values,
        ):
            return 0
        if self.every > 0 and (<long long>k) % self.every == 0:  # k fits: encode_row read it
            self.scene.append((self.n, k, tuple([row[i] for i in self.scene_index])))
        self.n += 1
        return self.n

    def reset(self):
        """``(steps written, [(step, k, scene values)])`` of the chunk; the next step is the first again."""
        out = (self.n, self.scene)
        self.n = 0
        self.scene = []
        return out


def fill_payload(bytes template, bytes places, list leaves):
    """A scene message's CDR payload (:func:`edtsim.scene.encode_fast`): ``template`` (the payload
    of its shape with every number 0) with the leaves written where ``places`` says: per place
    three int64 (little-endian) — the index in ``leaves``, the byte offset, the ``struct`` code
    (``d`` float64, ``f`` float32, ``i`` int32, ``I`` uint32), written as ``struct`` packs them
    (a leaf may have several places: a marker's stamp is in its header and its texture's).
    None (declined: ``struct`` decides) for a leaf that is not an exact float (``d``, ``f``) or
    int (``i``, ``I``), an int out of range, a float too large for float32, or a table that
    does not match."""
    cdef Py_ssize_t size = len(template), count = len(leaves), n = len(places) // 24, i
    cdef long long entry[3]
    cdef long long at, off, kind
    cdef const char* table = PyBytes_AS_STRING(places)
    cdef object v
    cdef double x = 0.0
    cdef float f
    cdef long long m = 0
    cdef int32_t i32
    cdef uint32_t u32
    if len(places) != n * 24:
        return None
    out = PyBytes_FromStringAndSize(NULL, size)
    cdef char* buf = PyBytes_AS_STRING(out)
    memcpy(buf, PyBytes_AS_STRING(template), size)
    for i in range(n):
        memcpy(entry, table + 24 * i, 24)
        at, off, kind = entry[0], entry[1], entry[2]
        if at < 0 or at >= count or off < 0 or off + (8 if kind == 100 else 4) > size:
            return None
        v = <object>PyList_GET_ITEM(leaves, at)
        if kind == 100 or kind == 102:  # d, f
            if not PyFloat_CheckExact(v):
                return None
            x = PyFloat_AS_DOUBLE(v)
            if kind == 100:
                memcpy(buf + off, &x, 8)
                continue
            f = <float>x
            if isinf(f) and not isinf(x):  # struct: "float too large to pack with f format"
                return None
            memcpy(buf + off, &f, 4)
        elif kind == 105 or kind == 73:  # i, I
            if not PyLong_CheckExact(v) or not as_int(v, &m):
                return None
            if kind == 105:
                if m < -2147483648 or m > 2147483647:
                    return None
                i32 = <int32_t>m
                memcpy(buf + off, &i32, 4)
            else:
                if m < 0 or m > 4294967295:
                    return None
                u32 = <uint32_t>m
                memcpy(buf + off, &u32, 4)
        else:
            return None
    return out


# --- the scene (edtsim.scene.SceneBuilder.sample + encode_fast, one sample) ----------------------------

cdef inline bint float3(object v, double* out):
    """A tuple or list of three exact floats; False otherwise."""
    return three(v, out, True)


cdef inline double norm(const double* v):
    """scene._norm / the sums of geodesy: math.sqrt(sum(c * c for c in v)), CPython ≤ 3.11's sum: ((0 + a) + b) + c."""
    return sqrt(((0.0 + v[0] * v[0]) + v[1] * v[1]) + v[2] * v[2])


cdef inline void cross(const double* a, const double* b, double* out):
    out[0] = a[1] * b[2] - a[2] * b[1]
    out[1] = a[2] * b[0] - a[0] * b[2]
    out[2] = a[0] * b[1] - a[1] * b[0]


cdef inline double m_remainder(double x, double y):
    """CPython's math.remainder for finite x and y, nonzero y (Modules/mathmodule.c, m_remainder)."""
    cdef double absx = fabs(x), absy = fabs(y), m, c, r
    m = fmod(absx, absy)
    c = absy - m
    if m < c:
        r = m
    elif m > c:
        r = -c
    else:
        r = m - 2.0 * fmod(0.5 * (absx - m), absy)
    return copysign(1.0, x) * r


cdef void rotation_quaternion(const double* x, const double* y, const double* z, double* q):
    """geodesy.rotation_quaternion (Shepperd's method), the same operations."""
    cdef double m00 = x[0], m10 = x[1], m20 = x[2], m01 = y[0], m11 = y[1], m21 = y[2]
    cdef double m02 = z[0], m12 = z[1], m22 = z[2], s
    cdef double trace = m00 + m11 + m22
    if trace > 0.0:
        s = 2.0 * sqrt(1.0 + trace)
        q[0] = (m21 - m12) / s; q[1] = (m02 - m20) / s; q[2] = (m10 - m01) / s; q[3] = 0.25 * s
    elif m00 > m11 and m00 > m22:
        s = 2.0 * sqrt(1.0 + m00 - m11 - m22)
        q[0] = 0.25 * s; q[1] = (m01 + m10) / s; q[2] = (m02 + m20) / s; q[3] = (m21 - m12) / s
    elif m11 > m22:
        s = 2.0 * sqrt(1.0 + m11 - m00 - m22)
        q[0] = (m01 + m10) / s; q[1] = 0.25 * s; q[2] = (m12 + m21) / s; q[3] = (m02 - m20) / s
    else:
        s = 2.0 * sqrt(1.0 + m22 - m00 - m11)
        q[0] = (m02 + m20) / s; q[1] = (m12 + m21) / s; q[2] = 0.25 * s; q[3] = (m10 - m01) / s


cdef object filled(tuple image, const double* leaf, Py_ssize_t count):
    """The payload of ``image`` ((template, places) of edtsim.scene._Writer.image) with the leaves
    ``leaf[0:count]`` (ints as exact doubles): fill_payload's writes; None if the tables do not match."""
    cdef bytes template = image[0], places = image[1]
    cdef Py_ssize_t size = len(template), n = len(places) // 24, i
    cdef long long entry[3]
    cdef const char* table = PyBytes_AS_STRING(places)
    cdef float f
    cdef int32_t i32
    cdef uint32_t u32
    out = PyBytes_FromStringAndSize(NULL, size)
    cdef char* buf = PyBytes_AS_STRING(out)
    memcpy(buf, PyBytes_AS_STRING(template), size)
    for i in range(n):
        memcpy(entry, table + 24 * i, 24)
        if entry[0] < 0 or entry[0] >= count or entry[1] < 0 or entry[1] + (8 if entry[2] == 100 else 4) > size:
            return None
        if entry[2] == 100:  # d
            memcpy(buf + entry[1], &leaf[entry[0]], 8)
        elif entry[2] == 102:  # f
            f = <float>leaf[entry[0]]
            memcpy(buf + entry[1], &f, 4)
        elif entry[2] == 105:  # i
            i32 = <int32_t><long long>leaf[entry[0]]
            memcpy(buf + entry[1], &i32, 4)
        elif entry[2] == 73:  # I
            u32 = <uint32_t><long long>leaf[entry[0]]
            memcpy(buf + entry[1], &u32, 4)
        else:
            return None
    return out


cdef class Scene:
    """The scene messages of one sample (:meth:`edtsim.scene.SceneBuilder.messages`), compiled:
    the geometry of :meth:`~edtsim.scene.SceneBuilder.sample` (the same operations, ``sum()`` as
    CPython ≤ 3.11 adds, ``math.remainder`` and ``math.degrees`` as CPython computes them, the
    WGS-84 conversion by :func:`components.models.geodesy.geocentric_to_geodetic` itself) and the
    payloads filled into the images of their message shapes.  It updates the builder's state
    (trail, sample count, largest |B| and |F_em|) as ``sample`` does.  :meth:`messages` declines
    (None, the builder untouched) for inputs that are not exact floats (or tuples or lists of
    three), a non-finite rotation angle and a state ``sample`` draws nothing for."""

    cdef object geodetic, images, topics
    cdef double styles[40]
    cdef double arrow_m, tether_scale, rad_to_deg
    cdef long trail_every

    def __init__(self, geodetic, images, topics, styles, double arrow_m, double tether_scale, long trail_every):
        """``geodetic``: geocentric_to_geodetic; ``images(n)``: the (navsat, tf, markers) images with a
        trail of ``n`` points; ``topics``: the three topics; ``styles``: the markers' (type, scale×3,
        colour×4); ARROW_M, TETHER_SCALE, TRAIL_EVERY."""
        cdef Py_ssize_t i, j
        self.geodetic = geodetic
        self.images = images
        self.topics = tuple(topics)
        if len(styles) != 5:
            raise ValueError("Scene: five marker styles")
        for i in range(5):
            kind, scale, color = styles[i]
            self.styles[8 * i] = <double><long>kind
            for j in range(3):
                self.styles[8 * i + 1 + j] = float(scale[j])
            for j in range(4):
                self.styles[8 * i + 4 + j] = float(color[j])
        self.arrow_m = arrow_m
        self.tether_scale = tether_scale
        self.trail_every = trail_every
        self.rad_to_deg = 180.0 / M_PI

    def messages(self, builder, long long sec, long long nanosec, r_obj, v_obj, theta_obj, period_obj, b_obj, f_obj, length_obj):
        """``[(topic, payload)] * 3`` of the sample (``sec``, ``nanosec``: its stamp), or None (declined)."""
        cdef double r[3]
        cdef double v[3]
        cdef double b[3]
        cdef double f[3]
        cdef double h[3]
        cdef double x[3]
        cdef double y[3]
        cdef double z[3]
        cdef double q[4]
        cdef double theta, period, length, rr, lat, lon, height, rn, hn, half, b_norm, f_norm, largest, scale, every_s
        cdef Py_ssize_t i, n_trail, count, k, m
        cdef double* leaf
        cdef double* st
        q[0] = q[1] = q[2] = q[3] = 0.0  # rotation_quaternion writes all four (for the compiler)
        if not (float3(r_obj, r) and float3(v_obj, v) and float3(b_obj, b) and float3(f_obj, f)):
            return None
        if not (PyFloat_CheckExact(theta_obj) and PyFloat_CheckExact(period_obj) and PyFloat_CheckExact(length_obj)):
            return None
        theta = PyFloat_AS_DOUBLE(theta_obj)
        period = PyFloat_AS_DOUBLE(period_obj)
        length = PyFloat_AS_DOUBLE(length_obj)
        if not isfinite(theta):
            return None  # math.remainder's error (infinite) or its NaN: the pure path
        for i in range(3):
            if not (isfinite(r[i]) and isfinite(v[i])):
                return None
        cross(r, v, h)
        if not (norm(r) > 0.0 and norm(h) > 0.0):
            return None  # nothing drawn: the pure path says so
        trail = builder._trail
        if type(trail) is not deque:
            return None
        # eci_to_geodetic
        rr = sqrt(r[0] * r[0] + r[1] * r[1] + r[2] * r[2])
        lat, height = self.geodetic(asin(r[2] / rr), rr)
        lon = m_remainder(atan2(r[1], r[0]) - theta, 2.0 * M_PI)
        if lon == -M_PI:
            lon = M_PI
        # orbit_frame and its quaternion
        rn = norm(r)
        for i in range(3):
            x[i] = r[i] / rn
        hn = norm(h)
        for i in range(3):
            z[i] = h[i] / hn
        cross(z, x, y)
        rotation_quaternion(x, y, z, q)
        half = 0.5 * theta
        # the trail and the largest |B|, |F_em| (the builder's state, as sample updates it)
        here_obj = (r_obj[0], r_obj[1], r_obj[2])
        if builder._samples % self.trail_every == 0:
            trail.append(here_obj)
        builder._samples += 1
        every_s = builder.every_s
        while len(trail) > 1 and <double>((len(trail) - 1) * self.trail_every) * every_s > period:
            trail.popleft()
        b_norm = norm(b)
        f_norm = norm(f)
        largest = builder._b_max
        if b_norm > largest:
            builder._b_max = b_norm
        largest = builder._f_max
        if f_norm > largest:
            builder._f_max = f_norm
        n_trail = len(trail) + 1
        images = self.images(n_trail)
        # the leaves, in edtsim.scene._leaves order
        count = 5 + 18 + 5 * 15 + 3 * (n_trail + 6)
        leaf = <double*>PyMem_Malloc(count * sizeof(double))
        if leaf == NULL:
            raise MemoryError()
        try:
            leaf[0] = <double>sec; leaf[1] = <double>nanosec
            leaf[2] = lat * self.rad_to_deg; leaf[3] = lon * self.rad_to_deg; leaf[4] = height
            navsat = filled(images[0], leaf, 5)
            k = 0
            leaf[k] = <double>sec; leaf[k + 1] = <double>nanosec
            leaf[k + 2] = 0.0; leaf[k + 3] = 0.0; leaf[k + 4] = 0.0
            leaf[k + 5] = 0.0; leaf[k + 6] = 0.0; leaf[k + 7] = sin(half); leaf[k + 8] = cos(half)
            leaf[k + 9] = <double>sec; leaf[k + 10] = <double>nanosec
            for i in range(3):
                leaf[k + 11 + i] = r[i]
            for i in range(4):
                leaf[k + 14 + i] = q[i]
            tf = filled(images[1], leaf, 18)
            k = 0
            for m in range(5):
                st = &self.styles[8 * m]
                leaf[k] = <double>sec; leaf[k + 1] = <double>nanosec; leaf[k + 2] = st[0]
                leaf[k + 3] = 0.0; leaf[k + 4] = 0.0; leaf[k + 5] = 0.0  # position
                for i in range(3):
                    leaf[k + 6 + i] = st[1 + i]
                for i in range(4):
                    leaf[k + 9 + i] = st[4 + i]
                k += 13
                if m == 1:  # the trail, then the vehicle
                    for point in trail:
                        if not float3(point, &leaf[k]):  # the trail holds the floats of r, both paths'
                            raise ValueError("records.Scene: a trail point is not three floats")
                        k += 3
                    for i in range(3):
                        leaf[k + i] = r[i]
                    k += 3
                elif m == 2:  # the tether, scaled
                    leaf[k] = 0.0; leaf[k + 1] = 0.0; leaf[k + 2] = 0.0
                    leaf[k + 3] = length * self.tether_scale; leaf[k + 4] = 0.0; leaf[k + 5] = 0.0
                    k += 6
                elif m >= 3:  # an arrow from the vehicle
                    largest = builder._b_max if m == 3 else builder._f_max
                    scale = self.arrow_m / largest if largest > 0 else 0.0
                    for i in range(3):
                        leaf[k + i] = r[i]
                        leaf[k + 3 + i] = r[i] + scale * (b[i] if m == 3 else f[i])
                    if not ((b_norm if m == 3 else f_norm) > 0):
                        leaf[k - 1] = 0.0  # transparent
                    k += 6
            markers = filled(images[2], leaf, k)
        finally:
            PyMem_Free(leaf)
        if navsat is None or tf is None or markers is None:
            raise ValueError("records.Scene: a payload image does not match its leaves")
        return [(self.topics[0], navsat), (self.topics[1], tf), (self.topics[2], markers)]

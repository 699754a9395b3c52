"""What the Map and 3-D panels of Foxglove show: position, frames and scene markers of a run.

Built from the recorded outputs (positions and frames computed in
:mod:`components.models.geodesy`), every :data:`SCENE_PERIOD_S` of simulated time (every step
if the step is longer), as ROS 2 messages of the recording's profile:

=========================  ============================  ============================================
topic                      type                          content
=========================  ============================  ============================================
``/edt/scene/navsat``      ``sensor_msgs/NavSatFix``     geodetic latitude, longitude (deg) and WGS-84
                                                         height (m) of the vehicle (frame ``orbit``)
``/tf``                    ``tf2_msgs/TFMessage``        ``eci`` → ``earth_fixed`` (rotation Θ about
                                                         Z) and ``eci`` → ``orbit`` (the vehicle:
                                                         x up, y along-track, z orbit normal)
``/edt/scene/markers``     ``visualization_msgs/         the Earth (sphere, ``earth_fixed``), the
                           MarkerArray``                 orbit trail (last orbit, a point every
                                                         :data:`TRAIL_EVERY` samples, ``eci``), the tether
                                                         (a line up from the vehicle, length ×
                                                         :data:`TETHER_SCALE`), B and F_em as arrows
=========================  ============================  ============================================

Positions are in metres; the tether (20 km against an Earth of 6378 km) is drawn
:data:`TETHER_SCALE` times longer, the arrows with a fixed length of :data:`ARROW_M` × |value| /
its largest value so far.  The payloads are written by :func:`encode` (little-endian CDR of the
Kilted definitions in :mod:`edtwire.msgdefs`; byte for byte rosbags' serialiser,
``tests/test_scene.py``) — in a run by :func:`encode_fast`, the same bytes with one ``struct``
pack per message, its layout worked out once per message shape (or its numbers written into
the shape's payload image by the compiled ``records.fill_payload``): about 6–10 µs a sample for
the three messages, against 45–50 µs field by field.  With the compiled kernel
(``edtsim/kernels/records.pyx``, ``Scene``) :meth:`SceneBuilder.messages` computes a whole
sample in C — the same operations as :meth:`SceneBuilder.sample`, the same state, the same
bytes, ≈ 9 µs against ≈ 40 µs (``tests/test_kernel_records.py``); :meth:`SceneBuilder.sample`
and :func:`encode_fast` stay the reference and run where it declines.
"""

from __future__ import annotations

import math
import operator
import re
import struct
import sys
from collections import deque
from collections.abc import Callable, Mapping
from itertools import chain

from components.constants import R_EARTH
from components.models.geodesy import (
    earth_rotation_quaternion,
    eci_to_geodetic,
    geocentric_to_geodetic,
    orbit_frame,
    rotation_quaternion,
)
from edtsim import kernels
from edtwire import cdr

#: the compiled payload filler (edtsim/kernels/records.pyx), None on the pure path
_K = kernels.load("records") if sys.byteorder == "little" else None

NAVSAT_TOPIC = "/edt/scene/navsat"
TF_TOPIC = "/tf"
MARKERS_TOPIC = "/edt/scene/markers"
TYPE_NAVSAT = "sensor_msgs/msg/NavSatFix"
TYPE_TF = "tf2_msgs/msg/TFMessage"
TYPE_MARKERS = "visualization_msgs/msg/MarkerArray"
#: (topic, type) of the scene channels, in recording order
SCENE_TOPICS = ((NAVSAT_TOPIC, TYPE_NAVSAT), (TF_TOPIC, TYPE_TF), (MARKERS_TOPIC, TYPE_MARKERS))
#: the outputs the scene is computed from
NEEDS = (
    "orbit.r_eci",
    "orbit.v_eci",
    "orbit.earth_rotation_angle",
    "orbit.orbital_period",
    "environment.b_eci",
    "tether.f_em_eci",
    "tether.length_actual",
)
#: simulated time between two scene samples (s)
SCENE_PERIOD_S = 60.0
#: the orbit trail keeps every TRAIL_EVERY-th scene sample (5 min at 60 s) of the last orbit, and the current one
TRAIL_EVERY = 5
#: the tether is drawn this many times longer than it is
TETHER_SCALE = 50.0
#: length of the B and F_em arrows at their largest value so far (m)
ARROW_M = 1.5e6
FRAME_ECI, FRAME_EARTH, FRAME_ORBIT = "eci", "earth_fixed", "orbit"
#: visualization_msgs/Marker types used
ARROW, LINE_STRIP, SPHERE = 0, 4, 2


class SceneBuilder:
    """Scene messages of successive samples (keeps the orbit trail and the arrow scales)."""

    def __init__(self, dt_ns: int) -> None:
        self.every = max(1, round(SCENE_PERIOD_S * cdr.NS_PER_S / dt_ns))
        self.every_s = self.every * dt_ns / cdr.NS_PER_S  # simulated s between two scene samples
        self._trail: deque[tuple[float, float, float]] = deque()
        self._samples = 0
        self._b_max = 0.0
        self._f_max = 0.0

    def wanted(self, k: int) -> bool:
        """Whether step ``k`` carries a scene sample."""
        return k % self.every == 0

    def messages(self, t_ns: int, v: Mapping[str, object]) -> list[tuple[str, bytes]]:
        """``(topic, CDR payload)`` of the scene at log time ``t_ns`` from the outputs ``v`` (keys of :data:`NEEDS`).

        Empty when the state has no position or orbit plane (r = 0, v ∥ r, non-finite).  With
        the compiled kernel (``records.Scene``) the sample's geometry and payloads are computed in
        C, the same bytes and the same state as :meth:`sample` and :func:`encode_fast`, which run
        where it declines.
        """
        kernel = _scene_kernel()
        if kernel is not None:
            sec, nanosec = cdr.split_time(t_ns)
            out = kernel.messages(
                self,
                sec,
                nanosec,
                v["orbit.r_eci"],
                v["orbit.v_eci"],
                v["orbit.earth_rotation_angle"],
                v["orbit.orbital_period"],
                v["environment.b_eci"],
                v["tether.f_em_eci"],
                v["tether.length_actual"],
            )
            if out is not None:
                return out
        return self._messages_pure(t_ns, v)

    def _messages_pure(self, t_ns: int, v: Mapping[str, object]) -> list[tuple[str, bytes]]:
        """:meth:`messages` in Python: :meth:`sample` and :func:`encode_fast` (the reference)."""
        return [
            (topic, encode_fast(msg_type, data)) for (topic, msg_type), data in zip(SCENE_TOPICS, self.sample(t_ns, v))
        ]

    def sample(self, t_ns: int, v: Mapping[str, object]) -> list:
        """The scene as plain data (:func:`encode` input): NavSatFix, TFMessage and MarkerArray fields."""
        stamp = cdr.split_time(t_ns)
        r, vel, theta = v["orbit.r_eci"], v["orbit.v_eci"], float(v["orbit.earth_rotation_angle"])
        if not _drawable(r, vel):
            return []  # no position or no orbit plane (r = 0, v ∥ r, NaN): nothing to show
        lat, lon, h = eci_to_geodetic(r, theta)
        navsat = (stamp, FRAME_ORBIT, math.degrees(lat), math.degrees(lon), h)
        here = tuple(float(c) for c in r)
        q_orbit = rotation_quaternion(*orbit_frame(r, vel))
        tf = [
            (stamp, FRAME_ECI, FRAME_EARTH, (0.0, 0.0, 0.0), earth_rotation_quaternion(theta)),
            (stamp, FRAME_ECI, FRAME_ORBIT, here, q_orbit),
        ]
        period = float(v["orbit.orbital_period"])
        if self._samples % TRAIL_EVERY == 0:
            self._trail.append(here)
        self._samples += 1
        while len(self._trail) > 1 and (len(self._trail) - 1) * TRAIL_EVERY * self.every_s > period:
            self._trail.popleft()
        b, f = v["environment.b_eci"], v["tether.f_em_eci"]
        self._b_max = max(self._b_max, _norm(b))
        self._f_max = max(self._f_max, _norm(f))
        length = float(v["tether.length_actual"]) * TETHER_SCALE
        origin = (0.0, 0.0, 0.0)
        earth, trail, tether, b_arrow, f_arrow = MARKER_STYLES
        markers = [
            _marker(stamp, earth, origin, []),
            _marker(stamp, trail, origin, [*self._trail, here]),
            _marker(stamp, tether, origin, [origin, (length, 0.0, 0.0)]),
            _arrow(stamp, b_arrow, here, b, self._b_max),
            _arrow(stamp, f_arrow, here, f, self._f_max),
        ]
        return [navsat, tf, markers]


#: the markers, in MarkerArray order: frame, namespace, type, scale, colour (RGBA)
MARKER_STYLES = (
    (FRAME_EARTH, "earth", SPHERE, (2 * R_EARTH,) * 3, (0.2, 0.4, 0.8, 0.6)),
    (FRAME_ECI, "orbit trail", LINE_STRIP, (2e4, 0.0, 0.0), (1.0, 1.0, 1.0, 0.8)),
    (FRAME_ORBIT, "tether", LINE_STRIP, (1e4, 0.0, 0.0), (1.0, 0.8, 0.2, 1.0)),
    (FRAME_ECI, "B", ARROW, (3e4, 6e4, 1e5), (0.2, 0.9, 0.3, 1.0)),
    (FRAME_ECI, "F_em", ARROW, (3e4, 6e4, 1e5), (0.9, 0.2, 0.2, 1.0)),
)


def _marker(stamp, style, position, points, color=None):
    """A marker of :data:`MARKER_STYLES` (its colour unless ``color``): :func:`encode`'s marker tuple."""
    frame, ns, kind, scale, own = style
    return (stamp, frame, ns, kind, position, scale, own if color is None else color, points)


def _arrow(stamp, style, origin, vector, largest: float):
    """An arrow marker from ``origin`` along ``vector``, :data:`ARROW_M` long at ``largest`` (transparent at 0)."""
    scale = ARROW_M / largest if largest > 0 else 0.0
    tip = tuple(o + scale * float(c) for o, c in zip(origin, vector))
    color = style[4]
    alpha = color if _norm(vector) > 0 else (*color[:3], 0.0)
    return _marker(stamp, style, (0.0, 0.0, 0.0), [origin, tip], alpha)


class _Writer:
    """Little-endian CDR (XCDR1, as :mod:`edtwire.cdr`): every primitive aligned to its size from the
    payload start.  It collects the ``struct`` format and the values of the whole payload and packs
    them once at the end (:meth:`payload`); the values may be stand-ins (:class:`_Slot`), then
    :meth:`plan` says where each goes (:func:`encode_fast`)."""

    __slots__ = ("fmt", "args", "size")

    def __init__(self) -> None:
        self.fmt = ["<4s"]
        self.args: list = [cdr.ENCAPSULATION]
        self.size = len(cdr.ENCAPSULATION)

    def put(self, fmt: str, size: int, *values) -> None:
        pad = (4 - self.size) % size
        if pad:
            self.fmt.append(f"{pad}x")
            self.size += pad
        self.fmt.append(fmt)
        self.args.extend(values)
        n = _SIZES.get(fmt)
        if n is None:
            n = _SIZES[fmt] = struct.calcsize("<" + fmt)
        self.size += n

    def string(self, text: str) -> None:
        raw = text.encode() + b"\0"
        self.put("I", 4, len(raw))
        self.fmt.append(f"{len(raw)}s")
        self.args.append(raw)
        self.size += len(raw)

    def header(self, stamp: tuple[int, int], frame: str) -> None:
        self.put("iI", 4, *stamp)
        self.string(frame)

    def _struct(self) -> struct.Struct:
        fmt = "".join(self.fmt)
        packer = _STRUCTS.get(fmt)
        if packer is None:
            packer = _STRUCTS[fmt] = struct.Struct(fmt)
        return packer

    def payload(self) -> bytes:
        return self._struct().pack(*self.args)

    def plan(self) -> tuple[struct.Struct, tuple, Callable[[list], tuple]]:
        """``(packer, constants, pick)``: ``packer.pack(*pick(leaves + constants))`` is the payload
        of a message of this shape whose numbers, in :func:`_leaves` order, are ``leaves``."""
        slots = [a.index for a in self.args if isinstance(a, _Slot)]
        n = max(slots, default=-1) + 1
        constants = tuple(a for a in self.args if not isinstance(a, _Slot))
        order, c = [], n
        for a in self.args:
            if isinstance(a, _Slot):
                order.append(a.index)
            else:
                order.append(c)
                c += 1
        pick = operator.itemgetter(*order) if len(order) > 1 else (lambda xs: (xs[order[0]],))
        return self._struct(), constants, pick

    def image(self) -> tuple[bytes, bytes] | None:
        """``(template, places)`` for the compiled filler (``records.fill_payload``): the payload
        with every :class:`_Slot` 0, and for each place of a slot (a stamp has two in a marker) its
        index, byte offset and ``struct`` code (int64 each); None when a code is not the filler's."""
        places: list[tuple[int, int, int]] = []
        values = []
        args = iter(self.args)
        offset = 0
        for count, code in _TOKEN.findall("".join(self.fmt)):
            count = int(count or 1)
            if code in "xs":
                if code == "s":
                    values.append(next(args))
                offset += count
                continue
            for _ in range(count):
                value = next(args)
                if isinstance(value, _Slot):
                    places.append((value.index, offset, ord(code)))
                    value = 0
                values.append(value)
                offset += struct.calcsize("<" + code)
        template = self._struct().pack(*values)
        if offset != len(template):
            raise AssertionError(f"scene payload image: {offset} bytes walked, {len(template)} packed")
        if {code for _, _, code in places} - set(map(ord, "dfiI")):
            return None
        return template, struct.pack(f"<{3 * len(places)}q", *chain.from_iterable(places))


class _Slot:
    """The stand-in for the ``index``-th number of a message (:func:`encode_fast`)."""

    __slots__ = ("index",)

    def __init__(self, index: int) -> None:
        self.index = index


#: ``struct`` sizes and packers by format (little-endian), made once
_SIZES: dict[str, int] = {}
#: one item of a ``struct`` format: repeat count and code
_TOKEN = re.compile(r"(\d*)([xcbB?hHiIlLqQnNefdspP])")
_STRUCTS: dict[str, struct.Struct] = {}


def _walk(msg_type: str, data) -> _Writer:
    """The message written field by field into a :class:`_Writer`."""
    w = _Writer()
    if msg_type == TYPE_NAVSAT:
        stamp, frame, lat, lon, alt = data
        w.header(stamp, frame)
        w.put("b", 1, 0)  # status STATUS_FIX
        w.put("H", 2, 0)  # service unknown
        w.put("3d9d", 8, lat, lon, alt, *([0.0] * 9))
        w.put("B", 1, 0)  # COVARIANCE_TYPE_UNKNOWN
    elif msg_type == TYPE_TF:
        w.put("I", 4, len(data))
        for stamp, parent, child, t, q in data:
            w.header(stamp, parent)
            w.string(child)
            w.put("7d", 8, *t, *q)
    elif msg_type == TYPE_MARKERS:
        w.put("I", 4, len(data))
        for stamp, frame, ns, kind, position, scale, color, points in data:
            w.header(stamp, frame)
            w.string(ns)
            w.put("iii", 4, 0, kind, 0)  # id, type, action ADD
            w.put("10d", 8, *position, 0.0, 0.0, 0.0, 1.0, *scale)  # pose (identity orientation), scale
            w.put("4f", 4, *color)
            w.put("iI?", 4, 0, 0, False)  # lifetime 0 (forever), frame_locked
            w.put("I", 4, len(points))
            if points:  # back to back, each 8-aligned like the first: one pack
                w.put(f"{3 * len(points)}d", 8, *chain.from_iterable(points))
            w.put("I", 4, 0)  # colors
            w.string("")  # texture_resource
            w.header(stamp, frame)  # texture (sensor_msgs/CompressedImage): empty
            w.string("")
            w.put("I", 4, 0)
            w.put("I", 4, 0)  # uv_coordinates
            w.string("")  # text
            w.string("")  # mesh_resource
            w.string("")  # mesh_file (visualization_msgs/MeshFile): empty
            w.put("I", 4, 0)
            w.put("?", 1, False)  # mesh_use_embedded_materials
    else:
        raise cdr.CdrError(f"no scene encoder for {msg_type!r}")
    return w


def encode(msg_type: str, data) -> bytes:
    """CDR payload of a scene message from :meth:`SceneBuilder.sample` data (``tests/test_scene.py``:
    byte for byte rosbags' serialiser).  The reference of :func:`encode_fast`."""
    return _walk(msg_type, data).payload()


def _leaves(msg_type: str, data) -> list:
    """The numbers of ``data``, depth first, in the order the message holds them (strings and
    lengths are the shape, :func:`_shape`)."""
    out: list = []
    if msg_type == TYPE_NAVSAT:
        stamp, _, lat, lon, alt = data
        out += (*stamp, lat, lon, alt)
    elif msg_type == TYPE_TF:
        for stamp, _, _, t, q in data:
            out += (*stamp, *t, *q)
    else:
        for stamp, _, _, kind, position, scale, color, points in data:
            out += (*stamp, kind, *position, *scale, *color)
            for p in points:
                out += p
    return out


def _shape(msg_type: str, data) -> tuple:
    """What fixes a message's layout: its strings and the lengths of its sequences."""
    if msg_type == TYPE_NAVSAT:
        return (msg_type, data[1])
    if msg_type == TYPE_TF:
        return (msg_type, *((parent, child) for _, parent, child, _, _ in data))
    return (msg_type, *((frame, ns, len(points)) for _, frame, ns, _, _, _, _, points in data))


def _with_slots(msg_type: str, data):
    """``data`` with every number replaced by its :class:`_Slot` (in :func:`_leaves` order)."""
    slots = iter(_Slot(i) for i in range(len(_leaves(msg_type, data))))

    def take(values) -> tuple:
        return tuple(next(slots) for _ in values)

    if msg_type == TYPE_NAVSAT:
        stamp, frame, *_ = data
        return (take(stamp), frame, *take(range(3)))
    if msg_type == TYPE_TF:
        return [(take(stamp), parent, child, take(t), take(q)) for stamp, parent, child, t, q in data]
    out = []
    for stamp, frame, ns, _, position, scale, color, points in data:
        head = (take(stamp), frame, ns, next(slots), take(position), take(scale), take(color))
        out.append((*head, [take(p) for p in points]))
    return out


_PLANS: dict[tuple, tuple] = {}


def encode_fast(msg_type: str, data) -> bytes:
    """:func:`encode`, byte for byte, with one ``struct`` pack per message: the layout of each
    message shape (:func:`_shape`) is worked out once by walking :func:`encode`'s code with
    stand-ins for the numbers.  With the compiled kernel the numbers are written into the
    shape's payload image instead (``records.fill_payload``; ``struct`` packs what it declines)."""
    if msg_type not in _LEAF_TYPES:
        raise cdr.CdrError(f"no scene encoder for {msg_type!r}")
    key = _shape(msg_type, data)
    plan = _PLANS.get(key)
    if plan is None:
        walked = _walk(msg_type, _with_slots(msg_type, data))
        plan = _PLANS[key] = (*walked.plan(), walked.image() if _K is not None else None)
    packer, constants, pick, image = plan
    leaves = _leaves(msg_type, data)
    if image is not None:
        payload = _K.fill_payload(*image, leaves)
        if payload is not None:
            return payload
    leaves += constants
    return packer.pack(*pick(leaves))


_LEAF_TYPES = frozenset((TYPE_NAVSAT, TYPE_TF, TYPE_MARKERS))


def _shape_data(key: tuple):
    """Data of the message shape ``key`` (:func:`_shape`) with every number 0."""
    msg_type, *parts = key
    if msg_type == TYPE_NAVSAT:
        return ((0, 0), parts[0], 0.0, 0.0, 0.0)
    if msg_type == TYPE_TF:
        return [((0, 0), parent, child, (0.0,) * 3, (0.0,) * 4) for parent, child in parts]
    return [((0, 0), frame, ns, 0, (0.0,) * 3, (0.0,) * 3, (0.0,) * 4, [(0.0,) * 3] * n) for frame, ns, n in parts]


_SCENE_IMAGES: dict[int, tuple] = {}


def _scene_images(trail_points: int) -> tuple:
    """The payload images (``_Writer.image``) of a sample's three messages, a trail of ``trail_points``."""
    images = _SCENE_IMAGES.get(trail_points)
    if images is None:
        counts = (0, trail_points, 2, 2, 2)  # the points of the markers (sample)
        shapes = (
            (TYPE_NAVSAT, FRAME_ORBIT),
            (TYPE_TF, (FRAME_ECI, FRAME_EARTH), (FRAME_ECI, FRAME_ORBIT)),
            (TYPE_MARKERS, *((frame, ns, n) for (frame, ns, *_), n in zip(MARKER_STYLES, counts))),
        )
        images = tuple(_walk(key[0], _with_slots(key[0], _shape_data(key))).image() for key in shapes)
        if None in images:
            raise AssertionError("scene payload images: a field the kernel does not write")
        _SCENE_IMAGES[trail_points] = images
    return images


_SCENE_KERNEL: list = []


def _scene_kernel():
    """The compiled scene (``records.Scene``), made once; None on the pure path, and on Python 3.12+,
    whose ``sum()`` of floats is compensated (the kernel adds as CPython 3.11 and before)."""
    if not _SCENE_KERNEL:
        kernel = None
        if _K is not None and sys.version_info < (3, 12):
            topics = [topic for topic, _ in SCENE_TOPICS]
            styles = [(kind, scale, color) for _, _, kind, scale, color in MARKER_STYLES]
            kernel = _K.Scene(geocentric_to_geodetic, _scene_images, topics, styles, ARROW_M, TETHER_SCALE, TRAIL_EVERY)
        _SCENE_KERNEL.append(kernel)
    return _SCENE_KERNEL[0]


def _drawable(r, v) -> bool:
    h = (r[1] * v[2] - r[2] * v[1], r[2] * v[0] - r[0] * v[2], r[0] * v[1] - r[1] * v[0])
    return all(math.isfinite(float(c)) for c in (*r, *v)) and _norm(r) > 0.0 and _norm(h) > 0.0


def _norm(v) -> float:
    return math.sqrt(sum(float(c) * float(c) for c in v))

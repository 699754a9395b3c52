"""Hand-written CDR serialisation of the five ROS 2 message types edtsim records.

The recorder writes ~600 000 messages per simulated day; a generic serialiser (mcap_ros2,
rosbags) costs 5–10 µs a message, so the payloads are laid out here once, with ``struct``
for single messages and with matching NumPy structured dtypes for the recorder's
vectorised chunk builder (:mod:`edtsim.recorder`).  Both are checked byte for byte against
``rosbags`` and ``mcap_ros2`` in ``tests/test_recorder.py``.

Encoding (OMG XCDR1 as used by ROS 2 / Fast-DDS, plain little-endian CDR):

* a 4-byte encapsulation header ``00 01 00 00`` (representation id ``CDR_LE``, options 0);
* then the payload; every primitive is aligned to its own size (max 8) *relative to the
  start of the payload*, i.e. the byte after the encapsulation header;
* a string is a ``uint32`` length that counts the terminating NUL, the bytes, then the NUL.

Layouts (payload offsets):

=================================  ==========================================================
``std_msgs/msg/Float64``            0: float64 data (8 bytes)
``std_msgs/msg/Int32``              0: int32 data (4 bytes)
``std_msgs/msg/Bool``               0: bool data (1 byte, no trailing padding)
``rosgraph_msgs/msg/Clock``         0: int32 sec, 4: uint32 nanosec
``geometry_msgs/msg/Vector3Stamped`` 0: int32 sec, 4: uint32 nanosec, 8: uint32 len(frame)+1,
                                    12: frame bytes + NUL, padding to a multiple of 8,
                                    then float64 x, y, z
=================================  ==========================================================
"""

from __future__ import annotations

import struct

from components.contract import NS_PER_S
from edtsim.topics import CLOCK_TYPE, TYPE_BOOL, TYPE_FLOAT64, TYPE_INT32, TYPE_VECTOR3_STAMPED

#: encapsulation header: CDR little endian, no options
ENCAPSULATION = b"\x00\x01\x00\x00"
#: the same four bytes read as a little-endian uint32 (for NumPy layouts)
ENCAPSULATION_U32 = 0x00000100

INT32_MIN = -(2**31)
INT32_MAX = 2**31 - 1

_F64 = struct.Struct("<4sd")
_I32 = struct.Struct("<4si")
_BOOL = struct.Struct("<4s?")
_CLOCK = struct.Struct("<4siI")


class CdrError(ValueError):
    """A value cannot be represented in the message type (out of range, bad frame)."""


def split_time(t_ns: int) -> tuple[int, int]:
    """``builtin_interfaces/Time`` (sec, nanosec) of an integer time in ns (nanosec in [0, 1e9))."""
    sec, nanosec = divmod(int(t_ns), NS_PER_S)
    if not INT32_MIN <= sec <= INT32_MAX:
        raise CdrError(f"time {t_ns} ns does not fit builtin_interfaces/Time (int32 seconds)")
    return sec, nanosec


def _frame_bytes(frame_id: str) -> bytes:
    raw = frame_id.encode("utf-8")
    if b"\x00" in raw:
        raise CdrError(f"frame_id {frame_id!r} contains a NUL character")
    return raw


def string_padding(frame_id: str) -> int:
    """Bytes of padding after the NUL of ``frame_id`` so that the vector starts 8-aligned."""
    end = 12 + len(_frame_bytes(frame_id)) + 1
    return (-end) % 8


def serialize_float64(value: float) -> bytes:
    return _F64.pack(ENCAPSULATION, float(value))


def serialize_int32(value: int) -> bytes:
    value = int(value)
    if not INT32_MIN <= value <= INT32_MAX:
        raise CdrError(f"{value} does not fit std_msgs/Int32")
    return _I32.pack(ENCAPSULATION, value)


def serialize_bool(value: bool) -> bytes:
    return _BOOL.pack(ENCAPSULATION, bool(value))


def serialize_clock(t_ns: int) -> bytes:
    sec, nanosec = split_time(t_ns)
    return _CLOCK.pack(ENCAPSULATION, sec, nanosec)


def serialize_vector3_stamped(t_ns: int, frame_id: str, vector: tuple[float, float, float]) -> bytes:
    sec, nanosec = split_time(t_ns)
    raw = _frame_bytes(frame_id)
    pad = string_padding(frame_id)
    fmt = f"<4siII{len(raw) + 1}s{pad}xddd"
    x, y, z = vector
    return struct.pack(fmt, ENCAPSULATION, sec, nanosec, len(raw) + 1, raw, float(x), float(y), float(z))


def serialize(msg_type: str, t_ns: int, value, frame_id: str | None = None) -> bytes:
    """Serialise one edtsim value as ``msg_type`` (``value`` ignored for the clock)."""
    if msg_type == TYPE_FLOAT64:
        return serialize_float64(value)
    if msg_type == TYPE_INT32:
        return serialize_int32(value)
    if msg_type == TYPE_BOOL:
        return serialize_bool(value)
    if msg_type == TYPE_VECTOR3_STAMPED:
        if frame_id is None:
            raise CdrError("Vector3Stamped needs a frame_id")
        return serialize_vector3_stamped(t_ns, frame_id, value)
    if msg_type == CLOCK_TYPE:
        return serialize_clock(t_ns)
    raise CdrError(f"no CDR serialiser for message type {msg_type!r}")


def payload_layout(msg_type: str, frame_id: str | None = None) -> list[tuple[str, str]]:
    """NumPy structured-dtype fields (name, dtype) of the whole serialised message.

    Field names: ``enc`` (encapsulation header, ``uint32`` = :data:`ENCAPSULATION_U32`),
    ``data``; ``sec``, ``nanosec``; ``flen``, ``frame`` (bytes incl. NUL), ``pad``, ``x``,
    ``y``, ``z``.  The packed (unaligned) dtype built from these fields reproduces
    :func:`serialize` byte for byte.
    """
    if msg_type == TYPE_FLOAT64:
        return [("enc", "<u4"), ("data", "<f8")]
    if msg_type == TYPE_INT32:
        return [("enc", "<u4"), ("data", "<i4")]
    if msg_type == TYPE_BOOL:
        return [("enc", "<u4"), ("data", "u1")]
    if msg_type == CLOCK_TYPE:
        return [("enc", "<u4"), ("sec", "<i4"), ("nanosec", "<u4")]
    if msg_type == TYPE_VECTOR3_STAMPED:
        if frame_id is None:
            raise CdrError("Vector3Stamped needs a frame_id")
        n = len(_frame_bytes(frame_id)) + 1
        fields = [("enc", "<u4"), ("sec", "<i4"), ("nanosec", "<u4"), ("flen", "<u4"), ("frame", f"S{n}")]
        pad = string_padding(frame_id)
        if pad:
            fields.append(("pad", f"V{pad}"))
        return fields + [("x", "<f8"), ("y", "<f8"), ("z", "<f8")]
    raise CdrError(f"no CDR layout for message type {msg_type!r}")

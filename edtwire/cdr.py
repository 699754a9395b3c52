"""The one CDR codec of the five ROS 2 message types edtsim records and exchanges.

The recorder writes ~600 000 messages per simulated day and the ROS 2 graph moves ~100 per
macro step; a generic serialiser (mcap_ros2, rosbags) costs 5–10 µs a message, so the
payloads are laid out here once:

* encoders — :func:`serialize` and one ``serialize_*`` per type (``struct``), and
  :func:`payload_layout`, the matching NumPy structured dtype fields for the recorder's
  vectorised chunk builder;
* decoders — :func:`decode` and one ``decode_*`` per type (both encapsulations, little and
  big endian; truncated or malformed payloads raise :class:`CdrError`), and
  :func:`decode_columns`, the vectorised decoder of many little-endian payloads in one
  buffer (the replay's fast path).

They are checked byte for byte against ``rosbags``, ``mcap_ros2`` and rclpy's own
serialiser in ``tests/test_recorder.py``, ``tests/test_replay.py`` and
``tests/test_ros_nodes.py``.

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
from typing import Any

import numpy as np

from components.contract import NS_PER_S, EdtsimError
from edtwire.topics import CLOCK_TYPE, TYPE_BOOL, TYPE_FLOAT64, TYPE_INT32, TYPE_VECTOR3_STAMPED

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


class CdrError(EdtsimError, ValueError):
    """A value cannot be represented in the message type (out of range, bad frame), or bytes
    are not a payload of the message type (encapsulation, length, boolean byte)."""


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


# --------------------------------------------------------------------------------------
# Decoding
# --------------------------------------------------------------------------------------

#: (little-endian, big-endian) structs of the decoders
_D_F64 = (struct.Struct("<d"), struct.Struct(">d"))
_D_I32 = (struct.Struct("<i"), struct.Struct(">i"))
_D_STAMP = (struct.Struct("<iI"), struct.Struct(">iI"))
_D_LEN = (struct.Struct("<I"), struct.Struct(">I"))
_D_XYZ = (struct.Struct("<ddd"), struct.Struct(">ddd"))


def _order(data: bytes, size: int, msg_type: str) -> int:
    """Check the encapsulation (``00 01`` little, ``00 00`` big endian) and the length; 0 LE, 1 BE."""
    if len(data) < 4 + size or data[0] != 0 or data[1] not in (0, 1):
        raise CdrError(f"not a {msg_type} CDR payload ({len(data)} bytes)")
    return 0 if data[1] == 1 else 1


def decode_float64(data: bytes) -> float:
    return _D_F64[_order(data, 8, TYPE_FLOAT64)].unpack_from(data, 4)[0]


def decode_int32(data: bytes) -> int:
    return _D_I32[_order(data, 4, TYPE_INT32)].unpack_from(data, 4)[0]


def decode_bool(data: bytes) -> bool:
    _order(data, 1, TYPE_BOOL)
    b = data[4]
    if b > 1:
        raise CdrError(f"boolean byte {b} is neither 0 nor 1")
    return b == 1


def decode_clock(data: bytes) -> int:
    """``rosgraph_msgs/msg/Clock`` → time in ns."""
    sec, nanosec = _D_STAMP[_order(data, 8, CLOCK_TYPE)].unpack_from(data, 4)
    return sec * NS_PER_S + nanosec


def decode_vector3_stamped(data: bytes) -> tuple[int, bytes, tuple[float, float, float]]:
    """``geometry_msgs/msg/Vector3Stamped`` → (``header.stamp`` in ns, ``frame_id`` bytes, (x, y, z))."""
    o = _order(data, 12, TYPE_VECTOR3_STAMPED)
    sec, nanosec = _D_STAMP[o].unpack_from(data, 4)
    (flen,) = _D_LEN[o].unpack_from(data, 12)
    start = 16 + flen  # 4 encapsulation + 12, then the string incl. NUL
    start += (-(start - 4)) % 8
    if flen == 0 or len(data) < start + 24:
        raise CdrError(f"truncated {TYPE_VECTOR3_STAMPED} ({len(data)} bytes)")
    return sec * NS_PER_S + nanosec, data[16 : 15 + flen], _D_XYZ[o].unpack_from(data, start)


_DECODERS = {
    TYPE_FLOAT64: decode_float64,
    TYPE_INT32: decode_int32,
    TYPE_BOOL: decode_bool,
    CLOCK_TYPE: decode_clock,
    TYPE_VECTOR3_STAMPED: lambda data: decode_vector3_stamped(data)[2],
}


def decode(msg_type: str, data: bytes) -> Any:
    """One CDR message → its value: float, int, bool, the clock's ns, or the vector's (x, y, z)."""
    decoder = _DECODERS.get(msg_type)
    if decoder is None:
        raise CdrError(f"no CDR decoder for message type {msg_type!r}")
    return decoder(data)


def gather(buf: np.ndarray, pos: np.ndarray, nbytes: int, dtype: str) -> np.ndarray:
    """Values of ``dtype`` (``nbytes`` each) starting at the byte offsets ``pos`` of ``buf``."""
    idx = pos[:, None] + np.arange(nbytes, dtype=np.int64)
    return np.ascontiguousarray(buf[idx]).view(dtype).reshape(len(pos), -1)


def decode_columns(msg_type: str, buf: np.ndarray, payload: np.ndarray) -> np.ndarray | None:
    """Values of the messages whose payloads start at the offsets ``payload`` of ``buf`` (uint8).

    One array per call: float64, int32, bool, int64 ns (clock) or (n, 3) float64 (vector).
    Returns None when a payload is not little-endian CDR or a boolean byte is neither 0 nor 1
    (the caller decodes those one by one with :func:`decode`, which names the problem).
    The payloads are trusted to be complete (an indexed MCAP chunk).
    """
    enc = gather(buf, payload, 2, "u1")
    if np.any(enc[:, 0] != 0) or np.any(enc[:, 1] != 1):
        return None
    body = payload + 4  # after the encapsulation header
    if msg_type == TYPE_FLOAT64:
        return gather(buf, body, 8, "<f8")[:, 0]
    if msg_type == TYPE_INT32:
        return gather(buf, body, 4, "<i4")[:, 0]
    if msg_type == TYPE_BOOL:
        b = buf[body]
        return None if np.any(b > 1) else b == 1
    if msg_type == CLOCK_TYPE:
        sec = gather(buf, body, 4, "<i4")[:, 0].astype(np.int64)
        nanosec = gather(buf, body + 4, 4, "<u4")[:, 0].astype(np.int64)
        return sec * NS_PER_S + nanosec
    if msg_type == TYPE_VECTOR3_STAMPED:
        # stamp (8), frame_id length (4) + bytes, pad to 8, then x, y, z
        flen = gather(buf, body + 8, 4, "<u4")[:, 0].astype(np.int64)
        start = 12 + flen
        start += (-start) % 8
        return gather(buf, body + start, 24, "<f8")
    raise CdrError(f"no CDR decoder for message type {msg_type!r}")

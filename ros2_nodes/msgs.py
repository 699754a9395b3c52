"""Signal values ↔ the standard messages of :mod:`edtwire.topics`, as serialised CDR bytes.

The graph moves ~100 messages per macro step, so neither side builds rclpy message objects
for the signal topics: nodes publish the CDR bytes of :mod:`edtwire.cdr` (``publish(bytes)``)
and the orchestrator takes raw bytes and decodes them with the same codec.  The bytes are
those rclpy's own serialiser produces (checked in ``tests/test_ros_nodes.py``), so any
ROS 2 node, in any language, reads and writes these topics with the ordinary types.

:class:`OutputCodec` also checks what arrives (the orchestrator's "garbage" detection):
encapsulation and length, a finite value, a boolean byte of 0 or 1 (:mod:`edtwire.cdr`),
the declared ``frame_id`` and the expected ``header.stamp`` of a ``Vector3Stamped``.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

from components.contract import EdtsimError
from edtwire import cdr
from edtwire.topics import TYPE_BOOL, TYPE_FLOAT64, TYPE_INT32, TYPE_VECTOR3_STAMPED, TopicSpec


class GarbageError(EdtsimError, ValueError):
    """A message on a signal topic cannot be a valid value of that signal."""


class OutputCodec:
    """Encoder (node side) and checking decoder (orchestrator side) of one output topic."""

    def __init__(self, spec: TopicSpec) -> None:
        self.spec = spec
        self.name = spec.signal.name
        self.topic = spec.topic
        self.msg_type = spec.msg_type
        self.frame = spec.signal.frame
        if self.msg_type == TYPE_VECTOR3_STAMPED:
            self._frame_bytes = self.frame.encode()
            self.encode: Callable[[Any, int], bytes] = self._encode_vector
            self.decode: Callable[[bytes, int], Any] = self._decode_vector
        elif self.msg_type == TYPE_FLOAT64:
            self.encode, self.decode = self._encode_float, self._decode_float
        elif self.msg_type == TYPE_INT32:
            self.encode, self.decode = self._encode_int, self._decode_int
        elif self.msg_type == TYPE_BOOL:
            self.encode, self.decode = self._encode_bool, self._decode_bool
        else:
            raise ValueError(f"{self.topic}: no codec for {self.msg_type}")

    # --- encoding (node) ----------------------------------------------------------------

    @staticmethod
    def _encode_float(value: Any, stamp: int) -> bytes:
        return cdr.serialize_float64(value)

    def _encode_int(self, value: Any, stamp: int) -> bytes:
        try:
            return cdr.serialize_int32(value)
        except cdr.CdrError as exc:
            raise GarbageError(f"output {self.name}: {exc}") from None

    @staticmethod
    def _encode_bool(value: Any, stamp: int) -> bytes:
        return cdr.serialize_bool(value)

    def _encode_vector(self, value: Any, stamp: int) -> bytes:
        return cdr.serialize_vector3_stamped(stamp, self.frame, value)

    # --- decoding (orchestrator) ----------------------------------------------------------

    def _garbage(self, exc: Exception) -> GarbageError:
        return GarbageError(f"{self.topic}: {exc}")

    def _decode_float(self, data: bytes, stamp: int) -> float:
        try:
            v = cdr.decode_float64(data)
        except cdr.CdrError as exc:
            raise self._garbage(exc) from None
        if not math.isfinite(v):
            raise GarbageError(f"{self.topic}: non-finite value {v!r}")
        return v

    def _decode_int(self, data: bytes, stamp: int) -> int:
        try:
            return cdr.decode_int32(data)
        except cdr.CdrError as exc:
            raise self._garbage(exc) from None

    def _decode_bool(self, data: bytes, stamp: int) -> bool:
        try:
            return cdr.decode_bool(data)
        except cdr.CdrError as exc:
            raise self._garbage(exc) from None

    def _decode_vector(self, data: bytes, stamp: int) -> tuple[float, float, float]:
        try:
            got, frame, (x, y, z) = cdr.decode_vector3_stamped(data)
        except cdr.CdrError as exc:
            raise self._garbage(exc) from None
        if frame != self._frame_bytes:
            raise GarbageError(
                f"{self.topic}: frame_id {frame.decode(errors='replace')!r}, expected the declared {self.frame!r}"
            )
        if got != stamp:
            raise GarbageError(f"{self.topic}: header.stamp {got} ns, expected {stamp} ns (stale or early sample)")
        if not (math.isfinite(x) and math.isfinite(y) and math.isfinite(z)):
            raise GarbageError(f"{self.topic}: non-finite vector ({x!r}, {y!r}, {z!r})")
        return (x, y, z)


__all__ = ["GarbageError", "OutputCodec"]

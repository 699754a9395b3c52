"""The lockstep protocol between the orchestrator and one component node (pure Python).

Standard messages only, every field meaning what it says (``docs/ros2-protocol.md`` is the
reference for someone writing a node in C++ or behind a microcontroller bridge).  Per
component ``C`` of a run under namespace ``N`` (default ``/edt``):

``N/C/step`` — ``sensor_msgs/msg/JointState``, orchestrator → node
    The trigger.  ``header.stamp`` = the simulation time the node must reach (INIT: t0;
    STEP: t_k + dt, the same value as ``/clock``), ``header.frame_id`` = the phase
    (``init``, ``step``, ``terminate``), ``name`` = the input slots of ``C`` in declaration
    order (``r_eci.x``, ``altitude`` …), ``position`` = their values (plain doubles; booleans
    0.0/1.0, integers exact), ``velocity`` and ``effort`` empty.  A STEP advances from the
    node's previous time (the stamp of its last trigger) to ``header.stamp``.

``N/C/state`` — ``sensor_msgs/msg/JointState``, node → orchestrator: the acknowledgement
    Published once per trigger, after every output topic: ``header.stamp`` = the time the
    outputs hold (= the trigger's stamp), ``header.frame_id`` = ``C``, ``name`` = the
    output slots, ``position`` = their values.  This is the orchestrator's barrier.

``N/C/<output>`` — the typed signal topics of :mod:`edtwire.topics` (``std_msgs/Float64``,
    ``Int32``, ``Bool``, ``geometry_msgs/Vector3Stamped``), one message each per trigger,
    for ROS tools; the same values as ``state``.

``N/C/heartbeat`` — ``std_msgs/msg/Header``, node → orchestrator
    While a trigger takes longer than :data:`HEARTBEAT_S`: ``stamp`` = the trigger's stamp,
    ``frame_id`` = ``C``.  The orchestrator's step timeout counts silence, not work.

``N/C/error`` — ``std_msgs/msg/String``, node → orchestrator: why a trigger failed (instead
    of the state).

The samples travel as CDR bytes built and read here (:class:`NamedValues`, the bytes rclpy's
serialiser produces — checked in ``tests/test_ros_nodes.py``), so neither side builds
message objects per step.
"""

from __future__ import annotations

import math
import re
import struct
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

from components.contract import Component, EdtsimError, Kind, Signal
from components.registry import component_classes
from edtwire.cdr import ENCAPSULATION, split_time
from edtwire.layout import Layout, layout

PROTOCOL_VERSION = 2

PHASE_INIT = "init"
PHASE_STEP = "step"
PHASE_TERMINATE = "terminate"
PHASES = (PHASE_INIT, PHASE_STEP, PHASE_TERMINATE)

TRIGGER_TYPE = "sensor_msgs/msg/JointState"
STATE_TYPE = "sensor_msgs/msg/JointState"
HEARTBEAT_TYPE = "std_msgs/msg/Header"
ERROR_TYPE = "std_msgs/msg/String"

#: namespace of a run unless ``--namespace`` says otherwise
DEFAULT_NAMESPACE = "/edt"
#: a node working on one trigger longer than this sends a heartbeat (s), and every this often
HEARTBEAT_S = 0.5

_NAMESPACE_RE = re.compile(r"^(/[A-Za-z][A-Za-z0-9_]*)+$")


class ProtocolError(EdtsimError, ValueError):
    """A protocol message does not have the documented shape."""


def check_namespace(namespace: str) -> str:
    """``namespace`` as an absolute ROS namespace (``edt2`` → ``/edt2``), or ProtocolError."""
    ns = "/" + str(namespace).strip().strip("/")
    if not _NAMESPACE_RE.match(ns):
        raise ProtocolError(
            f"namespace {namespace!r}: must be /NAME[/NAME…], each NAME a letter then letters, digits or _"
        )
    return ns


def step_topic(component: str, namespace: str = DEFAULT_NAMESPACE) -> str:
    return f"{namespace}/{component}/step"


def state_topic(component: str, namespace: str = DEFAULT_NAMESPACE) -> str:
    return f"{namespace}/{component}/state"


def heartbeat_topic(component: str, namespace: str = DEFAULT_NAMESPACE) -> str:
    return f"{namespace}/{component}/heartbeat"


def error_topic(component: str, namespace: str = DEFAULT_NAMESPACE) -> str:
    return f"{namespace}/{component}/error"


def signal_topic(topic: str, namespace: str = DEFAULT_NAMESPACE) -> str:
    """The graph topic of a topic-map topic (``/edt/C/s``) in a run under ``namespace``."""
    return namespace + topic[len(DEFAULT_NAMESPACE) :] if topic.startswith(DEFAULT_NAMESPACE + "/") else topic


def clock_topic(namespace: str = DEFAULT_NAMESPACE) -> str:
    """``/clock`` for the default namespace; ``N/clock`` for any other (nodes remap theirs)."""
    return "/clock" if namespace == DEFAULT_NAMESPACE else f"{namespace}/clock"


def protocol_topics(component: str, namespace: str = DEFAULT_NAMESPACE) -> dict[str, str]:
    """``topic → type`` of the protocol topics of one component (besides its outputs)."""
    return {
        step_topic(component, namespace): TRIGGER_TYPE,
        state_topic(component, namespace): STATE_TYPE,
        heartbeat_topic(component, namespace): HEARTBEAT_TYPE,
        error_topic(component, namespace): ERROR_TYPE,
    }


# --------------------------------------------------------------------------------------
# CDR of std_msgs/Header and sensor_msgs/JointState
# --------------------------------------------------------------------------------------


def _cdr_string(offset: int, text: str) -> bytes:
    """A CDR string at ``offset`` (from the end of the encapsulation): padding to 4, length, bytes, NUL."""
    raw = text.encode("utf-8")
    if b"\x00" in raw:
        raise ProtocolError(f"{text!r} contains a NUL character")
    return b"\x00" * ((-offset) % 4) + struct.pack("<I", len(raw) + 1) + raw + b"\x00"


def encode_header(t_ns: int, frame_id: str) -> bytes:
    """``std_msgs/msg/Header`` bytes."""
    sec, nanosec = split_time(t_ns)
    return ENCAPSULATION + struct.pack("<iI", sec, nanosec) + _cdr_string(8, frame_id)


def decode_header(data: bytes) -> tuple[int, str]:
    """``(stamp ns, frame_id)`` of ``std_msgs/msg/Header`` bytes (little or big endian)."""
    r = _Reader(data)
    stamp = r.stamp()
    return stamp, r.string()


class _Reader:
    """Sequential CDR reader (XCDR1, either byte order) for the messages of this protocol."""

    def __init__(self, data: bytes) -> None:
        data = bytes(data)
        if len(data) < 4 or data[0] != 0 or data[1] not in (0, 1):
            raise ProtocolError(f"not a CDR payload (encapsulation {data[:4].hex()})")
        self.data, self.pos, self.e = data, 4, "<" if data[1] == 1 else ">"

    def _take(self, fmt: str, align: int):
        self.pos += (-(self.pos - 4)) % align
        s = struct.calcsize(fmt)
        if self.pos + s > len(self.data):
            raise ProtocolError(f"truncated payload ({len(self.data)} bytes)")
        out = struct.unpack_from(self.e + fmt, self.data, self.pos)
        self.pos += s
        return out

    def stamp(self) -> int:
        sec, nanosec = self._take("iI", 4)
        return sec * 1_000_000_000 + nanosec

    def string(self) -> str:
        (n,) = self._take("I", 4)
        raw = self.data[self.pos : self.pos + n]
        if n < 1 or len(raw) != n or raw[-1] != 0:
            raise ProtocolError("malformed string")
        self.pos += n
        return raw[:-1].decode("utf-8", errors="replace")

    def count(self) -> int:
        (n,) = self._take("I", 4)
        if n > len(self.data):
            raise ProtocolError(f"sequence length {n} beyond the payload")
        return n

    def doubles(self) -> tuple[float, ...]:
        n = self.count()
        return self._take(f"{n}d", 8) if n else ()  # Fast CDR does not align an empty sequence


def decode_joint_state(data: bytes) -> tuple[int, str, list[str], tuple[float, ...]]:
    """``(stamp ns, frame_id, name, position)`` of ``sensor_msgs/msg/JointState`` bytes."""
    r = _Reader(data)
    stamp, frame = r.stamp(), r.string()
    names = [r.string() for _ in range(r.count())]
    position = r.doubles()
    if r.doubles() or r.doubles():
        raise ProtocolError("velocity and effort must be empty")
    return stamp, frame, names, position


class NamedValues:
    """``sensor_msgs/msg/JointState`` with a fixed ``frame_id`` and ``name``: encoder and fast decoder.

    The bytes after the stamp up to the first value are the same in every message (the
    frame, the names, the counts), so encoding packs the stamp and the values around a
    constant block, and decoding compares that block and unpacks the values at a fixed
    offset; any other payload is parsed in full and refused with what differs.
    """

    def __init__(self, frame_id: str, names: Sequence[str]) -> None:
        self.frame_id = frame_id
        self.names = list(names)
        n = len(self.names)
        mid = bytearray(_cdr_string(8, frame_id))
        mid += b"\x00" * ((-(8 + len(mid))) % 4) + struct.pack("<I", n)
        for name in self.names:
            mid += _cdr_string(8 + len(mid), name)
        mid += b"\x00" * ((-(8 + len(mid))) % 4) + struct.pack("<I", n)
        if n:  # Fast CDR aligns the doubles, not an empty sequence
            mid += b"\x00" * ((-(8 + len(mid))) % 8)
        self._mid = bytes(mid)
        self._values_at = 4 + 8 + len(mid)
        self._values = struct.Struct(f"<{n}d")
        self._tail = struct.pack("<II", 0, 0)  # velocity[], effort[]
        self.size = self._values_at + self._values.size + len(self._tail)

    def encode(self, t_ns: int, values: Sequence[float]) -> bytes:
        sec, nanosec = split_time(t_ns)
        return b"".join(
            (ENCAPSULATION, struct.pack("<iI", sec, nanosec), self._mid, self._values.pack(*values), self._tail)
        )

    def fast(self, data: bytes) -> tuple[int, tuple[float, ...]] | None:
        """``(stamp ns, values)`` if ``data`` is this frame and these names as we serialise them, else None."""
        at = self._values_at
        if len(data) >= self.size and data[:4] == ENCAPSULATION and data[12:at] == self._mid:
            sec, nanosec = struct.unpack_from("<iI", data, 4)
            return sec * 1_000_000_000 + nanosec, self._values.unpack_from(data, at)
        return None

    def decode(self, data: bytes) -> tuple[int, tuple[float, ...]]:
        """``(stamp ns, values)``; ProtocolError naming what differs from this frame and these names."""
        got = self.fast(data)
        if got is not None:
            return got
        stamp, frame, names, position = decode_joint_state(data)
        if frame != self.frame_id:
            raise ProtocolError(f"header.frame_id {frame!r}, expected {self.frame_id!r}")
        if names != self.names:
            raise ProtocolError(f"name {names}, expected {self.names}")
        if len(position) != len(names):
            raise ProtocolError(f"{len(position)} positions for {len(names)} names")
        return stamp, tuple(position)


# --------------------------------------------------------------------------------------
# Layouts
# --------------------------------------------------------------------------------------


class SlotCodec:
    """The slots of some declared signals ↔ ``{signal: value}`` typed as declared."""

    def __init__(self, component: str, signals: Sequence[Signal]) -> None:
        self.component = component
        self.layout: Layout = layout(signals)
        #: one per signal: name, first slot, size (1 or 3), signal
        self.fields = self.layout.fields
        self.n_slots = len(self.layout)
        self.names = [s.label for s in self.layout.slots]

    def doubles(self, values: Mapping[str, Any]) -> list[float]:
        """The values as the flat list of doubles (every signal must be present)."""
        return [float(x) for x in self.layout.flatten(values)]

    def typed(self, flat: Sequence[float]) -> dict[str, Any]:
        """Slot doubles → ``{signal: value}`` (float, int, bool, 3-tuple), refusing impossible values."""
        if len(flat) != self.n_slots:
            raise ProtocolError(f"{self.component}: expected {self.n_slots} values, got {len(flat)}")
        out = self.layout.unflatten(flat)
        for name, _, size, sig in self.fields:
            if size == 1 and sig.kind is Kind.BOOLEAN:
                out[name] = _as_bool(sig, out[name])
            elif size == 1 and sig.kind is Kind.INTEGER:
                out[name] = _as_int(sig, out[name])
        return out

    def rows(self) -> list[tuple[int, str, str, str, str]]:
        """``(index, slot, type, unit, description)`` rows for the documentation."""
        rows = []
        for slot in self.layout.slots:
            s = slot.signal
            kind = "bool (0.0/1.0)" if s.kind is Kind.BOOLEAN else ("int" if s.kind is Kind.INTEGER else "float64")
            label = kind + (f", {s.frame}" if s.frame else "")
            rows.append((slot.offset, slot.label, label, s.unit or "—", s.description))
        return rows


class InputLayout(SlotCodec):
    """The input slots of one component class: the ``name``/``position`` of its triggers."""

    def __init__(self, cls: type[Component]) -> None:
        super().__init__(cls.name, list(cls.input_signals().values()))
        self.trigger = {p: NamedValues(p, [] if p == PHASE_TERMINATE else self.names) for p in PHASES}

    def decode(self, flat: Sequence[float]) -> dict[str, Any]:
        return self.typed(flat)


class OutputLayout(SlotCodec):
    """The output slots of one component class: the ``name``/``position`` of its states."""

    def __init__(self, cls: type[Component]) -> None:
        super().__init__(cls.name, list(cls.output_signals().values()))
        self.state = NamedValues(cls.name, self.names)
        self._real = [i for i, s in enumerate(self.layout.slots) if s.signal.kind is Kind.REAL]

    def decode(self, flat: Sequence[float]) -> dict[str, Any]:
        bad = [self.names[i] for i in self._real if not math.isfinite(flat[i])]
        if bad:
            raise ProtocolError(f"non-finite value of {', '.join(bad[:4])}")
        return self.typed(flat)


def _as_bool(sig: Signal, x: float) -> bool:
    if x == 0.0:
        return False
    if x == 1.0:
        return True
    raise ProtocolError(f"{sig.name}: boolean holds {x!r}, not 0.0 or 1.0")


def _as_int(sig: Signal, x: float) -> int:
    if not math.isfinite(x) or x != int(x) or not -(2**31) <= x < 2**31:
        raise ProtocolError(f"{sig.name}: integer holds {x!r}")
    return int(x)


@dataclass(frozen=True)
class Trigger:
    """One decoded trigger: the phase, the time to reach and the inputs."""

    phase: str
    stamp_ns: int
    inputs: dict[str, Any]


def encode_trigger(lay: InputLayout, phase: str, stamp_ns: int, values: Mapping[str, Any] | None = None) -> bytes:
    """Trigger bytes; ``values`` (every input) for INIT and STEP, ignored for TERMINATE."""
    if phase not in PHASES:
        raise ProtocolError(f"unknown phase {phase!r}; one of {list(PHASES)}")
    flat = [] if phase == PHASE_TERMINATE else lay.doubles(values or {})
    return lay.trigger[phase].encode(stamp_ns, flat)


def decode_trigger(lay: InputLayout, data: bytes) -> Trigger:
    for phase in (PHASE_STEP, PHASE_INIT):  # the bytes of our own orchestrator: no parsing
        got = lay.trigger[phase].fast(data)
        if got is not None:
            return Trigger(phase, got[0], lay.decode(got[1]))
    stamp, frame, names, position = decode_joint_state(data)
    if frame not in PHASES:
        raise ProtocolError(f"{lay.component}: header.frame_id {frame!r} is not a phase ({', '.join(PHASES)})")
    if frame == PHASE_TERMINATE:
        return Trigger(frame, stamp, {})
    if names != lay.names:
        raise ProtocolError(f"{lay.component}: trigger name {names}, expected the inputs {lay.names}")
    if len(position) != len(names):
        raise ProtocolError(f"{lay.component}: {len(position)} positions for {len(names)} inputs")
    return Trigger(frame, stamp, lay.decode(position))


def markdown_layout(classes: Mapping[str, type[Component]]) -> str:
    """Per component, the ``name`` entries of its trigger and state (for docs/ros2-protocol.md)."""
    parts = []
    for name, cls in classes.items():
        for what, lay, topic in (
            ("trigger", InputLayout(cls), step_topic(name)),
            ("state", OutputLayout(cls), state_topic(name)),
        ):
            parts.append(f"### `{name}` {what}: `{topic}` has {lay.n_slots} values\n")
            parts.append("| index | name | type | unit | description |\n| --- | --- | --- | --- | --- |")
            for idx, slot, kind, unit, desc in lay.rows():
                parts.append(f"| {idx} | `{slot}` | {kind} | {unit} | {desc.replace('|', chr(92) + '|')} |")
            parts.append("")
    return "\n".join(parts)


if __name__ == "__main__":  # the generated tables of docs/ros2-protocol.md
    print(markdown_layout(component_classes()), end="")

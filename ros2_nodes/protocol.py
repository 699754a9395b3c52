"""The lockstep protocol between the orchestrator and one component node (pure Python).

Everything here is standard ROS 2 messages; ``docs/ros2-protocol.md`` is the reference for
someone writing a node in C++ or behind a microcontroller bridge.  Per component ``C``:

``/edt/C/step`` — ``std_msgs/msg/UInt64MultiArray``, orchestrator → node, reliable
    The step trigger, carrying the node's inputs (the master hands each node its inputs,
    exactly as the in-process master calls ``set_inputs``)::

        data[0] = seq        0 for the initialisation, k + 1 for the step t_k → t_k+1
        data[1] = phase      0 INIT, 1 STEP, 2 TERMINATE
        data[2] = t_ns       start time of the step (INIT: t0), int64 two's complement
        data[3] = dt_ns      macro step (INIT, TERMINATE: 0)
        data[4 + i]          the inputs, in declaration order, each slot the IEEE-754
                             binary64 bit pattern of the value (a vector takes 3 slots x, y,
                             z; booleans are 0.0/1.0, integers exact doubles)

    ``layout`` is empty; the message has exactly ``4 + n_slots`` elements.

``/edt/C/<output>`` — the output topics of :mod:`edtwire.topics`, node → orchestrator
    Exactly one message on every output topic per trigger, all published *before* the
    acknowledgement; ``Vector3Stamped.header.stamp`` is the time the outputs hold (INIT: t0;
    STEP: t_ns + dt_ns) and ``header.frame_id`` the declared frame.

``/edt/C/step_done`` — ``std_msgs/msg/UInt64MultiArray``, node → orchestrator, reliable
    ``data = [seq, status]``: status 0 ok, 1 failed.  A failed step first publishes the
    reason on ``/edt/C/error`` (``std_msgs/msg/String``).

Time also travels on ``/clock`` (``rosgraph_msgs/msg/Clock``, the start time of the macro step
being computed), for nodes with ``use_sim_time``; it is never the barrier (rclpy subscribes
to it best effort with depth 1).
"""

from __future__ import annotations

import math
import struct
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

from components.contract import Component, EdtsimError, Kind, Signal
from components.registry import component_classes
from edtwire.layout import layout

PROTOCOL_VERSION = 1

PHASE_INIT = 0
PHASE_STEP = 1
PHASE_TERMINATE = 2
PHASE_NAMES = {PHASE_INIT: "INIT", PHASE_STEP: "STEP", PHASE_TERMINATE: "TERMINATE"}

STATUS_OK = 0
STATUS_FAILED = 1

#: header slots of a trigger: seq, phase, t_ns, dt_ns
HEADER_SLOTS = 4

STEP_TYPE = "std_msgs/msg/UInt64MultiArray"
DONE_TYPE = "std_msgs/msg/UInt64MultiArray"
ERROR_TYPE = "std_msgs/msg/String"

_U64 = (1 << 64) - 1


class ProtocolError(EdtsimError, ValueError):
    """A protocol message does not have the documented shape."""


def step_topic(component: str) -> str:
    return f"/edt/{component}/step"


def done_topic(component: str) -> str:
    return f"/edt/{component}/step_done"


def error_topic(component: str) -> str:
    return f"/edt/{component}/error"


def protocol_topics(component: str) -> dict[str, str]:
    """``topic → type`` of the protocol topics of one component (besides its outputs)."""
    return {step_topic(component): STEP_TYPE, done_topic(component): DONE_TYPE, error_topic(component): ERROR_TYPE}


def to_u64(value: int) -> int:
    """int64 (two's complement) → the uint64 slot."""
    value = int(value)
    if not -(1 << 63) <= value < (1 << 63):
        raise ProtocolError(f"{value} does not fit int64")
    return value & _U64


def from_u64(slot: int) -> int:
    """The uint64 slot → int64."""
    slot = int(slot)
    return slot - (1 << 64) if slot >= (1 << 63) else slot


class InputLayout:
    """The input slots of one component class: :func:`edtwire.layout.layout` of its inputs."""

    def __init__(self, cls: type[Component]) -> None:
        self.component = cls.name
        self.layout = layout(cls.input_signals().values())
        #: one per input: name, first slot, size (1 or 3), signal
        self.fields = self.layout.fields
        self.n_slots = n = len(self.layout)
        self._pack = struct.Struct(f"<{n}d")
        self._unpack = struct.Struct(f"<{n}Q")

    @property
    def length(self) -> int:
        """Number of ``data`` elements of a trigger."""
        return HEADER_SLOTS + self.n_slots

    def doubles(self, values: Mapping[str, Any]) -> list[float]:
        """The input values as the flat list of doubles (every input must be present)."""
        return [float(x) for x in self.layout.flatten(values)]

    def encode(self, values: Mapping[str, Any]) -> list[int]:
        """Input slots (bit patterns) of ``values``."""
        if not self.n_slots:
            return []
        return list(self._unpack.unpack(self._pack.pack(*self.doubles(values))))

    def decode(self, slots: Sequence[int]) -> dict[str, Any]:
        """Input slots → ``{input: value}`` typed as declared (float, int, bool, 3-tuple)."""
        if len(slots) != self.n_slots:
            raise ProtocolError(f"{self.component}: expected {self.n_slots} input slots, got {len(slots)}")
        if not self.n_slots:
            return {}
        out = self.layout.unflatten(self._pack.unpack(self._unpack.pack(*slots)))
        for name, _, size, sig in self.fields:
            if size == 1 and sig.kind is Kind.BOOLEAN:
                out[name] = _as_bool(sig, out[name])
            elif size == 1 and sig.kind is Kind.INTEGER:
                out[name] = _as_int(sig, out[name])
        return out

    def rows(self) -> list[tuple[int, str, str, str, str]]:
        """``(data index, input, type, unit, description)`` rows for the documentation."""
        rows = []
        for slot in self.layout.slots:
            s = slot.signal
            kind = "bool (0.0/1.0)" if s.kind is Kind.BOOLEAN else ("int" if s.kind is Kind.INTEGER else "float64")
            label = kind + (f", {s.frame}" if s.frame else "")
            rows.append((HEADER_SLOTS + slot.offset, slot.label, label, s.unit or "—", s.description))
        return rows


def _as_bool(sig: Signal, x: float) -> bool:
    if x == 0.0:
        return False
    if x == 1.0:
        return True
    raise ProtocolError(f"input {sig.name}: boolean slot holds {x!r}, not 0.0 or 1.0")


def _as_int(sig: Signal, x: float) -> int:
    if not math.isfinite(x) or x != int(x):
        raise ProtocolError(f"input {sig.name}: integer slot holds {x!r}")
    return int(x)


@dataclass(frozen=True)
class Trigger:
    """One decoded step trigger."""

    seq: int
    phase: int
    t_ns: int
    dt_ns: int
    inputs: dict[str, Any]

    @property
    def stamp_ns(self) -> int:
        """The time the outputs hold after this trigger (INIT: t0; STEP: t + dt)."""
        return self.t_ns + self.dt_ns if self.phase == PHASE_STEP else self.t_ns


def encode_trigger(layout: InputLayout, seq: int, phase: int, t_ns: int, dt_ns: int, values=None) -> list[int]:
    """``data`` of a trigger; ``values`` (every input) for INIT and STEP, ignored for TERMINATE."""
    if phase not in PHASE_NAMES:
        raise ProtocolError(f"unknown phase {phase}")
    head = [int(seq), int(phase), to_u64(t_ns), to_u64(dt_ns)]
    if phase == PHASE_TERMINATE:
        return head + [0] * layout.n_slots
    return head + layout.encode(values)


def decode_trigger(layout: InputLayout, data: Sequence[int]) -> Trigger:
    if len(data) != layout.length:
        raise ProtocolError(
            f"{layout.component}: a trigger has {layout.length} elements (4 header + {layout.n_slots} inputs), "
            f"got {len(data)}"
        )
    seq, phase, t, dt = int(data[0]), int(data[1]), from_u64(data[2]), from_u64(data[3])
    if phase not in PHASE_NAMES:
        raise ProtocolError(f"{layout.component}: unknown phase {phase} in trigger {seq}")
    if phase == PHASE_STEP and dt <= 0:
        raise ProtocolError(f"{layout.component}: STEP trigger {seq} has dt_ns = {dt}")
    inputs = {} if phase == PHASE_TERMINATE else layout.decode(list(data[HEADER_SLOTS:]))
    return Trigger(seq, phase, t, dt, inputs)


def markdown_layout(classes: Mapping[str, type[Component]]) -> str:
    """Per component, the index of every input in the trigger's ``data`` (for docs/ros2-protocol.md)."""
    parts = []
    for name, cls in classes.items():
        layout = InputLayout(cls)
        parts.append(f"### `{name}`: `{step_topic(name)}` has {layout.length} elements\n")
        parts.append("| index | input | type | unit | description |\n| --- | --- | --- | --- | --- |")
        parts.append("| 0–3 | seq, phase, t_ns, dt_ns | uint64 | —, —, ns, ns | header |")
        for idx, inp, kind, unit, desc in layout.rows():
            parts.append(f"| {idx} | `{inp}` | {kind} | {unit} | {desc.replace('|', chr(92) + '|')} |")
        parts.append("")
    return "\n".join(parts)


if __name__ == "__main__":  # the generated tables of docs/ros2-protocol.md
    print(markdown_layout(component_classes()), end="")

"""The one flattening of declared signals into scalar slots, shared by every transport.

A scalar signal takes one slot; a 3-vector takes three consecutive slots, its x, y, z in the
declared frame.  Slots follow the order of the signals given.  The FMU variables
(:func:`fmus.slave.scalar_variables`: value reference = slot offset of ``cls.SIGNALS``), the
FMU importer's get/set plans (:mod:`edtsim.transports.fmu`) and the ROS 2 trigger's input
slots (:class:`ros2_nodes.protocol.InputLayout`) are all this layout.

Copied into every FMU with the slave: it imports only the standard library and ``components``.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any, NamedTuple

from components.contract import Signal

AXES = ("x", "y", "z")


@dataclass(frozen=True)
class Slot:
    """One scalar slot: a scalar signal, or one axis of a 3-vector."""

    signal: Signal
    #: axis 0, 1, 2 (x, y, z) of a vector; None for a scalar signal
    index: int | None
    #: position in the layout
    offset: int

    @property
    def label(self) -> str:
        """``altitude``, or ``r_eci.x`` for an axis of a vector."""
        return self.signal.name if self.index is None else f"{self.signal.name}.{AXES[self.index]}"

    @property
    def start(self) -> Any:
        """Declared start value of this slot (an element for a vector)."""
        s = self.signal.start
        return s if self.index is None else s[self.index]


class Field(NamedTuple):
    """Where one signal sits: ``slots[offset : offset + size]``."""

    name: str
    offset: int
    size: int
    signal: Signal


class Layout:
    """Signals flattened into scalar slots (see the module docstring)."""

    def __init__(self, signals: Iterable[Signal]) -> None:
        self.signals: tuple[Signal, ...] = tuple(signals)
        slots: list[Slot] = []
        fields: list[Field] = []
        for sig in self.signals:
            offset = len(slots)
            fields.append(Field(sig.name, offset, sig.size, sig))
            if sig.is_vector:
                slots.extend(Slot(sig, i, offset + i) for i in range(3))
            else:
                slots.append(Slot(sig, None, offset))
        self.slots: tuple[Slot, ...] = tuple(slots)
        self.fields: tuple[Field, ...] = tuple(fields)

    def __len__(self) -> int:
        return len(self.slots)

    def flatten(self, values: Mapping[str, Any]) -> list[Any]:
        """The slot values of ``{signal: value}`` (every signal of the layout must be present)."""
        flat: list[Any] = []
        for name, _, size, _ in self.fields:
            v = values[name]
            if size == 3:
                flat.extend((v[0], v[1], v[2]))
            else:
                flat.append(v)
        return flat

    def unflatten(self, flat: Sequence[Any], fields: Iterable[Field] | None = None) -> dict[str, Any]:
        """``{signal: value}`` of slot values (a vector as a 3-tuple); ``fields`` selects signals."""
        return {
            name: (flat[o], flat[o + 1], flat[o + 2]) if size == 3 else flat[o]
            for name, o, size, _ in (self.fields if fields is None else fields)
        }


def layout(signals: Iterable[Signal]) -> Layout:
    """The slot layout of ``signals`` (in the order given)."""
    return Layout(signals)

"""The one flattening of declared signals into scalar slots, shared by every transport.

A scalar signal takes one slot; a 3-vector takes three consecutive slots, its x, y, z in the
declared frame.  Slots follow the order of the signals given.  The FMU variables
(:func:`fmus.slave.scalar_variables`: value reference = slot offset of ``cls.SIGNALS``), the
FMU importer's get/set plans (:mod:`edtsim.transports.fmu`) and the ROS 2 trigger's input
slots (:class:`ros2_nodes.protocol.InputLayout`) are all this layout.

Copied into every FMU with the slave: it imports only the standard library and ``components``.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass
from itertools import chain
from typing import Any, NamedTuple

from components.contract import Signal, tuple_getter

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


# --------------------------------------------------------------------------------------
# Precomputed (un)flattening for the per-step paths: a few C-level item gets per call, no
# Python loop over the values (the FMU importer and slave, edtsim.transports.fmu / fmus.slave)
# --------------------------------------------------------------------------------------


def _reorder(canonical: Sequence[Any], wanted: Sequence[Any]) -> Callable[[tuple], tuple] | None:
    """``canonical-order tuple → wanted-order tuple`` (None when the orders agree)."""
    if list(canonical) == list(wanted):
        return None
    where = {key: i for i, key in enumerate(canonical)}
    return tuple_getter([where[key] for key in wanted])


def flattener(entries: Sequence[tuple[Any, int | None]]) -> Callable[[Any], list]:
    """``values → list of the slots entries name``: ``(key, None)`` is the scalar ``values[key]``,
    ``(key, axis)`` one axis of the 3-vector there (``values`` a sequence or a mapping).

    Fastest when ``entries`` list the scalars first, then whole vectors axis by axis (no
    reordering pass); any order is served.
    """
    entries = [tuple(e) for e in entries]
    scalars = [p for p, axis in entries if axis is None]
    vectors = list(dict.fromkeys(p for p, axis in entries if axis is not None))
    canonical = [(p, None) for p in scalars] + [(p, axis) for p in vectors for axis in range(3)]
    pick_s, pick_v = tuple_getter(scalars), tuple_getter(vectors)
    reorder = _reorder(canonical, entries)
    from_iterable = chain.from_iterable
    if reorder is None:
        return lambda values: [*pick_s(values), *from_iterable(pick_v(values))]
    return lambda values: list(reorder((*pick_s(values), *from_iterable(pick_v(values)))))


def unflattener(entries: Sequence[tuple[int, int]]) -> Callable[[Sequence[Any]], tuple]:
    """``flat slots → tuple of values``: ``(offset, 1)`` is the scalar ``flat[offset]``,
    ``(offset, 3)`` the vector ``(flat[offset], flat[offset + 1], flat[offset + 2])``, in the
    order of ``entries``."""
    entries = [tuple(e) for e in entries]
    bad = [e for e in entries if e[1] not in (1, 3)]
    if bad:
        raise ValueError(f"slot entries must have size 1 or 3: {bad}")
    scalars = [o for o, n in entries if n == 1]
    vectors = [o for o, n in entries if n == 3]
    pick_s = tuple_getter(scalars)
    pick_v = tuple_getter([o + axis for o in vectors for axis in range(3)])
    reorder = _reorder([(o, 1) for o in scalars] + [(o, 3) for o in vectors], entries)
    if not vectors and reorder is None:
        return pick_s

    def unflatten(flat: Sequence[Any]) -> tuple:
        it = iter(pick_v(flat))
        items = pick_s(flat) + tuple(zip(it, it, it))
        return items if reorder is None else reorder(items)

    return unflatten

"""The shared leaf package: the one signal layout, the one CDR codec's decoders, the loader.

* layout: vectors take three consecutive slots, offsets follow the declarations, and
  flatten/unflatten round-trip every component's inputs, outputs and parameters;
* CDR: the decoders read what the encoders write (both byte orders for the single-message
  decoders, little endian for the vectorised one) and name what is wrong with a bad payload;
* loader: names and ``module:Class`` specs, with an error saying why a spec is not a component;
* the modules copied into every FMU (``layout``, ``loader``) import only the standard
  library and ``components``.
"""

from __future__ import annotations

import ast
import struct
import sys
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from components.contract import Causality
from components.registry import component_classes
from components.tether import Tether
from edtwire import cdr
from edtwire.layout import layout
from edtwire.loader import ComponentLoadError, load_component_class
from edtwire.msgdefs import MessageTypeError, message_class
from edtwire.topics import CLOCK_TYPE, TYPE_BOOL, TYPE_FLOAT64, TYPE_INT32, TYPE_VECTOR3_STAMPED

ROOT = Path(__file__).resolve().parents[1]
CLASSES = component_classes()


@pytest.mark.parametrize("name", list(CLASSES))
@pytest.mark.parametrize("causality", list(Causality))
def test_layout_slots_follow_the_declarations_and_round_trip(name, causality):
    signals = list(CLASSES[name].signals(causality).values())
    lay = layout(signals)
    assert len(lay) == sum(s.size for s in signals)
    assert [f.offset for f in lay.fields] == [sum(s.size for s in signals[:i]) for i in range(len(signals))]
    for f in lay.fields:
        slots = lay.slots[f.offset : f.offset + f.size]
        assert all(s.signal is f.signal for s in slots)
        assert [s.index for s in slots] == ([0, 1, 2] if f.size == 3 else [None])
    values = {s.name: s.start for s in signals}
    flat = lay.flatten(values)
    assert flat == [s.start for s in lay.slots]
    assert lay.unflatten(flat) == values
    first_vector = [f for f in lay.fields if f.size == 3][:1]
    assert set(lay.unflatten(flat, first_vector)) == {f.name for f in first_vector}


def test_slot_labels_name_the_axis():
    labels = [s.label for s in layout(Tether.input_signals().values()).slots]
    assert "r_eci.x" in labels and "r_eci.z" in labels


@settings(max_examples=80, deadline=None)
@given(
    x=st.floats(allow_nan=False, width=64),
    n=st.integers(-(2**31), 2**31 - 1),
    b=st.booleans(),
    t=st.integers(0, 2**40),
    frame=st.text(alphabet="abcdefghij_", min_size=0, max_size=12),
)
def test_decoders_read_what_the_encoders_write(x, n, b, t, frame):
    cases = [
        (TYPE_FLOAT64, cdr.serialize_float64(x), x),
        (TYPE_INT32, cdr.serialize_int32(n), n),
        (TYPE_BOOL, cdr.serialize_bool(b), b),
        (CLOCK_TYPE, cdr.serialize_clock(t), t),
        (TYPE_VECTOR3_STAMPED, cdr.serialize_vector3_stamped(t, frame, (x, -x, 1.5)), (x, -x, 1.5)),
    ]
    for msg_type, raw, value in cases:
        assert cdr.decode(msg_type, raw) == value, msg_type
        buf = np.frombuffer(b"\x07" * 3 + raw + raw, dtype=np.uint8)
        cols = cdr.decode_columns(msg_type, buf, np.array([3, 3 + len(raw)]))
        assert np.array_equal(cols, np.array([value, value])), msg_type
    assert cdr.decode_vector3_stamped(cases[-1][1])[:2] == (t, frame.encode())


def test_bad_payloads_are_named():
    with pytest.raises(cdr.CdrError, match="not a std_msgs/msg/Float64 CDR payload"):
        cdr.decode(TYPE_FLOAT64, b"\x00\x01\x00\x00\x01")
    with pytest.raises(cdr.CdrError, match="not a std_msgs/msg/Int32 CDR payload"):
        cdr.decode(TYPE_INT32, b"\x01\x01\x00\x00" + struct.pack("<i", 3))
    with pytest.raises(cdr.CdrError, match="boolean byte 2"):
        cdr.decode(TYPE_BOOL, b"\x00\x01\x00\x00\x02")
    good = cdr.serialize_vector3_stamped(5, "eci", (1.0, 2.0, 3.0))
    with pytest.raises(cdr.CdrError, match="truncated"):
        cdr.decode(TYPE_VECTOR3_STAMPED, good[:-1])
    with pytest.raises(cdr.CdrError, match="no CDR decoder"):
        cdr.decode("std_msgs/msg/String", good)
    big = b"\x00\x00\x00\x00" + struct.pack(">d", 2.5)
    assert cdr.decode(TYPE_FLOAT64, big) == 2.5
    buf = np.frombuffer(big, dtype=np.uint8)
    assert cdr.decode_columns(TYPE_FLOAT64, buf, np.array([0])) is None  # big endian: one by one
    bad_bool = np.frombuffer(b"\x00\x01\x00\x00\x02", dtype=np.uint8)
    assert cdr.decode_columns(TYPE_BOOL, bad_bool, np.array([0])) is None


def test_the_loader_takes_names_and_module_specs():
    assert load_component_class("tether") is Tether
    assert load_component_class("components.tether:Tether") is Tether
    with pytest.raises(ComponentLoadError, match="unknown component 'nope'"):
        load_component_class("nope")
    with pytest.raises(ComponentLoadError, match="cannot import"):
        load_component_class("no_such_module_xyz:Thing")
    with pytest.raises(ComponentLoadError, match="not a components.contract.Component subclass"):
        load_component_class("components.contract:Signal")
    with pytest.raises(ComponentLoadError, match="NAME or 'module:Class'"):
        load_component_class(":Tether")


def test_message_class_names_a_missing_package():
    with pytest.raises(MessageTypeError, match="not a ROS 2 type name"):
        message_class("Float64")
    with pytest.raises(MessageTypeError, match="install ros-no-such-msgs"):
        message_class("no_such_msgs/msg/Thing")


@pytest.mark.parametrize("module", ["__init__.py", "layout.py", "loader.py"])
def test_the_modules_copied_into_fmus_import_only_the_standard_library_and_components(module):
    tree = ast.parse((ROOT / "edtwire" / module).read_text())
    names = [a.name for n in ast.walk(tree) if isinstance(n, ast.Import) for a in n.names]
    names += [n.module for n in ast.walk(tree) if isinstance(n, ast.ImportFrom) and n.module]
    roots = {name.split(".")[0] for name in names} - {"__future__", "components"}
    assert roots <= set(sys.stdlib_module_names), roots


def test_flattener_and_unflattener_agree_with_the_layout():
    """The per-step (un)flattening of edtwire.layout gives Layout.flatten / unflatten's values
    for any order of the slots, from a sequence or a mapping."""
    from components.registry import component_classes
    from edtwire.layout import flattener, layout, unflattener

    for cls in component_classes().values():
        lay = layout(cls.SIGNALS)
        values = {s.name: tuple(float(i + 0.5 * k) for k in range(3)) if s.is_vector else float(i)
                  for i, s in enumerate(cls.SIGNALS)}  # fmt: skip
        flat = lay.flatten(values)
        entries = [(slot.signal.name, slot.index) for slot in lay.slots]
        assert flattener(entries)(values) == flat
        assert flattener(entries[::-1])(values) == flat[::-1]
        by_position = [values[s.name] for s in cls.SIGNALS]
        position = {s.name: i for i, s in enumerate(cls.SIGNALS)}
        assert flattener([(position[n], axis) for n, axis in entries])(by_position) == flat
        fields = [(f.offset, f.size) for f in lay.fields]
        assert unflattener(fields)(flat) == tuple(values[f.name] for f in lay.fields)
        assert unflattener(fields[::-1])(flat) == tuple(values[f.name] for f in lay.fields[::-1])

"""The generated nodes and the lockstep protocol.

* trigger (``sensor_msgs/JointState``: stamp, phase in frame_id, input names and values):
  exact round trip of every input value — a Hypothesis property — and clear errors for
  malformed triggers and states;
* the CDR bytes the nodes publish are the bytes rclpy's own serialiser produces for the
  standard messages, and the orchestrator's decoder rejects garbage;
* a node declares every component parameter as a read-only, documented ROS parameter,
  takes the scenario's values through a params file bit for bit, and reports every invalid
  parameter at once through the component's own validation (exit code 2);
* ``main(args)`` strips ROS arguments before its own parsing; ``docs/ros2-protocol.md``
  lists the trigger layout of the components as declared.
"""

from __future__ import annotations

import math
import struct
import subprocess
import sys
from pathlib import Path

import pytest
from conftest_ros import check_ros_environment, require_rclpy
from hypothesis import given, settings
from hypothesis import strategies as st

from components.contract import Causality, Kind
from components.registry import component_classes
from edtsim.scenario import find_scenario, load_scenario
from edtsim.transports.ros2 import params_file_text
from edtwire import cdr
from edtwire.topics import topics_for
from ros2_nodes import protocol
from ros2_nodes.msgs import GarbageError, OutputCodec

ROOT = Path(__file__).resolve().parents[1]
CLASSES = component_classes()


def _bits(x: float) -> int:
    return struct.unpack("<Q", struct.pack("<d", x))[0]


def _value_strategy(sig):
    if sig.kind is Kind.BOOLEAN:
        return st.booleans()
    if sig.kind is Kind.INTEGER:
        return st.integers(-(2**31), 2**31 - 1)
    f = st.floats(allow_nan=True, allow_infinity=True, width=64)
    return st.tuples(f, f, f) if sig.is_vector else f


@st.composite
def _trigger_case(draw):
    cls = draw(st.sampled_from(list(CLASSES.values())))
    values = {n: draw(_value_strategy(s)) for n, s in cls.input_signals().items()}
    stamp = draw(st.integers(-(2**40), 2**60))
    return cls, values, stamp


@settings(max_examples=200, deadline=None)
@given(_trigger_case(), st.sampled_from([protocol.PHASE_INIT, protocol.PHASE_STEP]))
def test_trigger_round_trip_is_exact_for_every_input(case, phase):
    cls, values, stamp = case
    layout = protocol.InputLayout(cls)
    data = protocol.encode_trigger(layout, phase, stamp, values)
    trig = protocol.decode_trigger(layout, data)
    assert (trig.phase, trig.stamp_ns) == (phase, stamp)
    assert set(trig.inputs) == set(values)
    for name, v in values.items():
        got = trig.inputs[name]
        if isinstance(v, tuple):
            assert [_bits(a) for a in got] == [_bits(b) for b in v]
        elif isinstance(v, bool):
            assert got is v
        elif isinstance(v, int):
            assert type(got) is int and got == v
        else:
            assert _bits(got) == _bits(v)  # -0.0, NaN payloads and subnormals included


def test_trigger_and_state_names_follow_the_declaration_order():
    cls = CLASSES["tether"]
    layout = protocol.InputLayout(cls)
    inputs = [s for s in cls.SIGNALS if s.causality is Causality.INPUT]
    assert [s.name for s in layout.fields] == [s.name for s in inputs]
    assert layout.n_slots == sum(s.size for s in inputs)
    assert layout.names[:3] == ["r_eci.x", "r_eci.y", "r_eci.z"]
    outputs = protocol.OutputLayout(cls)
    assert [f.name for f in outputs.fields] == list(cls.output_signals())
    assert outputs.state.frame_id == "tether"


def test_malformed_triggers_are_rejected_with_the_reason():
    layout = protocol.InputLayout(CLASSES["controller"])
    values = {n: s.start for n, s in CLASSES["controller"].input_signals().items()}
    good = protocol.encode_trigger(layout, protocol.PHASE_STEP, 10, values)
    with pytest.raises(protocol.ProtocolError, match="truncated"):
        protocol.decode_trigger(layout, good[:-12])
    with pytest.raises(protocol.ProtocolError, match="'jump' is not a phase"):
        protocol.decode_trigger(layout, protocol.NamedValues("jump", layout.names).encode(10, [0.0] * layout.n_slots))
    with pytest.raises(protocol.ProtocolError, match="expected the inputs"):
        protocol.decode_trigger(layout, protocol.NamedValues("step", ["a"]).encode(10, [0.0]))
    flat = layout.doubles(values)
    flat[0] = 0.5  # in_eclipse is the first input
    with pytest.raises(protocol.ProtocolError, match="in_eclipse: boolean holds 0.5"):
        protocol.decode_trigger(layout, layout.trigger["step"].encode(10, flat))
    with pytest.raises(protocol.ProtocolError, match="unknown phase"):
        protocol.encode_trigger(layout, "jump", 0, values)
    assert protocol.decode_trigger(layout, protocol.encode_trigger(layout, "terminate", 5)).phase == "terminate"


def test_the_orchestrator_decoder_of_the_state_rejects_garbage():
    out = protocol.OutputLayout(CLASSES["controller"])
    values = {n: s.start for n, s in CLASSES["controller"].output_signals().items()}
    flat = out.doubles(values)
    stamp, got = out.state.decode(out.state.encode(7, flat))
    assert stamp == 7 and out.decode(got) == values
    bad = list(flat)
    bad[1] = math.nan  # setpoint_cmd
    with pytest.raises(protocol.ProtocolError, match="non-finite value of setpoint_cmd"):
        out.decode(bad)
    bad = list(flat)
    bad[0] = 2.5  # mode
    with pytest.raises(protocol.ProtocolError, match="mode: integer holds 2.5"):
        out.decode(bad)
    with pytest.raises(protocol.ProtocolError, match="header.frame_id 'tether', expected 'controller'"):
        out.state.decode(protocol.NamedValues("tether", out.names).encode(7, flat))
    with pytest.raises(protocol.ProtocolError, match="name"):
        out.state.decode(protocol.NamedValues("controller", out.names[::-1]).encode(7, flat))
    with pytest.raises(protocol.ProtocolError, match="not a CDR payload"):
        out.state.decode(b"\x07\x07\x00\x00")
    assert protocol.decode_header(protocol.encode_header(-3, "tether")) == (-3, "tether")


def test_namespaces_are_checked_and_place_every_topic():
    assert protocol.check_namespace("edt2") == "/edt2"
    with pytest.raises(protocol.ProtocolError, match="namespace '/2x'"):
        protocol.check_namespace("/2x")
    assert protocol.step_topic("orbit", "/a/b") == "/a/b/orbit/step"
    assert protocol.signal_topic("/edt/orbit/r_eci", "/a") == "/a/orbit/r_eci"
    assert protocol.clock_topic() == "/clock" and protocol.clock_topic("/a") == "/a/clock"


def _spec(component: str, signal: str):
    return next(s for s in topics_for(CLASSES[component]) if s.signal.name == signal)


def test_the_signal_codec_rejects_garbage():
    vec = OutputCodec(_spec("tether", "f_em_eci"))
    good = vec.encode((1.0, -2.0, 3.5), 10**9)
    assert vec.decode(good, 10**9) == (1.0, -2.0, 3.5)
    with pytest.raises(GarbageError, match="header.stamp 1000000000 ns, expected 2000000000 ns"):
        vec.decode(good, 2 * 10**9)
    with pytest.raises(GarbageError, match="frame_id 'ecef'"):
        vec.decode(cdr.serialize_vector3_stamped(10**9, "ecef", (1.0, 2.0, 3.0)), 10**9)
    with pytest.raises(GarbageError, match="non-finite vector"):
        vec.decode(cdr.serialize_vector3_stamped(10**9, "eci", (1.0, math.inf, 3.0)), 10**9)
    with pytest.raises(GarbageError, match="truncated"):
        vec.decode(good[:-8], 10**9)
    f = OutputCodec(_spec("tether", "current"))
    assert f.decode(cdr.serialize_float64(-0.25), 0) == -0.25
    with pytest.raises(GarbageError, match="non-finite value nan"):
        f.decode(cdr.serialize_float64(math.nan), 0)
    with pytest.raises(GarbageError, match="not a std_msgs/msg/Float64 CDR payload"):
        f.decode(b"\x00\x01\x00\x00\x01", 0)
    b = OutputCodec(_spec("tether", "model_valid"))
    assert b.decode(cdr.serialize_bool(True), 0) is True
    with pytest.raises(GarbageError, match="boolean byte 7"):
        b.decode(b"\x00\x01\x00\x00\x07", 0)
    i = OutputCodec(_spec("controller", "mode"))
    assert i.decode(cdr.serialize_int32(-3), 0) == -3
    with pytest.raises(GarbageError, match="does not fit std_msgs/Int32"):
        i.encode(2**31, 0)


def test_big_endian_payloads_are_read_too():
    f = OutputCodec(_spec("tether", "current"))
    assert f.decode(b"\x00\x00\x00\x00" + struct.pack(">d", 2.5), 0) == 2.5


def test_the_docs_list_the_trigger_and_state_layouts_as_declared():
    doc = (ROOT / "docs" / "ros2-protocol.md").read_text()
    assert protocol.markdown_layout(CLASSES) in doc, "regenerate with: python -m ros2_nodes.protocol"


# --------------------------------------------------------------------------------------
# with rclpy
# --------------------------------------------------------------------------------------


@pytest.fixture
def ros_context():
    require_rclpy()
    check_ros_environment()
    contexts = []

    def make(args=()):
        import rclpy
        from rclpy.context import Context

        ctx = Context()
        rclpy.init(args=["test", *args], context=ctx)
        contexts.append(ctx)
        return ctx

    yield make
    import rclpy

    for ctx in contexts:
        if ctx.ok():
            rclpy.shutdown(context=ctx)


@pytest.mark.ros
def test_node_bytes_are_what_rclpy_serialises(ros_context):
    """Byte for byte up to the trailing alignment padding (Fast DDS pads to 4 bytes), both ways."""
    from geometry_msgs.msg import Vector3Stamped
    from rclpy.serialization import deserialize_message, serialize_message
    from std_msgs.msg import Bool, Float64, Int32

    v = Vector3Stamped()
    v.header.stamp.sec, v.header.stamp.nanosec = 12, 345
    v.header.frame_id = "eci"
    v.vector.x, v.vector.y, v.vector.z = 1.0, -2.0, 3e-300
    cases = [
        (_spec("tether", "f_em_eci"), (1.0, -2.0, 3e-300), v),
        (_spec("tether", "current"), -1.5e-7, Float64(data=-1.5e-7)),
        (_spec("controller", "mode"), 6, Int32(data=6)),
        (_spec("tether", "model_valid"), True, Bool(data=True)),
    ]
    stamp = 12 * 10**9 + 345
    for spec, value, msg in cases:
        codec = OutputCodec(spec)
        ours, theirs = codec.encode(value, stamp), serialize_message(msg)
        assert theirs[: len(ours)] == ours and len(theirs) - len(ours) < 4, spec.topic
        assert deserialize_message(ours, type(msg)) == msg
        assert codec.decode(theirs, stamp) == value
    from sensor_msgs.msg import JointState
    from std_msgs.msg import Header

    layout = protocol.InputLayout(CLASSES["power"])
    values = {"load_power": 1.25e4, "supply_power": 0.0, "mode": 3}
    trig = deserialize_message(protocol.encode_trigger(layout, "step", stamp, values), JointState)
    assert (trig.header.stamp.sec, trig.header.stamp.nanosec, trig.header.frame_id) == (12, 345, "step")
    assert list(trig.name) == ["load_power", "supply_power", "mode"] and list(trig.position) == [1.25e4, 0.0, 3.0]
    assert protocol.decode_trigger(layout, serialize_message(trig)).inputs == values
    head = Header(frame_id="power")
    head.stamp.sec, head.stamp.nanosec = 12, 345
    assert deserialize_message(protocol.encode_header(stamp, "power"), Header) == head
    assert protocol.decode_header(serialize_message(head)) == (stamp, "power")


@pytest.mark.ros
def test_a_node_declares_documented_read_only_parameters_and_uses_sim_time(ros_context):
    from ros2_nodes.node import ComponentNode

    node = ComponentNode(CLASSES["controller"], context=ros_context())
    try:
        n = node.node
        assert n.get_fully_qualified_name() == "/edt/controller"
        assert n.get_parameter("use_sim_time").value is True
        declared = CLASSES["controller"].parameters()
        for name, sig in declared.items():
            d = n.describe_parameter(name)
            assert d.read_only and sig.description in d.description
        d = n.describe_parameter("ion_current_cap")
        assert (
            "[A]" in d.description
            and "FLAG K1" in d.additional_constraints
            and "in [0.0, inf] A" in (d.additional_constraints)
        )
        assert "one of ['max_power'" in n.describe_parameter("strategy").additional_constraints
        pubs = {name: types for name, types in n.get_publisher_names_and_types_by_node("controller", "/edt")}
        for spec in topics_for(CLASSES["controller"]):
            assert pubs[spec.topic] == [spec.msg_type]
        for topic, msg_type in protocol.protocol_topics("controller").items():
            if topic != protocol.step_topic("controller"):
                assert pubs[topic] == [msg_type]
        subs = dict(n.get_subscriber_names_and_types_by_node("controller", "/edt"))
        assert subs[protocol.step_topic("controller")] == [protocol.TRIGGER_TYPE]
    finally:
        node.destroy()


@pytest.mark.ros
def test_scenario_parameters_reach_the_node_bit_for_bit(ros_context, tmp_path):
    from ros2_nodes.node import ComponentNode

    scenario = load_scenario(find_scenario("short"), overrides=["tether.length_km=15.3", "orbit.substeps=7"])
    for name in ("tether", "orbit", "environment"):
        params = scenario.params_of(name)
        path = tmp_path / f"{name}.yaml"
        path.write_text(params_file_text(f"/edt/{name}", params))
        node = ComponentNode(CLASSES[name], context=ros_context(["--ros-args", "--params-file", str(path)]))
        try:
            got = node.component.params
            assert set(got) == set(params)
            for k, v in params.items():
                assert type(got[k]) is type(v) and got[k] == v, (name, k, got[k], v)
                if isinstance(v, float):
                    assert _bits(got[k]) == _bits(v)
        finally:
            node.destroy()


@pytest.mark.ros
def test_invalid_parameters_are_all_reported_by_the_components_validation():
    require_rclpy()
    check_ros_environment()
    proc = subprocess.run(
        [sys.executable, "-m", "ros2_nodes.power", "--ros-args", "-p", "regulator_efficiency:=3.0", "-p", "bogus:=1"],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert proc.returncode == 2
    assert "invalid parameters of component 'power'" in proc.stderr
    assert "power.regulator_efficiency = 3.0: must be in [0.01, 1.0]" in proc.stderr
    assert "power.bogus = 1: unknown parameter" in proc.stderr


@pytest.mark.ros
def test_main_strips_ros_arguments_before_its_own_options(capsys):
    require_rclpy()
    from ros2_nodes import tether
    from ros2_nodes.node import main

    assert tether.main(["tether", "--describe", "--ros-args", "-p", "length:=1.0", "--log-level", "warn"]) == 0
    out = capsys.readouterr().out
    for spec in topics_for(CLASSES["tether"]):
        assert f"  {spec.topic}  {spec.msg_type}" in out
    assert "  [0] r_eci.x" in out and "state: header.stamp" in out
    assert main(["x", "--component-class", "toys:Acc", "--describe"]) == 0
    assert "/edt/acc/x" in capsys.readouterr().out
    assert main(["x", "--component-class", "toys:nothing"]) == 2


@pytest.mark.ros
def test_edtsim_node_lists_the_components_and_describes_one():
    require_rclpy()
    edtsim = str(Path(sys.executable).parent / "edtsim")
    proc = subprocess.run([edtsim, "node", "nope"], capture_output=True, text=True, timeout=60)
    assert proc.returncode == 2 and "unknown component 'nope'" in proc.stderr
    proc = subprocess.run([edtsim, "node", "power", "--describe"], capture_output=True, text=True, timeout=60)
    assert proc.returncode == 0, proc.stderr
    assert "/edt/power/state_of_charge  std_msgs/msg/Float64" in proc.stdout


@pytest.mark.ros
def test_edtsim_node_serves_the_scenarios_parameters_over_ros(ros_context):
    """``edtsim node NAME --scenario … --set …`` then ``-p`` overrides; read back through the parameter service."""
    from rcl_interfaces.srv import GetParameters, SetParameters
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.parameter import Parameter

    edtsim = str(Path(sys.executable).parent / "edtsim")
    cmd = [edtsim, "node", "tether", "--scenario", "short", "--set", "tether.length_km=15.5"]
    proc = subprocess.Popen([*cmd, "--ros-args", "-p", "n_tethers:=2"], stderr=subprocess.PIPE, text=True)
    ctx = ros_context()
    import rclpy

    node = rclpy.create_node("probe", context=ctx)
    ex = SingleThreadedExecutor(context=ctx)
    ex.add_node(node)
    try:
        get = node.create_client(GetParameters, "/edt/tether/get_parameters")
        assert get.wait_for_service(timeout_sec=30), "node did not come up"
        fut = get.call_async(GetParameters.Request(names=["length", "n_tethers", "use_sim_time"]))
        ex.spin_until_future_complete(fut, timeout_sec=30)
        assert fut.done(), "no answer from /edt/tether/get_parameters within 30 s"
        length, n, sim_time = fut.result().values
        assert (length.double_value, n.integer_value, sim_time.bool_value) == (15500.0, 2, True)
        put = node.create_client(SetParameters, "/edt/tether/set_parameters")
        assert put.wait_for_service(timeout_sec=10)
        fut = put.call_async(SetParameters.Request(parameters=[Parameter("length", value=1.0).to_parameter_msg()]))
        ex.spin_until_future_complete(fut, timeout_sec=30)
        assert fut.done(), "no answer from /edt/tether/set_parameters within 30 s"
        assert not fut.result().results[0].successful  # read-only: the node computes with what it started with
    finally:
        ex.shutdown(timeout_sec=0)
        node.destroy_node()
        proc.terminate()
        code = proc.wait(timeout=10)
        assert code == 0, f"edtsim node exited with {code}: {proc.stderr.read()[-2000:]}"

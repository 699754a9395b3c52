"""What :mod:`ros2_nodes.rclpy_compat` assumes of rclpy's internals, checked against the
installed rclpy: an upgrade that changes one of them fails here, by name, before a node or
the orchestrator misbehaves (names and signatures, then the behaviour on a real graph)."""

from __future__ import annotations

import time

import pytest
from conftest_ros import check_ros_environment, require_rclpy

from ros2_nodes.rclpy_compat import SubscriptionWaitSet, parameter_overrides, publisher_gid, take


def test_the_rcl_bindings_have_the_names_the_compat_module_uses():
    require_rclpy()
    from rclpy.impl.implementation_singleton import rclpy_implementation

    ws = rclpy_implementation.WaitSet
    for name in ("clear_entities", "add_subscription", "wait", "get_ready_entities"):
        assert callable(getattr(ws, name, None)), f"rclpy WaitSet.{name} is gone"
    assert callable(getattr(rclpy_implementation.Subscription, "take_message", None))


@pytest.mark.ros
def test_wait_take_gid_and_overrides_on_a_real_graph():
    require_rclpy()
    check_ros_environment()
    import rclpy
    from rclpy.context import Context
    from rclpy.parameter import Parameter
    from std_msgs.msg import Float64

    ctx = Context()
    rclpy.init(args=["test", "--ros-args", "-p", "undeclared:=3"], context=ctx)
    try:
        node = rclpy.create_node("compat", context=ctx, parameter_overrides=[Parameter("x", value=1.0)])
        overrides = parameter_overrides(node)
        assert overrides["undeclared"].value == 3 and overrides["x"].value == 1.0
        pub = node.create_publisher(Float64, "/edt_compat_test", 10)
        sub = node.create_subscription(Float64, "/edt_compat_test", lambda m: None, 10, raw=False)
        raw = node.create_subscription(Float64, "/edt_compat_test", lambda m: None, 10, raw=True)
        ws = SubscriptionWaitSet(2, ctx)
        deadline = time.monotonic() + 10
        while pub.get_subscription_count() < 2 and time.monotonic() < deadline:
            time.sleep(0.01)
        assert take(sub) is None
        assert not ws.wait([sub], 1_000_000)
        assert ws.ready([sub, raw], 1_000_000) == []
        pub.publish(Float64(data=2.5))
        assert ws.wait([sub, raw], 5_000_000_000)
        assert ws.ready([sub, raw], 5_000_000_000) == [sub, raw]  # both hold the sample
        msg, info = take(sub)
        assert msg.data == 2.5
        data, _ = take(raw, True)
        assert isinstance(data, bytes) and data[4:] == b"\x00\x00\x00\x00\x00\x00\x04@"
        gid = publisher_gid(info)
        assert isinstance(gid, bytes) and len(gid) >= 16
        assert publisher_gid({}) is None
        node.destroy_node()
    finally:
        rclpy.shutdown(context=ctx)

#!/usr/bin/env python3
"""A hand-written external controller node (plain rclpy) for hardware-in-the-loop runs.

It replaces edtsim's ``controller`` component in the ROS 2 graph and speaks the lockstep
protocol of ``docs/ros2-protocol.md`` with nothing but rclpy and the standard messages — the
same thing a C++ node or a microcontroller bridge would do.  It does not import edtsim.

Control law (power limiting with a battery-full derating): run the generator at maximum
power, but clip the load power to an upper limit UL that is lowered linearly when the
battery is nearly full::

    UL(soc) = p_upper_max                                           soc ≤ soc_knee
            = p_upper_max − (p_upper_max − p_upper_min)·(soc − soc_knee)/(soc_full − soc_knee)
            = p_upper_min                                           soc ≥ soc_full

Outputs: mode = GENERATOR_LIMITED (2) with power_upper_cmd = UL and power_lower_cmd = 0 (no
lower limit, so no gas-feed ramp), ion_current_cmd / ion_current_cap_cmd passed from the
parameters, setpoint_cmd = thrust_cap_cmd = load_resistance_cmd = 0, protection_state = 1
while derated (UL < p_upper_max), else 0.

Run (then ``edtsim run SCENARIO --transport ros2 --external controller``)::

    python examples/external_controller.py --ros-args -p p_upper_max:=15000.0

The node exits after the orchestrator's TERMINATE (``--serve-forever`` keeps it for the next run).
"""

from __future__ import annotations

import argparse
import struct
import sys
import time

import rclpy
from rcl_interfaces.msg import ParameterDescriptor
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rclpy.utilities import remove_ros_args
from std_msgs.msg import Float64, Int32, String, UInt64MultiArray

COMPONENT = "controller"
# --- protocol constants (docs/ros2-protocol.md) -----------------------------------------
INIT, STEP, TERMINATE = 0, 1, 2
OK, FAILED = 0, 1
#: the controller's inputs in trigger order (data[4:]); one float64 bit pattern each
INPUTS = (
    "in_eclipse",
    "load_power",
    "supply_power",
    "thrust",
    "p_max_available",
    "state_of_charge",
    "regulator_demand",
)
#: the controller's outputs: topic /edt/controller/<name>, message type
OUTPUTS = (
    ("mode", Int32),
    ("setpoint_cmd", Float64),
    ("power_upper_cmd", Float64),
    ("power_lower_cmd", Float64),
    ("ion_current_cmd", Float64),
    ("ion_current_cap_cmd", Float64),
    ("thrust_cap_cmd", Float64),
    ("load_resistance_cmd", Float64),
    ("protection_state", Int32),
)
GENERATOR_LIMITED = 2
RELIABLE = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=10,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.VOLATILE,
)


def upper_limit(soc: float, p_upper_max: float, p_upper_min: float, soc_knee: float, soc_full: float) -> float:
    """The derated upper limit UL of the load power (W) at state of charge ``soc``."""
    if soc <= soc_knee:
        return p_upper_max
    if soc >= soc_full:
        return p_upper_min
    return p_upper_max - (p_upper_max - p_upper_min) * (soc - soc_knee) / (soc_full - soc_knee)


class ExternalController(Node):
    def __init__(self, serve_forever: bool = False) -> None:
        super().__init__(COMPONENT, namespace="/edt", parameter_overrides=[Parameter("use_sim_time", value=True)])
        d = ParameterDescriptor
        self.declare_parameter("p_upper_max", 20.0e3, d(description="UL when the battery is not full [W]"))
        self.declare_parameter("p_upper_min", 2.0e3, d(description="UL at soc_full and above [W]"))
        self.declare_parameter("soc_knee", 0.8, d(description="derating starts above this state of charge [1]"))
        self.declare_parameter("soc_full", 1.0, d(description="UL reaches p_upper_min here [1]"))
        self.declare_parameter("ion_current", 1.0, d(description="commanded nominal ion current I_ia0 [A]"))
        self.declare_parameter("ion_current_cap", 2.0, d(description="cap of the I_ia0 ramp [A]"))
        p = {n: self.get_parameter(n).value for n in ("p_upper_max", "p_upper_min", "soc_knee", "soc_full")}
        if not (0.0 <= p["p_upper_min"] <= p["p_upper_max"] and 0.0 <= p["soc_knee"] < p["soc_full"] <= 1.0):
            raise ValueError(f"need 0 <= p_upper_min <= p_upper_max and 0 <= soc_knee < soc_full <= 1, got {p}")
        self.law = p
        self.serve_forever = serve_forever
        self.finished = False
        self.pubs = {name: (self.create_publisher(t, f"/edt/{COMPONENT}/{name}", RELIABLE), t) for name, t in OUTPUTS}
        self.done = self.create_publisher(UInt64MultiArray, f"/edt/{COMPONENT}/step_done", RELIABLE)
        self.error = self.create_publisher(String, f"/edt/{COMPONENT}/error", RELIABLE)
        self.create_subscription(UInt64MultiArray, f"/edt/{COMPONENT}/step", self.on_step, RELIABLE)
        self.get_logger().info(f"external controller ready, law {self.law}")

    def ack(self, seq: int, status: int) -> None:
        self.done.publish(UInt64MultiArray(data=[seq, status]))

    def on_step(self, msg: UInt64MultiArray) -> None:
        data = list(msg.data)
        seq = data[0] if data else 0
        if len(data) != 4 + len(INPUTS):
            self.error.publish(String(data=f"expected {4 + len(INPUTS)} elements, got {len(data)}"))
            self.ack(seq, FAILED)
            return
        phase = data[1]
        if phase == TERMINATE:
            self.ack(seq, OK)
            self.finished = not self.serve_forever
            return
        # inputs: IEEE-754 bit patterns → doubles
        values = struct.unpack(f"<{len(INPUTS)}d", struct.pack(f"<{len(INPUTS)}Q", *data[4:]))
        u = dict(zip(INPUTS, values))
        if phase == INIT:  # the orchestrator must be matched before the first outputs (bounded wait)
            deadline = time.monotonic() + 10.0
            pubs = [pub for pub, _ in self.pubs.values()] + [self.done]
            while time.monotonic() < deadline and any(pub.get_subscription_count() < 1 for pub in pubs):
                time.sleep(0.005)
        ul = upper_limit(u["state_of_charge"], **self.law)
        out = {
            "mode": GENERATOR_LIMITED,
            "setpoint_cmd": 0.0,
            "power_upper_cmd": ul,
            "power_lower_cmd": 0.0,
            "ion_current_cmd": float(self.get_parameter("ion_current").value),
            "ion_current_cap_cmd": float(self.get_parameter("ion_current_cap").value),
            "thrust_cap_cmd": 0.0,
            "load_resistance_cmd": 0.0,
            "protection_state": 1 if ul < self.law["p_upper_max"] else 0,
        }
        for name, value in out.items():
            pub, msg_type = self.pubs[name]
            pub.publish(msg_type(data=value))
        self.ack(seq, OK)


def main(args=None) -> int:
    argv = sys.argv if args is None else list(args)
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--serve-forever", action="store_true", help="stay up after TERMINATE (several runs)")
    opts = parser.parse_args(remove_ros_args(argv)[1:])
    rclpy.init(args=argv)
    node = ExternalController(serve_forever=opts.serve_forever)
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    try:
        while rclpy.ok() and not node.finished:
            executor.spin_once(timeout_sec=0.1)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        node.destroy_node()
        if rclpy.ok():
            rclpy.shutdown()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

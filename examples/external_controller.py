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

The node exits after the orchestrator's TERMINATE (``--serve-forever`` keeps it for the next
run; ``--namespace /edt2`` joins a run started with that namespace).  Its read-only
parameter ``strategy`` says what it does; the run's summary reports it.
"""

from __future__ import annotations

import argparse
import sys
import time

import rclpy
from rcl_interfaces.msg import ParameterDescriptor
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rclpy.utilities import remove_ros_args
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64, Int32, String

COMPONENT = "controller"
STRATEGY = "external_soc_derating"
#: the controller's inputs: the trigger's name[] (and position[] in the same order)
INPUTS = (
    "in_eclipse",
    "load_power",
    "supply_power",
    "thrust",
    "p_max_available",
    "state_of_charge",
    "regulator_demand",
)
#: the controller's outputs: topic NS/controller/<name>, message type; also the state's name[]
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
    def __init__(self, serve_forever: bool = False, namespace: str = "/edt") -> None:
        super().__init__(COMPONENT, namespace=namespace, parameter_overrides=[Parameter("use_sim_time", value=True)])
        d = ParameterDescriptor
        self.declare_parameter("strategy", STRATEGY, d(description="what this controller does", read_only=True))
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
        base = f"{namespace}/{COMPONENT}"
        self.pubs = {name: (self.create_publisher(t, f"{base}/{name}", RELIABLE), t) for name, t in OUTPUTS}
        self.state = self.create_publisher(JointState, f"{base}/state", RELIABLE)
        self.error = self.create_publisher(String, f"{base}/error", RELIABLE)
        self.create_subscription(JointState, f"{base}/step", self.on_step, RELIABLE)
        self.get_logger().info(f"external controller ready, law {self.law}")

    def on_step(self, msg: JointState) -> None:
        phase = msg.header.frame_id
        if phase == "terminate":
            self.finished = not self.serve_forever
            return
        if list(msg.name) != list(INPUTS):
            self.error.publish(String(data=f"trigger inputs {list(msg.name)}, expected {list(INPUTS)}"))
            return
        u = dict(zip(msg.name, msg.position))
        if phase == "init":  # the orchestrator must be matched before the first answer (bounded wait)
            deadline = time.monotonic() + 10.0
            while time.monotonic() < deadline and self.state.get_subscription_count() < 1:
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
        # the acknowledgement: every output, as doubles, stamped with the trigger's time
        state = JointState(name=list(out), position=[float(v) for v in out.values()])
        state.header.stamp, state.header.frame_id = msg.header.stamp, COMPONENT
        self.state.publish(state)


def main(args=None) -> int:
    argv = sys.argv if args is None else list(args)
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--serve-forever", action="store_true", help="stay up after TERMINATE (several runs)")
    parser.add_argument("--namespace", default="/edt", help="namespace of the run (default /edt)")
    opts = parser.parse_args(remove_ros_args(argv)[1:])
    rclpy.init(args=argv)
    node = ExternalController(serve_forever=opts.serve_forever, namespace=opts.namespace)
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

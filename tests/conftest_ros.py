"""Helpers shared by the ROS 2 tests (imported by tests/test_ros_*.py; not a pytest conftest).

* :func:`require_rclpy` — skip without rclpy, except in CI (``CI`` set) where a missing rclpy
  must fail loudly;
* :func:`check_ros_environment` — the session's own ROS_DOMAIN_ID (never 0) and
  ``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST`` (set by tests/conftest.py);
* :func:`our_node_pids` — every live process started on behalf of this test process (the ROS
  2 transport marks its nodes with ``EDTSIM_ROS_PARENT_PID``), found through ``/proc``;
* :data:`FAKE_SIG_NODE` — a plain-rclpy node serving the toy component ``sig``
  (tests/toys.py) that can publish garbage at a chosen step.
"""

from __future__ import annotations

import os
import subprocess
import sys
import time
from pathlib import Path

import pytest

from ros2_nodes.node import PARENT_ENV


def require_rclpy() -> None:
    if os.environ.get("CI"):
        import rclpy  # noqa: F401 — in CI the ROS 2 tests must run: a missing rclpy fails here

    else:
        pytest.importorskip("rclpy")


def check_ros_environment() -> None:
    domain = os.environ.get("ROS_DOMAIN_ID", "")
    assert domain.isdigit() and 1 <= int(domain) <= 101, f"tests need their own ROS_DOMAIN_ID, got {domain!r}"
    assert os.environ.get("ROS_AUTOMATIC_DISCOVERY_RANGE") == "LOCALHOST"


def _state(pid: int) -> str | None:
    try:
        stat = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return None
    return stat.rsplit(")", 1)[1].split()[0]


def alive(pid: int) -> bool:
    """The process exists and is not a zombie."""
    state = _state(pid)
    return state is not None and state not in ("Z", "X")


def our_node_pids(parent: int | None = None) -> list[int]:
    """Live processes whose environment names this process (or ``parent``) as their orchestrator."""
    marker = f"{PARENT_ENV}={os.getpid() if parent is None else parent}".encode()
    found = []
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            env = (entry / "environ").read_bytes()
        except OSError:
            continue
        if marker in env.split(b"\0") and alive(int(entry.name)):
            found.append(int(entry.name))
    return found


def wait_gone(pids, timeout_s: float = 5.0) -> list[int]:
    deadline = time.monotonic() + timeout_s
    left = [p for p in pids if alive(p)]
    while left and time.monotonic() < deadline:
        time.sleep(0.05)
        left = [p for p in left if alive(p)]
    return left


def start_script(path: Path, *args: str, log: Path | None = None) -> subprocess.Popen:
    out = open(log, "wb") if log is not None else subprocess.DEVNULL  # noqa: SIM115
    return subprocess.Popen([sys.executable, str(path), *args], stdin=subprocess.DEVNULL, stdout=out, stderr=out)


def end_process(proc: subprocess.Popen) -> None:
    """End a process this test started, by its PID."""
    if proc.poll() is None:
        proc.terminate()
        try:
            proc.wait(timeout=3)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait(timeout=5)


#: plain-rclpy node for the toy component ``sig`` (no inputs; outputs r, n, flag, v_eci, w_body),
#: written from docs/ros2-protocol.md alone; argv[1] = fault (none | nan | frame | stamp | names |
#: silent | error), argv[2] = the trigger (0 = init, k = the k-th step) at which to inject it
FAKE_SIG_NODE = r"""
import math, sys, time
import rclpy
from rclpy.executors import SingleThreadedExecutor
from rclpy.qos import QoSProfile, ReliabilityPolicy, HistoryPolicy, DurabilityPolicy
from sensor_msgs.msg import JointState
from std_msgs.msg import String

fault, at = sys.argv[1], int(sys.argv[2])
Q = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=10, reliability=ReliabilityPolicy.RELIABLE,
               durability=DurabilityPolicy.VOLATILE)
NAMES = ["r", "n", "flag", "v_eci.x", "v_eci.y", "v_eci.z", "w_body.x", "w_body.y", "w_body.z"]
rclpy.init()
node = rclpy.create_node("sig", namespace="/edt")
state = node.create_publisher(JointState, "/edt/sig/state", Q)
error = node.create_publisher(String, "/edt/sig/error", Q)
count = [-1]
finished = [False]

def on_step(msg):
    if msg.header.frame_id == "terminate":
        finished[0] = True
        return
    count[0] = seq = 0 if msg.header.frame_id == "init" else count[0] + 1
    if seq == 0:
        while state.get_subscription_count() < 1:
            time.sleep(0.005)
    bad = seq == at
    if bad and fault == "silent":
        return
    if bad and fault == "error":
        error.publish(String(data=f"fake failure at trigger {seq}"))
        return
    out = JointState()
    out.header.stamp = msg.header.stamp
    if bad and fault == "stamp":
        out.header.stamp.nanosec += 1
    out.header.frame_id = "sog" if bad and fault == "frame" else "sig"
    out.name = NAMES[::-1] if bad and fault == "names" else NAMES
    r = math.nan if bad and fault == "nan" else 1.5 * seq
    out.position = [r, float(seq), float(seq % 2), 1.0, 2.0, float(seq), 0.0, 0.0, 1.0]
    state.publish(out)

node.create_subscription(JointState, "/edt/sig/step", on_step, Q)
ex = SingleThreadedExecutor(); ex.add_node(node)
deadline = time.monotonic() + 60
while rclpy.ok() and not finished[0] and time.monotonic() < deadline:
    ex.spin_once(timeout_sec=0.05)
"""

"""QoS profiles of the graph and of ``run.mcap``, as plain data (rosbag2's YAML form).

One profile is what rosbag2 (metadata version 9) writes into a channel's
``offered_qos_profiles``: enum names (``keep_last``, ``reliable``, ``volatile``) and
durations as ``{sec, nsec}`` with RMW's "infinite".  The recorder writes them as channel
metadata (:func:`qos_yaml`); the ROS 2 nodes and the orchestrator convert the same dicts
to rclpy profiles (:func:`ros2_nodes.qos.rclpy_qos`), so graph and recording agree:

* signal topics: reliable, keep last 10, volatile — a lost sample would break the step;
* ``/clock``: best effort, keep last 1 (``rclcpp::ClockQoS``, what rclpy's time source
  subscribes with); information for ``use_sim_time``, never the barrier;
* protocol topics (trigger, acknowledgement, error): reliable, keep last 10, volatile.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import yaml

#: rosbag2 (Jazzy and later) writes "infinite" QoS durations as RMW_DURATION_INFINITE
INFINITE = {"sec": 9223372036, "nsec": 854775807}


def qos_profile(reliability: str, depth: int, durability: str = "volatile") -> dict[str, Any]:
    """One QoS profile as rosbag2 serialises it (metadata version 9 field names)."""
    return {
        "history": "keep_last",
        "depth": depth,
        "reliability": reliability,
        "durability": durability,
        "deadline": dict(INFINITE),
        "lifespan": dict(INFINITE),
        "liveliness": "automatic",
        "liveliness_lease_duration": dict(INFINITE),
        "avoid_ros_namespace_conventions": False,
    }


#: QoS of the signal topics, of /clock and of the lockstep protocol topics
SIGNAL_QOS = qos_profile("reliable", 10)
CLOCK_QOS = qos_profile("best_effort", 1)
PROTOCOL_QOS = qos_profile("reliable", 10)


def qos_yaml(profile: Mapping[str, Any]) -> str:
    """``offered_qos_profiles`` channel metadata text (a YAML list with one profile).

    Emitted once per distinct profile (a recording has a hundred channels and two profiles).
    """
    key = repr(list(profile.items()))
    text = _QOS_TEXT.get(key)
    if text is None:
        text = _QOS_TEXT[key] = yaml.safe_dump([dict(profile)], sort_keys=False, default_flow_style=False).rstrip("\n")
    return text


_QOS_TEXT: dict[str, str] = {}

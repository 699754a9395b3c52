"""QoS of the ROS 2 graph: the plain profiles of :mod:`edtwire.qos` as rclpy ``QoSProfile`` objects.

The signal topics and ``/clock`` use the profiles the MCAP recording declares in its
``offered_qos_profiles`` (:data:`edtwire.qos.SIGNAL_QOS`, :data:`edtwire.qos.CLOCK_QOS`),
so the graph and ``run.mcap`` agree:

* signal topics: reliable, keep last 10, volatile — what a bag recorder of the graph
  expects (the orchestrator's barrier is the state, not these);
* ``/clock``: best effort, keep last 1 (what rclpy's time source subscribes with); it is
  information for ``use_sim_time``, never the barrier;
* protocol topics (``NS/C/step``, ``NS/C/state``, ``NS/C/heartbeat``, ``NS/C/error``):
  reliable, keep last 10, volatile.  Nothing is latched: a node that (re)joins late must not act on an old
  trigger; the orchestrator waits for discovery before the first trigger instead.

:func:`rclpy_qos` converts any rosbag2-YAML profile (also the player's, :func:`edtsim.replay.play`).
rclpy is imported when a profile is converted: importing this module needs no ROS 2.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from components.contract import NS_PER_S, EdtsimError
from edtwire.qos import CLOCK_QOS, PROTOCOL_QOS, SIGNAL_QOS

#: RMW_DURATION_INFINITE in ns (rosbag2 writes it as 9223372036 s 854775807 ns)
_INFINITE_NS = 9223372036854775807


class QosError(EdtsimError, ValueError):
    """A QoS profile names a policy value ROS 2 does not have."""


def rclpy_qos(profile: Mapping[str, Any]):
    """rosbag2-YAML QoS profile (version 9 names, or the integer enums of version ≤ 8) → ``rclpy.qos.QoSProfile``."""
    from rclpy.duration import Duration, Infinite
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, LivelinessPolicy, QoSProfile, ReliabilityPolicy

    def policy(enum, key: str, default: str):
        value = profile.get(key, default)
        if isinstance(value, int):
            return enum(value)
        try:
            return enum.get_from_short_key(str(value))
        except KeyError:
            raise QosError(f"QoS {key} = {value!r} is not a ROS 2 {enum.__name__}") from None

    def duration(key: str):
        value = profile.get(key)
        if not value:
            return Duration()
        ns = int(value.get("sec", 0)) * NS_PER_S + int(value.get("nsec", 0))
        if ns >= _INFINITE_NS or int(value.get("sec", 0)) >= 0x7FFFFFFF:
            return Infinite
        return Duration(nanoseconds=ns)

    history = policy(HistoryPolicy, "history", "keep_last")
    depth = int(profile.get("depth", 10))
    return QoSProfile(
        history=history,
        depth=max(depth, 1) if history == HistoryPolicy.KEEP_LAST else depth,
        reliability=policy(ReliabilityPolicy, "reliability", "reliable"),
        durability=policy(DurabilityPolicy, "durability", "volatile"),
        deadline=duration("deadline"),
        lifespan=duration("lifespan"),
        liveliness=policy(LivelinessPolicy, "liveliness", "automatic"),
        liveliness_lease_duration=duration("liveliness_lease_duration"),
        avoid_ros_namespace_conventions=bool(profile.get("avoid_ros_namespace_conventions", False)),
    )


def signal_qos():
    """rclpy ``QoSProfile`` of the signal (output) topics."""
    return rclpy_qos(SIGNAL_QOS)


def clock_qos():
    """rclpy ``QoSProfile`` of ``/clock``."""
    return rclpy_qos(CLOCK_QOS)


def protocol_qos():
    """rclpy ``QoSProfile`` of the trigger, acknowledgement and error topics."""
    return rclpy_qos(PROTOCOL_QOS)

"""QoS profiles of the ROS 2 graph.

The signal topics and ``/clock`` use the profiles the MCAP recording declares in its
``offered_qos_profiles`` (:data:`edtsim.recorder.SIGNAL_QOS`, :data:`edtsim.recorder.CLOCK_QOS`),
so the graph and ``run.mcap`` agree:

* signal topics: reliable, keep last 10, volatile — a lost sample would break the step, so
  the barrier waits for every one of them;
* ``/clock``: best effort, keep last 1 (what rclpy's time source subscribes with); it is
  information for ``use_sim_time``, never the barrier;
* protocol topics (``/edt/C/step``, ``/edt/C/step_done``, ``/edt/C/error``): reliable, keep last
  10, volatile.  Nothing is latched: a node that (re)joins late must not act on an old
  trigger; the orchestrator waits for discovery before the first trigger instead.
"""

from __future__ import annotations

from edtsim.recorder import CLOCK_QOS as _CLOCK
from edtsim.recorder import SIGNAL_QOS as _SIGNAL
from edtsim.recorder import qos_profile
from edtsim.replay import rclpy_qos

#: rosbag2-style dicts (also what the recorder writes as channel metadata)
SIGNAL_PROFILE = dict(_SIGNAL)
CLOCK_PROFILE = dict(_CLOCK)
PROTOCOL_PROFILE = qos_profile("reliable", 10)


def _rclpy(profile):
    return rclpy_qos(profile)


def signal_qos():
    """rclpy ``QoSProfile`` of the signal (output) topics."""
    return _rclpy(SIGNAL_PROFILE)


def clock_qos():
    """rclpy ``QoSProfile`` of ``/clock``."""
    return _rclpy(CLOCK_PROFILE)


def protocol_qos():
    """rclpy ``QoSProfile`` of the trigger, acknowledgement and error topics."""
    return _rclpy(PROTOCOL_PROFILE)

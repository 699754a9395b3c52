"""Transports: how the orchestrator reaches a component through a ``ComponentHandle`` —
in-process, FMU (fmpy), ROS 2 (rclpy) or replay from a recording; ``registry`` selects one.
"""

"""ROS 2 adapter: one rclpy node per component, generated from its declarations, and the node
side of the lockstep protocol (docs/ros2-protocol.md); importing it does not import rclpy.
"""

NODE_MODULES = ("orbit", "environment", "controller", "tether", "power")

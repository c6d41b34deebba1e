"""Python tools for the object-retrieval ROS 2 graph, built on rclpy:
recording to rosbag2 (MCAP), replaying recordings into a running graph, and
inspecting nodes, topics, services and actions."""

__all__ = ["bag", "types"]

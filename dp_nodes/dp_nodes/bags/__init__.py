"""Bags without ROS: the mcap libraries only (no rclpy, no message modules).

* :mod:`.read` — a run's MCAP (or rosbag2 directory) back into arrays
* :mod:`.files` — rosbag2's ``metadata.yaml`` and ``./dp bag repair``
* :mod:`.schema` — ros2msg schema text as rosbag2 Jazzy writes it
"""

"""dp_nodes: the stand's control computer and simulator as a ROS 2 graph, by role.

* :mod:`.core` — pure maths: observer, PID, allocation, DNV indicators
* :mod:`.config` — scenario and graph files read into frozen dataclasses
* :mod:`.loop` — the closed loop without ROS: runners, in-process loop, lockstep, mocap, summary
* :mod:`.bags` — MCAP / rosbag2 reading, writing, schemas, repair (mcap libraries only)
* :mod:`.nodes` — one module per rclpy node, and what a node process shares
* :mod:`.launch` — the runner that starts and supervises the node processes
* :mod:`.view` — Rerun

``core``, ``config``, ``loop`` and ``bags`` never import rclpy or a generated message module.
"""

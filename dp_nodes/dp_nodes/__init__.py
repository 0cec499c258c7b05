"""rclpy nodes of the dp-stand graph.

Each node is a thin adapter: it converts messages to numpy arrays, calls the pure cores in
``sim_plant`` and ``static_tool`` and publishes the result. ``dp_nodes.ros_env.child_env`` gives
the environment a node process started by a runner needs.
"""

"""The rclpy nodes of the stand's graph, one module each, and what runs inside a node process.

Each ``*_node`` module is a thin adapter: it converts messages (:mod:`.conversions`, the only
place that knows message field names), calls a runner of :mod:`dp_nodes.loop` and publishes.
:mod:`.node_common` holds what every node shares, :mod:`.stand_executor` the executor they spin
in and :mod:`.clock_driver` the base of the node that drives sim time (plant, replayer).
"""

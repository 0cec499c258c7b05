"""Starting and supervising the graph's processes.

* :mod:`.runner` — ``./dp run`` / ``./dp replay``: one process per node, supervised, summary.json
* :mod:`.ros_env` — the environment a node process needs (the colcon workspace's)
* :mod:`.cpu_latency` — the CPU wake-up latency request of real-time runs
"""

"""The closed loop without ROS (pure numpy/scipy; no rclpy, no message modules).

* :mod:`.runners` — the stateful runners each node holds around its core's explicit step
* :mod:`.inprocess` — the whole graph's loop in one process, tick for tick as the lockstep graph
* :mod:`.lockstep` — which tick a node may process, which answers the plant still waits for
* :mod:`.mocap_model` — what the simulated Qualisys reports for a true motion
* :mod:`.summary` — ``summary.json``: the DNV indicators of a recorded run
* :mod:`.run_metadata` — what a run was (scenario, vessel, seed, revision, versions)
"""

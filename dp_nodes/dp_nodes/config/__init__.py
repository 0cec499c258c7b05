"""The files a run is configured by, read once into frozen dataclasses (pure Python, no rclpy).

* :mod:`.scenario` — a scenario file (``scenarios/test21.yaml`` …): vessel, sea state, pose, qualisys
* :mod:`.sections` — its sections for sim_plant and the control cores (observer, controller,
  allocation, evaluation); the cores receive the dataclasses, never a mapping
* :mod:`.fields` — vector, matrix and per-thruster fields on top of static_tool's FieldReader
* :mod:`.graph` — ``graph.yaml``: topic names, types, rates, QoS and the lockstep step
"""

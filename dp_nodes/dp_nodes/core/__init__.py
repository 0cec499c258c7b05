"""The control computer's cores, pure numpy/scipy/static_tool (no rclpy, no messages).

* :mod:`.observer` — Fossen's nonlinear passive observer with wave filter (Eqs. 5.1–5.16)
* :mod:`.pid` — MIMO PID with anti-windup and reference smoothing (Eq. 5.17)
* :mod:`.fixed_angle` — the stand's fixed-angle pseudo-inverse allocation (Eqs. 7.1–7.3)
* :mod:`.dynamic_allocation` — the simulator's rate-limited QP allocation (Eqs. 5.22–5.24)
* :mod:`.indicators` — the DNV quality indicators of §8.1 (Eqs. 8.1–8.7), batch and online

Estimators and controllers step explicitly, ``step(state, measurement, dt, params) -> (output,
new_state)``, with frozen parameter and state dataclasses whose arrays are read-only.
"""

from . import dynamic_allocation, fixed_angle, indicators, observer, pid

__all__ = ["dynamic_allocation", "fixed_angle", "indicators", "observer", "pid"]

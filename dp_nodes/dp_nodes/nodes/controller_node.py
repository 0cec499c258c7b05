"""The DP controller: observer estimate → control force (MIMO PID, Eq. 5.17), the DP status with
the live DNV footprint indicators, and the operator services (reference, mode, run summary).

The PID gains are ROS parameters (``pid.kp``, ``pid.ki``: tank axes x, y, ψ; ``pid.kd``: body axes
u, v, r; units in :mod:`dp_nodes.core.pid`), tuned live from the panel; a value that is not three
finite non-negative numbers is refused. In manual mode the operator's joystick
(graph.yaml ``operator.joy``, axes surge, sway, yaw in [-1, 1]) gives the force, scaled by
:meth:`~dp_nodes.loop.runners.ControllerRunner.joystick_tau`, while its last message is younger
than ``operator.timeout_s``; else the force is zero.
"""

from __future__ import annotations

import json
import math
import sys
import time
from dataclasses import replace

import numpy as np
from rcl_interfaces.msg import SetParametersResult

from dp_msgs.msg import DpStatus

from ..loop.lockstep import NS, TickInputs
from ..loop.runners import ControllerRunner, dropped_by_feedback
from . import conversions as cv
from .node_common import DpNode, message_class, qos_profile, run_node

MODE_NAMES = {DpStatus.MODE_OFF: "off", DpStatus.MODE_DP: "dp", DpStatus.MODE_MANUAL: "manual",
              DpStatus.MODE_EMERGENCY_STOP: "emergency_stop"}


GAINS = {"pid.kp": "Kp", "pid.ki": "Ki", "pid.kd": "Kd"}


class ControllerNode(DpNode):
    node_key = "controller"
    parameter_services = True

    def __init__(self, args) -> None:
        super().__init__(args)
        self.core = ControllerRunner(self.scenario, self.graph.step_s)
        self.mode = DpStatus.MODE_DP
        # the frame of the same tick: whether the position is trusted (core.failsafe); with the MPC also
        # the drives' feedback of the previous tick, as the allocator takes it (its force box drops a faulted unit)
        sides = {"pose": 0, **({"feedback": -1} if self.core.mpc is not None else {})}
        self.inputs = TickInputs(self.step_ns, self.lockstep, sides)
        self.force_pub = self.pub("control_force")
        self.status_pub = self.pub("dp_status")
        self.sub("observer", self.on_observer)
        self.sub("pose", self.on_pose)
        self.sub("feedback", self.on_feedback)  # always (the graph's wiring); used by the MPC only
        s = self.graph.services
        self.create_service(message_class(s["set_reference"].type), s["set_reference"].name,
                            self.on_set_reference)
        self.create_service(message_class(s["set_mode"].type), s["set_mode"].name, self.on_set_mode)
        self.create_service(message_class(s["run_summary"].type), s["run_summary"].name, self.on_run_summary)
        for name, attr in GAINS.items():
            self.declare_parameter(name, [float(v) for v in getattr(self.core.params, attr)])
        self.add_on_set_parameters_callback(self.on_set_gains)
        self.joy: tuple[float, np.ndarray] | None = None  # (arrival, monotonic [s]; axes)
        op = self.graph.operator
        if op is not None:
            self.joy_timeout_s = op.timeout_s
            self.sub_topic(op.joy.name, op.joy.type, self.on_joy, qos_profile(self.graph.topic("dp_status").qos))

    def on_joy(self, msg) -> None:
        axes = np.array(list(msg.axes)[:3] + [0.0] * (3 - len(msg.axes[:3])), dtype=float)
        self.joy = (time.monotonic(), np.where(np.isfinite(axes), np.clip(axes, -1.0, 1.0), 0.0))

    def manual_force(self) -> np.ndarray:
        """The joystick's force [N, N, N·m, body] while its last message is recent, else zero."""
        if self.joy is None or time.monotonic() - self.joy[0] > self.joy_timeout_s:
            return np.zeros(3)
        return self.core.joystick_tau(self.joy[1])

    def on_set_gains(self, params) -> SetParametersResult:
        new = {}
        for p in params:
            if p.name not in GAINS:
                continue
            v = p.value
            if v is None or len(v) != 3 or not all(math.isfinite(x) and x >= 0.0 for x in v):
                return SetParametersResult(successful=False,
                                           reason=f"{p.name} = {list(v) if v is not None else v}: three finite "
                                                  "non-negative numbers (x, y, psi)")
            new[GAINS[p.name]] = np.array(v, dtype=float)
        if new:
            self.core.params = replace(self.core.params, **new)
            self.get_logger().info("gains " + ", ".join(f"{k} {v.tolist()}" for k, v in new.items()))
        return SetParametersResult(successful=True)
    def on_pose(self, msg) -> None:
        self.process(self.inputs.add_side("pose", cv.stamp_ns(msg), msg))

    def on_feedback(self, msg) -> None:
        if self.core.mpc is not None:
            self.process(self.inputs.add_side("feedback", cv.stamp_ns(msg), msg))

    def on_observer(self, msg) -> None:
        self.process(self.inputs.add_trigger(cv.stamp_ns(msg), msg))

    def process(self, ready) -> None:
        for t, est, sides in ready:
            eta_hat_tank, nu_hat_body, _, _ = cv.arrays_of_observer(est)
            mode = self.mode
            if self.core.at(t / NS) and mode == DpStatus.MODE_DP:
                mode = DpStatus.MODE_MANUAL   # the excitation's manual thrust: the allocator gives it
            if mode == DpStatus.MODE_DP:
                fb = sides.get("feedback")
                if fb is not None:
                    self.core.drives_dropped(dropped_by_feedback(cv.arrays_of_feedback(fb, self.scenario.thruster_names)[2]))
                pose = sides["pose"]
                tau = self.core.dp_step(t / NS, pose is not None and cv.eta_of_pose(pose)[1], eta_hat_tank, nu_hat_body)
            elif mode == DpStatus.MODE_MANUAL and self.mode == DpStatus.MODE_MANUAL:
                tau = self.manual_force()  # the operator's joystick
                self.core.hold()
            else:
                tau = np.zeros(3)
                self.core.hold()
            self.force_pub.publish(cv.wrench_msg(t, tau))  # first: the allocator waits for it
            ind = self.core.indicators(t / NS, eta_hat_tank)
            self.status_pub.publish(cv.status_msg(
                t, mode, self.core.alarms(ind), self.core.reference, ind.radius_m, ind.radius_max_m,
                ind.heading_error_rad, ind.heading_error_max_rad, ind.rms_radius_m, ind.rms_heading_error_rad,
                t / NS, ind.within_limits))
            self.answer(t)

    def on_set_reference(self, request, response):
        ref = np.array([request.x_m, request.y_m, request.yaw_rad], dtype=float)
        if not np.all(np.isfinite(ref)):
            response.accepted, response.message = False, f"reference {ref.tolist()} is not finite"
            return response
        self.core.set_reference(ref)
        response.accepted = True
        response.message = f"reference x={ref[0]:.3f} m, y={ref[1]:.3f} m, heading={math.degrees(ref[2]):.1f} deg"
        return response

    def on_set_mode(self, request, response):
        if request.mode not in MODE_NAMES:
            response.accepted, response.message = False, f"unknown mode {request.mode} (have {MODE_NAMES})"
            return response
        if self.mode == DpStatus.MODE_EMERGENCY_STOP and request.mode not in (DpStatus.MODE_OFF,
                                                                                DpStatus.MODE_EMERGENCY_STOP):
            # latched: the operator resets it (mode off) before DP or manual may take the drives again
            response.accepted = False
            response.message = f"emergency stop latched: set mode off first, then {MODE_NAMES[request.mode]}"
            return response
        self.mode = request.mode
        response.accepted, response.message = True, f"mode {MODE_NAMES[self.mode]}"
        return response

    def on_run_summary(self, request, response):
        response.ok = True
        response.summary_json = json.dumps(self.core.summary())
        return response


def main(argv: list[str] | None = None) -> int:
    return run_node(ControllerNode, argv)


if __name__ == "__main__":
    sys.exit(main())

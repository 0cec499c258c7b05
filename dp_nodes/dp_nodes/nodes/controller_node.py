"""The DP controller: observer estimate → control force (MIMO PID, Eq. 5.17), the DP status with
the live DNV footprint indicators, and the operator services (reference, mode, run summary)."""

from __future__ import annotations

import json
import math
import sys

import numpy as np

from dp_msgs.msg import DpStatus

from ..loop.lockstep import NS, TickInputs
from ..loop.runners import ControllerRunner
from . import conversions as cv
from .node_common import DpNode, message_class, run_node

MODE_NAMES = {DpStatus.MODE_OFF: "off", DpStatus.MODE_DP: "dp", DpStatus.MODE_MANUAL: "manual",
              DpStatus.MODE_EMERGENCY_STOP: "emergency_stop"}


class ControllerNode(DpNode):
    node_key = "controller"

    def __init__(self, args) -> None:
        super().__init__(args)
        self.core = ControllerRunner(self.scenario, self.graph.step_s)
        self.mode = DpStatus.MODE_DP
        # the frame of the same tick: whether the position is trusted (core.failsafe)
        self.inputs = TickInputs(self.step_ns, self.lockstep, {"pose": 0})
        self.force_pub = self.pub("control_force")
        self.status_pub = self.pub("dp_status")
        self.sub("observer", self.on_observer)
        self.sub("pose", self.on_pose)
        s = self.graph.services
        self.create_service(message_class(s["set_reference"].type), s["set_reference"].name,
                            self.on_set_reference)
        self.create_service(message_class(s["set_mode"].type), s["set_mode"].name, self.on_set_mode)
        self.create_service(message_class(s["run_summary"].type), s["run_summary"].name, self.on_run_summary)

    def on_pose(self, msg) -> None:
        self.process(self.inputs.add_side("pose", cv.stamp_ns(msg), msg))

    def on_observer(self, msg) -> None:
        self.process(self.inputs.add_trigger(cv.stamp_ns(msg), msg))

    def process(self, ready) -> None:
        for t, est, sides in ready:
            eta_hat_tank, nu_hat_body, _, _ = cv.arrays_of_observer(est)
            mode = self.mode
            if self.core.at(t / NS) and mode == DpStatus.MODE_DP:
                mode = DpStatus.MODE_MANUAL   # the excitation's manual thrust: the allocator gives it
            if mode == DpStatus.MODE_DP:
                pose = sides["pose"]
                tau = self.core.dp_step(t / NS, pose is not None and cv.eta_of_pose(pose)[1], eta_hat_tank, nu_hat_body)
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

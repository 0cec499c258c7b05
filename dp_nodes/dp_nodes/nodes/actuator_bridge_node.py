"""The actuator control system (ACS) bridge: allocated thrust → rpm and azimuth setpoints through
the thruster models, and 10 Hz feedback of the actual rpm and azimuth. Simulation backend: the
setpoints go to the plant and the feedback comes from the plant's thruster states."""

from __future__ import annotations

import sys

from ..loop.lockstep import NS, TickInputs
from ..loop.runners import BridgeRunner
from . import conversions as cv
from .node_common import DpNode, run_node


class ActuatorBridgeNode(DpNode):
    node_key = "actuator_bridge"

    def __init__(self, args) -> None:
        super().__init__(args)
        self.names = self.scenario.thruster_names
        self.core = BridgeRunner(self.scenario)
        self.inputs = TickInputs(self.step_ns, self.lockstep, {"plant_actuators": 0})
        self.setpoint_pub = self.pub("setpoints")
        self.feedback_pub = self.pub("feedback")
        self.sub("allocation", self.on_allocation)
        self.sub("plant_actuators", self.on_plant_actuators)

    def on_plant_actuators(self, msg) -> None:
        self.process(self.inputs.add_side("plant_actuators", cv.stamp_ns(msg), msg))

    def on_allocation(self, msg) -> None:
        self.process(self.inputs.add_trigger(cv.stamp_ns(msg), msg))

    def process(self, ready) -> None:
        for t, alloc, sides in ready:
            tx, ty = cv.thrust_vectors_of_allocation(alloc, self.names)
            rpm, az = self.core.setpoints(tx, ty, t / NS)
            self.setpoint_pub.publish(cv.setpoints_msg(t, self.names, rpm, az))
            actual = sides["plant_actuators"]
            if actual is not None:
                a_rpm, a_az, status = cv.arrays_of_feedback(actual, self.names)
                self.feedback_pub.publish(cv.feedback_msg(t, self.names, a_rpm, a_az, self.core.status(status)))
            self.answer(t)


def main(argv: list[str] | None = None) -> int:
    return run_node(ActuatorBridgeNode, argv)


if __name__ == "__main__":
    sys.exit(main())

"""The actuator control system (ACS) bridge: allocated thrust → rpm and azimuth set-points through
the thruster models, and 10 Hz feedback of the actual rpm and azimuth.

Two backends, the same topics:

- simulation (default): the set-points go to the plant and the feedback comes from the plant's
  thruster states, in lockstep or real time;
- the real stand (``--stand STAND.yaml``, real time): the set-points go to the ACS over Modbus
  (:mod:`dp_nodes.stand.acs_client`: heartbeat, the stand file's register map and scaling, its
  own 10 Hz cycle) and the feedback is what the ACS reads back, stamped with the wall clock.
  When the allocator stops (a node died) the link writes zero rpm after ``setpoint_timeout_s``;
  a cycle the ACS does not answer is published with ``FAULT_COMM`` on every drive.

In both, the controller's emergency stop (``DpStatus.MODE_EMERGENCY_STOP``, latched by the
controller until the operator sets mode off) zeroes the rpm set-points in the tick its status
says so (on the stand: at once), whatever the allocation; the azimuths are held.
"""

from __future__ import annotations

import sys
import time

import numpy as np

from dp_msgs.msg import DpStatus

from ..config.stand import AcsLink, load_stand
from ..loop.lockstep import NS, TickInputs
from ..loop.runners import BridgeRunner
from ..stand.acs_client import AcsLinkThread
from . import conversions as cv
from .node_common import DpNode, run_node

E_STOP = DpStatus.MODE_EMERGENCY_STOP


class ActuatorBridgeNode(DpNode):
    node_key = "actuator_bridge"

    def __init__(self, args) -> None:
        super().__init__(args)
        self.names = self.scenario.thruster_names
        self.core = BridgeRunner(self.scenario)
        self.setpoint_pub = self.pub("setpoints")
        self.feedback_pub = self.pub("feedback")
        self.link: AcsLinkThread | None = None
        self.stopped = False  # the controller's emergency stop (DpStatus), latched there
        if args.stand is not None:
            if self.lockstep:
                raise SystemExit("actuator_bridge: --stand runs in real time (--mode realtime): the stand has no sim clock")
            stand = load_stand(args.stand)
            if stand.acs is None:
                raise SystemExit(f"{stand.source}: acs = <missing>: the stand file has no acs section")
            self._live(stand.source, stand.acs)
            self.sub("allocation", self.on_stand_allocation)
            self.sub("dp_status", self.on_stand_status)
            return
        # the DP status of the same tick: an emergency stop zeroes the set-points in that tick
        self.inputs = TickInputs(self.step_ns, self.lockstep, {"plant_actuators": 0, "dp_status": 0})
        self.sub("allocation", self.on_allocation)
        self.sub("plant_actuators", self.on_plant_actuators)
        self.sub("dp_status", self.on_status)

    def on_status(self, msg) -> None:
        self.process(self.inputs.add_side("dp_status", cv.stamp_ns(msg), msg))

    def on_plant_actuators(self, msg) -> None:
        self.process(self.inputs.add_side("plant_actuators", cv.stamp_ns(msg), msg))

    def on_allocation(self, msg) -> None:
        self.process(self.inputs.add_trigger(cv.stamp_ns(msg), msg))

    def process(self, ready) -> None:
        for t, alloc, sides in ready:
            tx, ty = cv.thrust_vectors_of_allocation(alloc, self.names)
            status = sides["dp_status"]
            rpm, az = self.core.setpoints(tx, ty, t / NS, stopped=status is not None and status.mode == E_STOP)
            self.setpoint_pub.publish(cv.setpoints_msg(t, self.names, rpm, az))
            actual = sides["plant_actuators"]
            if actual is not None:
                a_rpm, a_az, status = cv.arrays_of_feedback(actual, self.names)
                self.feedback_pub.publish(cv.feedback_msg(t, self.names, a_rpm, a_az, self.core.status(status)))
            self.answer(t)

    # --- the real stand -----------------------------------------------------------------------------
    def _live(self, source: str, link: AcsLink) -> None:
        if sorted(link.map.thrusters) != sorted(self.names):
            raise SystemExit(f"{source}: acs.thrusters = {list(link.map.thrusters)}: the vessel's thrusters are "
                             f"{list(self.names)}")
        self.to_map = [self.names.index(n) for n in link.map.thrusters]     # map slot → vessel index
        self.from_map = [link.map.thrusters.index(n) for n in self.names]   # vessel index → map slot
        self.link = AcsLinkThread(link, self.on_stand_feedback, lambda text: self.get_logger().warning(text),
                                  initial_azimuth_rad=[float(self.core.azimuth[i]) for i in self.to_map]).start()

    def on_stand_status(self, msg) -> None:
        stopped = msg.mode == E_STOP
        if stopped and not self.stopped:  # at once, not at the next allocation
            self.stopped = True
            rpm, az = self.core.setpoints(np.zeros(len(self.names)), np.zeros(len(self.names)), stopped=True)
            assert self.link is not None
            self.link.set([float(rpm[i]) for i in self.to_map], [float(az[i]) for i in self.to_map])
        self.stopped = stopped

    def on_stand_allocation(self, msg) -> None:
        t = cv.stamp_ns(msg)
        tx, ty = cv.thrust_vectors_of_allocation(msg, self.names)
        rpm, az = self.core.setpoints(tx, ty, t / NS, stopped=self.stopped)
        assert self.link is not None
        self.link.set([float(rpm[i]) for i in self.to_map], [float(az[i]) for i in self.to_map])
        self.setpoint_pub.publish(cv.setpoints_msg(t, self.names, rpm, az))

    def on_stand_feedback(self, rpm: list[float], az: list[float], status: list[int], _answered: bool) -> None:
        """The ACS's answer of a cycle (called in the link's thread; rcl's publish is thread-safe)."""
        self.feedback_pub.publish(cv.feedback_msg(time.time_ns(), self.names, np.array([rpm[k] for k in self.from_map]),
                                                  np.array([az[k] for k in self.from_map]),
                                                  [status[k] for k in self.from_map]))

    def close(self) -> None:
        if self.link is not None:
            self.link.stop()


def main(argv: list[str] | None = None) -> int:
    return run_node(ActuatorBridgeNode, argv)


if __name__ == "__main__":
    sys.exit(main())

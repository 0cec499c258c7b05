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

In manual mode the operator's rpm/azimuth set-points (graph.yaml ``operator.manual``, from the
panel) replace the allocation's while their last message is younger than ``operator.timeout_s``
(rpm clipped to each drive's range, a value that is not finite refused: zero rpm).
"""

from __future__ import annotations

import math
import sys
import time

import numpy as np

from dp_msgs.msg import DpStatus

from ..config.stand import AcsLink, load_stand
from ..loop.lockstep import NS, TickInputs
from ..loop.runners import BridgeRunner
from ..stand.acs_client import AcsLinkThread
from . import conversions as cv
from .node_common import DpNode, qos_profile, run_node

E_STOP = DpStatus.MODE_EMERGENCY_STOP
MANUAL = DpStatus.MODE_MANUAL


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
        self.mode = DpStatus.MODE_OFF  # the stand: the last DP status's mode
        self.manual: tuple[float, np.ndarray, np.ndarray] | None = None  # (arrival, monotonic [s]; rpm, azimuth [rad])
        op = self.graph.operator
        if op is not None:
            self.manual_timeout_s = op.timeout_s
            self.sub_topic(op.manual.name, op.manual.type, self.on_manual, qos_profile(self.graph.topic("setpoints").qos))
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

    def on_manual(self, msg) -> None:
        rpm, az = cv.arrays_of_setpoints(msg, self.names)
        if not (np.all(np.isfinite(rpm)) and np.all(np.isfinite(az))):
            self.get_logger().warning(f"manual set-points not finite (rpm {rpm.tolist()}, azimuth {az.tolist()}): "
                                      "refused, zero rpm")
            rpm, az = np.zeros(len(self.names)), self.core.azimuth.copy()
        self.manual = (time.monotonic(), np.clip(rpm, self.core.params.rpm_min, self.core.params.rpm_max),
                       np.mod(az, 2.0 * math.pi))

    def operator_setpoints(self, mode: int) -> tuple[np.ndarray, np.ndarray] | None:
        """The operator's manual set-points, when in manual mode and recent; else None."""
        if mode != MANUAL or self.manual is None or time.monotonic() - self.manual[0] > self.manual_timeout_s:
            return None
        rpm, az = self.manual[1].copy(), self.manual[2].copy()
        steer = np.asarray(self.core.params.azimuthing, dtype=bool)
        az = np.where(steer, az, self.core.azimuth)  # a tunnel has no angle to set
        self.core.azimuth = az.copy()  # DP takes over from where the units point
        return rpm, az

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
            manual = None if status is None else self.operator_setpoints(status.mode)
            if manual is not None:
                rpm, az = manual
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
        where = f"{link.host}:{link.port}" if link.transport == "tcp" else link.serial.device
        self.link = AcsLinkThread(link, self.on_stand_feedback, self.stand_alarms("acs", where),
                                  initial_azimuth_rad=[float(self.core.azimuth[i]) for i in self.to_map]).start()

    def on_stand_status(self, msg) -> None:
        self.mode = msg.mode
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
        manual = None if self.stopped else self.operator_setpoints(self.mode)
        if manual is not None:
            rpm, az = manual
        assert self.link is not None
        self.link.set([float(rpm[i]) for i in self.to_map], [float(az[i]) for i in self.to_map])
        self.setpoint_pub.publish(cv.setpoints_msg(t, self.names, rpm, az))

    def on_stand_feedback(self, rpm: list[float], az: list[float], status: list[int], _answered: bool) -> None:
        """The ACS's answer of a cycle (called in the link's thread; rcl's publish is thread-safe).
        While the node shuts down (the context gone, the link's last zero-rpm writes still to
        come) there is nobody to tell."""
        if not self.context.ok():
            return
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

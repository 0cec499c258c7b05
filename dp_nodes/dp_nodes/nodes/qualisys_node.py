"""Qualisys motion capture: the stand's position source, 10 Hz frames on the pose topic.

Two backends, the same topic and message:

- simulation (default): frames of the plant's truth (:mod:`dp_nodes.loop.mocap_model`), in
  lockstep or real time;
- the real stand (``--stand STAND.yaml``, real time): QTM's frames over its real-time protocol
  (:mod:`dp_nodes.stand.qtm_client`), stamped with the wall clock when they arrive. A frame with
  the body untracked or a poor fit is published invalid (NaN pose). It connects once every node
  of the run is matched (their READY on the ack topic), as the simulation's clock starts; when no
  frame has come for ``stale_s`` (a stall, a lost link), an invalid frame repeating the last frame number is
  published every period until frames come again; a lost connection is re-made.
"""

from __future__ import annotations

import math
import sys
import time

import numpy as np
from rclpy.clock import Clock, ClockType

from ..config.stand import QtmLink, load_stand
from ..loop.lockstep import NS, READY_STEP
from ..loop.mocap_model import TruthHistory, sample_frame
from ..stand.qtm_client import QtmStream
from ..stand.qtm_frames import StaleWatch, StandFrame, invalid_frame
from . import conversions as cv
from .node_common import DpNode, qos_profile, run_node


class QualisysNode(DpNode):
    node_key = "qualisys"

    def __init__(self, args) -> None:
        super().__init__(args)
        self.pose_pub = self.pub("pose")
        self.frame = 0
        self.stream: QtmStream | None = None
        if args.stand is not None:
            if self.lockstep:
                raise SystemExit("qualisys: --stand runs in real time (--mode realtime): the stand has no sim clock")
            self._live(load_stand(args.stand).qualisys)
            return
        self.params = self.scenario.qualisys
        self.rng = np.random.default_rng([self.scenario.seed, 1])
        self.period_ns = round(NS / self.graph.topic("pose").rate_hz)
        self.history = TruthHistory(self.graph.plant_dt_s, self.params.latency_s)
        self.sub("truth", self.on_truth)

    def on_truth(self, msg) -> None:
        t = cv.stamp_ns(msg)
        self.history.add(t / NS, cv.eta_of_truth(msg))
        if t % self.period_ns:
            return
        f = sample_frame(self.history, t / NS, self.params, self.rng)
        self.frame += 1
        self.pose_pub.publish(cv.pose_msg(t, self.frame, f.camera_time_s, f.eta, f.valid, f.residual_m))
        if t % self.step_ns == 0:
            self.answer(t)

    # --- the real stand -----------------------------------------------------------------------------
    def _live(self, link: QtmLink) -> None:
        self.link = link
        self.watch = StaleWatch(link.stale_s, time.monotonic())
        self.last: StandFrame = invalid_frame(0, math.nan, "stale")
        self.was_stale = False
        # The frames drive the chain, as the plant's clock does in simulation: they start once every
        # node of the run has its writers and readers matched (READY on the ack topic), so that the
        # first frames are neither lost nor recorded by half the graph.
        self.ready_nodes: set[str] = set()
        self.sub_topic(self.graph.ack_topic, "dp_msgs/msg/StepAck", self.on_ack, qos_profile(self.graph.ack_qos))
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        self.create_timer(1.0 / link.rate_hz, self.check_stale, clock=steady)
        self.start_timer = self.create_timer(0.02, self.start_when_ready, clock=steady)
        self.alarm = self.stand_alarms("qualisys", f"{link.host}:{link.port}")
        self.stream = QtmStream(link, self.on_stand_frame, self.alarm)

    def on_ack(self, msg) -> None:
        if int(msg.step) == READY_STEP:
            self.ready_nodes.add(msg.node)

    def start_when_ready(self) -> None:
        waiting = [n for n in self.run_nodes if n != self.node_key and n not in self.ready_nodes]
        if waiting or not self.ready or self.stream is None or self.stream.started:
            return
        self.start_timer.cancel()
        self.get_logger().info("graph connected; connecting to QTM")
        self.watch = StaleWatch(self.link.stale_s, time.monotonic())
        self.stream.start()

    def on_stand_frame(self, f: StandFrame) -> None:
        """A frame from QTM (called in the client's thread; rcl's publish is thread-safe)."""
        if not self.context.ok():  # shutting down: nobody to tell
            return
        self.watch.frame(time.monotonic())
        self.last = f
        self.pose_pub.publish(cv.stand_pose_msg(time.time_ns(), f))

    def check_stale(self) -> None:
        if self.stream is None or not self.stream.started:
            return
        stale = self.watch.stale(time.monotonic())
        if stale != self.was_stale:
            self.was_stale = stale
            last = f"last frame {self.last.frame_number}, stale after {self.link.stale_s:g} s"
            if stale:
                self.alarm(f"QTM frames stopped: publishing invalid frames ({last})", False)
            else:
                self.alarm(f"QTM frames came back ({last})", True)
        if stale:
            self.pose_pub.publish(cv.stand_pose_msg(
                time.time_ns(), invalid_frame(self.last.frame_number, self.last.camera_time_s, "stale")))

    def close(self) -> None:
        if self.stream is not None:
            self.stream.stop()


def main(argv: list[str] | None = None) -> int:
    return run_node(QualisysNode, argv)


if __name__ == "__main__":
    sys.exit(main())

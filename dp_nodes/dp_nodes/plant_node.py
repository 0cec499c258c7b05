"""The plant: sim_plant's vessel in the tank. Publishes /clock and the truth at every sim step.

Lockstep: it publishes the state at tick t_k, waits until every node has answered tick k and the
actuator setpoints stamped t_k are in, then integrates to t_{k+1} with them. Real time: a steady
wall-clock timer integrates one step per period with the latest setpoints. Before the first tick
it waits until every topic of the graph has its publisher and subscribers.
"""

from __future__ import annotations

import json
import sys
import time

import numpy as np
from rclpy.clock import Clock, ClockType

from . import conversions as cv
from .lockstep import NS, AnswerBook
from .node_common import DpNode, qos_profile, run_node
from .sections import make_plant

SETTLE_S = 0.5        # after discovery looks complete, let the matching finish
CONNECT_TIMEOUT_S = 60.0


class PlantNode(DpNode):
    node_key = "plant"

    def __init__(self, args) -> None:
        super().__init__(args)
        sc, g = self.scenario, self.graph
        self.names = sc.thruster_names
        self.dt_ns = round(g.plant_dt_s * NS)
        self.sim = make_plant(sc, g.plant_dt_s)
        self.pubs = {k: self.pub(k) for k in ("clock", "truth", "environment", "plant_actuators")}
        self.env_period_ns = g.every_n_plant_steps("environment") * self.dt_ns
        self.act_period_ns = g.every_n_plant_steps("plant_actuators") * self.dt_ns
        self.sub("setpoints", self.on_setpoints)
        self.sub_topic(g.ack_topic, "dp_msgs/msg/StepAck", self.on_ack, qos_profile(g.topics["clock"].qos))
        self.book = AnswerBook(g.answer_from)
        self.setpoints: dict[int, tuple[np.ndarray, np.ndarray]] = {}
        self.command = self.sim.initial_command()
        self.end_ns = round(sc.duration_s * NS)
        self.t_ns = 0
        self.step_k = 0
        self.started = False
        self.t_connect = time.monotonic()
        self.t_progress = time.monotonic()
        self.settled_at: float | None = None
        self.steady = Clock(clock_type=ClockType.STEADY_TIME)
        self.poll_timer = self.create_timer(0.02, self.poll, clock=self.steady)
        self.rt_timer = None

    # -- publishing -------------------------------------------------------------------------
    def publish_state(self) -> None:
        o = self.sim.output()
        t = self.t_ns
        # the truth first: the motion capture, the head of the control chain, waits for it
        self.pubs["truth"].publish(cv.truth_msg(t, o.eta, o.nu, o.nu_dot, o.loads, o.tau_thrusters))
        self.pubs["clock"].publish(cv.clock_msg(t))
        if t % self.env_period_ns == 0:
            self.pubs["environment"].publish(cv.environment_msg(
                t, o.wave_elevation_m, o.current_speed_m_s, o.current_direction_rad, o.wind_speed_m_s,
                o.wind_direction_rad, o.carriage_speed_m_s, o.load_ramp))
        if t % self.act_period_ns == 0:
            self.pubs["plant_actuators"].publish(cv.feedback_msg(t, self.names, o.rpm, o.azimuth_rad, self.sim.status(o)))

    def advance(self) -> None:
        """One sim step with the current command, then publish the new state."""
        self.sim.step(*self.command)
        self.t_ns += self.dt_ns
        self.publish_state()

    # -- inputs -----------------------------------------------------------------------------
    def on_setpoints(self, msg) -> None:
        t = cv.stamp_ns(msg)
        rpm, az = cv.arrays_of_setpoints(msg, self.names)
        if self.lockstep:
            self.setpoints[t] = (rpm, az)
            self.try_advance()
        else:
            self.command = (rpm, az)

    def on_ack(self, msg) -> None:
        self.book.answer(msg.node, int(msg.step))
        self.try_advance()

    # -- stepping ---------------------------------------------------------------------------
    def try_advance(self) -> None:
        if not (self.lockstep and self.started):
            return
        while self.t_ns in self.setpoints:
            last = self.t_ns >= self.end_ns
            if self.book.missing(self.step_k if last else self.step_k - self.graph.answer_lag_steps):
                return
            self.t_progress = time.monotonic()
            self.command = self.setpoints.pop(self.t_ns)
            if last:
                self.finish()
            for _ in range(self.graph.substeps):
                self.advance()
            self.step_k += 1

    def finish(self) -> None:
        self.get_logger().info(f"run complete at t = {self.t_ns / NS:.2f} s")
        if self.args.out is not None:
            # the stepping alone, without process start-up and connection (for bench/graph_speed.py)
            timing = {"sim_s": self.t_ns / NS, "wall_s": time.monotonic() - self.t_started, "mode": self.args.mode}
            (self.args.out / "plant_timing.json").write_text(json.dumps(timing), encoding="utf-8")
        raise SystemExit(0)

    def graph_missing(self) -> list[str]:
        """Topics still lacking a publisher or a subscriber, and nodes not answering yet."""
        out = []
        for t in self.graph.topics.values():
            if self.count_publishers(t.name) < 1:
                out.append(f"{t.name}: no publisher ({t.publisher})")
            n_sub = self.count_subscribers(t.name)
            if n_sub < len(t.subscribers):
                out.append(f"{t.name}: {n_sub} of {len(t.subscribers)} subscribers ({', '.join(t.subscribers)})")
        n_ack = self.count_publishers(self.graph.ack_topic)
        if n_ack < len(self.book.nodes):
            out.append(f"{self.graph.ack_topic}: {n_ack} of {len(self.book.nodes)} nodes")
        return out

    def poll(self) -> None:
        now = time.monotonic()
        if not self.started:
            missing = self.graph_missing()
            if missing:
                self.settled_at = None
                if now - self.t_connect > CONNECT_TIMEOUT_S:
                    print("plant: the graph did not connect: " + "; ".join(missing), file=sys.stderr)
                    raise SystemExit(2)
                return
            if self.settled_at is None:
                self.settled_at = now
            if now - self.settled_at < SETTLE_S:
                return
            self.started = True
            self.t_progress = self.t_started = now
            self.get_logger().info("graph connected; starting the clock")
            self.publish_state()
            if not self.lockstep:
                self.rt_timer = self.create_timer(self.graph.plant_dt_s, self.realtime_step, clock=self.steady)
            return
        if self.lockstep and now - self.t_progress > self.graph.answer_timeout_s:
            missing = self.book.missing(self.step_k - (0 if self.t_ns >= self.end_ns else self.graph.answer_lag_steps))
            late = ", ".join(missing) if missing else f"actuator setpoints for t = {self.t_ns / NS:.2f} s"
            print(f"plant: no answer for step {self.step_k} within {self.graph.answer_timeout_s} s from: {late}",
                  file=sys.stderr)
            raise SystemExit(2)

    def realtime_step(self) -> None:
        if self.t_ns >= self.end_ns:
            self.finish()
        self.advance()


def main(argv: list[str] | None = None) -> int:
    return run_node(PlantNode, argv)


if __name__ == "__main__":
    sys.exit(main())

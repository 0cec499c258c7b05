"""What the node that drives sim time does — the plant in a simulation, the replayer on a bag:
wait until the graph is connected, start the clock, and in lockstep move on from tick k only when
the actuator set-points stamped t_k and the answers (graph.yaml ``lockstep``) are in; report a
graph that does not connect or a step nobody answers, naming what is missing, and exit 2."""

from __future__ import annotations

import json
import sys
import time
from abc import abstractmethod

import numpy as np
from rclpy.clock import Clock, ClockType

from ..loop.lockstep import NS, READY_STEP, AnswerBook
from . import conversions as cv
from .node_common import DpNode, qos_profile

SETTLE_S = 0.2        # after every node reports its writers matched (a margin, not the mechanism)
CONNECT_TIMEOUT_S = 60.0


class ClockDriver(DpNode):
    """Subclasses publish the state of tick ``t_ns`` (:meth:`publish_tick`) and move the world on by
    one lockstep step with the tick's set-points (:meth:`step_world`), or one plant step in real
    time (:meth:`realtime_step`). A tick's command arrives on graph topic ``command_key``: the
    bridge's set-points, or (replay use b) the recorded actuator feedback."""

    def __init__(self, args, expected_topics: list[str], expected_nodes: set[str], *,
                 command_key: str = "setpoints") -> None:
        super().__init__(args)
        g = self.graph
        self.names = self.scenario.thruster_names
        self.expected_topics = expected_topics   # graph topic keys that must be connected
        self.expected_nodes = expected_nodes     # the nodes of this run (for subscriber counts)
        self.sub(command_key, self.on_setpoints)
        self.sub_topic(g.ack_topic, "dp_msgs/msg/StepAck", self.on_ack, qos_profile(g.ack_qos))
        self.ready_nodes: set[str] = set()  # nodes whose writers are all matched (READY_STEP)
        self.book = AnswerBook(tuple(n for n in g.answer_from if n in expected_nodes))
        self.setpoints: dict[int, tuple[np.ndarray, np.ndarray]] = {}
        self.end_ns = round(self.scenario.duration_s * NS)
        self.t_ns = 0
        self.step_k = 0
        self.started = False
        self.t_connect = self.t_progress = self.t_started = time.monotonic()
        self.settled_at: float | None = None
        self.steady = Clock(clock_type=ClockType.STEADY_TIME)
        self.poll_timer = self.create_timer(0.02, self.poll, clock=self.steady)
        self.rt_timer = None

    @abstractmethod
    def publish_tick(self) -> None: ...

    @abstractmethod
    def step_world(self, command: tuple[np.ndarray, np.ndarray]) -> None:
        """From t_k to t_{k+1} (publishing what happens on the way and at t_{k+1})."""

    def realtime_step(self) -> None:
        raise SystemExit(f"{self.node_key}: real time is not supported")

    def command_of(self, msg) -> tuple[np.ndarray, np.ndarray]:
        """(rpm, azimuth [rad]) per thruster of a command message."""
        return cv.arrays_of_setpoints(msg, self.names)

    def command_ready(self) -> bool:
        """May tick ``t_ns`` be stepped? (its command is in)"""
        return self.t_ns in self.setpoints

    def on_setpoints(self, msg) -> None:
        self.setpoints[cv.stamp_ns(msg)] = self.command_of(msg)
        if self.lockstep:
            self.try_advance()

    def on_ack(self, msg) -> None:
        if int(msg.step) == READY_STEP:
            self.ready_nodes.add(msg.node)
            return
        self.book.answer(msg.node, int(msg.step))
        self.try_advance()

    def _answers_missing(self) -> list[str]:
        last = self.t_ns >= self.end_ns  # the last step is waited for in full
        return self.book.missing(self.step_k if last else self.step_k - self.graph.answer_lag_steps)

    def try_advance(self) -> None:
        if not (self.lockstep and self.started):
            return
        while self.command_ready() and not self._answers_missing():
            self.t_progress = time.monotonic()
            command = self.setpoints.pop(self.t_ns)
            if self.t_ns >= self.end_ns:
                self.finish()
            self.step_world(command)
            self.step_k += 1

    def finish(self) -> None:
        self.get_logger().info(f"run complete at t = {self.t_ns / NS:.2f} s")
        if self.args.out is not None:
            # the stepping alone, without process start-up and connection (for bench/graph_speed.py)
            timing = {"sim_s": self.t_ns / NS, "wall_s": time.monotonic() - self.t_started, "mode": self.args.mode}
            (self.args.out / f"{self.node_key}_timing.json").write_text(json.dumps(timing), encoding="utf-8")
        raise SystemExit(0)

    def graph_missing(self) -> list[str]:
        """Topics of this run still lacking a publisher or a subscriber, and answering nodes not seen."""
        out = []
        for key in self.expected_topics:
            t = self.graph.topic(key)
            if self.count_publishers(t.name) < 1:
                out.append(f"{t.name}: no publisher")
            want = [n for n in t.subscribers if n in self.expected_nodes]
            n_sub = self.count_subscribers(t.name)
            if n_sub < len(want):
                out.append(f"{t.name}: {n_sub} of {len(want)} subscribers ({', '.join(want)})")
        waiting = sorted(n for n in self.expected_nodes if n != self.node_key and n not in self.ready_nodes)
        if waiting:
            out.append(f"writers and readers not yet matched in {', '.join(waiting)}")
        out += self.unmatched_endpoints()
        return out

    def poll(self) -> None:
        now = time.monotonic()
        if not self.started:
            missing = self.graph_missing()
            if missing:
                self.settled_at = None
                if now - self.t_connect > CONNECT_TIMEOUT_S:
                    print(f"{self.node_key}: the graph did not connect: " + "; ".join(missing), file=sys.stderr)
                    raise SystemExit(2)
                return
            if self.settled_at is None:
                self.settled_at = now
            if now - self.settled_at < SETTLE_S:
                return
            self.started = True
            self.t_progress = self.t_started = now
            self.get_logger().info("graph connected; starting the clock")
            self.publish_tick()
            if not self.lockstep:
                self.rt_timer = self.create_timer(self.graph.plant_dt_s, self.realtime_step, clock=self.steady)
            return
        if self.lockstep and now - self.t_progress > self.graph.answer_timeout_s:
            missing = self._answers_missing()
            late = ", ".join(missing) if missing else f"actuator setpoints for t = {self.t_ns / NS:.2f} s"
            print(f"{self.node_key}: no answer for step {self.step_k} within {self.graph.answer_timeout_s} s from: {late}",
                  file=sys.stderr)
            raise SystemExit(2)

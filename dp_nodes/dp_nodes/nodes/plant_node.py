"""The plant: sim_plant's vessel in the tank. Publishes /clock and the truth at every sim step.

Lockstep: it publishes the state at tick t_k, waits until tick k is answered (the actuator
set-points stamped t_k and the recorder, :mod:`dp_nodes.nodes.clock_driver`), then integrates to t_{k+1}
with them. Real time: a steady wall-clock timer integrates one step per period with the latest
set-points. Before the first tick it waits until every topic of the graph is connected.

``--imposed`` (replay use b, lockstep only): no bridge; the replayer feeds a run's recorded
actuator feedback (``/acs/feedback``), and the plant takes it as its drives' actual state —
between the 10 Hz samples t_k and t_{k+1} interpolated to the start of each plant step — so its
truth is the motion the model predicts for what the thrusters really did.
"""

from __future__ import annotations

import sys

from ..loop.runners import make_plant
from . import conversions as cv
from .clock_driver import ClockDriver
from .node_common import run_node


class PlantNode(ClockDriver):
    node_key = "plant"

    def __init__(self, args) -> None:
        from ..config.graph import PLANT_REPLAY_NODES, PLANT_REPLAY_TOPICS, load_graph

        g = load_graph(args.graph)
        self.imposed = bool(args.imposed)
        if self.imposed:
            if args.mode != "lockstep":
                raise SystemExit("plant: --imposed (replay against the plant) runs in lockstep only")
            super().__init__(args, list(PLANT_REPLAY_TOPICS), set(PLANT_REPLAY_NODES), command_key="feedback")
        else:
            super().__init__(args, list(g.topics), set(g.nodes))
        sc, g = self.scenario, self.graph
        self.dt_ns = round(g.plant_dt_s * cv.NS)
        self.sim = make_plant(sc, g.plant_dt_s, imposed=self.imposed)
        self.pubs = {k: self.pub(k) for k in ("clock", "truth", "environment", "plant_actuators")}
        self.env_period_ns = g.every_n_plant_steps("environment") * self.dt_ns
        self.act_period_ns = g.every_n_plant_steps("plant_actuators") * self.dt_ns
        self.command = self.sim.initial_command()

    def command_of(self, msg):
        if self.imposed:
            rpm, azimuth, _ = cv.arrays_of_feedback(msg, self.names)
            return rpm, azimuth
        return super().command_of(msg)

    def command_ready(self) -> bool:
        if not self.imposed or self.t_ns >= self.end_ns:
            return super().command_ready()
        # the feedback at both ends of the step, to interpolate between them
        return self.t_ns in self.setpoints and self.t_ns + self.step_ns in self.setpoints

    def publish_tick(self) -> None:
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
        self.publish_tick()

    def step_world(self, command) -> None:
        if self.imposed:
            end = self.setpoints[self.t_ns + self.step_ns]
            n = self.graph.substeps
            for j in range(n):
                self.sim.step_imposed(command, end, j / n)
                self.t_ns += self.dt_ns
                self.publish_tick()
            return
        self.command = command
        for _ in range(self.graph.substeps):
            self.advance()

    def on_setpoints(self, msg) -> None:
        super().on_setpoints(msg)
        if not self.lockstep:
            self.command = self.setpoints.pop(cv.stamp_ns(msg))

    def realtime_step(self) -> None:
        if self.t_ns >= self.end_ns:
            self.finish()
        self.advance()


def main(argv: list[str] | None = None) -> int:
    return run_node(PlantNode, argv)


if __name__ == "__main__":
    sys.exit(main())

"""Qualisys motion capture, simulation backend: 10 Hz frames of the plant's truth
(:mod:`dp_nodes.loop.mocap_model`), published as the stand's position source."""

from __future__ import annotations

import sys

import numpy as np

from ..loop.lockstep import NS
from ..loop.mocap_model import TruthHistory, sample_frame
from . import conversions as cv
from .node_common import DpNode, run_node


class QualisysNode(DpNode):
    node_key = "qualisys"

    def __init__(self, args) -> None:
        super().__init__(args)
        self.params = self.scenario.qualisys
        self.rng = np.random.default_rng([self.scenario.seed, 1])
        self.period_ns = round(NS / self.graph.topic("pose").rate_hz)
        self.history = TruthHistory(self.graph.plant_dt_s, self.params.latency_s)
        self.frame = 0
        self.pose_pub = self.pub("pose")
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


def main(argv: list[str] | None = None) -> int:
    return run_node(QualisysNode, argv)


if __name__ == "__main__":
    sys.exit(main())

"""Thrust allocation: control force → per-thruster thrust vectors, by the simulator's rate-limited
QP (Eqs. 5.22–5.24, static_tool's allocation core) or the stand's fixed-angle pseudo-inverse
(Eqs. 7.1–7.3), as the scenario selects."""

from __future__ import annotations

import sys

from ..loop.lockstep import NS, TickInputs
from ..loop.runners import AllocatorRunner
from . import conversions as cv
from .node_common import DpNode, run_node


class AllocatorNode(DpNode):
    node_key = "allocator"

    def __init__(self, args) -> None:
        super().__init__(args)
        self.core = AllocatorRunner(self.scenario, self.graph.step_s)
        self.inputs = TickInputs(self.step_ns, self.lockstep, {})
        self.result_pub = self.pub("allocation")
        self.sub("control_force", self.on_force)

    def on_force(self, msg) -> None:
        for t, m, _ in self.inputs.add_trigger(cv.stamp_ns(msg), msg):
            a = self.core.step(cv.tau_of_wrench(m), t / NS)
            self.result_pub.publish(cv.allocation_msg(
                t, a.method, self.scenario.thruster_names, a.tx_n, a.ty_n, a.power_w, a.utilisation, a.tau_demand,
                a.tau_allocated, a.feasible, a.balance_error, a.solve_time_s))
            self.answer(t)


def main(argv: list[str] | None = None) -> int:
    return run_node(AllocatorNode, argv)


if __name__ == "__main__":
    sys.exit(main())

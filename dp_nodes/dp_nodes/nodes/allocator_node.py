"""Thrust allocation: control force → per-thruster thrust vectors, by the simulator's rate-limited
QP (Eqs. 5.22–5.24, static_tool's allocation core) or the stand's fixed-angle pseudo-inverse
(Eqs. 7.1–7.3), as the scenario selects.

A unit whose drive reports a fault (``/acs/feedback``: FAULT_DRIVE or FAULT_DEAD) is allocated
nothing from the next tick on, the others taking its share (the method says "without …"): in
lockstep the feedback of the previous tick is waited for, in real time the latest is used -- the
ACS answers at the control rate, so the unit is dropped within one cycle of the fault's report.
"""

from __future__ import annotations

import sys

from ..loop.lockstep import NS, TickInputs
from ..loop.runners import AllocatorRunner, dropped_by_feedback
from . import conversions as cv
from .node_common import DpNode, run_node


class AllocatorNode(DpNode):
    node_key = "allocator"

    def __init__(self, args) -> None:
        super().__init__(args)
        self.core = AllocatorRunner(self.scenario, self.graph.step_s)
        self.inputs = TickInputs(self.step_ns, self.lockstep, {"feedback": -1})
        self.result_pub = self.pub("allocation")
        self.sub("control_force", self.on_force)
        self.sub("feedback", self.on_feedback)

    def on_feedback(self, msg) -> None:
        self.process(self.inputs.add_side("feedback", cv.stamp_ns(msg), msg))

    def on_force(self, msg) -> None:
        self.process(self.inputs.add_trigger(cv.stamp_ns(msg), msg))

    def process(self, ready) -> None:
        for t, m, sides in ready:
            fb = sides["feedback"]
            dropped = None if fb is None else dropped_by_feedback(cv.arrays_of_feedback(fb, self.scenario.thruster_names)[2])
            a = self.core.step(cv.tau_of_wrench(m), t / NS, dropped)
            self.result_pub.publish(cv.allocation_msg(
                t, a.method, self.scenario.thruster_names, a.tx_n, a.ty_n, a.power_w, a.utilisation, a.tau_demand,
                a.tau_allocated, a.feasible, a.balance_error, a.solve_time_s))
            self.answer(t)


def main(argv: list[str] | None = None) -> int:
    return run_node(AllocatorNode, argv)


if __name__ == "__main__":
    sys.exit(main())

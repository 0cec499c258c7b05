"""The passive observer of the control computer: measured pose → η̂, ν̂, b̂, η̂_w (10 Hz).

It reads the allocated force of the previous tick as the model input τ. An invalid frame (dropout,
NaN) is not injected: the observer dead-reckons on its model for that tick.
"""

from __future__ import annotations

import sys

from ..loop.lockstep import TickInputs
from ..loop.runners import ObserverRunner
from . import conversions as cv
from .node_common import DpNode, run_node


class ObserverNode(DpNode):
    node_key = "observer"

    def __init__(self, args) -> None:
        super().__init__(args)
        self.core = ObserverRunner(self.scenario, self.graph.step_s)
        self.inputs = TickInputs(self.step_ns, self.lockstep, {"allocation": -1})
        self.state_pub = self.pub("observer")
        self.sub("pose", self.on_pose)
        self.sub("allocation", self.on_allocation)

    def on_allocation(self, msg) -> None:
        self.process(self.inputs.add_side("allocation", cv.stamp_ns(msg), msg))

    def on_pose(self, msg) -> None:
        self.process(self.inputs.add_trigger(cv.stamp_ns(msg), msg))

    def process(self, ready) -> None:
        for t, pose, sides in ready:
            eta, usable = cv.eta_of_pose(pose)
            alloc = sides["allocation"]
            tau = None if alloc is None else alloc.tau_allocated
            eta_hat_tank, nu_hat_body, bias_hat_body, eta_w_hat_tank = self.core.step(eta, usable, tau)
            self.state_pub.publish(cv.observer_msg(t, eta_hat_tank, nu_hat_body, bias_hat_body, eta_w_hat_tank))
            self.answer(t)


def main(argv: list[str] | None = None) -> int:
    return run_node(ObserverNode, argv)


if __name__ == "__main__":
    sys.exit(main())

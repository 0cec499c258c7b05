"""The replayer: a recorded bag's topics back into the graph with their stamps, driving sim time
as the plant would (:mod:`dp_nodes.clock_driver`).

Use (a) of issue 4, *the control computer on recorded data*: the measured motion capture, the
clock and the actuators' recorded state go in; observer → controller → allocator → bridge run on
them and a new bag records what they answer. In lockstep the messages of tick k (stamps in
(t_{k-1}, t_k]) are published in their recorded order, then the replayer waits for the tick's
set-points and the recorder before going on, so the chain sees exactly what it saw in the run.
"""

from __future__ import annotations

import math
import sys
from collections import defaultdict

from mcap.reader import make_reader

from .clock_driver import ClockDriver
from .node_common import message_class, qos_profile, run_node


class ReplayNode(ClockDriver):
    node_key = "replay"

    def __init__(self, args) -> None:
        from .graph import REPLAY_NODES, REPLAYED, load_graph

        g = load_graph(args.graph)
        keys = [k for k in g.topics if k in REPLAYED or g.topics[k].publisher in REPLAY_NODES]
        self.replayed = REPLAYED
        super().__init__(args, keys, set(REPLAY_NODES))
        if args.bag is None:
            raise SystemExit("replay: --bag is required")
        by_name = {t.name: t for t in self.graph.topics.values() if t.key in self.replayed}
        self.pubs = {name: self.create_publisher(message_class(t.type), name, qos_profile(t.qos))
                     for name, t in by_name.items()}
        self.ticks: dict[int, list[tuple[str, bytes]]] = defaultdict(list)
        with open(args.bag, "rb") as f:
            for _, ch, m in make_reader(f).iter_messages(topics=list(by_name), log_time_order=True):
                if m.log_time <= self.end_ns:
                    self.ticks[math.ceil(m.log_time / self.step_ns)].append((ch.topic, m.data))
        if not self.ticks:
            raise SystemExit(f"replay: {args.bag} holds none of {', '.join(by_name)}")

    def publish_tick(self) -> None:
        for name, data in self.ticks.pop(self.step_k, []):
            self.pubs[name].publish(data)  # raw CDR, exactly as recorded

    def step_world(self, command) -> None:
        # the recorded world does not respond to the command: it only moves on to the next tick
        self.t_ns += self.step_ns
        for name, data in self.ticks.pop(self.step_k + 1, []):
            self.pubs[name].publish(data)


def main(argv: list[str] | None = None) -> int:
    return run_node(ReplayNode, argv)


if __name__ == "__main__":
    sys.exit(main())

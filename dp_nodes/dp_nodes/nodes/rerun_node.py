"""The live Rerun view of a run (``./dp run … --rerun [URL]``): the recording ``./dp view`` makes
from the bag — same entities, same blueprint, same ``sim_time`` timeline of the message stamps
(:mod:`dp_nodes.view.rerun_log`) — streamed while the run goes.

It subscribes to the topics the recording is made of (graph.yaml lists it among their
``subscribers``, so with ``--rerun`` every writer of them waits until it reaches this node, and
the clock driver waits for that: it sees every message from the first). It is not in the lockstep
answer set: no step waits for it. So that it does not take the CPUs from the control chain, it
runs at a lower priority, takes its messages from deep queues (a lag of many seconds of sim time
loses nothing) in batches on a timer rather than one executor wake-up each, decodes only those
that make a sample, and sends its samples to Rerun column-wise a few times a second.

Sinks: ``--serve-port P`` (a gRPC server on 127.0.0.1:P, viewers connect to
``rerun+http://127.0.0.1:P/proxy``), ``--connect URL`` (a running viewer), ``--save FILE`` (an
.rrd). On SIGINT (the runner's clean stop) it first takes what is still queued (until nothing
came for :data:`DRAIN_IDLE_S`, at most :data:`DRAIN_MAX_S`), then flushes the sinks and exits 0.
"""

from __future__ import annotations

import argparse
import functools
import os
import signal
import sys
import time
from pathlib import Path
from typing import Any

import rclpy
import rerun as rr
from rclpy.clock import Clock, ClockType
from rclpy.event_handler import SubscriptionEventCallbacks
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rclpy.serialization import deserialize_message

from ..config.sections import evaluation_limits
from ..view.rerun_log import APP_ID, TOPIC_KEYS, RunFrames, blueprint
from .node_common import DRAIN_IDLE_S, DRAIN_MAX_S, DpNode, message_class, run_node

NICENESS = 10
LIVE_DEPTH = 5000        # per topic: a lag of 250 s of sim time at 20 Hz before anything is lost
FLUSH_S = 0.25           # wall time between sends to Rerun
TIMER_S = 0.05           # wall time between polls of the subscriptions
TAKE_PER_ROUND = 8
MAX_PER_POLL = 5000
FLUSH_TIMEOUT_S = 2.0
SERVER_MEMORY = "512MiB"


def parse_live_args(argv: list[str]) -> tuple[argparse.Namespace, list[str]]:
    """This node's own options, and the rest for :func:`dp_nodes.nodes.node_common.parse_args`."""
    p = argparse.ArgumentParser(add_help=False)
    p.add_argument("--serve-port", type=int, default=None, help="serve gRPC on 127.0.0.1:PORT")
    p.add_argument("--connect", default=None, metavar="URL", help="send to a running viewer")
    p.add_argument("--save", type=Path, default=None, help="write an .rrd")
    live, rest = p.parse_known_args(argv[1:])
    return live, [argv[0], *rest]


class RerunNode(DpNode):
    node_key = "rerun"

    def __init__(self, args: argparse.Namespace, live: argparse.Namespace) -> None:
        super().__init__(args)
        os.nice(NICENESS)
        not_listed = [k for k in TOPIC_KEYS if self.node_key not in self.graph.topic(k).subscribers]
        if not_listed:  # the clock driver would not wait for these subscriptions
            raise ValueError(f"{self.graph.source}: topics {', '.join(not_listed)} do not list '{self.node_key}' "
                             "among their subscribers")
        # One recording stream per sink, so that a viewer that is not (or no longer) there cannot
        # hold up the file's completion at the stop; the file is finished first.
        sinks: list[tuple[str, Any]] = []
        if live.save is not None:
            live.save.parent.mkdir(parents=True, exist_ok=True)
            sinks.append((str(live.save), rr.FileSink(str(live.save))))
        if live.serve_port is not None:
            sinks.append((f"127.0.0.1:{live.serve_port}", rr.GrpcServerSink(
                bind_ip="127.0.0.1", port=live.serve_port, server_memory_limit=SERVER_MEMORY)))
        if live.connect:
            sinks.append((live.connect, rr.GrpcSink(live.connect)))
        if not sinks:
            raise ValueError("rerun node: no sink (give --serve-port, --connect or --save)")
        bp = blueprint(self.scenario.thruster_names)
        self.recs: list[tuple[str, rr.RecordingStream]] = []
        for where, sink in sinks:
            rec = rr.RecordingStream(APP_ID, recording_id=f"live:{Path(args.out or '.').resolve()}")
            rec.set_log_time_enabled(False)
            rec.set_sinks(sink, default_blueprint=bp)
            self.recs.append((where, rec))
        radius_m, heading_deg = evaluation_limits(self.scenario.raw, self.scenario.source)  # as ./dp view reads them
        self.frames = RunFrames(*(rec for _, rec in self.recs), radius_limit_m=radius_m, heading_limit_deg=heading_deg)
        # The subscriptions live on a node that no executor spins: a timer takes their messages in
        # batches, so that this node costs no executor wake-up per message.
        self.inbox = rclpy.create_node(f"{self.node_key}_inbox", start_parameter_services=False, enable_rosout=False)
        self.classes: dict[str, type] = {}
        self.subs = {k: self._subscribe(k) for k in TOPIC_KEYS}
        self.last_msg = self.last_flush = time.monotonic()
        self.stop_requested: float | None = None
        self.closed = False
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        self.create_timer(TIMER_S, self.on_timer, clock=steady)
        # a clean stop (SIGINT) drains the queues first; SIGTERM stays rclpy's (stop now, still flushed)
        signal.signal(signal.SIGINT, self.on_sigint)

    def _subscribe(self, key: str) -> Any:
        t = self.graph.topic(key)
        # deeper than the graph's queues: this node may lag (it is not waited for), but not lose
        qos = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=max(LIVE_DEPTH, t.qos.depth),
                         reliability=ReliabilityPolicy.RELIABLE if t.qos.reliability == "reliable"
                         else ReliabilityPolicy.BEST_EFFORT,
                         durability=DurabilityPolicy.VOLATILE)
        self.classes[key] = message_class(t.type)
        return self.track_reader(self.inbox.create_subscription(
            self.classes[key], t.name, _never_called, qos, raw=True,
            event_callbacks=SubscriptionEventCallbacks(use_default_callbacks=False)), key)

    def poll(self) -> int:
        """Take what the subscriptions hold, topic by topic in rounds of :data:`TAKE_PER_ROUND` (so
        that the topics stay within a second or so of sim time of each other, well inside the
        pairing horizon of :class:`RunFrames`); decode only what makes a sample."""
        taken = 0
        busy = True
        while busy and taken < MAX_PER_POLL:  # the timer's other work (flush, stop) must come round
            busy = False
            for key, sub in self.subs.items():
                for _ in range(TAKE_PER_ROUND):
                    with sub.handle:
                        got = sub.handle.take_message(sub.msg_type, True)
                    if got is None:
                        break
                    busy = True
                    taken += 1
                    if self.frames.wants(key):
                        self.frames.feed(key, deserialize_message(got[0], self.classes[key]))
                    else:
                        self.frames.skip(key)
        return taken

    def on_sigint(self, _signum: int, _frame: object) -> None:
        if self.stop_requested is None:
            self.stop_requested = time.monotonic()

    def on_timer(self) -> None:
        now = time.monotonic()
        if self.poll():
            self.last_msg = now
        if self.stop_requested is not None:
            idle = now - max(self.last_msg, self.stop_requested)
            if idle >= DRAIN_IDLE_S or now - self.stop_requested >= DRAIN_MAX_S:
                raise SystemExit(0)  # run_node then calls close()
        if now - self.last_flush >= FLUSH_S:
            self.frames.flush()
            self.last_flush = now

    def close(self) -> None:
        if self.closed:
            return
        self.closed = True
        self.frames.finish()
        counts = self.frames.seen
        print(f"dp node rerun: {sum(counts.values())} messages ({', '.join(f'{k} {n}' for k, n in counts.items())}), "
              f"{sum(self.frames.counts.values())} samples", file=sys.stderr)
        self.inbox.destroy_node()
        for where, rec in self.recs:  # the file first
            try:
                rec.flush(timeout_sec=FLUSH_TIMEOUT_S)
            except Exception as exc:  # a viewer that went away must not fail the run
                print(f"dp node rerun: {where}: {exc}", file=sys.stderr)
            rec.disconnect()  # ends the sink: the .rrd gets its footer


def _never_called(_msg: Any) -> None:  # the inbox is not spun: poll() takes its messages
    raise AssertionError("the rerun node's inbox is polled, not spun")


def main(argv: list[str] | None = None) -> int:
    live, rest = parse_live_args(list(sys.argv if argv is None else argv))
    factory: Any = functools.partial(RerunNode, live=live)
    factory.node_key = RerunNode.node_key  # run_node names the node by it
    return run_node(factory, rest)


if __name__ == "__main__":
    sys.exit(main())

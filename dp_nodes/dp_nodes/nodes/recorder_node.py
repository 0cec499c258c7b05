"""The recorder: every topic of the graph → one MCAP file in the rosbag2 format.

Profile ``ros2``, channels ``cdr`` with ``offered_qos_profiles``, schemas ``ros2msg`` as rosbag2
writes them (:mod:`dp_nodes.bags.schema`). Messages are stored as the raw CDR bytes received (no
re-serialisation); ``log_time`` is the message's own sim-time stamp, read from the CDR header, so
a lockstep run gives the same bag every time; ``publish_time`` is the sender's wall-clock time.
Every 2 s of sim time the current chunk is closed and flushed, so a recorder killed outright
leaves a file readable up to then (``./dp bag repair`` writes its summary). In lockstep it
answers tick k only when every topic has delivered all its messages up to t_k, so the plant can
never outrun it. The run metadata goes into the MCAP metadata record ``dp_run``; rosbag2's
``metadata.yaml`` is written beside the file at a clean stop.

The operator may pause the recording (service ``set_recording``, ``std_srvs/SetBool``: the panel's
start/stop): while paused nothing is written, the lockstep answers go on, and at the stop the MCAP
metadata record ``dp_recording`` lists each pause as [from, to] in the messages' stamps [ns].
"""

from __future__ import annotations

import json
import os
import signal
import struct
import sys
import time
from pathlib import Path

from mcap.writer import CompressionType, Writer
from rclpy.clock import Clock, ClockType

from ..bags.files import TopicCount, qos_yaml, rosbag2_metadata
from ..bags.schema import schema_text
from ..loop.lockstep import NS, all_present
from ..loop.run_metadata import run_metadata
from .node_common import DRAIN_IDLE_S, DpNode, message_class, qos_profile, run_node

LIBRARY = "dp-stand recorder"
RECORDER_NICENESS = 10
#: The recorder's reader queues, whatever the publishers keep: a reader's KEEP_LAST depth is its own,
#: and /clock's 10 would be only 25 ms of slack at 20x the graph's rate (bench/bag_io.py).
READER_DEPTH = 2000
DRAIN_TICK_S = 0.05
#: The longest drain on SIGINT [s]; the runner's SIGTERM to the recorder comes later (RECORDER_STOP_GRACE_S).
RECORDER_DRAIN_MAX_S = 8.0
FLUSH_EVERY_NS = 2 * NS  # sim time between closed chunks (crash safety)
_TIME = struct.Struct("<iI")  # builtin_interfaces/Time, the first field of every recorded type (after the CDR header)


class RecorderNode(DpNode):
    node_key = "recorder"

    def __init__(self, args) -> None:
        super().__init__(args)
        # The recorder must not compete with the control chain for the CPUs: it only has to keep up
        # on average (its reliable queues are deep, and in lockstep it may answer a step late),
        # while the chain is the critical path of every tick.
        os.nice(RECORDER_NICENESS)
        out = Path(args.out or "out/run")
        self.bag_dir = out / "bag"
        self.bag_dir.mkdir(parents=True, exist_ok=True)
        self.path = self.bag_dir / "bag_0.mcap"
        self.stream = open(self.path, "wb")
        self.writer = Writer(self.stream, chunk_size=256 * 1024, compression=CompressionType.ZSTD)
        self.writer.start(profile="ros2", library=LIBRARY)
        self.counts: dict[str, int] = {}  # written to the file
        self.seen: dict[str, int] = {}    # received, written or not (the lockstep answers)
        self.recording = True
        self.pauses: list[list[int | None]] = []  # [from, to] stamps [ns] of each pause (to None: still paused)
        self.latest_ns = 0
        self.first_ns: dict[str, int] = {}
        self.last_ns: dict[str, int] = {}
        keys = list(self.graph.topics) if args.record is None else list(args.record)
        unknown = [k for k in keys if k not in self.graph.topics]
        if unknown:
            raise ValueError(f"recorder: no such graph topic(s) {', '.join(unknown)}")
        self.topics = {k: self.graph.topics[k] for k in keys}
        self.rates = {k: t.rate_hz for k, t in self.topics.items()}
        self.pending: set[int] = set()
        self.last_flush_ns = 0
        schemas: dict[str, int] = {}
        self.channels: dict[str, int] = {}
        for key, t in self.topics.items():
            if t.type not in schemas:
                schemas[t.type] = self.writer.register_schema(t.type, "ros2msg", schema_text(t.type).encode())
            self.channels[key] = self.writer.register_channel(
                t.name, "cdr", schemas[t.type], metadata={"offered_qos_profiles": qos_yaml(t.qos)})
            qos = qos_profile(t.qos)
            qos.depth = max(qos.depth, READER_DEPTH)
            self.track_reader(self.sub_topic(t.name, t.type, lambda data, info, key=key: self.on_message(key, data, info),
                                             qos, raw=True), key)
        # the event topics (graph.yaml events: the stand's alarms) beside them, outside the counts of the
        # lockstep; a channel only once its first event comes, so that a run without any has the graph's topics
        self.events = {} if args.record is not None else dict(self.graph.events or {})
        self.schemas = schemas
        for key, e in self.events.items():
            qos = qos_profile(e.qos)
            qos.depth = max(qos.depth, READER_DEPTH)
            self.sub_topic(e.name, e.type, lambda data, info, key=key: self.on_event(key, data, info), qos, raw=True)
        self.writer.add_metadata("dp_run", run_metadata(self.scenario, args))
        srv = self.graph.services.get("set_recording")
        if srv is not None:
            self.create_service(message_class(srv.type), srv.name, self.on_set_recording)
        self.closed = False
        # A clean stop (SIGINT) drains first: in real time (a --rate replay) the last messages can
        # still be in flight when the runner, after the others have exited, stops the recorder.
        # SIGTERM stays rclpy's (stop now; close() still writes the summary).
        self.last_msg = time.monotonic()
        self.stop_requested: float | None = None
        self.quiet_ticks = 0
        self.create_timer(DRAIN_TICK_S, self.on_drain_timer, clock=Clock(clock_type=ClockType.STEADY_TIME))
        signal.signal(signal.SIGINT, self.on_sigint)

    def on_sigint(self, _signum: int, _frame: object) -> None:
        if self.stop_requested is None:
            self.stop_requested = time.monotonic()

    def on_drain_timer(self) -> None:
        if self.stop_requested is None:
            return
        now = time.monotonic()
        idle = now - max(self.last_msg, self.stop_requested)
        # quiet counted in ticks this process ran, not in wall time: a recorder starved of CPU on a
        # busy machine (it runs niced) must not take the time it did not get for silence
        self.quiet_ticks = self.quiet_ticks + 1 if idle >= DRAIN_TICK_S else 0
        if (idle >= DRAIN_IDLE_S and self.quiet_ticks >= DRAIN_IDLE_S / DRAIN_TICK_S) \
                or now - self.stop_requested >= RECORDER_DRAIN_MAX_S:
            raise SystemExit(0)  # run_node then calls close()

    def on_set_recording(self, request, response):
        if bool(request.data) != self.recording:
            self.recording = bool(request.data)
            if self.recording:
                self.pauses[-1][1] = self.latest_ns
            else:
                self.pauses.append([self.latest_ns, None])
        response.success = True
        response.message = "recording" if self.recording else f"paused at {self.latest_ns / NS:.2f} s (stamps)"
        self.get_logger().info(f"set_recording: {response.message}")
        return response

    def on_message(self, key: str, data: bytes, info: dict) -> None:
        sec, nsec = _TIME.unpack_from(data, 4)
        t = sec * NS + nsec
        self.latest_ns = max(self.latest_ns, t)
        if self.recording:
            self._file(key, t, data, info)
        self.last_msg = time.monotonic()
        self.seen[key] = self.seen.get(key, 0) + 1
        if self.lockstep and t % self.step_ns == 0:
            self.pending.add(t)
        if key == "clock" and t - self.last_flush_ns >= FLUSH_EVERY_NS:
            # close the chunk and hand it to the OS: a SIGKILL loses at most this much
            self.writer.flush()
            self.last_flush_ns = t
        self.try_answer()

    def on_event(self, key: str, data: bytes, info: dict) -> None:
        sec, nsec = _TIME.unpack_from(data, 4)
        t = sec * NS + nsec
        if self.recording:
            if key not in self.channels:
                e = self.events[key]
                if e.type not in self.schemas:
                    self.schemas[e.type] = self.writer.register_schema(e.type, "ros2msg", schema_text(e.type).encode())
                self.channels[key] = self.writer.register_channel(
                    e.name, "cdr", self.schemas[e.type], metadata={"offered_qos_profiles": qos_yaml(e.qos)})
            self._file(key, t, data, info)
        self.last_msg = time.monotonic()

    def _file(self, key: str, t: int, data: bytes, info: dict) -> None:
        self.writer.add_message(self.channels[key], log_time=t, data=data,
                                publish_time=int(info.get("source_timestamp", t)), sequence=0)
        self.counts[key] = self.counts.get(key, 0) + 1
        self.first_ns.setdefault(key, t)
        self.last_ns[key] = t

    def try_answer(self) -> None:
        for t in sorted(self.pending):
            if not all_present(self.seen, self.rates, 0, t):
                break
            self.pending.discard(t)
            self.answer(t)

    def close(self) -> None:
        if self.closed:
            return
        self.closed = True
        if self.pauses:
            self.writer.add_metadata("dp_recording", {"paused_ns": json.dumps(
                [[a, self.latest_ns if b is None else b] for a, b in self.pauses])})
        self.writer.finish()
        self.stream.close()
        summary = {k: {"count": self.counts.get(k, 0), "first_s": self.first_ns.get(k, 0) / NS,
                       "last_s": self.last_ns.get(k, 0) / NS} for k in self.topics}
        (self.bag_dir.parent / "recorder.json").write_text(json.dumps(summary, indent=1), encoding="utf-8")
        topics = [TopicCount(t.name, t.type, qos_yaml(t.qos), self.counts.get(k, 0))
                  for k, t in (*self.topics.items(), *((k, e) for k, e in self.events.items() if k in self.channels))]
        (self.bag_dir / "metadata.yaml").write_text(
            rosbag2_metadata(self.path.name, topics, min(self.first_ns.values(), default=0),
                             max(self.last_ns.values(), default=0)), encoding="utf-8")


def main(argv: list[str] | None = None) -> int:
    return run_node(RecorderNode, argv)


if __name__ == "__main__":
    sys.exit(main())

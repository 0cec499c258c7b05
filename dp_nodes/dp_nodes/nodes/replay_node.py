"""The replayer: a recorded bag's messages back onto their topics, as raw CDR, with their stamps.

Three uses (``--use``):

``control`` (issue 4, use a) — *the control computer on recorded data*: the measured motion
capture, the clock and the actuators' recorded state go into observer → controller → allocator →
bridge, and a new bag records what they answer. In lockstep the replayer drives sim time as the
plant would (:mod:`dp_nodes.nodes.clock_driver`): the messages of tick k (stamps in (t_{k-1}, t_k]) are
published in their recorded order, then it waits for the tick's set-points and the recorder, so
the chain sees exactly what it saw in the run. With ``--mode realtime`` they are published at
their recorded times divided by ``--rate``.

``plant`` (use b) — *the recorded bag against the simulator*: the measured motion capture and the
actuators' recorded feedback go out; the plant (``--imposed``) takes the feedback as its drives'
state and drives the clock; at its tick t_k the replayer publishes what was recorded up to
t_{k+1} (the plant interpolates the feedback across the step). The recorder files the predicted
motion (``/sim/truth``) next to the measured one (``/qualisys/pose``). Lockstep only.

``play`` — plain playback of ``--topics`` (and ``/clock``) at ``--rate``, ``--loop`` to start
again at the end; nothing else is started. On a loop the stamps start again too, as in a
``ros2 bag play --loop``.

In real time the messages are published from a thread of their own that sleeps until each
message's time (``time.sleep`` wakes within ~0.1 ms here), not from executor timers, at a fixed
real-time priority where the OS allows (as the control chain in real time); the lateness of
every publication against its schedule is written to ``OUT/playback_timing.json``.
"""

from __future__ import annotations

import json
import math
import sys
import threading
import time
from collections import defaultdict
from collections.abc import Callable, Sequence
from pathlib import Path

from mcap.reader import make_reader
from rclpy.duration import Duration

from ..bags.read import bag_topics
from ..loop.lockstep import NS
from . import conversions as cv
from .clock_driver import SETTLE_S, ClockDriver
from .node_common import DpNode, message_class, qos_profile, run_node

#: Plain playback waits at most this long for a reader on every topic before it starts [s, wall]
PLAYBACK_WAIT_S = 5.0
#: In real time, the longest a finished replayer waits for its readers to acknowledge the last messages [s].
DELIVERY_WAIT_S = 2.0

Message = tuple[int, str, bytes]  # (log time = stamp [ns], topic, raw CDR)


def read_messages(bag: Path, topics: Sequence[str], end_ns: int | None = None) -> tuple[list[Message], dict[str, str]]:
    """The bag's messages on ``topics`` in log-time order (up to ``end_ns``), and each topic's type."""
    with open(bag, "rb") as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        types = {}
        if summary is not None:
            types = {ch.topic: summary.schemas[ch.schema_id].name for ch in summary.channels.values()
                     if ch.topic in topics and ch.schema_id in summary.schemas}
        msgs = [(m.log_time, ch.topic, m.data) for _, ch, m in
                reader.iter_messages(topics=list(topics), log_time_order=True, ending_at=end_ns)]
    return msgs, types


class TimedPlayer:
    """Publishes ``messages`` at wall time start + (stamp − first stamp) / rate, from its own thread."""

    def __init__(self, messages: list[Message], publish: Callable[[str, bytes], None], rate: float, loop: bool,
                 in_thread: Callable[[], None] | None = None, running: Callable[[], bool] = lambda: True) -> None:
        if not messages:
            raise ValueError("nothing to play")
        if not (rate > 0.0 and math.isfinite(rate)):
            raise ValueError(f"--rate {rate}: give a positive playback speed factor")
        self.messages, self.publish, self.rate, self.loop = messages, publish, rate, loop
        self.in_thread = in_thread  # run first in the player's thread (its scheduling priority)
        self.running = running      # False once the process is stopping (Ctrl-C): publish no more
        self.lateness_s: list[float] = []
        self.loops = 0
        self.started = False
        self.done = threading.Event()
        self.error: BaseException | None = None
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, name="replay-player", daemon=True)

    def start(self) -> None:
        # the executor thread must hand over the GIL promptly when a message is due
        sys.setswitchinterval(0.0005)
        self.started = True
        self._thread.start()

    def stop(self) -> None:
        self._stop.set()

    def _run(self) -> None:
        try:
            if self.in_thread is not None:
                self.in_thread()
            first = self.messages[0][0]
            span_s = (self.messages[-1][0] - first) / NS / self.rate
            gap_s = 0.1 / self.rate  # between the last message of a loop and the first of the next
            start = time.monotonic()
            while not self._stop.is_set():
                for stamp, topic, data in self.messages:
                    due = start + (stamp - first) / NS / self.rate
                    wait = due - time.monotonic()
                    if (wait > 0.0 and self._stop.wait(wait)) or not self.running():
                        return
                    self.publish(topic, data)
                    self.lateness_s.append(time.monotonic() - due)
                self.loops += 1
                if not self.loop:
                    break
                start += span_s + gap_s
        except BaseException as exc:  # reported by the node's poll, in the executor thread
            self.error = exc
        finally:
            self.done.set()

    def report(self) -> dict:
        late = sorted(self.lateness_s)
        pick = (lambda q: late[min(len(late) - 1, int(q * len(late)))]) if late else (lambda q: math.nan)
        return {"messages": len(late), "loops": self.loops, "rate": self.rate,
                "lateness_p50_s": pick(0.5), "lateness_p99_s": pick(0.99), "lateness_max_s": late[-1] if late else math.nan}


class _Publishers:
    """One raw publisher per replayed topic, with the graph's QoS where the graph has the topic."""

    def __init__(self, node: DpNode, types: dict[str, str], extra_readers: dict[str, int] | None = None) -> None:
        by_name = {t.name: t for t in node.graph.topics.values()}
        data_qos = node.graph.topics["pose"].qos
        self.pubs = {}
        for name, type_name in types.items():
            pub = node.create_publisher(message_class(type_name), name,
                                        qos_profile(by_name[name].qos if name in by_name else data_qos))
            if name in by_name:  # a graph topic: its readers in this run must be matched first
                node.track_writer(pub, by_name[name].key, (extra_readers or {}).get(by_name[name].key, 0))
            self.pubs[name] = pub

    def publish(self, topic: str, data: bytes) -> None:
        self.pubs[topic].publish(data)  # raw CDR, exactly as recorded

    def wait_delivered(self, timeout_s: float) -> None:
        """Until every reader has acknowledged everything sent (reliable QoS), at most ``timeout_s``:
        a replayer that exits right after its last message must not take it with it."""
        deadline = time.monotonic() + timeout_s
        for pub in self.pubs.values():
            left = deadline - time.monotonic()
            if left <= 0.0:
                break
            pub.wait_for_all_acked(Duration(nanoseconds=int(left * 1e9)))


def _write_timing(args, player: TimedPlayer | None) -> None:
    if args.out is not None and player is not None:
        (Path(args.out) / "playback_timing.json").write_text(json.dumps(player.report()), encoding="utf-8")


def by_tick(messages: list[Message], step_ns: int) -> dict[int, list[tuple[str, bytes]]]:
    """Messages grouped by lockstep tick: tick k holds the stamps in (t_{k-1}, t_k], in order."""
    ticks: dict[int, list[tuple[str, bytes]]] = defaultdict(list)
    for stamp, topic, data in messages:
        ticks[math.ceil(stamp / step_ns)].append((topic, data))
    return ticks


def _names_of(node: DpNode, keys: Sequence[str]) -> list[str]:
    return [node.graph.topic(k).name for k in keys]


class ReplayNode(ClockDriver):
    """Use (a): the replayer in the plant's place, in lockstep or at ``--rate`` in real time."""

    node_key = "replay"

    def __init__(self, args) -> None:
        from ..config.graph import REPLAY_NODES, REPLAYED, load_graph

        g = load_graph(args.graph)
        keys = [k for k in g.topics if k in REPLAYED or g.topics[k].publisher in REPLAY_NODES]
        super().__init__(args, keys, set(REPLAY_NODES))
        names = _names_of(self, [k for k in self.graph.topics if k in REPLAYED])
        msgs, _ = read_messages(args.bag, names, self.end_ns)
        if not msgs:
            raise SystemExit(f"replay: {args.bag} holds none of {', '.join(names)}")
        self.out = _Publishers(self, {self.graph.topic(k).name: self.graph.topic(k).type for k in REPLAYED})
        self.ticks = by_tick(msgs, self.step_ns)
        self.player = None if self.lockstep else TimedPlayer(msgs, self.out.publish, args.rate, loop=False,
                                                             in_thread=self._realtime_priority, running=self.context.ok)

    def publish_tick(self) -> None:
        if self.player is not None:  # real time: the first tick starts the player
            self.player.start()
            return
        for name, data in self.ticks.pop(self.step_k, []):
            self.out.publish(name, data)

    def step_world(self, command) -> None:
        # the recorded world does not respond to the command: it only moves on to the next tick
        self.t_ns += self.step_ns
        for name, data in self.ticks.pop(self.step_k + 1, []):
            self.out.publish(name, data)

    def realtime_step(self) -> None:
        assert self.player is not None
        if self.player.error is not None:
            raise self.player.error
        if self.player.done.is_set():
            self.t_ns = self.end_ns
            _write_timing(self.args, self.player)
            self.out.wait_delivered(DELIVERY_WAIT_S)
            self.finish()

    def close(self) -> None:
        if self.player is not None:
            self.player.stop()


class PlantFeedNode(DpNode):
    """Use (b): feeds the plant the recorded actuator feedback (and the measured motion) one tick
    ahead of its clock."""

    node_key = "replay"

    def __init__(self, args) -> None:
        from ..config.graph import REPLAYED_FOR_PLANT

        super().__init__(args)
        if not self.lockstep:
            raise SystemExit("replay: --use plant runs in lockstep only")
        self.end_ns = round(self.scenario.duration_s * NS)
        keys = list(REPLAYED_FOR_PLANT)
        names = _names_of(self, keys)
        msgs, _ = read_messages(args.bag, names, self.end_ns)
        have = {topic for _, topic, _ in msgs}
        missing = [n for n in names if n not in have]
        if missing:
            raise SystemExit(f"replay: {args.bag} has no messages on {', '.join(missing)} (needed to replay "
                             "against the plant)")
        # the plant reads the feedback too, though graph.yaml (a bridge's topic) does not list it
        self.out = _Publishers(self, {self.graph.topic(k).name: self.graph.topic(k).type for k in keys}, {"feedback": 1})
        self.ticks = by_tick(msgs, self.step_ns)
        self.next_tick = 0
        self.sub("clock", self.on_clock)
        self.primed = False
        self.create_timer(0.05, self.prime)

    def prime(self) -> None:
        """Ticks 0 and 1 as soon as every writer reaches its readers: the plant needs both for its
        first step."""
        if self.primed or not self.ready:
            return
        self.primed = True
        self.publish_up_to(1)

    def publish_up_to(self, tick: int) -> None:
        while self.next_tick <= tick:
            for name, data in self.ticks.pop(self.next_tick, []):
                self.out.publish(name, data)
            self.next_tick += 1

    def on_clock(self, msg) -> None:
        if self.primed:
            self.publish_up_to(math.ceil(cv.stamp_ns(msg) / self.step_ns) + 1)


class PlaybackNode(DpNode):
    """``play``: the bag's ``--topics`` and ``/clock`` at ``--rate``, optionally in a loop."""

    node_key = "replay"

    def __init__(self, args) -> None:
        super().__init__(args)
        if self.lockstep:
            raise SystemExit("replay: plain playback (--topics) runs in real time: give --rate X, not --lockstep")
        end = None if args.duration is None else round(args.duration * NS)
        topics = list(dict.fromkeys([*(args.topics or bag_topics(args.bag)), "/clock"]))
        msgs, types = read_messages(args.bag, topics, end)
        absent = [t for t in args.topics or [] if t not in types]
        if absent:
            raise SystemExit(f"replay: {args.bag} has no topic {', '.join(absent)}")
        if not msgs:
            raise SystemExit(f"replay: {args.bag} has no messages on {', '.join(topics)}")
        self.out = _Publishers(self, types)
        self.player = TimedPlayer(msgs, self.out.publish, args.rate, args.loop, in_thread=self._realtime_priority,
                                  running=self.context.ok)
        self.t_created = time.monotonic()
        self.create_timer(0.02, self.poll)

    def poll(self) -> None:
        if not self.player.done.is_set():
            if not self.player.started:
                waited = time.monotonic() - self.t_created
                every_topic_read = all(p.get_subscription_count() > 0 for p in self.out.pubs.values())
                # once every topic has a reader (and a moment more for the others to match), or at
                # the latest after PLAYBACK_WAIT_S for readers that are not there
                if (every_topic_read and waited > 2 * SETTLE_S) or waited > PLAYBACK_WAIT_S:
                    self.player.start()
                    readers = "every topic has a reader" if every_topic_read else "not every topic has a reader"
                    self.get_logger().info(f"playback started (after {waited:.1f} s; {readers})")
            return
        if self.player.error is not None:
            raise self.player.error
        _write_timing(self.args, self.player)
        self.get_logger().info(f"played {len(self.player.lateness_s)} messages")
        raise SystemExit(0)

    def close(self) -> None:
        """A looped playback ends with Ctrl-C: its account is written then. (Whether the player's
        thread has already seen the stop does not matter: at real-time priority it may finish before
        this line runs, and its account was then lost.)"""
        self.player.stop()
        if self.player.started:
            self.player.done.wait(1.0)
            _write_timing(self.args, self.player)


def make_replay_node(args) -> DpNode:
    if args.bag is None:
        raise SystemExit("replay: --bag is required")
    if args.topics:
        return PlaybackNode(args)
    if args.loop:
        raise SystemExit("replay: --loop is for plain playback of --topics (the graph's sim time cannot run backwards)")
    return {"control": ReplayNode, "plant": PlantFeedNode, "play": PlaybackNode}[args.use](args)


make_replay_node.node_key = "replay"  # type: ignore[attr-defined]


def main(argv: list[str] | None = None) -> int:
    return run_node(make_replay_node, argv)


if __name__ == "__main__":
    sys.exit(main())

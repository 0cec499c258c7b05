"""What every dp_nodes process shares: argument parsing, the graph's topics and QoS, the lockstep
answer, sim time, and a main() that turns any failure into a clear message and exit code 2."""

from __future__ import annotations

import argparse
import importlib
import os
import resource
import sys
import time
import traceback
from collections.abc import Callable
from pathlib import Path
from typing import Any

import rclpy
from rclpy.clock import Clock, ClockType
from rclpy.event_handler import PublisherEventCallbacks, SubscriptionEventCallbacks
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from ..config.graph import GRAPH_FILE, GraphConfig, QosSpec, load_graph
from ..config.scenario import Scenario, load_scenario
from ..loop.lockstep import NS, READY_STEP
from .conversions import ack_msg
from .conversions import alarm_msg as cv_alarm
from .stand_executor import StandExecutor

#: The nodes between a measurement and the actuator set-points it leads to.
CONTROL_CHAIN = ("qualisys", "observer", "controller", "allocator", "actuator_bridge")
#: A node that files what others sent (recorder, live view) drains on SIGINT: it keeps taking
#: messages until none came for DRAIN_IDLE_S, at most DRAIN_MAX_S (the runner's SIGTERM comes
#: STOP_GRACE_S = 3 s after its SIGINT), so that what was in flight when the senders stopped is kept.
DRAIN_IDLE_S = 0.3
DRAIN_MAX_S = 2.0
REALTIME_PRIORITY = 20


def qos_profile(spec: QosSpec) -> QoSProfile:
    return QoSProfile(
        history=HistoryPolicy.KEEP_LAST, depth=spec.depth,
        reliability=ReliabilityPolicy.RELIABLE if spec.reliability == "reliable" else ReliabilityPolicy.BEST_EFFORT,
        durability=DurabilityPolicy.TRANSIENT_LOCAL if spec.durability == "transient_local" else DurabilityPolicy.VOLATILE,
    )


def message_class(type_name: str) -> type:
    """``pkg/msg/Type`` → the generated class (rclpy has no lookup by name without rosidl_runtime_py)."""
    pkg, kind, name = type_name.split("/")
    return getattr(importlib.import_module(f"{pkg}.{kind}"), name)


def realtime_priority() -> str | None:
    """In real time the measurement → set-point chain has a deadline: run the calling thread,
    and every thread it starts later, at a fixed real-time priority when the OS allows
    (SCHED_FIFO needs CAP_SYS_NICE). Returns why not, or None. The nodes block between
    messages, so they cannot starve the machine."""
    try:
        os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(REALTIME_PRIORITY))
    except (PermissionError, OSError, AttributeError) as exc:
        return str(exc)
    return None


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    p = argparse.ArgumentParser(description="a dp-stand node")
    p.add_argument("--scenario", required=True, type=Path, help="scenario YAML")
    p.add_argument("--graph", type=Path, default=GRAPH_FILE, help="graph configuration YAML")
    p.add_argument("--mode", choices=("lockstep", "realtime"), default="lockstep")
    p.add_argument("--out", type=Path, default=None, help="run directory (recorder, plant)")
    p.add_argument("--duration", type=float, default=None, help="override the scenario's duration [s]")
    p.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                   help="override a scenario field, e.g. allocation.method=qp")
    p.add_argument("--bag", type=Path, default=None, help="the bag to replay (replay node)")
    p.add_argument("--record", nargs="*", default=None, metavar="TOPIC_KEY",
                   help="graph topic keys to record (recorder; default: all)")
    p.add_argument("--use", choices=("control", "plant", "play"), default="control",
                   help="replay node: into the control chain (a), against the plant (b), or plain playback")
    p.add_argument("--rate", type=float, default=1.0, help="replay node, real time: playback speed factor")
    p.add_argument("--topics", nargs="*", default=None, metavar="TOPIC", help="replay node, playback: topic names")
    p.add_argument("--loop", action="store_true", help="replay node, playback: start again at the end")
    p.add_argument("--run-nodes", default=None, metavar="A,B,…",
                   help="the nodes of this run (default: graph.yaml's nodes), whose readers this node's writers wait for")
    p.add_argument("--stand", type=Path, default=None, metavar="STAND.yaml",
                   help="qualisys: the real stand's QTM (config/stand.yaml's layout) instead of the simulator")
    p.add_argument("--panel-port", type=int, default=0, metavar="PORT",
                   help="panel: the HTTP port on 127.0.0.1 (0: a free one)")
    p.add_argument("--imposed", action="store_true",
                   help="plant: take the replayed actuator feedback as the drives' state (replay use b)")
    args = rclpy.utilities.remove_ros_args(sys.argv if argv is None else argv)[1:]
    return p.parse_args(args)


class DpNode(Node):
    """A node of the stand's graph. Subclasses create their publishers/subscriptions by topic key."""

    node_key = "node"
    #: rclpy's parameter services (the controller's gains, tuned from the panel); the others have none
    parameter_services = False

    def __init__(self, args: argparse.Namespace) -> None:
        # Time is sim time, taken from the stamps of the messages that trigger each callback (the
        # plant's /clock and truth stamps, propagated down the chain), never from a wall clock; so
        # the nodes need neither the /clock subscription of use_sim_time nor parameter services,
        # and without them rclpy's executor has far fewer entities to wait on per message.
        super().__init__(self.node_key, start_parameter_services=self.parameter_services, enable_rosout=False)
        self.args = args
        self.lockstep = args.mode == "lockstep"
        self.graph: GraphConfig = load_graph(args.graph)
        self.scenario: Scenario = load_scenario(args.scenario, overrides=args.set, duration_s=args.duration)
        self.step_ns = round(self.graph.step_s * NS)
        self.run_nodes: tuple[str, ...] = tuple(args.run_nodes.split(",")) if args.run_nodes else self.graph.nodes
        self._answers = self.node_key in self.graph.answer_from
        # every node says on the ack topic when its writers are matched (lockstep.READY_STEP)
        self._ack = self.create_publisher(message_class("dp_msgs/msg/StepAck"), self.graph.ack_topic,
                                          qos_profile(self.graph.ack_qos),
                                          event_callbacks=PublisherEventCallbacks(use_default_callbacks=False))
        self._writers: list[tuple[Any, int, str]] = [(self._ack, 1, self.graph.ack_topic)]  # (writer, readers, topic)
        self._readers: list[tuple[Any, str]] = []  # (reader, topic) that must be matched to the topic's writer
        self.ready = False
        self._ready_timer = self.create_timer(0.02, self._check_ready, clock=Clock(clock_type=ClockType.STEADY_TIME))

    def _realtime_priority(self) -> None:
        """The calling thread at the chain's real-time priority (see :func:`realtime_priority`)."""
        self.warn_priority_refused(realtime_priority())

    def warn_priority_refused(self, why: str | None) -> None:
        if why:
            self.get_logger().warning(f"real-time priority not available ({why}); latency may be higher")

    def pub(self, key: str) -> Any:
        t = self.graph.topic(key)
        if t.publisher != self.node_key:
            raise RuntimeError(f"graph.yaml: topic {key} is published by {t.publisher}, not {self.node_key}")
        return self.track_writer(self.create_publisher(message_class(t.type), t.name, qos_profile(t.qos),
                                                       event_callbacks=PublisherEventCallbacks(use_default_callbacks=False)),
                                 key)

    def stand_alarms(self, link: str, hardware_id: str) -> Callable[[str, bool], None]:
        """A sink for the events of this node's stand link ``link`` (text, cleared?): each is
        logged and published on graph.yaml's ``events.stand_alarms`` (ERROR when raised, OK when
        cleared), stamped with the wall clock, so that the bag has it."""
        spec = (self.graph.events or {}).get("stand_alarms")
        pub = None if spec is None else self.create_publisher(message_class(spec.type), spec.name, qos_profile(spec.qos))
        log = self.get_logger()

        def say(text: str, cleared: bool = False) -> None:
            # one call site per severity: rclpy's logger refuses a site whose severity changes
            if cleared:
                log.info(text)
            else:
                log.warning(text)
            if pub is not None and self.context.ok():
                pub.publish(cv_alarm(time.time_ns(), link, hardware_id, text, cleared))
        return say

    def readers_of(self, key: str) -> int:
        """How many nodes of this run read graph topic ``key``."""
        return sum(n in self.run_nodes and n != self.node_key for n in self.graph.topic(key).subscribers)

    def track_writer(self, writer: Any, key: str, extra_readers: int = 0) -> Any:
        """Count ``writer`` (of graph topic ``key``) among those that must be matched before this
        node reports ready: to every reader of this run, plus ``extra_readers``."""
        self._writers.append((writer, self.readers_of(key) + extra_readers, self.graph.topic(key).name))
        return writer

    def track_reader(self, reader: Any, key: str) -> Any:
        """Count ``reader`` (of graph topic ``key``) among those that must be matched to the topic's
        writer before this node reports ready, when the graph's publisher of it is in this run.

        Discovery is not symmetric: a writer can match a reader before the reader knows the
        writer, and what it sends until then is dropped at the reader; for a short run, the
        retransmission may come too late. So each end waits for its own match.
        """
        t = self.graph.topic(key)
        if t.publisher in self.run_nodes and t.publisher != self.node_key:
            self._readers.append((reader, t.name))
        return reader

    def unmatched_endpoints(self) -> list[str]:
        return [f"{topic}: {w.get_subscription_count()} of {n} readers matched"
                for w, n, topic in self._writers if w.get_subscription_count() < n] + \
            [f"{topic}: reader not yet matched to its writer" for r, topic in self._readers if r.get_publisher_count() < 1]

    def _check_ready(self) -> None:
        """Once every writer reaches its readers and every reader its writer, say so (once; the ack
        topic keeps it for a late reader)."""
        if self.ready or self.unmatched_endpoints():
            return
        self.ready = True
        self._ready_timer.cancel()
        self._ack.publish(ack_msg(self.node_key, READY_STEP, 0))

    def sub(self, key: str, callback: Callable[..., None], *, raw: bool = False) -> Any:
        return self.track_reader(self.sub_topic(self.graph.topic(key).name, self.graph.topic(key).type, callback,
                                                qos_profile(self.graph.topic(key).qos), raw=raw), key)

    def sub_topic(self, name: str, type_name: str, callback: Callable[..., None], qos: QoSProfile, *,
                  raw: bool = False) -> Any:
        # No QoS-event handlers: every graph topic's QoS comes from one config, and each handler is
        # one more entity the executor waits on for every message.
        return self.create_subscription(message_class(type_name), name, callback, qos, raw=raw,
                                        event_callbacks=SubscriptionEventCallbacks(use_default_callbacks=False))

    def answer(self, t_ns: int) -> None:
        """Done with the lockstep step at ``t_ns``: tell the plant, if it waits for this node
        (graph.yaml ``lockstep.answer_from``; the others answer with their output)."""
        if self._answers:
            self._ack.publish(ack_msg(self.node_key, round(t_ns / self.step_ns), t_ns))


def run_node(factory: Callable[[argparse.Namespace], Node], argv: list[str] | None = None) -> int:
    """Entry point shared by every node: exit 0 on SIGINT/SIGTERM, 2 on any error (named)."""
    args = parse_args(argv)
    # before rclpy.init: the DDS threads that receive and hand over messages inherit it
    priority_refused = realtime_priority() if (args.mode == "realtime"
                                               and getattr(factory, "node_key", None) in CONTROL_CHAIN) else None
    rclpy.init(args=sys.argv if argv is None else argv)
    node = None
    code = 0
    try:
        node = factory(args)
        if isinstance(node, DpNode):
            node.warn_priority_refused(priority_refused)
        # rclpy's own executor on request (DP_EXECUTOR=rclpy), e.g. to compare, and for a node with
        # service clients (the panel), which StandExecutor does not serve; see stand_executor
        rclpy_executor = os.environ.get("DP_EXECUTOR") == "rclpy" or getattr(node, "rclpy_executor", False)
        executor = SingleThreadedExecutor() if rclpy_executor else StandExecutor()
        executor.add_node(node)
        profile_dir = os.environ.get("DP_PROFILE_DIR")  # developer aid: a cProfile dump per node
        if profile_dir:
            import cProfile

            prof = cProfile.Profile()
            try:
                prof.runcall(executor.spin)
            finally:
                prof.dump_stats(os.path.join(profile_dir, f"{node.get_name()}.prof"))
        else:
            executor.spin()
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except SystemExit as exc:
        if isinstance(exc.code, str):  # SystemExit("why"): a clear refusal
            print(f"dp node: {exc.code}", file=sys.stderr)
            code = 2
        else:
            code = int(exc.code or 0)
    except Exception as exc:  # a node that dies says why, in one line first
        name = getattr(factory, "node_key", getattr(node, "node_key", "node"))
        print(f"dp node {name}: {type(exc).__name__}: {exc}", file=sys.stderr)
        traceback.print_exc(file=sys.stderr)
        code = 2
    finally:
        use = resource.getrusage(resource.RUSAGE_SELF)
        print(f"dp node {getattr(factory, 'node_key', 'node')}: cpu user {use.ru_utime:.2f} s, system {use.ru_stime:.2f} s",
              file=sys.stderr)
        if node is not None:
            closer = getattr(node, "close", None)
            if callable(closer):
                closer()
            node.destroy_node()
        rclpy.try_shutdown()
    return code

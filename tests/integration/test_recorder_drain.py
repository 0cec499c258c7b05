"""A recorder told to stop while it is behind still files everything that was sent to it.

In real time (``./dp replay … --rate``) the runner stops the recorder right after the others have
exited; on a busy machine the recorder (niced) can then still have the last messages in flight —
run 1 of 3 under load lost the final /qualisys/pose of a --rate 2 replay that way. Here the
recorder is frozen (SIGSTOP) while 150 messages are published to it and told to stop (SIGINT)
before it resumes (SIGCONT): it must drain its queues first, so the bag holds all 150, once, in
order. The publisher stays up (reliable resends) until the recorder has exited."""

from __future__ import annotations

import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import rclpy
from mcap.reader import make_reader
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor

from dp_nodes.config.graph import load_graph
from dp_nodes.config.scenario import resolve_scenario
from dp_nodes.loop.lockstep import READY_STEP
from dp_nodes.nodes.node_common import message_class, qos_profile

pytestmark = [pytest.mark.slow,
              pytest.mark.filterwarnings("ignore:module 'sre_(parse|constants)' is deprecated:DeprecationWarning")]
REPO = Path(__file__).resolve().parents[2]
COUNT = 150


def test_a_recorder_stopped_while_behind_drains_before_it_closes(tmp_path, graph_env, monkeypatch):
    spec = load_graph().topic("pose")
    out = tmp_path / "rec"
    rec = subprocess.Popen([sys.executable, "-m", "dp_nodes.nodes.recorder_node", "--scenario",
                            str(resolve_scenario("test21")), "--mode", "realtime", "--out", str(out), "--record", "pose"],
                           env=graph_env, cwd=REPO, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    monkeypatch.setenv("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    ctx = Context()
    rclpy.init(context=ctx, domain_id=int(graph_env["ROS_DOMAIN_ID"]))
    log = ""
    try:
        node = rclpy.create_node("drain_publisher", context=ctx, start_parameter_services=False, enable_rosout=False)
        ex = SingleThreadedExecutor(context=ctx)
        ex.add_node(node)
        cls = message_class(spec.type)
        pub = node.create_publisher(cls, spec.name, qos_profile(spec.qos))
        ready = []
        graph = load_graph()
        node.create_subscription(message_class("dp_msgs/msg/StepAck"), graph.ack_topic,
                                 lambda m: ready.append(m) if m.node == "recorder" and m.step == READY_STEP else None,
                                 qos_profile(graph.ack_qos))
        deadline = time.monotonic() + 60.0
        while not ready or pub.get_subscription_count() < 1:  # its ready: constructed, signal handler set
            assert time.monotonic() < deadline and rec.poll() is None, "the recorder did not get ready"
            ex.spin_once(timeout_sec=0.05)
        # a first message, acknowledged: the recorder's reader has matched this writer too (volatile
        # durability: what is published before that is not delivered to it)
        pub.publish(cls())
        assert pub.wait_for_all_acked(rclpy.duration.Duration(seconds=30))
        rec.send_signal(signal.SIGSTOP)
        for k in range(COUNT):
            msg = cls()
            msg.header.stamp.sec, msg.header.stamp.nanosec = divmod((k + 1) * 100_000_000, 1_000_000_000)
            msg.frame_number = k + 1
            pub.publish(msg)
        rec.send_signal(signal.SIGINT)
        rec.send_signal(signal.SIGCONT)
        deadline = time.monotonic() + 20.0
        while rec.poll() is None and time.monotonic() < deadline:
            ex.spin_once(timeout_sec=0.05)
    finally:
        if rec.poll() is None:
            rec.kill()
        log = rec.communicate()[0]
        ctx.try_shutdown()
    assert rec.returncode == 0, log
    with open(out / "bag" / "bag_0.mcap", "rb") as f:
        stamps = [m.log_time for _, _, m in make_reader(f).iter_messages(log_time_order=True)]
    assert stamps == [0] + [(k + 1) * 100_000_000 for k in range(COUNT)], f"{len(stamps) - 1} of {COUNT} filed"

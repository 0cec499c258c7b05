"""A node reports ready only when both ends of each of its graph connections are matched: its
writers to their readers and its readers to their writer (discovery is not symmetric, and what a
writer sends before the reader knows it is dropped)."""

from __future__ import annotations

import os
import time
from collections.abc import Iterator

import pytest
import rclpy
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor

from dp_nodes.config.graph import load_graph
from dp_nodes.nodes.node_common import DpNode, message_class, parse_args, qos_profile

GRAPH = load_graph()


@pytest.fixture
def context(monkeypatch: pytest.MonkeyPatch) -> Iterator[Context]:
    """rclpy's default context (the nodes create theirs in it), on loopback and a domain of its own."""
    monkeypatch.setenv("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    rclpy.init(domain_id=int(os.environ.get("ROS_DOMAIN_ID") or os.getpid() % 90 + 10))
    try:
        yield rclpy.get_default_context()
    finally:
        rclpy.shutdown()


class PoseReader(DpNode):
    node_key = "observer"

    def __init__(self, args) -> None:
        super().__init__(args)
        self.sub("pose", lambda _msg: None)


def _reader(run_nodes: str) -> PoseReader:
    return PoseReader(parse_args(["node", "--scenario", "test21", "--run-nodes", run_nodes]))


def _spin(ex: SingleThreadedExecutor, seconds: float, until=lambda: False) -> None:
    deadline = time.monotonic() + seconds
    while time.monotonic() < deadline and not until():
        ex.spin_once(timeout_sec=0.02)


def test_a_reader_waits_for_its_writer_before_the_node_is_ready(context: Context) -> None:
    node = _reader("qualisys,observer")
    peer = rclpy.create_node("peer", context=context)
    ex = SingleThreadedExecutor(context=context)
    ex.add_node(node)
    ex.add_node(peer)
    try:
        peer.create_subscription(message_class("dp_msgs/msg/StepAck"), GRAPH.ack_topic, lambda _m: None,
                                 qos_profile(GRAPH.ack_qos))  # the ack writer has its reader
        _spin(ex, 1.0)
        assert not node.ready
        assert node.unmatched_endpoints() == [f"{GRAPH.topic('pose').name}: reader not yet matched to its writer"]
        t = GRAPH.topic("pose")
        peer.create_publisher(message_class(t.type), t.name, qos_profile(t.qos))
        _spin(ex, 10.0, until=lambda: node.ready)
        assert node.ready and node.unmatched_endpoints() == []
    finally:
        ex.shutdown()
        node.destroy_node()
        peer.destroy_node()


def test_a_reader_whose_writer_is_not_in_the_run_is_not_waited_for(context: Context) -> None:
    node = _reader("observer")
    try:
        assert not any("pose" in e for e in node.unmatched_endpoints())
    finally:
        node.destroy_node()

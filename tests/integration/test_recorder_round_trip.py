"""Publish → record → read back: the real recorder process gets, on every graph topic, messages of
that topic's type with every field set away from its default (dp_msgs' nested types included),
and the bag gives them back exactly — as CDR (rclpy) and through the bag's own ros2msg schemas
(mcap-ros2-support, the decoder Foxglove-style readers use), field by field, floats bit for bit.

``dp_msgs/StepAck`` is the lockstep's handshake on ``/lockstep/ack``, not a recorded topic; its
CDR round trip is in tests/dp_msgs/test_messages.py."""

from __future__ import annotations

import math
import signal
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import rclpy
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.serialization import deserialize_message

from dp_nodes.config.graph import load_graph
from dp_nodes.config.scenario import resolve_scenario
from dp_nodes.nodes.node_common import message_class, qos_profile
from tests.msg_values import Filler, assert_same, differs_from_default

pytestmark = [pytest.mark.slow,
              pytest.mark.filterwarnings("ignore:module 'sre_(parse|constants)' is deprecated:DeprecationWarning")]
REPO = Path(__file__).resolve().parents[2]
PER_TOPIC = 3


def _stamped(msg: Any, t_ns: int) -> Any:
    stamp = msg.clock if hasattr(msg, "clock") else msg.header.stamp
    stamp.sec, stamp.nanosec = divmod(t_ns, 1_000_000_000)
    return msg


def _nested_types(cls: Any, seen: set[str]) -> None:
    """Every dp_msgs type reachable from ``cls`` (its own and its fields')."""
    mod = cls.__module__.split(".")[0]
    if mod == "dp_msgs":
        seen.add(cls.__name__)
    for name in cls.get_fields_and_field_types():
        value = getattr(cls(), name)
        sub = value if hasattr(value, "get_fields_and_field_types") else None
        idl = cls.get_fields_and_field_types()[name]
        if sub is None and idl.startswith("sequence<dp_msgs/"):
            sub = message_class("dp_msgs/msg/" + idl[len("sequence<dp_msgs/"):-1])()
        if sub is not None:
            _nested_types(type(sub), seen)


def _same_as_decoded(orig: Any, dec: Any, where: str) -> None:
    """``orig`` (rclpy) against mcap_ros2's decoding of the bag (its own classes, lists for arrays)."""
    if hasattr(orig, "get_fields_and_field_types"):
        for name in orig.get_fields_and_field_types():
            _same_as_decoded(getattr(orig, name), getattr(dec, name), f"{where}.{name}")
    elif isinstance(orig, np.ndarray | list | tuple):
        assert len(orig) == len(dec), where
        for i, (a, b) in enumerate(zip(orig, dec)):
            _same_as_decoded(a, b, f"{where}[{i}]")
    elif isinstance(orig, float):
        assert isinstance(b := dec, float) and (a := orig) == b and math.copysign(1, a) == math.copysign(1, b), where
    else:
        assert orig == dec, f"{where}: {orig!r} != {dec!r}"


def test_every_recorded_type_comes_back_from_the_bag_exactly(tmp_path, graph_env, monkeypatch):
    graph = load_graph()
    out = tmp_path / "rec"
    rec = subprocess.Popen([sys.executable, "-m", "dp_nodes.nodes.recorder_node", "--scenario", str(resolve_scenario("test21")),
                            "--mode", "realtime", "--out", str(out)], env=graph_env, cwd=REPO,
                           stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    monkeypatch.setenv("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    ctx = Context()
    rclpy.init(context=ctx, domain_id=int(graph_env["ROS_DOMAIN_ID"]))
    sent: dict[str, list[Any]] = {}
    try:
        node = rclpy.create_node("round_trip_publisher", context=ctx, start_parameter_services=False, enable_rosout=False)
        ex = SingleThreadedExecutor(context=ctx)
        ex.add_node(node)
        pubs = {t.name: (node.create_publisher(message_class(t.type), t.name, qos_profile(t.qos)), message_class(t.type))
                for t in graph.topics.values()}
        deadline = time.monotonic() + 30.0
        while any(p.get_subscription_count() < 1 for p, _ in pubs.values()):
            assert time.monotonic() < deadline and rec.poll() is None, "the recorder did not subscribe"
            ex.spin_once(timeout_sec=0.05)
        filler = Filler()
        for k in range(PER_TOPIC):
            for name, (pub, cls) in pubs.items():
                msg = _stamped(filler.message(cls), 1_000_000_000 * (k + 1) + 123_456_789)
                assert differs_from_default(msg, cls()), name  # every field away from its default
                sent.setdefault(name, []).append(msg)
                pub.publish(msg)
        # reliable: wait until the recorder has acknowledged everything, then stop it cleanly
        for pub, _ in pubs.values():
            assert pub.wait_for_all_acked(rclpy.duration.Duration(seconds=10))
        time.sleep(0.5)
    finally:
        rec.send_signal(signal.SIGINT)
        try:
            log = rec.communicate(timeout=20)[0]
        except subprocess.TimeoutExpired:
            rec.kill()
            log = rec.communicate()[0]
        ctx.try_shutdown()
    assert rec.returncode == 0, log
    bag = out / "bag" / "bag_0.mcap"
    raw: dict[str, list[tuple[int, bytes]]] = {}
    with open(bag, "rb") as f:
        for _, ch, m in make_reader(f).iter_messages(log_time_order=True):
            raw.setdefault(ch.topic, []).append((m.log_time, m.data))
    decoded: dict[str, list[Any]] = {}
    with open(bag, "rb") as f:
        for _, ch, _, m in make_reader(f, decoder_factories=[DecoderFactory()]).iter_decoded_messages(log_time_order=True):
            decoded.setdefault(ch.topic, []).append(m)
    assert set(raw) == set(sent) == set(decoded)
    for name, msgs in sent.items():
        cls = pubs[name][1]
        assert [t for t, _ in raw[name]] == [1_000_000_000 * (k + 1) + 123_456_789 for k in range(PER_TOPIC)], name
        for i, (msg, (_, data), dec) in enumerate(zip(msgs, raw[name], decoded[name], strict=True)):
            assert_same(msg, deserialize_message(data, cls), f"{name}[{i}]")
            _same_as_decoded(msg, dec, f"{name}[{i}] (ros2msg schema)")
    # the recorded topics carry every dp_msgs type but the lockstep handshake
    covered: set[str] = set()
    for _, cls in pubs.values():
        _nested_types(cls, covered)
    from tests.dp_msgs.test_messages import MESSAGES

    assert covered == set(MESSAGES) - {"StepAck"}

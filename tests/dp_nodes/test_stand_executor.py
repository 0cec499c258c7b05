"""StandExecutor, the nodes' executor: it must run what rclpy's SingleThreadedExecutor runs for
these nodes (subscriptions with and without message info, raw or not, timers created later,
services, exceptions and shutdown), and refuse what it does not serve."""

from __future__ import annotations

import os
import threading
import time
from collections.abc import Iterator

import pytest
import rclpy
from rclpy.context import Context
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rclpy.serialization import deserialize_message
from std_msgs.msg import Int64
from std_srvs.srv import Trigger

from dp_nodes.nodes.stand_executor import StandExecutor

QOS = QoSProfile(depth=50, reliability=ReliabilityPolicy.RELIABLE)


@pytest.fixture
def context(monkeypatch: pytest.MonkeyPatch) -> Iterator[Context]:
    monkeypatch.setenv("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    ctx = Context()
    rclpy.init(context=ctx, domain_id=int(os.environ.get("ROS_DOMAIN_ID") or os.getpid() % 90 + 10))
    try:
        yield ctx
    finally:
        ctx.try_shutdown()


def spin_until(executor: StandExecutor, done, timeout_s: float = 10.0) -> None:
    deadline = time.monotonic() + timeout_s
    while not done() and time.monotonic() < deadline:
        executor.spin_once(timeout_sec=0.05)
    assert done(), "timed out"


def test_subscriptions_timers_and_order_of_delivery(context: Context) -> None:
    node = rclpy.create_node("stand_executor_test", context=context, start_parameter_services=False,
                             enable_rosout=False)
    ex = StandExecutor(context=context)
    ex.add_node(node)
    plain: list[int] = []
    with_info: list[tuple[int, int]] = []
    node.create_subscription(Int64, "/t/a", lambda m: plain.append(m.data), QOS)
    node.create_subscription(Int64, "/t/a", lambda raw, info: with_info.append(
        (deserialize_message(raw, Int64).data, info["source_timestamp"])), QOS, raw=True)
    pub = node.create_publisher(Int64, "/t/a", QOS)
    spin_until(ex, lambda: pub.get_subscription_count() == 2)
    for i in range(20):
        pub.publish(Int64(data=i))
    spin_until(ex, lambda: len(plain) == 20 and len(with_info) == 20)
    assert plain == list(range(20)) and [d for d, _ in with_info] == list(range(20))
    assert all(t > 0 for _, t in with_info)
    # a timer made while spinning is served; a cancelled one is not
    fired: list[str] = []
    node.create_timer(0.01, lambda: fired.append("late"))
    node.create_timer(0.01, lambda: fired.append("cancelled")).cancel()
    spin_until(ex, lambda: fired.count("late") >= 3)
    assert "cancelled" not in fired
    node.destroy_node()


def test_a_service_is_answered(context: Context) -> None:
    server = rclpy.create_node("stand_executor_server", context=context, enable_rosout=False)
    client_node = rclpy.create_node("stand_executor_client", context=context, enable_rosout=False)
    calls: list[int] = []

    def on_trigger(request, response):
        calls.append(1)
        response.success, response.message = True, f"call {len(calls)}"
        return response

    server.create_service(Trigger, "/t/trigger", on_trigger)
    ex = StandExecutor(context=context)
    ex.add_node(server)
    other = SingleThreadedExecutor(context=context)  # the client side, as the runner's would be
    other.add_node(client_node)
    worker = threading.Thread(target=other.spin, daemon=True)
    worker.start()
    try:
        client = client_node.create_client(Trigger, "/t/trigger")
        spin_until(ex, client.service_is_ready)
        future = client.call_async(Trigger.Request())
        spin_until(ex, future.done)
        assert future.result().success and future.result().message == "call 1" and calls == [1]
    finally:
        other.shutdown(timeout_sec=1.0)
        client_node.destroy_node()
        server.destroy_node()


def test_a_callback_error_reaches_the_caller_and_shutdown_ends_spin(context: Context) -> None:
    node = rclpy.create_node("stand_executor_errors", context=context, enable_rosout=False)
    ex = StandExecutor(context=context)
    ex.add_node(node)

    def boom() -> None:
        raise ZeroDivisionError("in a timer")

    t = node.create_timer(0.01, boom)
    with pytest.raises(ZeroDivisionError, match="in a timer"):
        spin_until(ex, lambda: False, timeout_s=5.0)
    t.cancel()
    # shut down from another thread while it waits (as on SIGINT): the wait ends at once
    threading.Timer(0.2, context.shutdown).start()
    t0 = time.monotonic()
    with pytest.raises(ExternalShutdownException):
        ex.spin_once(timeout_sec=120.0)
    assert time.monotonic() - t0 < 60.0  # the shutdown ended it, not the 120 s timeout
    ex.spin()  # returns: the context is down
    node.destroy_node()


def test_a_node_with_an_entity_it_does_not_serve_is_refused(context: Context) -> None:
    node = rclpy.create_node("stand_executor_client_only", context=context, enable_rosout=False)
    node.create_client(Trigger, "/t/none")
    with pytest.raises(RuntimeError, match="client"):
        StandExecutor(context=context).add_node(node)
    node.destroy_node()

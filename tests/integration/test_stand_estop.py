"""The emergency stop on the emulated stand, through the controller's set_mode service as an
operator panel would call it: the set-points go to zero rpm within one cycle of the status that
says so, and stay there; the stop is latched -- DP is refused until the operator sets mode off
-- and after the reset DP takes the drives again. Everything is read back from the run's bag."""

from __future__ import annotations

import subprocess
import sys
import time

import pytest
import rclpy
from conftest import REPO, runner_env, stop_runner
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor

from dp_msgs.msg import DpStatus
from dp_msgs.srv import SetMode
from dp_nodes.config.graph import load_graph

pytestmark = [pytest.mark.slow,
              pytest.mark.filterwarnings("ignore:module 'sre_(parse|constants)' is deprecated:DeprecationWarning")]
WAIT_S = 60.0


def test_the_emergency_stop_zeroes_the_set_points_at_once_and_is_latched(tmp_path, monkeypatch):
    env = runner_env()
    out = tmp_path / "run"
    runner = subprocess.Popen([sys.executable, "-m", "dp_nodes.launch.runner", "test21", "--profile", "stand-emulated",
                               "--duration", "12", "--out", str(out), "--no-cpu-latency-request"],
                              stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, env=env, cwd=REPO)
    monkeypatch.setenv("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    ctx = Context()
    rclpy.init(context=ctx, domain_id=int(env["ROS_DOMAIN_ID"]))
    answers = []
    try:
        node = rclpy.create_node("operator", context=ctx, start_parameter_services=False, enable_rosout=False)
        ex = SingleThreadedExecutor(context=ctx)
        ex.add_node(node)
        client = node.create_client(SetMode, load_graph().services["set_mode"].name)
        deadline = time.monotonic() + WAIT_S
        log = out / "logs" / "qualisys.log"
        while not (log.exists() and "streaming" in log.read_text(errors="replace")) or not client.service_is_ready():
            assert runner.poll() is None and time.monotonic() < deadline, runner.stdout.read() if runner.stdout else ""
            ex.spin_once(timeout_sec=0.05)

        def call(mode: int) -> None:
            future = client.call_async(SetMode.Request(mode=mode))
            ex.spin_until_future_complete(future, timeout_sec=30.0)
            answers.append((mode, future.result().accepted, future.result().message))
            end = time.monotonic() + 1.5  # let the chain run on in this mode
            while time.monotonic() < end:
                ex.spin_once(timeout_sec=0.05)

        end = time.monotonic() + 2.0
        while time.monotonic() < end:
            ex.spin_once(timeout_sec=0.05)
        call(DpStatus.MODE_EMERGENCY_STOP)
        call(DpStatus.MODE_DP)          # refused: latched
        call(DpStatus.MODE_OFF)         # the reset
        call(DpStatus.MODE_DP)
        text, _ = runner.communicate(timeout=120)
    finally:
        stop_runner(runner)
        rclpy.shutdown(context=ctx)
    assert runner.returncode in (0, 1), text
    assert [a[:2] for a in answers] == [(3, True), (1, False), (0, True), (1, True)], answers
    assert "latched" in answers[1][2]
    with open(out / "bag" / "bag_0.mcap", "rb") as f:
        msgs = list(make_reader(f, decoder_factories=[DecoderFactory()]).iter_decoded_messages(
            topics=["/control/status", "/acs/setpoints"]))
    stamp = lambda m: m.header.stamp.sec * 1_000_000_000 + m.header.stamp.nanosec  # noqa: E731
    modes = {stamp(m): m.mode for _, ch, _, m in msgs if ch.topic == "/control/status"}
    rpm = {stamp(m): [t.rpm for t in m.thrusters] for _, ch, _, m in msgs if ch.topic == "/acs/setpoints"}
    ticks = sorted(set(modes) & set(rpm))
    stopped = [t for t in ticks if modes[t] == DpStatus.MODE_EMERGENCY_STOP]
    assert stopped, "no status said emergency stop"
    first = ticks.index(stopped[0])
    assert any(any(r != 0.0 for r in rpm[t]) for t in ticks[:first])            # DP was driving before
    for t in ticks[first + 1: ticks.index(stopped[-1]) + 1]:                     # from the next cycle on: zero
        assert rpm[t] == [0.0] * 4, (t, rpm[t])
    again = [t for t in ticks[ticks.index(stopped[-1]) + 1:] if modes[t] == DpStatus.MODE_DP]
    assert again and any(any(r != 0.0 for r in rpm[t]) for t in again)           # DP after the reset

"""The qualisys node on the real stand's backend (--stand), as its own process, against the QTM
emulator on 127.0.0.1: valid frames on /qualisys/pose with the stand file's transform; lost
markers published invalid (NaN, never numbers); a stall published as invalid frames that repeat
the last frame number until frames come again; a lost connection re-made; SIGINT ends the stream
and the process cleanly. Assertions are about what arrived and in which order, not how fast."""

from __future__ import annotations

import math
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import rclpy
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor

from dp_nodes.config.graph import load_graph
from dp_nodes.config.scenario import resolve_scenario
from dp_nodes.emulators.qtm_server import BodyPose, QtmEmulator
from dp_nodes.nodes.node_common import message_class, qos_profile

pytestmark = [pytest.mark.slow,
              pytest.mark.filterwarnings("ignore:module 'sre_(parse|constants)' is deprecated:DeprecationWarning")]
REPO = Path(__file__).resolve().parents[2]
WAIT_S = 60.0


def test_the_qualisys_node_streams_the_stand_and_publishes_each_fault_as_invalid(tmp_path, graph_env, monkeypatch):
    em = QtmEmulator(lambda t: [BodyPose((1000.0, 500.0, 20.0), (0.0, 0.0, 45.0), 0.3)]).start()
    stand = tmp_path / "stand.yaml"
    stand.write_text(f"qualisys:\n  host: 127.0.0.1\n  port: {em.port}\n  body: MSV\n  stale_s: 0.3\n  reconnect_s: 0.2\n"
                     "  transform: {qtm_origin_m: [2.0, 0.0], qtm_yaw_deg: 90.0}\n")
    log = tmp_path / "qualisys.log"
    with log.open("w") as out:
        node = subprocess.Popen([sys.executable, "-m", "dp_nodes.nodes.qualisys_node", "--scenario",
                                 str(resolve_scenario("test21")), "--mode", "realtime", "--stand", str(stand),
                                 "--run-nodes", "qualisys"], env=graph_env, cwd=REPO, stdout=out, stderr=subprocess.STDOUT)
    monkeypatch.setenv("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    ctx = Context()
    rclpy.init(context=ctx, domain_id=int(graph_env["ROS_DOMAIN_ID"]))
    got: list = []
    try:
        listener = rclpy.create_node("pose_listener", context=ctx, start_parameter_services=False, enable_rosout=False)
        ex = SingleThreadedExecutor(context=ctx)
        ex.add_node(listener)
        spec = load_graph().topic("pose")
        listener.create_subscription(message_class(spec.type), spec.name, got.append, qos_profile(spec.qos))
        alarms: list = []
        ev = load_graph().events["stand_alarms"]
        listener.create_subscription(message_class(ev.type), ev.name, lambda m: alarms.extend(m.status),
                                     qos_profile(ev.qos))

        def until(what: str, cond) -> None:
            deadline = time.monotonic() + WAIT_S
            while not cond():
                assert node.poll() is None, f"the node ended: {log.read_text()}"
                assert time.monotonic() < deadline, f"no {what} within {WAIT_S} s: {log.read_text()}"
                ex.spin_once(timeout_sec=0.05)

        until("valid frames", lambda: sum(m.valid for m in got) >= 5)
        valid = [m for m in got if m.valid]
        # QTM (1 m, 0.5 m), 45°; QTM frame turned 90° and moved 2 m along the tank: (2 − 0.5, 1), 135°
        m = valid[-1]
        assert (m.x_m, m.y_m, m.z_m) == pytest.approx((1.5, 1.0, 0.02), abs=1e-6)
        assert m.yaw_rad == pytest.approx(math.radians(135.0), abs=1e-6) and m.residual_m == pytest.approx(3e-4)
        assert m.header.frame_id == "tank" and m.header.stamp.sec > 1_600_000_000  # wall clock, as the stand stamps

        n = len(got)
        em.untrack(2)
        until("lost-marker frames", lambda: sum(not x.valid for x in got[n:]) >= 2 and got[-1].valid)
        lost = [x for x in got[n:] if not x.valid]
        assert all(math.isnan(v) for x in lost for v in (x.x_m, x.y_m, x.yaw_rad)) and lost[0].frame_number > m.frame_number

        n = len(got)
        em.stall(1.5)
        until("stale frames and then fresh ones",
              lambda: sum(not x.valid for x in got[n:]) >= 3 and got[-1].valid)
        for i in range(n, len(got)):
            if not got[i].valid:  # a stale frame repeats the number of the last frame QTM sent
                last = next(x for x in reversed(got[:i]) if x.valid)
                assert got[i].frame_number == last.frame_number and math.isnan(got[i].x_m)

        n = len(got)
        em.disconnect()
        until("frames after the reconnect", lambda: em.connections >= 2 and sum(x.valid for x in got[n:]) >= 3)
        # each link fault on /stand/alarms, raised (ERROR) and cleared (OK): the stall, the disconnect
        until("the alarms", lambda: sum("streaming" in a.message for a in alarms) >= 2)
        said = [(a.level, a.message) for a in alarms]
        assert all(a.name == "qualisys" and a.hardware_id == f"127.0.0.1:{em.port}" for a in alarms)
        print(said)
        stopped = next(i for i, (_, m) in enumerate(said) if m.startswith("QTM frames stopped"))
        assert said[stopped][0] == alarms[0].ERROR and any(lv == alarms[0].OK and m.startswith("QTM frames came back")
                                                           for lv, m in said[stopped:])
        lost = next(i for i, (_, m) in enumerate(said) if "connection lost" in m)
        assert said[lost][0] == alarms[0].ERROR and any(lv == alarms[0].OK and "streaming" in m for lv, m in said[lost:])
        numbers = [x.frame_number for x in got if x.valid]
        assert numbers == sorted(numbers)

        node.send_signal(signal.SIGINT)
        assert node.wait(30) == 0, log.read_text()
        deadline = time.monotonic() + WAIT_S  # the emulator's thread takes the last command when it takes it
        while "streamframes stop" not in [c.lower() for c in em.commands]:
            assert time.monotonic() < deadline, em.commands
            time.sleep(0.02)
        assert "came back" in log.read_text() and "stopped: publishing invalid frames" in log.read_text()
    finally:
        if node.poll() is None:
            node.kill()
            node.wait()
        rclpy.shutdown(context=ctx)
        em.stop()

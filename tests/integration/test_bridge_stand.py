"""The actuator bridge on the real stand's backend (--stand), as its own process, against the
emulated ACS over Modbus TCP on 127.0.0.1: an allocation becomes the set-points the in-process
BridgeRunner computes (an exact reference), in the ACS's registers with the stand file's scaling;
the feedback is published in the vessel's thruster order with wall-clock stamps; when the
allocations stop (a chain node died) the bridge writes zero rpm; a Modbus timeout gives FAULT_COMM
feedback; each raises its alarm on /stand/alarms and clears it; when the bridge is killed the
ACS's watchdog trips. Assertions are about what happened, not how fast."""

from __future__ import annotations

import math
import signal
import subprocess
import sys
import time
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
import rclpy
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor

from dp_nodes.config.graph import load_graph
from dp_nodes.config.scenario import load_scenario, resolve_scenario
from dp_nodes.config.stand import load_stand
from dp_nodes.emulators.acs_server import AcsEmulator
from dp_nodes.loop.runners import BridgeRunner
from dp_nodes.nodes import conversions as cv
from dp_nodes.nodes.node_common import message_class, qos_profile

pytestmark = [pytest.mark.slow,
              pytest.mark.filterwarnings("ignore:module 'sre_(parse|constants)' is deprecated:DeprecationWarning")]
REPO = Path(__file__).resolve().parents[2]
WAIT_S = 60.0
TX = np.array([0.6, 0.2, 0.0, 0.0])
TY = np.array([0.4, -0.7, 0.9, -0.5])


def test_the_bridge_drives_the_emulated_acs_and_fails_safe(tmp_path, graph_env, monkeypatch):
    acs = load_stand().acs
    assert acs is not None
    scenario = load_scenario("test21")
    want_rpm, want_az = BridgeRunner(scenario).setpoints(TX, TY)
    order = ("Thr2", "Thr1", "Thr4", "Thr3")  # not the vessel's order: the map's is used on the line
    em = AcsEmulator(replace(acs.map, thrusters=order), watchdog_s=1.0).start()
    stand = tmp_path / "stand.yaml"
    stand.write_text("qualisys: {host: 127.0.0.1, body: MSV}\n"
                     f"acs: {{transport: tcp, port: {em.port}, timeout_s: 0.05, setpoint_timeout_s: 0.5, "
                     f"thrusters: [{', '.join(order)}]}}\n")
    log = tmp_path / "bridge.log"
    with log.open("w") as out:
        node = subprocess.Popen([sys.executable, "-m", "dp_nodes.nodes.actuator_bridge_node", "--scenario",
                                 str(resolve_scenario("test21")), "--mode", "realtime", "--stand", str(stand),
                                 "--run-nodes", "actuator_bridge"], env=graph_env, cwd=REPO, stdout=out,
                                stderr=subprocess.STDOUT)
    monkeypatch.setenv("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    ctx = Context()
    rclpy.init(context=ctx, domain_id=int(graph_env["ROS_DOMAIN_ID"]))
    graph = load_graph()
    feedback: list = []
    setpoints: list = []
    alarms: list = []
    try:
        n = rclpy.create_node("acs_test", context=ctx, start_parameter_services=False, enable_rosout=False)
        ex = SingleThreadedExecutor(context=ctx)
        ex.add_node(n)
        spec = graph.topic("allocation")
        pub = n.create_publisher(message_class(spec.type), spec.name, qos_profile(spec.qos))
        for key, sink in (("feedback", feedback), ("setpoints", setpoints)):
            t = graph.topic(key)
            n.create_subscription(message_class(t.type), t.name, sink.append, qos_profile(t.qos))
        ev = graph.events["stand_alarms"]
        n.create_subscription(message_class(ev.type), ev.name, lambda m: alarms.extend(m.status), qos_profile(ev.qos))
        names = scenario.thruster_names
        zeros = np.zeros(4)

        def allocate() -> None:
            pub.publish(cv.allocation_msg(time.time_ns(), "qp", names, TX, TY, zeros, zeros, np.zeros(3), np.zeros(3),
                                          True, 0.0, 0.0))

        def until(what: str, cond, sending: bool) -> None:
            deadline = time.monotonic() + WAIT_S
            last = 0.0
            while not cond():
                assert node.poll() is None, f"the bridge ended: {log.read_text()}"
                assert time.monotonic() < deadline, f"no {what} within {WAIT_S} s: {em.state()} {log.read_text()}"
                if sending and time.monotonic() - last >= 0.1:
                    allocate()
                    last = time.monotonic()
                ex.spin_once(timeout_sec=0.02)

        def registers_hold(rpm, az_deg) -> bool:
            s = em.state()
            return all(s[k]["set_rpm"] == round(r) and abs(math.remainder(s[k]["set_azimuth_deg"] - a, 360.0)) <= 0.05
                       for k, r, a in zip(names, rpm, az_deg))

        until("set-points in the registers and on the topic",
              lambda: registers_hold(want_rpm, np.degrees(want_az)) and bool(setpoints), sending=True)
        m = setpoints[-1]
        assert [c.name for c in m.thrusters] == list(names)
        assert [c.rpm for c in m.thrusters] == pytest.approx(want_rpm.tolist(), abs=1e-9)
        # Thr1 turning the way it was set, read back in its own slot (the drive lags its set-point)
        until("Thr1 turning", lambda: feedback and feedback[-1].thrusters[0].rpm * want_rpm[0] > 0.0, sending=True)
        fb = feedback[-1]
        assert [f.name for f in fb.thrusters] == list(names) and fb.header.stamp.sec > 1_600_000_000

        until("zero rpm after the allocations stop", lambda: registers_hold([0.0] * 4, np.degrees(want_az)), sending=False)
        assert not em.watchdog_tripped() and "no set-points from the chain" in log.read_text()
        until("the alarm", lambda: any("no set-points from the chain" in a.message for a in alarms), sending=False)
        raised = next(a for a in alarms if "no set-points from the chain" in a.message)
        assert raised.level == raised.ERROR and raised.name == "acs" and raised.hardware_id == f"127.0.0.1:{em.port}"
        until("the chain again", lambda: any(a.message == "set-points from the chain again" and a.level == a.OK
                                             for a in alarms), sending=True)

        # the ACS stops answering (a Modbus timeout): FAULT_COMM on every drive, the alarm raised and cleared
        n_fb = len(feedback)
        em.silence(0.5)
        until("the ACS again", lambda: any("answering again" in a.message for a in alarms), sending=True)
        assert any(all(f.status & 512 and math.isnan(f.rpm) for f in m.thrusters) for m in feedback[n_fb:])
        timeout = [a for a in alarms if a.message.startswith("ACS:")]
        assert timeout and all(a.level == a.ERROR for a in timeout)
        assert next(a for a in alarms if "answering again" in a.message).level == raised.OK
        until("zero rpm again", lambda: registers_hold([0.0] * 4, np.degrees(want_az)), sending=False)

        node.send_signal(signal.SIGKILL)
        node.wait(30)
        until_tripped = time.monotonic() + WAIT_S
        while not em.watchdog_tripped():
            assert time.monotonic() < until_tripped, "the ACS watchdog did not trip"
            time.sleep(0.05)
    finally:
        if node.poll() is None:
            node.kill()
            node.wait()
        rclpy.shutdown(context=ctx)
        em.stop()

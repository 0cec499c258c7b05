"""The whole stand profile against both emulators, with the faults a stand run meets staged by the
scenario: a 0.5-s marker loss (QTM sends NaN: published invalid, never passed on as numbers), a
QTM disconnect (invalid frames while it lasts, the link's alarm raised and cleared, frames again),
and an ACS that stops answering for half a second (a Modbus timeout: FAULT_COMM on every drive,
the alarm raised and cleared). Every reaction is read from the bag, where its alarm is."""

from __future__ import annotations

import json
import math
import os
import signal
import subprocess
import sys
import time
import urllib.request

import numpy as np
import pytest
from conftest import REPO, bag_messages, panel_url, runner_env, stand_run, stop_runner, wait_for_line

pytestmark = pytest.mark.slow
OK, ERROR = 0, 2  # diagnostic_msgs/DiagnosticStatus levels, as the bag decoder gives them


def _stamp(m) -> float:
    return m.header.stamp.sec + m.header.stamp.nanosec * 1e-9


def test_marker_loss_qtm_disconnect_and_modbus_timeout_each_give_their_reaction_and_alarm(tmp_path):
    out = tmp_path / "run"
    proc = subprocess.run([sys.executable, "-m", "dp_nodes.launch.runner", "test21", "--profile", "stand-emulated",
                           "--duration", "12", "--set", "qualisys.outages_s=[[2.0, 2.5]]",
                           "--set", "emulated_stand={qtm_disconnects_s: [5.0], acs_silences_s: [[8.0, 0.5]]}",
                           "--out", str(out), "--no-cpu-latency-request"],
                          capture_output=True, text=True, env=runner_env(), cwd=REPO, timeout=300)
    assert proc.returncode in (0, 1), proc.stderr
    msgs = bag_messages(out / "bag" / "bag_0.mcap")
    pose, force, feedback = msgs["/qualisys/pose"], msgs["/control/force"], msgs["/acs/feedback"]
    alarms = [(s.name, s.level, s.message) for m in msgs["/stand/alarms"] for s in m.status]

    # the marker loss: frames invalid with NaN, never numbers; no force that is not finite
    invalid = [m for m in pose if not m.valid]
    assert sum(math.isnan(m.x_m) for m in invalid) == len(invalid) >= 4
    assert all(math.isfinite(v) for m in force for v in (m.wrench.force.x, m.wrench.force.y, m.wrench.torque.z))

    # the QTM disconnect: raised, then streaming again, and valid frames after it
    lost = next(i for i, a in enumerate(alarms) if a[0] == "qualisys" and "connection lost" in a[2])
    assert alarms[lost][1] == ERROR and any(a[0] == "qualisys" and a[1] == OK and "streaming" in a[2]
                                              for a in alarms[lost:])
    t_lost = _stamp(next(m for m in msgs["/stand/alarms"] if "connection lost" in m.status[0].message))
    assert any(m.valid for m in pose if _stamp(m) > t_lost + 1.0)

    # the Modbus timeout: FAULT_COMM on every drive (rpm unknown), raised and cleared, answers again
    comm = [m for m in feedback if all(t.status & 512 for t in m.thrusters)]
    assert comm and all(all(math.isnan(t.rpm) for t in m.thrusters) for m in comm)
    acs = [a for a in alarms if a[0] == "acs"]
    raised = next(i for i, a in enumerate(acs) if a[2].startswith("ACS:"))
    assert acs[raised][1] == ERROR and any("answering again" in a[2] and a[1] == OK for a in acs[raised:])
    again = _stamp(next(m for m in msgs["/stand/alarms"] if "answering again" in m.status[0].message))
    after = [m for m in feedback if again < _stamp(m) < again + 2.0]  # (the run's end stops the emulator too)
    assert after and not any(t.status & 512 for m in after for t in m.thrusters)
    assert np.isfinite([t.rpm for m in after for t in m.thrusters]).all()


def test_a_killed_controller_leaves_the_acs_link_to_zero_the_drives_with_its_alarm_in_the_bag(tmp_path):
    """SIGKILL to the controller mid-run: the allocations stop, the ACS link zeroes the rpm once the
    chain has been silent for acs.setpoint_timeout_s (its alarm raised on /stand/alarms), the drives
    run down; the runner keeps recording through that, then stops cleanly and exits 2."""


    out = tmp_path / "run"
    runner = stand_run(out, "--panel")
    try:
        wait_for_line(out / "logs" / "qualisys.log", "streaming", runner, 120.0)
        url = panel_url(out / "logs" / "panel.log")
        deadline = time.monotonic() + 60.0
        while not _turning(url):  # the drives under way (the panel shows their feedback), so that running down shows
            assert time.monotonic() < deadline and runner.poll() is None
            time.sleep(0.2)
        _kill_and_see_the_run_end(runner, out, "controller")
    finally:
        stop_runner(runner)
    msgs = bag_messages(out / "bag" / "bag_0.mcap")
    last_allocation = _stamp(msgs["/allocation/result"][-1])
    zeroed = [m for m in msgs["/stand/alarms"] for s in m.status
              if s.name == "acs" and s.level == ERROR and "no set-points from the chain" in s.message]
    assert zeroed and _stamp(zeroed[0]) > last_allocation
    rpm = [(_stamp(m), max(abs(t.rpm) for t in m.thrusters)) for m in msgs["/acs/feedback"]
           if all(math.isfinite(t.rpm) for t in m.thrusters)]
    at_alarm = max(r for t, r in rpm if t <= _stamp(zeroed[0]))
    after = [r for t, r in rpm if t > _stamp(zeroed[0])]
    assert after and after[-1] < at_alarm  # running down from the zero set-points


def _kill_and_see_the_run_end(runner: subprocess.Popen, out, node: str) -> None:
    """SIGKILL to ``node`` of the run: the runner names it, exits 2 and writes the summary with why."""
    os.kill(json.loads((out / "pids.json").read_text())[node], signal.SIGKILL)
    text, _ = runner.communicate(timeout=120)
    assert runner.returncode == 2 and f"node '{node}'" in text, text
    assert json.loads((out / "summary.json").read_text())["ended_by"] == f"node {node} died"


def _turning(url: str) -> bool:
    """Does the panel show a drive above 100 rpm? (Not yet while no feedback has come, nor while
    every rpm is unknown, as in the first answers after the ACS link is up.)"""
    with urllib.request.urlopen(url + "api/state", timeout=10) as r:
        fb = json.loads(r.read()).get("feedback")
    known = [abs(v) for v in fb["rpm"] if v is not None] if fb else []
    return bool(known) and max(known) > 100.0


def test_when_the_runner_is_killed_its_nodes_stop_as_on_a_clean_stop(tmp_path):
    """SIGKILL to the runner itself: the kernel sends each of its nodes SIGTERM (they die with it),
    so none is left driving the stand; the bridge stops as on SIGTERM (its last write zero rpm, if
    the ACS still answers; if not, the ACS's own watchdog zeroes the drives)."""
    out = tmp_path / "run"
    runner = subprocess.Popen([sys.executable, "-m", "dp_nodes.launch.runner", "test21", "--profile", "stand-emulated",
                               "--duration", "400", "--out", str(out), "--no-cpu-latency-request"],
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=runner_env(), cwd=REPO)
    try:
        wait_for_line(out / "logs" / "qualisys.log", "streaming", runner, 120.0)
        pids = json.loads((out / "pids.json").read_text())
        runner.kill()
        runner.wait()
        deadline = time.monotonic() + 60.0
        while alive := [n for n, pid in pids.items() if _running(pid)]:
            assert time.monotonic() < deadline, f"still running after the runner died: {alive}"
            time.sleep(0.1)
    finally:
        stop_runner(runner)
    log = (out / "logs" / "actuator_bridge.log").read_text()
    assert "cpu user" in log  # it ended as on a clean stop (SIGTERM), not killed
    assert "Traceback" not in log, log


def _running(pid: int) -> bool:
    try:
        with open(f"/proc/{pid}/status") as fh:
            return "zombie" not in fh.read()
    except FileNotFoundError:
        return False


def test_a_killed_bridge_leaves_the_drives_to_the_acs_watchdog(tmp_path):
    """SIGKILL to the actuator bridge mid-run: its heartbeat stops, and the emulated ACS's watchdog
    trips (after its second) and runs the drives down -- while the runner keeps the run going for
    the set-points' timeout and a second, then stops it and exits 2 naming the node."""
    out = tmp_path / "run"
    runner = stand_run(out)
    try:
        wait_for_line(out / "logs" / "qualisys.log", "streaming", runner, 120.0)
        killed_ns = time.time_ns()
        _kill_and_see_the_run_end(runner, out, "actuator_bridge")
    finally:
        stop_runner(runner)
    # (a trip at the start, before the bridge's first heartbeat, is the ACS waiting for it)
    trips = [t for t in json.loads((out / "emulated_stand.json").read_text())["acs_watchdog_trips_ns"] if t > killed_ns]
    last_frame = max(m.header.stamp.sec * 1_000_000_000 + m.header.stamp.nanosec
                     for m in bag_messages(out / "bag" / "bag_0.mcap", ["/qualisys/pose"])["/qualisys/pose"])
    assert trips and trips[0] < last_frame  # tripped while the run went on, not at its stop

"""``./dp run SCENARIO --profile stand-emulated``: the stand's nodes (no plant, wall clock) with the
real-stand backends against the QTM and ACS emulators, the vessel behind them. The run records
the stand's bag layout (no /sim/* topics) that compare reads as a stand bag; every TCP socket a
process of the run listens on is on 127.0.0.1; the observer, controller and allocator are the
very processes of a simulation run (same module, same arguments but the profile's)."""

from __future__ import annotations

import json
import subprocess
import sys
import time

import pytest
from conftest import REPO, command_line, listening_on, runner_env, stop_runner
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory

from dp_nodes.bags.measured import read_measured_run

pytestmark = pytest.mark.slow


def test_a_stand_emulated_run_records_the_stand_layout_and_listens_on_loopback_only(tmp_path):
    """... and a 3-s marker loss on the emulated QTM gives the controller's fail-safe, its alarm in
    the bag, and DP again when the markers are back; a drive fault on the emulated ACS (Thr3 at
    8 s) is reported in the feedback, and every allocation from one cycle later on leaves that
    unit out, saying so."""
    out = tmp_path / "run"
    runner = subprocess.Popen([sys.executable, "-m", "dp_nodes.launch.runner", "test21", "--profile", "stand-emulated",
                               "--duration", "10", "--set", "qualisys.outages_s=[[3.0, 6.0]]",
                               "--set", "drive_faults=[{thruster: Thr3, at_s: 8.0}]", "--out", str(out),
                               "--no-cpu-latency-request"],
                              stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, env=runner_env(), cwd=REPO)
    listening: dict[str, list[str]] = {}
    cmdlines: dict[str, list[str]] = {}
    deadline = time.monotonic() + 120.0
    try:
        while runner.poll() is None and time.monotonic() < deadline:
            log = out / "logs" / "qualisys.log"
            if (out / "pids.json").exists() and log.exists() and "streaming" in log.read_text(errors="replace"):
                for name, pid in json.loads((out / "pids.json").read_text()).items():
                    listening[name] = listening_on(pid)
                    cmdlines[name] = command_line(pid)
                break
            time.sleep(0.1)
        text, _ = runner.communicate(timeout=120)
    finally:
        stop_runner(runner)
    assert runner.returncode in (0, 1), text
    assert listening, text
    tcp = [a for addrs in listening.values() for a in addrs]
    assert any(listening.get("stand_emulator", [])), listening  # the QTM and ACS emulators' servers
    assert all(a.startswith("0100007F:") or a.startswith("0000000000000000FFFF00000100007F:") for a in tcp), listening
    for name in ("observer", "controller", "allocator"):  # the simulation's processes, nothing of the stand
        assert f"dp_nodes.nodes.{name}_node" in cmdlines[name] and "--stand" not in cmdlines[name], cmdlines[name]
    assert all("--stand" in cmdlines[n] for n in ("qualisys", "actuator_bridge")) and "plant" not in cmdlines
    summary = json.loads((out / "summary.json").read_text())
    assert summary["profile"] == "stand-emulated"
    with open(out / "bag" / "bag_0.mcap", "rb") as f:
        topics = {ch.topic for _, ch, _ in make_reader(f).iter_messages()}
    assert {"/qualisys/pose", "/acs/feedback", "/acs/setpoints", "/allocation/result"} <= topics
    assert not any(t.startswith("/sim/") for t in topics) and "/clock" not in topics
    run = read_measured_run(out / "bag")
    assert 0.5 < run.pose.valid.mean() < 0.85 and run.pose.t_s[-1] > 8.0  # 3 s of 10 lost
    with open(out / "bag" / "bag_0.mcap", "rb") as f:
        statuses = [m for _, _, _, m in make_reader(f, decoder_factories=[DecoderFactory()])
                    .iter_decoded_messages(topics=["/control/status"])]
    lost = [any(a.startswith("position lost") for a in m.alarms) for m in statuses]
    first = lost.index(True)
    assert any(lost) and not lost[-1] and not any(lost[:first]) and sum(lost) >= 20  # alarm, then DP again
    assert any("thrust ramping to zero" in a for m in statuses for a in m.alarms)
    assert abs(run.feedback.rpm).max() > 0.0  # the drives turned: set-points reached the emulated ACS
    with open(out / "bag" / "bag_0.mcap", "rb") as f:
        decoded = [(ch.topic, m) for _, ch, _, m in make_reader(f, decoder_factories=[DecoderFactory()])
                   .iter_decoded_messages(topics=["/acs/feedback", "/allocation/result"])]
    stamp = lambda m: m.header.stamp.sec + m.header.stamp.nanosec * 1e-9  # noqa: E731
    reported = min(stamp(m) for t, m in decoded if t == "/acs/feedback" and m.thrusters[2].status & 256)
    later = [m for t, m in decoded if t == "/allocation/result" and stamp(m) >= reported + 0.1]
    assert later and all("without Thr3 (drive fault)" in m.method and m.thrusters[2].thrust_n == 0.0 for m in later)
    assert not any("without" in m.method for t, m in decoded if t == "/allocation/result" and stamp(m) < reported)
    with open(out / "bag" / "bag_0.mcap", "rb") as f:  # the stand links' events are in the bag
        events = [s for _, _, _, m in make_reader(f, decoder_factories=[DecoderFactory()])
                  .iter_decoded_messages(topics=["/stand/alarms"]) for s in m.status]
    assert any(s.name == "qualisys" and "streaming" in s.message and s.level == 0 for s in events)  # OK
    assert not any("missing" in n for n in run.notes), run.notes  # every 10th camera frame is the stream's step
    stand = (out / "stand.yaml").read_text()
    assert "host: 127.0.0.1" in stand and "transport: tcp" in stand

"""The node graph through the runner: station keeping, reproducibility, rates, failures."""

from __future__ import annotations

import json
import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
from rosbags.rosbag2 import Reader
from rosbags.typesys import Stores, get_types_from_msg, get_typestore

from dp_nodes.config.graph import load_graph
from dp_nodes.config.scenario import load_scenario
from dp_nodes.loop.inprocess import run_inprocess
from dp_nodes.loop.lockstep import NS

pytestmark = pytest.mark.slow
REPO = Path(__file__).resolve().parents[2]


def _messages(bag):
    out: dict[str, list[tuple[int, bytes]]] = {}
    with open(bag, "rb") as f:
        for _, ch, m in make_reader(f).iter_messages(log_time_order=True):
            out.setdefault(ch.topic, []).append((m.log_time, m.data))
    return out


def _decoded(bag: Path, topics: list[str]) -> dict[str, list]:
    """The messages of ``topics``, decoded, by topic, in log order."""
    with open(bag, "rb") as f:
        r = make_reader(f, decoder_factories=[DecoderFactory()])
        got: dict[str, list] = {}
        for _, ch, _, m in r.iter_decoded_messages(topics=topics):
            got.setdefault(ch.topic, []).append(m)
    return got


def test_test21_current_is_kept_within_dnv_limits_with_pid_and_qp(run_graph):
    """Stand test 21 (current 0.03 m/s, beam) with the simulator's QP allocation: within 0.14 m / 3°."""
    proc, out = run_graph("test21", "--set", "allocation.method=qp")
    assert proc.returncode == 0, proc.stderr
    s = json.loads((out / "summary.json").read_text())
    assert s["kept"] and s["measured"]["samples"] >= 1600
    assert s["measured"]["r_max_m"] <= 0.14 and s["measured"]["dpsi_max_deg"] <= 3.0
    # the loop really worked against the current: the mean thrust balances the ~0.17 N current load
    assert 0.1 < s["t_total_n"] < 2.0
    assert "KEPT" in proc.stdout


def test_two_lockstep_runs_give_identical_bags_and_every_topic_has_its_rate(run_graph, tmp_path):
    """Bit-identical payloads on every topic (the allocation's wall-clock solve time aside), and
    exactly rate × duration + 1 messages per topic, stamped on the rate's grid."""
    runs = []
    for name in ("a", "b"):
        proc, out = run_graph("test29", "--duration", "12", out=tmp_path / name)
        assert proc.returncode in (0, 1), proc.stderr
        runs.append(_messages(out / "bag" / "bag_0.mcap"))
    a, b = runs
    graph = load_graph()
    assert set(a) == set(b) == {t.name for t in graph.topics.values()}
    for spec in graph.topics.values():
        msgs = a[spec.name]
        assert len(msgs) == round(12 * spec.rate_hz) + 1, spec.name
        period = round(NS / spec.rate_hz)
        assert [t for t, _ in msgs] == [k * period for k in range(len(msgs))], spec.name
        if spec.key != "allocation":
            assert msgs == b[spec.name], spec.name
    # AllocationResult carries the wall-clock solve time: compare everything else, decoded
    fields = ("method", "thrusters", "tau_demand", "tau_allocated", "feasible", "balance_error", "total_power_w")

    def decoded(bag):
        with open(bag, "rb") as f:
            r = make_reader(f, decoder_factories=[DecoderFactory()])
            return [tuple(repr(getattr(m, k)) for k in fields)
                    for _, _, _, m in r.iter_decoded_messages(topics=["/allocation/result"])]

    assert decoded(tmp_path / "a" / "bag" / "bag_0.mcap") == decoded(tmp_path / "b" / "bag" / "bag_0.mcap")


def test_the_bag_is_a_ros2_bag_for_an_independent_reader(run_graph):
    """The recorder's MCAP opens with the rosbags reader (no ROS, no mcap library) as a ROS 2 bag,
    both as the single file and as the bag directory: profile ros2, cdr payloads, and ros2msg
    schemas complete enough to decode every message."""
    proc, out = run_graph("test21", "--duration", "3")
    assert proc.returncode in (0, 1), proc.stderr
    bag = out / "bag" / "bag_0.mcap"
    with open(bag, "rb") as f:
        assert make_reader(f).get_header().profile == "ros2"
    store = get_typestore(Stores.ROS2_JAZZY)
    poses = []
    with Reader(bag) as r:
        types = {}
        for c in r.connections:
            assert c.msgdef.format.name == "MSG" and c.ext.serialization_format == "cdr"
            if c.msgtype.startswith("dp_msgs/"):
                types.update(get_types_from_msg(c.msgdef.data, c.msgtype))
        store.register(types)
        count = 0
        for c, t, raw in r.messages():
            m = store.deserialize_cdr(raw, c.msgtype)
            count += 1
            if c.topic == "/qualisys/pose":
                poses.append((t, m.x_m, m.y_m, m.yaw_rad, m.valid))
        assert count == r.message_count == sum(round(3 * s.rate_hz) + 1 for s in load_graph().topics.values())
    with open(bag, "rb") as f:
        ref = [(msg.log_time, d.x_m, d.y_m, d.yaw_rad, d.valid) for _, _, msg, d in
               make_reader(f, decoder_factories=[DecoderFactory()]).iter_decoded_messages(topics=["/qualisys/pose"])]
    # and the bag directory, through the rosbag2 metadata.yaml the recorder writes beside the file
    with Reader(bag.parent) as rd:
        assert rd.message_count == count and {c.topic for c in rd.connections} == {t.name for t in load_graph().topics.values()}
        assert sum(1 for _ in rd.messages()) == count
    assert len(poses) == len(ref) == 31
    assert np.array_equal(np.array(poses, dtype=float), np.array(ref, dtype=float), equal_nan=True)


def test_a_node_killed_mid_run_makes_the_runner_exit_2_naming_it(tmp_path, graph_env):
    out = tmp_path / "run"
    proc = subprocess.Popen([sys.executable, "-m", "dp_nodes.launch.runner", "test25", "--out", str(out)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=graph_env, cwd=REPO)
    try:
        deadline = time.monotonic() + 60
        plant_log = out / "logs" / "plant.log"
        while time.monotonic() < deadline:
            if plant_log.exists() and "starting the clock" in plant_log.read_text():
                break
            assert proc.poll() is None, proc.communicate()
            time.sleep(0.05)
        else:
            pytest.fail("the graph did not start")
        time.sleep(0.5)
        pids = json.loads((out / "pids.json").read_text())
        t_kill = time.monotonic()
        os.kill(pids["observer"], signal.SIGKILL)
        _, err = proc.communicate(timeout=60)
        elapsed = time.monotonic() - t_kill
    finally:
        if proc.poll() is None:
            proc.send_signal(signal.SIGINT)
            proc.wait(timeout=20)
    assert proc.returncode == 2
    # found by the supervision, not by the run's end (test 25 lasts minutes); how soon (target
    # 2 s) is the machine's figure: bench/replay_timing.py
    assert elapsed < 30.0, elapsed
    assert "'observer'" in err and "-9" in err
    # and nothing the runner started is left behind
    for name, pid in pids.items():
        try:
            os.kill(pid, 0)
        except ProcessLookupError:
            continue
        pytest.fail(f"{name} (pid {pid}) still runs")


def test_a_malformed_scenario_fails_before_anything_starts(tmp_path, run_graph):
    bad = tmp_path / "bad.yaml"
    text = (REPO / "dp_nodes" / "dp_nodes" / "config" / "scenarios" / "test21.yaml").read_text()
    bad.write_text(text.replace("position_noise_m: 0.0005", "position_noise_m: -0.5"))
    proc, out = run_graph(str(bad))
    assert proc.returncode == 2
    assert "qualisys.position_noise_m" in proc.stderr and "-0.5" in proc.stderr and str(bad) in proc.stderr
    assert not (out / "logs").exists() and not (out / "pids.json").exists()
    assert len(proc.stderr.strip().splitlines()) == 1


def test_realtime_mode_runs_at_wall_clock_speed(run_graph):
    t0 = time.monotonic()
    proc, out = run_graph("test21", "--realtime", "--duration", "3")
    wall = time.monotonic() - t0
    assert proc.returncode in (0, 1), proc.stderr
    s = json.loads((out / "summary.json").read_text())
    assert s["mode"] == "realtime"
    assert wall > 3.0
    # free-running: the plant published all its steps and the chain answered (how many of the 31
    # ticks it keeps up with is the machine's figure: bench/replay_timing.py)
    assert s["topics"]["/sim/truth"]["messages"] == 61
    assert 1 <= s["topics"]["/acs/setpoints"]["messages"] <= 31
    assert math.isfinite(s["measured"]["r_max_m"]) or s["measured"]["samples"] == 0


def test_the_graph_computes_exactly_what_the_same_loop_computes_in_one_process(run_graph):
    """Seven processes over DDS in lockstep and dp_nodes.loop.inprocess (same cores, no DDS) agree to the
    bit: the graph adds transport, never a different order of evaluation or a lost message.
    (Both with one BLAS thread, see tests/conftest.py.)"""
    assert os.environ.get("OPENBLAS_NUM_THREADS") == "1"
    proc, out = run_graph("test29", "--duration", "8")
    assert proc.returncode in (0, 1), proc.stderr
    got = _decoded(out / "bag" / "bag_0.mcap", ["/qualisys/pose", "/control/force", "/acs/setpoints"])
    rec = run_inprocess(load_scenario("test29", duration_s=8.0)).arrays()
    pose = [[m.x_m, m.y_m, m.yaw_rad] for m in got["/qualisys/pose"]]
    force = [[m.wrench.force.x, m.wrench.force.y, m.wrench.torque.z] for m in got["/control/force"]]
    rpm = [[t.rpm for t in m.thrusters] for m in got["/acs/setpoints"]]
    assert np.array_equal(np.array(pose), rec["pose"], equal_nan=True)
    assert np.array_equal(np.array(force), rec["tau_control"])
    assert np.array_equal(np.array(rpm), rec["rpm_cmd"])


def test_the_mpc_runs_in_the_controller_node_exactly_as_in_one_process(run_graph):
    """controller.method mpc: the controller node's forces and the set-points are, to the bit, the
    in-process loop's (the MPC is in ControllerRunner, which both use)."""
    # a drive fault at 3 s: the allocator drops Thr1 and the MPC's force box loses it, in both
    over = ["controller.method=mpc", "allocation.method=qp", "drive_faults=[{thruster: Thr1, at_s: 3.0}]"]
    proc, out = run_graph("test29", "--duration", "6", *(a for o in over for a in ("--set", o)))
    assert proc.returncode in (0, 1), proc.stderr
    got = _decoded(out / "bag" / "bag_0.mcap", ["/control/force", "/acs/setpoints"])
    rec = run_inprocess(load_scenario("test29", duration_s=6.0, overrides=over)).arrays()
    force = np.array([[m.wrench.force.x, m.wrench.force.y, m.wrench.torque.z] for m in got["/control/force"]])
    assert np.array_equal(force, rec["tau_control"]) and np.abs(force).max() > 1e-4  # early in the build-up: small
    assert np.array_equal(np.array([[t.rpm for t in m.thrusters] for m in got["/acs/setpoints"]]), rec["rpm_cmd"])


#: One short run with every kind of excitation: an azimuth step at 3 s, manual thrust 5-7 s, a reference step at 8 s.
EXCITE = ["excitation.azimuth_schedule=[{t_s: 3, angles_deg: {Thr1: 315, Thr2: 225}}]",
          "excitation.manual_thrust=[{t_s: 5, duration_s: 2, thrust_n: {Thr1: 0.2, Thr3: 0.3}, azimuth_deg: {Thr1: 60}}]",
          "excitation.reference_steps=[{t_s: 8, x_m: 0.05, heading_deg: 92}]"]


def test_an_excitation_schedule_runs_in_the_graph_exactly_as_in_one_process(run_graph):
    """The controller, allocator and bridge nodes follow the scenario's schedule on the sim clock,
    to the bit as the in-process loop does; the status says manual while DP is off."""
    args = [a for s in EXCITE for a in ("--set", s)]
    proc, out = run_graph("excite_sweep", "--duration", "10", *args)
    assert proc.returncode in (0, 1), proc.stderr
    got = _decoded(out / "bag" / "bag_0.mcap", ["/control/force", "/acs/setpoints", "/control/status"])
    rec = run_inprocess(load_scenario("excite_sweep", duration_s=10.0, overrides=EXCITE)).arrays()
    force = [[m.wrench.force.x, m.wrench.force.y, m.wrench.torque.z] for m in got["/control/force"]]
    rpm = [[t.rpm for t in m.thrusters] for m in got["/acs/setpoints"]]
    az = [[t.azimuth_rad for t in m.thrusters] for m in got["/acs/setpoints"]]
    assert np.array_equal(np.array(force), rec["tau_control"])
    assert np.array_equal(np.array(rpm), rec["rpm_cmd"])
    assert np.array_equal(np.array(az), rec["azimuth_cmd"])
    t = rec["t"]
    manual = (t >= 5.0 - 1e-9) & (t < 7.0 - 1e-9)
    modes = np.array([m.mode for m in got["/control/status"]])
    consts = dict(line.split("#")[0].split()[1].split("=") for line in
                  (REPO / "dp_msgs" / "msg" / "DpStatus.msg").read_text().splitlines() if line.startswith("uint8 MODE_"))
    assert np.all(modes[manual] == int(consts["MODE_MANUAL"])) and np.all(modes[~manual] == int(consts["MODE_DP"]))
    assert np.allclose(np.array(az)[manual][:, 0], math.radians(60.0))        # the manual direction
    assert np.allclose(np.array(az)[(t > 3.05) & (t < 5.0)][:, 1] % (2 * math.pi), math.radians(225.0))
    ref = np.array([m.eta_reference for m in got["/control/status"]])
    assert np.allclose(ref[t >= 8.0 - 1e-9], [0.05, 0.0, math.radians(92.0)])
    assert np.allclose(ref[t < 8.0 - 1e-9], [0.0, 0.0, math.radians(90.0)])


def test_the_azimuth_sweep_through_the_runner_reveals_app_b_skeg_loss(run_graph, tmp_path):
    """Issue 13 item 5 end to end: the node graph runs excite_sweep (the fixed pair turned through
    App. B's skeg sector, in test 21's current) on a truth whose starboard azimuth loses 40 % around
    225°; diagnose, given the recorded run and the baseline, names that loss on Thr2 first, with
    its depth within 20 % and its centre within one grid step, beyond the null calibration."""
    from dp_nodes.validation.runs import load_case
    from sim_plant.config import load_plant_model
    from sim_plant.validation.diagnose import diagnose
    from tests.msv_model import MSV_CFD_PATH

    truth = tmp_path / "truth.yaml"
    truth.write_text(f"base: {MSV_CFD_PATH}\neffects:\n"
                     "  - {name: hull_interaction, thruster: Thr2, loss: 0.4, centre_deg: 225, width_deg: 25}\n")
    proc, out = run_graph("excite_sweep", "--set", f"vessel={truth}")
    assert proc.returncode == 0, proc.stderr
    case = load_case(out, model=MSV_CFD_PATH)
    result = diagnose(load_plant_model(MSV_CFD_PATH), [(case.run, case.environment, case.env_offset_s)])
    best = result["findings"][0]
    assert (best["effect"], best["thruster"]) == ("hull_interaction", "Thr2"), result["ranking"][:3]
    assert best["parameters"]["loss"] == pytest.approx(0.4, rel=0.2)
    assert best["parameters"]["centre_deg"] == pytest.approx(225.0, abs=15.0)
    assert best["score"] > result["threshold_delta_bic"]


def test_a_marker_loss_gives_the_same_fail_safe_in_the_graph_as_in_one_process(run_graph):
    """Three seconds without usable frames (qualisys.outages_s): the controller node holds the last
    force and ramps it down exactly as the in-process loop does, and its status carries the alarm
    for just the ticks the position was lost, recorded in the bag."""
    over = ["qualisys.outages_s=[[4.0, 7.0]]"]
    proc, out = run_graph("test21", "--duration", "9", "--set", over[0])
    assert proc.returncode in (0, 1), proc.stderr
    got = _decoded(out / "bag" / "bag_0.mcap", ["/control/force", "/control/status"])
    rec = run_inprocess(load_scenario("test21", duration_s=9.0, overrides=over)).arrays()
    force = [[m.wrench.force.x, m.wrench.force.y, m.wrench.torque.z] for m in got["/control/force"]]
    assert np.array_equal(np.array(force), rec["tau_control"])
    t = rec["t"]
    alarmed = np.array([any(a.startswith("position lost") for a in m.alarms) for m in got["/control/status"]])
    assert np.array_equal(alarmed, (t > 4.45) & (t < 7.0 - 1e-9))  # last frame 3.9 s: lost from 4.5 s to the first new one


def test_a_drive_fault_is_dropped_by_the_allocator_one_tick_later_in_the_graph_as_in_one_process(run_graph):
    """Thr1's drive faults at 5 s (scenario drive_faults): the bridge's feedback says FAULT_DRIVE
    from that tick, the allocator gives Thr1 nothing from the next one on, the other units taking
    the demand (the QP), the method saying why -- to the bit as in the in-process loop."""
    over = ["drive_faults=[{thruster: Thr1, at_s: 5.0}]", "allocation.method=qp"]
    proc, out = run_graph("test21", "--duration", "8", *(a for o in over for a in ("--set", o)))
    assert proc.returncode in (0, 1), proc.stderr
    got = _decoded(out / "bag" / "bag_0.mcap", ["/allocation/result", "/acs/feedback"])
    rec = run_inprocess(load_scenario("test21", duration_s=8.0, overrides=over)).arrays()
    t = rec["t"]
    faulted = np.array([bool(m.thrusters[0].status & 256) for m in got["/acs/feedback"]])
    assert np.array_equal(faulted, t > 5.0 - 1e-9)
    without = np.array(["without Thr1 (drive fault)" in m.method for m in got["/allocation/result"]])
    assert np.array_equal(without, t > 5.05)  # the tick after the fault's report
    thrust = np.hypot(np.array([[a.tx_n for a in m.thrusters] for m in got["/allocation/result"]]),
                      np.array([[a.ty_n for a in m.thrusters] for m in got["/allocation/result"]]))
    assert np.array_equal(thrust, rec["thrust_n"])
    assert np.all(thrust[without, 0] == 0.0) and thrust[t < 5.0 - 1e-9, 0].max() > 0.0

"""Replay, use (a): the control computer on recorded data. The recorded motion capture, clock and
actuator state of a run go back into observer -> controller -> allocator -> bridge in lockstep;
with the recorded scenario the chain answers exactly what it answered in the run. (The run is
made here, not taken from bags/, so that bit-identity does not depend on the machine that made
the reference bags.)"""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory

from dp_nodes.loop.lockstep import NS

REPO_BAG = Path(__file__).resolve().parents[2] / "bags" / "test29" / "bag" / "bag_0.mcap"

pytestmark = pytest.mark.slow
CHAIN = ["/observer/state", "/control/force", "/control/status", "/acs/setpoints", "/acs/feedback"]


def _raw(bag, topics, end_ns):
    out: dict[str, list[tuple[int, bytes]]] = {}
    with open(bag, "rb") as f:
        for _, ch, m in make_reader(f).iter_messages(topics=topics, log_time_order=True, ending_at=end_ns):
            out.setdefault(ch.topic, []).append((m.log_time, m.data))
    return out


def _allocations(bag, end_ns):
    fields = ("method", "thrusters", "tau_demand", "tau_allocated", "feasible", "balance_error", "total_power_w")
    with open(bag, "rb") as f:
        r = make_reader(f, decoder_factories=[DecoderFactory()])
        return [(msg.log_time, *(repr(getattr(m, k)) for k in fields)) for _, _, msg, m in
                r.iter_decoded_messages(topics=["/allocation/result"], log_time_order=True, ending_at=end_ns)]


def test_replaying_the_motion_capture_reproduces_the_recorded_controller_outputs_exactly(tmp_path, run_graph):
    proc, recorded = run_graph("test29", "--duration", "10", out=tmp_path / "recorded")
    assert proc.returncode in (0, 1), proc.stderr
    bag = recorded / "bag" / "bag_0.mcap"
    proc, out = run_graph(None, "--replay", str(recorded), "--duration", "10", out=tmp_path / "replayed")
    assert proc.returncode in (0, 1), proc.stderr
    new = out / "bag" / "bag_0.mcap"
    end = 10 * NS
    replayed = ["/qualisys/pose", "/clock", "/sim/actuators"]
    before, after = _raw(bag, CHAIN + replayed, end), _raw(new, CHAIN + replayed, end)
    for topic in replayed:  # the input went in as recorded: every message, in order, once
        assert after[topic] == before[topic], topic
    for topic in CHAIN:
        assert len(after[topic]) == 101, topic
        assert after[topic] == before[topic], topic
    # the allocation's wall-clock solve time aside, it is the same too
    assert _allocations(new, end) == _allocations(bag, end)
    # nothing of the plant was run or recorded
    with open(new, "rb") as f:
        topics = {c.topic for c in make_reader(f).get_summary().channels.values()}
    assert "/sim/truth" not in topics and (out / "logs" / "replay.log").exists()


def test_replay_at_a_rate_runs_the_chain_in_real_time(tmp_path, run_graph):
    proc, out = run_graph(None, "--replay", str(REPO_BAG), "--rate", "2", "--duration", "8", out=tmp_path / "rt")
    assert proc.returncode in (0, 1), proc.stderr
    new = out / "bag" / "bag_0.mcap"
    after = _raw(new, CHAIN + ["/qualisys/pose"], 8 * NS)
    assert after["/qualisys/pose"] == _raw(REPO_BAG, ["/qualisys/pose"], 8 * NS)["/qualisys/pose"]
    # in real time the chain answers the measurements as they come (no lockstep holds it to the
    # clock): every answer is stamped with a measurement's tick, each once, in order. How many it
    # keeps up with (target 95 %) and the playback lateness (p99 < 5 ms) are the machine's figures:
    # bench/replay_timing.py
    poses = {t for t, _ in after["/qualisys/pose"]}
    for topic in CHAIN:
        stamps = [t for t, _ in after[topic]]
        assert stamps and stamps == sorted(set(stamps)), topic
        assert set(stamps) <= poses | {0}, topic
    timing = json.loads((out / "playback_timing.json").read_text())
    assert timing["rate"] == 2.0 and timing["messages"] > 0

"""Replay timing: plain playback (``--topics``) at x1 and x2 republishes each message at its
recorded time divided by the rate. Measured by an independent subscriber process: nothing may be
lost, reordered or duplicated, and the span is played at the rate asked for: the slope of arrival
against recorded time, which a late first message does not move (a busy machine delayed one by
0.3 s and failed the former whole-span bound). The latency target itself (p99 lateness < 5 ms) and
the drift are figures of the machine, measured by ``bench/replay_timing.py``, not asserted here."""

from __future__ import annotations

import json
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from conftest import wait_for_line
from mcap.reader import make_reader

from dp_nodes.nodes.replay_node import PLAYBACK_WAIT_S

pytestmark = pytest.mark.slow
REPO = Path(__file__).resolve().parents[2]
BAG = REPO / "bags" / "test21" / "bag" / "bag_0.mcap"
TOPICS = {"/qualisys/pose": "dp_msgs/msg/MocapPose", "/sim/truth": "dp_msgs/msg/PlantTruth",
          "/clock": "rosgraph_msgs/msg/Clock"}
SECONDS = 8.0
#: Largest relative error of the playback rate (least-squares slope of arrival against recorded
#: time / rate): far below what a wrong rate gives (x2 played at x1 is 100 % off)
RATE_TOL = 0.1


def _recorded(end_ns: int) -> dict[str, list[int]]:
    out: dict[str, list[int]] = {t: [] for t in TOPICS}
    with open(BAG, "rb") as f:
        for _, ch, m in make_reader(f).iter_messages(topics=list(TOPICS), log_time_order=True, ending_at=end_ns):
            out[ch.topic].append(m.log_time)
    return out


def _play(tmp_path: Path, env: dict[str, str], rate: float) -> tuple[list[tuple[str, float, int]], dict]:
    got = tmp_path / f"got_{rate:g}.json"
    listener = subprocess.Popen([sys.executable, str(Path(__file__).with_name("stamp_listener.py")), "--out", str(got),
                                 *(f"{k}={v}" for k, v in TOPICS.items())],
                                stdout=subprocess.PIPE, text=True, env=env, cwd=REPO)
    try:
        assert listener.stdout is not None and listener.stdout.readline().strip() == "ready"
        out = tmp_path / f"play_{rate:g}"
        proc = subprocess.run([sys.executable, "-m", "dp_nodes.launch.runner", "--replay", str(BAG), "--topics", "/qualisys/pose",
                               "/sim/truth", "--rate", repr(rate), "--duration", repr(SECONDS), "--out", str(out)],
                              capture_output=True, text=True, env=env, timeout=120, cwd=REPO)
        assert proc.returncode == 0, proc.stderr
        assert listener.wait(timeout=30) == 0
    finally:
        if listener.poll() is None:
            listener.kill()
    return json.loads(got.read_text()), json.loads((out / "playback_timing.json").read_text())


@pytest.mark.parametrize("rate", [1.0, 2.0])
def test_playback_plays_every_message_in_order_once_at_the_rate(tmp_path, graph_env, rate):
    got, own = _play(tmp_path, graph_env, rate)
    expected = _recorded(round(SECONDS * 1e9))
    for topic, stamps in expected.items():
        assert [s for t, _, s in got if t == topic] == stamps, topic  # all of them, in order, once
    arrival = np.array([a for _, a, _ in got])
    ideal = np.array([s for _, _, s in got]) / 1e9 / rate
    # played at the rate asked for (the slope, robust to a late start), and the replayer's own account agrees
    slope = float(np.polyfit(ideal, arrival, 1)[0])
    assert abs(slope - 1.0) < RATE_TOL, slope
    assert own["messages"] == len(got) and np.isfinite(own["lateness_p99_s"]) and own["lateness_p99_s"] >= 0.0


def test_looped_playback_starts_again_until_ctrl_c(tmp_path, graph_env):
    out = tmp_path / "loop"
    proc = subprocess.Popen([sys.executable, "-m", "dp_nodes.launch.runner", "--replay", str(BAG), "--topics", "/qualisys/pose",
                             "--rate", "10", "--duration", "2", "--loop", "--out", str(out)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=graph_env, cwd=REPO)
    try:
        # the start depends on the machine (no reader: PLAYBACK_WAIT_S, and the start-up): wait for
        # the replayer to say it started, then 3 s, 15 passes of 2 s at x10 (0.2 s each)
        wait_for_line(out / "logs" / "replay.log", "playback started", proc, PLAYBACK_WAIT_S + 120.0)
        time.sleep(3.0)
    finally:
        proc.send_signal(signal.SIGINT)
        _, err = proc.communicate(timeout=30)
    assert proc.returncode == 0, err
    timing = json.loads((out / "playback_timing.json").read_text())
    first = _recorded(2 * 10**9)
    per_pass = len(first["/qualisys/pose"]) + len(first["/clock"])  # what is played of the first 2 s
    assert timing["loops"] >= 3 and timing["messages"] >= timing["loops"] * per_pass
    assert np.isfinite(timing["lateness_p99_s"])

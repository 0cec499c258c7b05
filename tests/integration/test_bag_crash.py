"""A recorder killed outright (SIGKILL) leaves a bag readable up to its last closed chunk, and
``./dp bag repair`` gives it its summary back without losing a message of those chunks."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from mcap.reader import make_reader

from dp_nodes.bags.files import has_summary, repair
from dp_nodes.config.graph import load_graph
from dp_nodes.loop.lockstep import NS

pytestmark = pytest.mark.slow
REPO = Path(__file__).resolve().parents[2]


def test_sigkill_of_the_recorder_leaves_a_repairable_bag_with_every_message_up_to_the_last_chunk(tmp_path, graph_env):
    out = tmp_path / "run"
    proc = subprocess.Popen([sys.executable, "-m", "dp_nodes.launch.runner", "test21", "--out", str(out)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=graph_env, cwd=REPO)
    try:
        plant_log = out / "logs" / "plant.log"
        deadline = time.monotonic() + 60
        while not (plant_log.exists() and "starting the clock" in plant_log.read_text()):
            assert time.monotonic() < deadline and proc.poll() is None, "the graph did not start"
            time.sleep(0.05)
        time.sleep(3.0)  # well over 2 s of sim time at >= 1x: chunks have been closed
        os.kill(json.loads((out / "pids.json").read_text())["recorder"], signal.SIGKILL)
        _, err = proc.communicate(timeout=15)
    finally:
        if proc.poll() is None:
            proc.send_signal(signal.SIGINT)
            proc.wait(timeout=20)
    assert proc.returncode == 2 and "'recorder'" in err
    bag = out / "bag" / "bag_0.mcap"
    assert not has_summary(bag)
    kept, damaged = repair(bag)
    assert damaged and kept > 0 and (out / "bag" / "bag_0.mcap.damaged").exists()
    with open(bag, "rb") as f:
        reader = make_reader(f)
        assert reader.get_header().profile == "ros2"
        stamps: dict[str, list[int]] = {}
        for _, ch, m in reader.iter_messages(log_time_order=True):
            stamps.setdefault(ch.topic, []).append(m.log_time)
    # every topic holds its messages on its rate's grid from t = 0 with no hole, up to at least the
    # first closed chunk (2 s of sim time)
    for spec in load_graph().topics.values():
        got = stamps[spec.name]
        period = round(NS / spec.rate_hz)
        assert got == [k * period for k in range(len(got))], spec.name
        assert got[-1] >= 2 * NS - period, spec.name
    assert sum(map(len, stamps.values())) == kept
    # a complete bag is left alone
    assert repair(bag) == (-1, False)

"""The reference runs in bags/: readable as bags, their summaries reproduced from the bag, and the
models still computing what they recorded (a regression check on the whole closed loop)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
from rosbags.rosbag2 import Reader

from dp_nodes.config.graph import load_graph
from dp_nodes.config.scenario import load_scenario
from dp_nodes.loop.inprocess import run_inprocess
from dp_nodes.loop.lockstep import NS
from dp_nodes.loop.summary import summarise

BAGS = Path(__file__).resolve().parents[2] / "bags"
RUNS = ("test21", "test29", "test30")


@pytest.mark.parametrize("name", RUNS)
def test_reference_bag_is_complete_and_its_summary_follows_from_it(name):
    run = BAGS / name
    bag = run / "bag" / "bag_0.mcap"
    assert bag.stat().st_size <= 5 * 2**20
    stored = json.loads((run / "summary.json").read_text())
    sc = load_scenario(name)
    graph = load_graph()
    again = summarise(bag, sc, graph)
    assert again["measured"] == stored["measured"] and again["kept"] == stored["kept"]
    for spec in graph.topics.values():
        assert again["topics"][spec.name]["messages"] == round(sc.duration_s * spec.rate_hz) + 1, spec.name
    with Reader(run / "bag") as r:  # the directory is a rosbag2 bag
        assert r.message_count == sum(t["messages"] for t in again["topics"].values())


def test_reference_footprints_are_the_ones_described():
    """Test 21 keeps well inside the DNV circle; test 29 leaves it (the stand failed it too)."""
    s21 = json.loads((BAGS / "test21" / "summary.json").read_text())["measured"]
    s29 = json.loads((BAGS / "test29" / "summary.json").read_text())["measured"]
    assert s21["r_max_m"] < 0.14 / 10 and s21["dpsi_max_deg"] < 3.0
    assert s29["r_max_m"] > 0.14 and not s29["position_kept"]


def test_the_models_still_compute_the_recorded_run():
    """The first 10 s of test 29 again, in one process: the measured poses and the control force
    equal the recorded ones (to round-off across machines, 1e-9). A model change fails this on
    purpose: regenerate bags/ (bags/README.md) when the change is meant."""
    rec = run_inprocess(load_scenario("test29", duration_s=10.0)).arrays()
    pose, force = [], []
    with open(BAGS / "test29" / "bag" / "bag_0.mcap", "rb") as f:
        r = make_reader(f, decoder_factories=[DecoderFactory()])
        for _, ch, _, m in r.iter_decoded_messages(topics=["/qualisys/pose", "/control/force"],
                                                     ending_at=10 * NS):
            if ch.topic == "/qualisys/pose":
                pose.append([m.x_m, m.y_m, m.yaw_rad])
            else:
                force.append([m.wrench.force.x, m.wrench.force.y, m.wrench.torque.z])
    assert len(pose) == len(force) == 101
    assert np.allclose(np.array(pose), rec["pose"], rtol=0.0, atol=1e-9, equal_nan=True)
    assert np.allclose(np.array(force), rec["tau_control"], rtol=1e-9, atol=1e-12)

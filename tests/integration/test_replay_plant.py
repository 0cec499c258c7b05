"""Replay, use (b): a recorded run against the simulator. The plant takes the run's recorded
actuator feedback as its drives' state; the new bag holds its predicted motion next to the
measured one. On a simulated run with the same model the prediction must be the recorded truth
(to the interpolation of 10 Hz feedback across the plant's steps); a model that differs from the
one that made the run (here: the towing speed that makes the current) must show as error."""

from __future__ import annotations

import json

import numpy as np
import pytest
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory

from dp_nodes.loop.lockstep import NS

pytestmark = pytest.mark.slow
SECONDS = 20


def _raw(bag, topic):
    with open(bag, "rb") as f:
        return [(m.log_time, m.data) for _, _, m in make_reader(f).iter_messages(topics=[topic], log_time_order=True,
                                                                                ending_at=SECONDS * NS)]


def _truth(bag):
    with open(bag, "rb") as f:
        r = make_reader(f, decoder_factories=[DecoderFactory()])
        return {msg.log_time: np.array(m.eta) for _, _, msg, m in r.iter_decoded_messages(topics=["/sim/truth"])}


def test_replay_against_the_plant_predicts_the_recorded_motion(tmp_path, run_graph):
    proc, rec = run_graph("test21", "--duration", str(SECONDS), out=tmp_path / "recorded")
    assert proc.returncode in (0, 1), proc.stderr
    proc, out = run_graph(None, "--replay", str(rec), "--use", "plant", out=tmp_path / "predicted")
    assert proc.returncode == 0, proc.stderr
    old, new = rec / "bag" / "bag_0.mcap", out / "bag" / "bag_0.mcap"
    # the measurement and the feedback went in as recorded, and are filed beside the prediction
    for topic in ("/qualisys/pose", "/acs/feedback"):
        assert _raw(new, topic) == _raw(old, topic), topic
    predicted, truth = _truth(new), _truth(old)
    assert sorted(predicted) == sorted(truth) and len(predicted) == 20 * SECONDS + 1
    err = np.array([predicted[t] - truth[t] for t in truth])
    assert np.max(np.abs(err[:, :2])) < 1e-4 and np.degrees(np.max(np.abs(err[:, 2]))) < 0.01
    # the vessel did move: the check is not on a vessel standing still
    assert np.ptp([v[0] for v in truth.values()]) > 10 * np.max(np.abs(err[:, 0]))
    with open(new, "rb") as f:
        topics = {c.topic for c in make_reader(f).get_summary().channels.values()}
    assert not topics & {"/observer/state", "/control/force", "/acs/setpoints"}  # no controller ran
    comparison = json.loads((out / "prediction.json").read_text())
    assert comparison["samples"] >= 0.98 * 10 * SECONDS
    # against the measurement: the motion capture's noise (0.5 mm, 0.05 deg) and little else
    assert comparison["rms_x_m"] < 0.001 and comparison["rms_y_m"] < 0.001 and comparison["rms_heading_deg"] < 0.1

    # a model that is not the one that made the run: 50 % more towing speed, i.e. more current
    proc, off = run_graph(None, "--replay", str(rec), "--use", "plant", "--set", "environment.carriage_speed_m_s=0.045",
                          out=tmp_path / "wrong_model")
    assert proc.returncode == 0, proc.stderr
    wrong = json.loads((off / "prediction.json").read_text())
    assert wrong["rms_x_m"] > 10 * comparison["rms_x_m"] and wrong["max_x_m"] > 0.02


def test_replay_against_the_plant_refuses_real_time(run_graph, tmp_path):
    proc, _ = run_graph(None, "--replay", str(tmp_path), "--use", "plant", "--rate", "1")
    assert proc.returncode == 2 and "lockstep only" in proc.stderr

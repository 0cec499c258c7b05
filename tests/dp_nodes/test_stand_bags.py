"""Stand bags in: a run laid out as the real stand records it (rosbag2 directory ``NAME/NAME_0.mcap``
… beside metadata.yaml, wall-clock stamps with jitter, split files, no simulator topics, no
metadata of ours) reads into the same measured run, and everything that can be wrong with one is
refused in one line naming the bag and what is missing — and the bag is never changed."""

from __future__ import annotations

import hashlib
import json
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest
from mcap.reader import make_reader

from dp_nodes.bags.measured import bag_location, read_measured_run
from dp_nodes.bags.read import BagError
from dp_nodes.bags.stand import write_stand_bag
from dp_nodes.validation.runs import load_case, recorded_scenario
from sim_plant.config import load_plant_model
from sim_plant.environment import EnvironmentSpec
from sim_plant.validation.compare import CompareSettings, compare_run
from sim_plant.validation.synthetic import SamplingSpec, prbs_setpoints, simulate_run
from tests.msv_model import MSV_CFD_PATH

REPO = Path(__file__).resolve().parents[2]
TEST21 = REPO / "bags" / "test21"
EPOCH = 1_765_432_100.123456789


@pytest.fixture(scope="module")
def model():
    return load_plant_model(MSV_CFD_PATH)


@pytest.fixture(scope="module")
def run(model):
    sp = prbs_setpoints(model, 40.0, seed=11, azimuth_deg={"Thr1": 300.0, "Thr2": 60.0})
    out = simulate_run(model, EnvironmentSpec(), sp, name="sim", seed=12, sampling=SamplingSpec(invalid_probability=0.03))
    assert (~out.pose.valid).sum() >= 3
    return out


def _digest(folder: Path) -> dict[str, str]:
    return {p.name: hashlib.sha256(p.read_bytes()).hexdigest() for p in sorted(folder.rglob("*")) if p.is_file()}


def test_a_split_stand_bag_reads_back_to_the_run_it_was_written_from(tmp_path, run):
    bag = write_stand_bag(run, tmp_path / "stand_run_3", epoch_s=EPOCH, split_s=15.0)
    assert sorted(p.name for p in bag.iterdir()) == ["metadata.yaml", "stand_run_3_0.mcap", "stand_run_3_1.mcap",
                                                     "stand_run_3_2.mcap"]
    before = _digest(bag)
    back = read_measured_run(bag)
    assert _digest(bag) == before  # read-only
    assert back.name == "stand_run_3" and back.thruster_names == run.thruster_names
    t0 = min(run.pose.t_s[0], run.feedback.t_s[0])
    assert back.t0_epoch_s == pytest.approx(EPOCH + t0, abs=1e-6)
    np.testing.assert_allclose(back.pose.t_s, run.pose.t_s - t0, rtol=0, atol=1e-9)
    np.testing.assert_array_equal(back.pose.valid, run.pose.valid)
    np.testing.assert_array_equal(back.pose.eta_tank, run.pose.eta_tank)  # NaN rows where invalid
    np.testing.assert_array_equal(back.feedback.rpm, run.feedback.rpm)
    np.testing.assert_array_equal(back.setpoints.azimuth_rad, run.setpoints.azimuth_rad)
    assert f"pose: {(~run.pose.valid).sum()} of {run.pose.count} frames invalid" in back.notes
    # one file of it is a bag too (its own 15 s)
    part = read_measured_run(bag / "stand_run_3_1.mcap")
    assert 14.0 < part.duration_s <= 15.0


def test_a_sqlite3_stand_bag_reads_as_its_mcap_twin(tmp_path, run):
    """rosbag2's other storage: the same messages rewritten by rosbags into a .db3 directory (as
    `ros2 bag record -s sqlite3` would store them) read back to the same run, and so does the
    .db3 file alone."""
    from rosbags.highlevel import AnyReader
    from rosbags.rosbag2 import StoragePlugin, Writer

    mcap_bag = write_stand_bag(run, tmp_path / "mcap_run", epoch_s=EPOCH)
    db3_bag = tmp_path / "db3_run"
    with AnyReader([mcap_bag]) as reader, Writer(db3_bag, version=8, storage_plugin=StoragePlugin.SQLITE3) as writer:
        out = {c.id: writer.add_connection(c.topic, c.msgtype, typestore=reader.typestore)
               for c in reader.connections}
        for c, t, data in reader.messages():
            writer.write(out[c.id], t, data)
    assert [p.suffix for p in db3_bag.iterdir() if p.name != "metadata.yaml"] == [".db3"]
    a = read_measured_run(mcap_bag)
    for b in (read_measured_run(db3_bag), read_measured_run(next(db3_bag.glob("*.db3")))):
        np.testing.assert_array_equal(b.pose.t_s, a.pose.t_s)
        np.testing.assert_array_equal(b.pose.eta_tank, a.pose.eta_tank)
        np.testing.assert_array_equal(b.feedback.rpm, a.feedback.rpm)
        np.testing.assert_array_equal(b.feedback.azimuth_rad, a.feedback.azimuth_rad)
        assert b.setpoints is not None and a.setpoints is not None
        np.testing.assert_array_equal(b.setpoints.rpm, a.setpoints.rpm)
        assert b.t0_epoch_s == a.t0_epoch_s and b.thruster_names == a.thruster_names


def test_a_project_bag_and_its_stand_copy_compare_the_same(tmp_path):
    """test21 recorded by this project and the same messages in the stand's layout at a wall-clock
    epoch: the same measured run (times from the first stamp), and with the scenario's model and
    environment given on the command line, the same comparison to the bit."""
    ours = read_measured_run(TEST21)
    stand = read_measured_run(write_stand_bag(ours, tmp_path / "t21", epoch_s=EPOCH))
    assert recorded_scenario(TEST21) is not None and recorded_scenario(tmp_path / "t21") is None
    np.testing.assert_array_equal(stand.pose.t_s, ours.pose.t_s - ours.pose.t_s[0])
    case = load_case(TEST21)
    assert case.env_offset_s == ours.t0_epoch_s == 0.0
    settings = CompareSettings(horizons_s=(1.0, 5.0))
    a = compare_run(case.model, case.environment, ours, settings).summary()
    b = compare_run(case.model, case.environment, stand, settings).summary()
    assert a["k_step"] == b["k_step"] and a["force_residual"] == b["force_residual"]


def test_stand_bags_without_a_model_or_with_missing_topics_are_refused_in_one_line(tmp_path, run):
    bag = write_stand_bag(run, tmp_path / "s", epoch_s=EPOCH)
    with pytest.raises(BagError, match=r"stand bag names no model: give --model VESSEL.yaml"):
        load_case(bag)
    # the same bag with its pose only (the feedback's channel and messages left out)
    only_pose = tmp_path / "only_pose"
    only_pose.mkdir()
    src = bag / "s_0.mcap"
    from mcap.writer import Writer

    with open(src, "rb") as f, open(only_pose / "p.mcap", "wb") as out:
        reader = make_reader(f)
        summary = reader.get_summary()
        w = Writer(out)
        w.start(profile="ros2")
        ids = {}
        for cid, ch in summary.channels.items():
            if ch.topic == "/qualisys/pose":
                sc = summary.schemas[ch.schema_id]
                ids[cid] = w.register_channel(ch.topic, ch.message_encoding, w.register_schema(sc.name, sc.encoding,
                                                                                               sc.data), ch.metadata)
        for _, ch, m in reader.iter_messages():
            if ch.id in ids:
                w.add_message(ids[ch.id], log_time=m.log_time, data=m.data, publish_time=m.publish_time)
        w.finish()
    with pytest.raises(BagError, match=r"p\.mcap: no messages on /acs/feedback"):
        read_measured_run(only_pose / "p.mcap")


def test_a_truncated_stand_bag_names_the_repair_command_and_stays_as_it_was(tmp_path, run):
    bag = write_stand_bag(run, tmp_path / "cut", epoch_s=EPOCH)
    f = bag / "cut_0.mcap"
    f.write_bytes(f.read_bytes()[: f.stat().st_size // 2])
    before = _digest(bag)
    with pytest.raises(BagError) as err:
        read_measured_run(bag)
    assert "./dp bag repair" in str(err.value) and "\n" not in str(err.value)
    assert _digest(bag) == before


def test_where_a_bag_is_found(tmp_path, run):
    one = write_stand_bag(run, tmp_path / "a" / "x", epoch_s=EPOCH)
    assert bag_location(one) == one
    assert bag_location(TEST21) == TEST21 / "bag"
    loose = tmp_path / "loose"
    loose.mkdir()
    shutil.copy(one / "x_0.mcap", loose / "run.mcap")
    assert bag_location(loose) == loose / "run.mcap"
    shutil.copy(one / "x_0.mcap", loose / "run2.mcap")
    with pytest.raises(BagError, match="2 bag files and no metadata.yaml"):
        bag_location(loose)
    with pytest.raises(BagError, match="no such bag"):
        bag_location(tmp_path / "nothing")


def test_out_of_order_and_repeated_stamps_are_sorted_and_dropped():
    """A live system can deliver a frame late or twice: sorted by stamp, each stamp once (the first
    copy kept), and both said in the notes."""
    from dp_nodes.bags.measured import _ordered

    notes: list[str] = []
    got = _ordered([(100, "a"), (300, "c"), (200, "b"), (300, "c2"), (400, "d")], "pose", notes)
    assert got == [(100, "a"), (200, "b"), (300, "c"), (400, "d")]
    assert notes == ["pose: stamps out of order, sorted", "pose: 1 samples with a repeated stamp dropped"]
    notes.clear()
    assert _ordered([(1, "a"), (2, "b")], "feedback", notes) == [(1, "a"), (2, "b")] and notes == []


def test_the_compare_command_on_a_stand_bag(tmp_path, run):
    bag = write_stand_bag(run, tmp_path / "cli_run", epoch_s=EPOCH)
    env = {"PATH": "/usr/bin:/bin"}
    cmd = [str(REPO / "dp"), "compare", str(bag)]
    proc = subprocess.run(cmd, capture_output=True, text=True, cwd=tmp_path, env=env, timeout=300)
    assert proc.returncode == 2 and proc.stderr.strip().count("\n") == 0
    assert "give --model VESSEL.yaml" in proc.stderr
    out_json = tmp_path / "cmp.json"
    proc = subprocess.run(cmd + ["--model", str(MSV_CFD_PATH), "--horizons", "1", "5", "--json", str(out_json),
                                 "--out", str(tmp_path / "figs")], capture_output=True, text=True, cwd=tmp_path,
                          env=env, timeout=300)
    assert proc.returncode == 0, proc.stderr
    data = json.loads(out_json.read_text())
    (entry,) = data["runs"]
    assert entry["run"] == "cli_run" and set(entry["k_step"]) == {"1", "5"}
    assert entry["k_step"]["5"]["x"]["fit_percent"] > 98.0  # the true model
    assert entry["environment_from"] == "calm water (no --env)"
    for name in ("prediction.png", "force_residual.png", "residual_acf.png", "compare.json"):
        assert (tmp_path / "figs" / "cli_run" / name).stat().st_size > 1000, name


def test_a_stand_run_goes_onto_the_tick_grid_for_lockstep_replay(tmp_path):
    """Each sample to its nearest 0.1 s tick (the later of two on one tick), a tick without a frame
    an invalid frame, one without feedback the last feedback held; /clock at the plant's step; the
    feedback also as /sim/actuators; the dp_run record as given."""
    from dp_nodes.bags.read import run_record
    from dp_nodes.bags.replayable import write_lockstep_bag
    from dp_nodes.config.graph import load_graph
    from sim_plant.validation.measured import ActuatorSeries, MeasuredRun, PoseSeries

    t = np.array([0.0015, 0.0985, 0.1010, 0.3020])
    eta = np.array([[0.0, 0.0, 0.1], [1.0, 0.0, 0.1], [2.0, 0.0, 0.1], [3.0, 0.0, 0.1]])
    pose = PoseSeries(t, eta, np.ones(4, bool), np.arange(1, 5), np.zeros(4))
    fb = ActuatorSeries(np.array([0.0, 0.1, 0.3]), np.array([[10.0], [20.0], [30.0]]), np.zeros((3, 1)),
                        np.full((3, 1), 3))
    run = MeasuredRun("grid", "<test>", ("Thr1",), pose, fb)
    bag = tmp_path / "g.mcap"
    notes = write_lockstep_bag(run, bag, load_graph(), 0.3, {"scenario_yaml": "{}", "scenario": "grid"})
    assert any("1 ticks without a frame" in n for n in notes) and any("1 ticks without a sample" in n for n in notes)
    back = read_measured_run(bag)
    np.testing.assert_allclose(back.pose.t_s, [0.0, 0.1, 0.2, 0.3], atol=1e-12)
    np.testing.assert_array_equal(back.pose.valid, [True, True, False, True])
    assert back.pose.eta_tank[1, 0] == 2.0  # the later of the two frames on tick 1
    np.testing.assert_array_equal(back.feedback.rpm[:, 0], [10.0, 20.0, 20.0, 30.0])
    with open(bag, "rb") as f:
        counts = {}
        for _, ch, _m in make_reader(f).iter_messages():
            counts[ch.topic] = counts.get(ch.topic, 0) + 1
    assert counts == {"/clock": 7, "/qualisys/pose": 4, "/acs/feedback": 4, "/sim/actuators": 4}
    assert run_record(bag)["scenario"] == "grid"

"""``./dp replay`` on a bag laid out as the real stand records it (issue 13, the cases of its "Why"):
a rosbag2 directory ``NAME/NAME_0.mcap`` … with metadata.yaml, stamps 0–2 ms off the 0.1 s grid
from a wall-clock epoch, no simulator topics and no metadata of ours. With ``--model`` (and
``--env``) it replays against the plant and into the control chain; without, and when truncated,
one line; ``--duration`` past the last sample is clipped with one line instead of a hang; the
input bag is never changed."""

from __future__ import annotations

import dataclasses
import hashlib
import json
from pathlib import Path

import numpy as np
import pytest
from mcap.reader import make_reader

from dp_nodes.bags.measured import read_measured_run
from dp_nodes.bags.stand import write_stand_bag
from tests.msv_model import MSV_CFD_PATH

pytestmark = pytest.mark.slow
REPO = Path(__file__).resolve().parents[2]
TEST21 = REPO / "bags" / "test21"
SECONDS = 20


@pytest.fixture(scope="module")
def stand_bag(tmp_path_factory) -> Path:
    """test21's pose, feedback and set-points as a stand records them: split every 60 s, stamps from
    1.765e9 s with ±2 ms of jitter."""
    run = read_measured_run(TEST21)
    rng = np.random.default_rng(3)

    def jitter(series):
        return dataclasses.replace(series, t_s=series.t_s + rng.uniform(-0.002, 0.002, series.count))

    run = dataclasses.replace(run, pose=jitter(run.pose), feedback=jitter(run.feedback),
                              setpoints=jitter(run.setpoints))
    return write_stand_bag(run, tmp_path_factory.mktemp("stand") / "stand21", epoch_s=1.765e9, split_s=60.0)


def _digest(folder: Path) -> dict[str, str]:
    return {p.name: hashlib.sha256(p.read_bytes()).hexdigest() for p in sorted(folder.iterdir())}


def _env_file(tmp_path: Path) -> Path:
    f = tmp_path / "env.yaml"
    f.write_text("environment:\n  carriage_speed_m_s: 0.03\n", encoding="utf-8")
    return f


def _stamps(bag: Path, topic: str) -> list[int]:
    with open(bag, "rb") as f:
        return [m.log_time for _, _, m in make_reader(f).iter_messages(topics=[topic], log_time_order=True)]


def test_a_stand_bag_replays_against_the_plant(tmp_path, run_graph, stand_bag):
    before = _digest(stand_bag)
    proc, out = run_graph(None, "--replay", str(stand_bag), "--use", "plant", "--model", str(MSV_CFD_PATH),
                          "--env", str(_env_file(tmp_path)), "--duration", "400", out=tmp_path / "plant")
    assert proc.returncode == 0, proc.stderr
    assert "--duration 400 s is past the last sample" in proc.stderr and "replaying 185 s" in proc.stderr
    assert "put on the 0.1 s grid" in proc.stderr
    assert _digest(stand_bag) == before
    comparison = json.loads((out / "prediction.json").read_text())
    assert comparison["samples"] > 1800
    ticks = [k * 100_000_000 for k in range(1851)]
    assert _stamps(out / "bag" / "bag_0.mcap", "/qualisys/pose") == ticks  # every tick, once, on the grid
    assert len(_stamps(out / "bag" / "bag_0.mcap", "/sim/truth")) > 3000


def test_a_stand_bag_replays_into_the_control_chain_from_its_feedback(tmp_path, run_graph, stand_bag):
    """--use control on a bag without /sim/actuators: the bridge reads the measured feedback; every
    chain output once per tick."""
    proc, out = run_graph(None, "--replay", str(stand_bag), "--model", str(MSV_CFD_PATH), "--duration", str(SECONDS),
                          out=tmp_path / "control")
    assert proc.returncode in (0, 1), proc.stderr
    bag = out / "bag" / "bag_0.mcap"
    for topic in ("/observer/state", "/control/force", "/allocation/result", "/acs/setpoints"):
        assert _stamps(bag, topic) == [k * 100_000_000 for k in range(SECONDS * 10 + 1)], topic
    summary = json.loads((out / "summary.json").read_text())
    assert summary["measured"]["r_max_m"] < 0.14


@pytest.mark.parametrize("case", ["no model", "truncated"])
def test_a_stand_bag_without_a_model_or_truncated_is_refused_in_one_line(tmp_path, run_graph, stand_bag, case):
    if case == "no model":
        proc, _ = run_graph(None, "--replay", str(stand_bag), out=tmp_path / "x")
        expected = "give --model VESSEL.yaml"
    else:
        cut = tmp_path / "cut"
        cut.mkdir()
        data = (stand_bag / "stand21_0.mcap").read_bytes()
        (cut / "cut_0.mcap").write_bytes(data[: len(data) // 2])
        proc, _ = run_graph(None, "--replay", str(cut / "cut_0.mcap"), "--model", str(MSV_CFD_PATH),
                            out=tmp_path / "x")
        expected = "./dp bag repair"
    assert proc.returncode == 2
    lines = [line for line in proc.stderr.splitlines() if line.strip()]
    assert len(lines) == 1 and expected in lines[0], proc.stderr


def test_a_project_bag_replayed_past_its_end_is_clipped_not_hung(tmp_path, run_graph):
    proc, out = run_graph(None, "--replay", str(TEST21), "--use", "plant", "--duration", "500", out=tmp_path / "p")
    assert proc.returncode == 0, proc.stderr
    assert "--duration 500 s is past the last sample" in proc.stderr
    assert json.loads((out / "prediction.json").read_text())["samples"] > 1800

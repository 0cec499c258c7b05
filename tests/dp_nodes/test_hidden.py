"""``./dp make-hidden``: a dataset whose truth has one effect more than its baseline — files that load,
stand bags that read, and a comparison that sees the difference."""

from __future__ import annotations

import json
import subprocess
from pathlib import Path

import pytest

from dp_nodes.bags.measured import read_measured_run
from dp_nodes.validation.hidden import make_hidden
from sim_plant.config import load_plant_model
from sim_plant.environment import EnvironmentSpec
from sim_plant.validation.compare import CompareSettings, compare_run

REPO = Path(__file__).resolve().parents[2]


def test_a_hidden_thrust_error_is_in_the_truth_and_the_bags_only(tmp_path):
    out = tmp_path / "hidden"
    info = make_hidden("thrust_coefficient", "Thr1", {"kappa": -0.3}, seed=5, out=out, runs=2, duration_s=60.0)
    baseline, truth = load_plant_model(out / "baseline.yaml"), load_plant_model(out / "truth.yaml")
    assert baseline.effect_settings == () and [s.name for s in truth.effect_settings] == ["thrust_coefficient"]
    assert truth.thrusters.thrust_coefficient_n_per_rpm2[0] == pytest.approx(
        0.7 * baseline.thrusters.thrust_coefficient_n_per_rpm2[0])
    assert json.loads((out / "hidden.json").read_text())["effect"] == info["effect"]
    runs = [read_measured_run(out / r) for r in info["runs"]]  # type: ignore[union-attr]
    assert [r.name for r in runs] == ["run_00", "run_01"] and all(r.duration_s > 59.0 for r in runs)
    assert runs[0].t0_epoch_s != runs[1].t0_epoch_s  # recorded an hour apart, as on the stand
    settings = CompareSettings(horizons_s=(20.0,))
    for run in runs:
        before = compare_run(baseline, EnvironmentSpec(), run, settings).summary()["k_step"]["20"]
        after = compare_run(truth, EnvironmentSpec(), run, settings).summary()["k_step"]["20"]
        assert all(after[d]["rmse"] < 0.7 * before[d]["rmse"] for d in ("x", "y", "psi")), (before, after)
    # the same seed makes the same dataset, bit for bit
    again = tmp_path / "again"
    make_hidden("thrust_coefficient", "Thr1", {"kappa": -0.3}, seed=5, out=again, runs=2, duration_s=60.0)
    for rel in ("runs/run_00/run_00_0.mcap", "runs/run_01/metadata.yaml", "truth.yaml"):
        assert (out / rel).read_bytes() == (again / rel).read_bytes(), rel


def test_make_hidden_refuses_in_one_line(tmp_path):
    for args, expected in ((["--effect", "no_such"], "--effect = 'no_such'"),
                           (["--effect", "thrust_coefficient", "--param", "kappa=2"], "outside its range"),
                           (["--effect", "mocap_latency", "--param", "delay"], "expected KEY=NUMBER")):
        proc = subprocess.run([str(REPO / "dp"), "make-hidden", *args, "--seed", "1", "--out", str(tmp_path / "x")],
                              capture_output=True, text=True, timeout=120)
        assert proc.returncode == 2 and expected in proc.stderr and proc.stderr.strip().count("\n") == 0, proc.stderr

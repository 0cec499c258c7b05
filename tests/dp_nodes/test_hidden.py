"""``./dp make-hidden``: a dataset whose truth has one effect more than its baseline — files that load,
stand bags that read, and a comparison that sees the difference."""

from __future__ import annotations

import json
import subprocess
from pathlib import Path

import numpy as np
import pytest

from dp_nodes.bags.measured import read_measured_run
from dp_nodes.validation.hidden import make_hidden
from sim_plant.config import load_plant_model
from sim_plant.environment import EnvironmentSpec
from sim_plant.validation.compare import CompareSettings, compare_run
from sim_plant.validation.synthetic import SlowDisturbance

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
        # the slow disturbance (beside the hidden effect in every truth) blurs one DOF or another
        assert sum(after[d]["nrmse"] / before[d]["nrmse"] for d in ("x", "y", "psi")) < 3 * 0.7, (before, after)
    # the same seed makes the same dataset, bit for bit
    again = tmp_path / "again"
    make_hidden("thrust_coefficient", "Thr1", {"kappa": -0.3}, seed=5, out=again, runs=2, duration_s=60.0)
    for rel in ("runs/run_00/run_00_0.mcap", "runs/run_01/metadata.yaml", "truth.yaml"):
        assert (out / rel).read_bytes() == (again / rel).read_bytes(), rel


def test_the_clean_case_hides_nothing_but_the_disturbance(tmp_path):
    out = tmp_path / "clean"
    info = make_hidden("none", None, {}, seed=2, out=out, runs=1, duration_s=30.0)
    assert info["effect"] is None and load_plant_model(out / "truth.yaml").effect_settings == ()
    assert info["disturbance"]["force_n"] > 0.0  # type: ignore[index]
    quiet = tmp_path / "quiet"
    make_hidden("none", None, {}, seed=2, out=quiet, runs=1, duration_s=30.0, disturbance=SlowDisturbance())
    moved = read_measured_run(out / "runs" / "run_00").pose.eta_tank - read_measured_run(quiet / "runs" / "run_00").pose.eta_tank
    assert 1e-4 < float(np.nanmax(np.abs(moved[:, :2]))) < 0.05  # the disturbance moves the model, by mm to cm


def test_make_hidden_refuses_in_one_line(tmp_path):
    for args, expected in ((["--effect", "no_such"], "--effect = 'no_such'"),
                           (["--effect", "none", "--param", "kappa=0.1"], "hides nothing"),
                           (["--effect", "none", "--disturbance", "-1"], "must be 0 or more"),
                           (["--effect", "none", "--rpm-fraction", "1.5"], "--rpm-fraction = '1.5': must be in (0, 1]"),
                           (["--effect", "thrust_coefficient", "--param", "kappa=2"], "outside its range"),
                           (["--effect", "mocap_latency", "--param", "delay"], "expected KEY=NUMBER")):
        proc = subprocess.run([str(REPO / "dp"), "make-hidden", *args, "--seed", "1", "--out", str(tmp_path / "x")],
                              capture_output=True, text=True, timeout=120)
        assert proc.returncode == 2 and expected in proc.stderr and proc.stderr.strip().count("\n") == 0, proc.stderr


def test_diagnose_names_the_hidden_effect_and_apply_writes_a_model_with_it(tmp_path, capsys):
    """``./dp diagnose`` on make-hidden's bags (the CLI in process): the JSON the issue specifies,
    the hidden thrust error first and within 20 %, and ``--apply`` a model file that loads with it."""
    from dp_nodes.validation.diagnose_cli import main

    out = tmp_path / "hidden"
    info = make_hidden("thrust_coefficient", "Thr2", {"kappa": -0.25}, seed=6, out=out, runs=3, duration_s=60.0)
    runs = [str(out / r) for r in info["runs"]]  # type: ignore[union-attr]
    report, fix = tmp_path / "diagnose.json", tmp_path / "fix"
    before = {p: p.read_bytes() for p in (out / "runs").rglob("*") if p.is_file()}
    assert main([*runs, "--model", str(out / "baseline.yaml"), "--json", str(report), "--apply", "--out", str(fix)]) == 0
    result = json.loads(report.read_text())
    assert result["nothing_missing"] is False
    best = result["findings"][0]
    assert {"effect", "thruster", "parameters", "uncertainty", "score", "equivalent", "separating_run",
            "p_value", "stability"} <= set(best)
    assert (best["effect"], best["thruster"]) == ("thrust_coefficient", "Thr2")
    assert best["parameters"]["kappa"] == pytest.approx(-0.25, rel=0.2)
    printed = capsys.readouterr().out
    assert "finding: thrust_coefficient on Thr2" in printed and "null surrogates" in printed
    fixed = load_plant_model(fix / "model.yaml")
    assert [(s.name, s.thruster) for s in fixed.effect_settings] == [("thrust_coefficient", "Thr2")]
    # the model holds the refit in simulation error, itself within 20 %, and it predicts better
    fit = json.loads((fix / "refit.json").read_text())
    assert fit["equation_error_parameters"]["kappa"] == pytest.approx(best["parameters"]["kappa"])
    assert fit["parameters"]["kappa"] == pytest.approx(-0.25, rel=0.2)
    assert fixed.thrusters.thrust_coefficient_n_per_rpm2[1] == pytest.approx(
        (1.0 + fit["parameters"]["kappa"]) * load_plant_model(out / "baseline.yaml").thrusters.thrust_coefficient_n_per_rpm2[1])
    for before_run, after_run in zip(fit["nrmse_before"], fit["nrmse_after"]):
        assert after_run["x"] + after_run["y"] + after_run["psi"] < 0.7 * (before_run["x"] + before_run["y"] + before_run["psi"])
    # the input is untouched, and a missing run is refused in one line
    assert {p: p.read_bytes() for p in (out / "runs").rglob("*") if p.is_file()} == before
    assert main([str(tmp_path / "no_such_bag"), "--model", str(out / "baseline.yaml")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "no_such_bag" in err, err

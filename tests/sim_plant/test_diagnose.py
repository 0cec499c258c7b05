"""``diagnose`` (first version): on excitation runs whose truth hides one effect, the effect (on the
right thruster) ranks first with its main parameter within 20 % of the truth; on runs with nothing
hidden it finds nothing. Truths on a 5x finer step than the model (no inverse crime), the stand's
mocap noise, three 60-s runs at different fixed azimuth angles."""

from __future__ import annotations

import pytest

from sim_plant.config import load_plant_model
from sim_plant.effects import REGISTRY, apply_effects
from sim_plant.environment import EnvironmentSpec
from sim_plant.validation.diagnose import diagnose
from sim_plant.validation.refit import refit
from sim_plant.validation.synthetic import excitation_runs
from tests.msv_model import MSV_PROTOTYPE_PATH


@pytest.fixture(scope="module")
def model():
    return load_plant_model(MSV_PROTOTYPE_PATH)


def _diagnose(model, truth, seed):
    runs = excitation_runs(truth, 3, 60.0, seed)
    return diagnose(model, [(r, EnvironmentSpec(), 0.0) for r in runs])


@pytest.mark.parametrize("name, thruster, values, main", [
    ("thrust_coefficient", "Thr1", {"kappa": -0.3}, "kappa"),
    ("hull_interaction", "Thr1", {"loss": 0.4, "centre_deg": 315.0, "width_deg": 30.0}, "loss"),
    ("mocap_latency", None, {"delay_s": 0.2}, "delay_s"),
    ("current", None, {"x_m_s": 0.02}, "x_m_s"),
    ("lever_arm", None, {"x_m": 0.2}, "x_m"),
])
def test_the_hidden_effect_ranks_first_with_its_parameter(model, name, thruster, values, main):
    truth = apply_effects(model, [REGISTRY[name].setting(thruster, **values)])
    result = _diagnose(model, truth, seed=3)
    assert not result["nothing_missing"]
    best = result["findings"][0]
    assert (best["effect"], best["thruster"]) == (name, thruster), result["ranking"][:3]
    assert best["parameters"][main] == pytest.approx(values[main], rel=0.2)
    # beyond the null calibration, and first in (nearly) every bootstrap draw
    assert best["score"] > result["null"]["threshold_delta_bic"]
    assert best["p_value"] <= 0.05
    assert best["stability"] >= 0.8
    assert 0.0 < best["uncertainty"][main] < abs(values[main])
    if name == "hull_interaction":  # where the loss is, not only how much
        assert best["parameters"]["centre_deg"] == pytest.approx(315.0, abs=15.0)


@pytest.mark.parametrize("seed", [4, 5])
def test_nothing_hidden_finds_nothing(model, seed):
    result = _diagnose(model, model, seed)
    assert result["nothing_missing"], result["ranking"][:3]
    assert result["findings"] == []


def test_the_refit_in_simulation_error_finds_the_truth_from_a_poor_start(model):
    """From an equation-error estimate far off (κ = −0.1 for a true −0.3), minimising the 5-s
    prediction error lands near the truth (its optimum on these noisy runs is −0.284: the
    smoothed start states' error), and the predictions improve over the start's."""
    truth = apply_effects(model, [REGISTRY["thrust_coefficient"].setting("Thr1", kappa=-0.3)])
    runs = [(r, EnvironmentSpec(), 0.0) for r in excitation_runs(truth, 2, 60.0, 8)]
    fit = refit(model, runs, "thrust_coefficient", "Thr1", {"kappa": -0.1})
    assert fit.start == {"kappa": -0.1}
    assert fit.parameters["kappa"] == pytest.approx(-0.3, rel=0.1)
    for start, after in zip(fit.nrmse_start, fit.nrmse_after):
        assert sum(after.values()) < 0.8 * sum(start.values())


def test_the_refit_keeps_parameters_in_their_physical_range(model):
    """A start outside the range is clipped into it, and the optimum stays inside: a thrust loss
    of more than the whole range is not fitted (κ ∈ [−0.6, 0.6])."""
    truth = apply_effects(model, [REGISTRY["thrust_coefficient"].setting("Thr1", kappa=-0.6)])
    truth = apply_effects(truth, [REGISTRY["thrust_coefficient"].setting("Thr1", kappa=-0.5)])  # 0.2 of nominal
    runs = [(r, EnvironmentSpec(), 0.0) for r in excitation_runs(truth, 1, 40.0, 9)]
    fit = refit(model, runs, "thrust_coefficient", "Thr1", {"kappa": -3.0})
    assert fit.start == {"kappa": -0.6}
    assert -0.6 <= fit.parameters["kappa"] <= 0.6
    assert fit.parameters["kappa"] == pytest.approx(-0.6, abs=0.02)  # at the bound the truth lies beyond


def test_a_slipstream_loss_is_told_from_a_thrust_error_by_when_it_acts(model):
    """Thr2 loses thrust only while Thr1 pushes to port (its jet on Thr2): with runs at that angle
    and at others, diagnose names the interaction on Thr2, not a thrust error of Thr2."""
    truth = apply_effects(model, [REGISTRY["thruster_interaction"].setting("Thr2", loss=0.5)])
    pairs = ((90.0, 0.0), (315.0, 45.0), (90.0, 315.0), (252.0, 0.0))
    runs = excitation_runs(truth, 4, 60.0, 12, pairs=pairs)
    result = diagnose(model, [(r, EnvironmentSpec(), 0.0) for r in runs])
    best = result["findings"][0]
    assert (best["effect"], best["thruster"]) == ("thruster_interaction", "Thr2"), result["ranking"][:3]
    assert best["parameters"]["loss"] == pytest.approx(0.5, rel=0.2)


@pytest.mark.parametrize("name, thruster, values, main, profiled, within", [
    ("wind", None, {"pressure_pa": 8.0, "from_deg": 120.0}, "pressure_pa", "from_deg", 30.0),
    ("ventilation", "Thr1", {"loss": 0.4, "onset_fraction": 0.45}, "loss", "onset_fraction", 0.1),
])
def test_a_profiled_effect_is_found_with_where_it_acts(model, name, thruster, values, main, profiled, within):
    """A fan wind (its direction on a 30° grid) and a ventilating azimuth (its onset on a grid of
    rpm shares; the runs' rpm reaches 0.6 of the maximum) rank first, the linear parameter within
    20 % and the profiled one within a grid step, with an uncertainty for it."""
    truth = apply_effects(model, [REGISTRY[name].setting(thruster, **values)])
    result = _diagnose(model, truth, seed=5)
    best = result["findings"][0]
    assert (best["effect"], best["thruster"]) == (name, thruster), result["ranking"][:3]
    assert best["parameters"][main] == pytest.approx(values[main], rel=0.2)
    assert abs(best["parameters"][profiled] - values[profiled]) <= within
    assert 0.0 < best["uncertainty"][profiled] < 2 * within


def test_a_missing_wave_drift_is_found_in_a_sea_state_and_nothing_in_the_same_sea_with_it(model):
    """Runs in the stand's irregular sea (Hs 0.04 m, Tp 0.92 s, beam on at first) by a truth with
    the table's drift, against the model without it: ``wave_drift`` ranks first with its scale
    within 20 %, though the first-order and the slowly varying drift stay in the residual; the
    model with the drift on the same kind of runs finds nothing."""
    import dataclasses

    from sim_plant.environment import WaveSpec

    env = EnvironmentSpec(waves=WaveSpec(0.04, 0.92, seed=7))
    no_drift = dataclasses.replace(model, waves=dataclasses.replace(model.waves, mean_drift=False, slow_drift=False))
    truth = apply_effects(no_drift, [REGISTRY["wave_drift"].setting(None, scale=1.0)])
    result = diagnose(no_drift, [(r, env, 0.0) for r in excitation_runs(truth, 3, 60.0, 3, env=env)])
    best = result["findings"][0]
    assert best["effect"] == "wave_drift", result["ranking"][:3]
    assert best["parameters"]["scale"] == pytest.approx(1.0, rel=0.2)
    clean = diagnose(truth, [(r, env, 0.0) for r in excitation_runs(truth, 3, 60.0, 4, env=env)])
    assert clean["nothing_missing"], clean["ranking"][:3]
    # without a sea state the effect is not screened (it would do nothing)
    calm = diagnose(model, [(r, EnvironmentSpec(), 0.0) for r in excitation_runs(model, 2, 30.0, 5)])
    assert all(r["effect"] != "wave_drift" for r in calm["ranking"])


def test_the_bootstrap_spread_is_sigma_for_a_normal_sample_and_ignores_a_few_wild_draws():
    import numpy as np

    from sim_plant.validation.diagnose import robust_sd

    x = np.random.default_rng(1).normal(0.4, 0.02, 200)
    assert robust_sd(x) == pytest.approx(0.02, rel=0.15)
    wild = x.copy()
    wild[:6] = 500.0   # draws whose blocks missed the exciting window: the grid's best point unconstrained
    assert np.std(wild) > 50.0
    assert robust_sd(wild) == pytest.approx(robust_sd(x), rel=0.15)


def test_a_fit_outside_the_effects_physical_range_is_no_finding(model):
    """A clean dataset (bench/diagnose.py's null seed 505) on which a slipstream loss of Thr3 fits
    the noise with loss 373 (a share of thrust: 0-0.8) just above the ΔBIC floor: ranked, marked
    unphysical, not reported."""
    from sim_plant.validation.synthetic import DETECTION_RUN_S, DETECTION_RUNS, STAND_DISTURBANCE

    runs = excitation_runs(model, DETECTION_RUNS, DETECTION_RUN_S, seed=505, disturbance=STAND_DISTURBANCE)
    result = diagnose(model, [(r, EnvironmentSpec(), 0.0) for r in runs])
    top = result["ranking"][0]
    assert (top["effect"], top["thruster"]) == ("thruster_interaction", "Thr3")
    assert top["score"] > result["threshold_delta_bic"] and top["physical"] is False
    assert result["nothing_missing"] and result["findings"] == []

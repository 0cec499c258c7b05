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
from sim_plant.validation.synthetic import excitation_runs
from tests.msv_model import MSV_CFD_PATH


@pytest.fixture(scope="module")
def model():
    return load_plant_model(MSV_CFD_PATH)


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
    if name == "hull_interaction":  # where the loss is, not only how much
        assert best["parameters"]["centre_deg"] == pytest.approx(315.0, abs=15.0)


@pytest.mark.parametrize("seed", [4, 5])
def test_nothing_hidden_finds_nothing(model, seed):
    result = _diagnose(model, model, seed)
    assert result["nothing_missing"], result["ranking"][:3]
    assert result["findings"] == []

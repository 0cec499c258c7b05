"""diagnose's detection and false-discovery rates on freshly generated data (issue 13): for each
effect that is not confounded with another on these runs, ten datasets with the parameter drawn
uniformly from a documented range (synthetic.DETECTION_CASES, bench/diagnose.py's too) rank it first at
least nine times, its main parameter within 20 %; twenty datasets with nothing hidden give at
most one discovery. Each dataset: three 45-s excitation runs at three azimuth pairs, a truth on a
5x finer step, the stand's mocap noise and the unmodelled slow disturbance. Seeded: the same
datasets every run."""

from __future__ import annotations

import numpy as np
import pytest

from sim_plant.config import load_plant_model
from sim_plant.effects import REGISTRY, apply_effects
from sim_plant.environment import EnvironmentSpec
from sim_plant.validation.diagnose import diagnose
from sim_plant.validation.synthetic import DETECTION_CASES, DETECTION_RUN_S, DETECTION_RUNS, STAND_DISTURBANCE, excitation_runs
from tests.msv_model import MSV_PROTOTYPE_PATH

TRIALS = 10
NULLS = 20
CASES = DETECTION_CASES


@pytest.fixture(scope="module")
def model():
    return load_plant_model(MSV_PROTOTYPE_PATH)


def _runs(truth, seed):
    return [(r, EnvironmentSpec(), 0.0) for r in excitation_runs(truth, DETECTION_RUNS, DETECTION_RUN_S, seed,
                                                                 disturbance=STAND_DISTURBANCE)]


@pytest.mark.slow
@pytest.mark.parametrize("name, thruster, key, bounds, extra", CASES, ids=[c[0] for c in CASES])
def test_each_effect_ranks_first_in_nine_of_ten_datasets(model, name, thruster, key, bounds, extra):
    rng = np.random.default_rng(sum(map(ord, name)))  # a seed per effect, stable across runs
    top1 = within = 0
    missed = []
    for k in range(TRIALS):
        value = float(rng.uniform(*bounds))
        truth = apply_effects(model, [REGISTRY[name].setting(thruster, **{key: value}, **extra)])
        result = diagnose(model, _runs(truth, 1000 + 17 * k))
        best = result["findings"][0] if result["findings"] else None
        if best is not None and (best["effect"], best["thruster"]) == (name, thruster):
            top1 += 1
            within += abs(best["parameters"][key] - value) <= 0.2 * abs(value)
        else:
            missed.append((value, result["ranking"][:2]))
    assert top1 >= 9, missed
    assert within >= 9


@pytest.mark.slow
def test_at_most_one_discovery_in_twenty_datasets_with_nothing_hidden(model):
    found = [r["findings"][0]["effect"] for r in (diagnose(model, _runs(model, 5000 + 17 * k)) for k in range(NULLS))
             if not r["nothing_missing"]]
    assert len(found) <= 1, found

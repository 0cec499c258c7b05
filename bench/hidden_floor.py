"""How much of the 5-s prediction error a hidden effect can take away, against how far the run moves
the model: the excitation choice behind bags/hidden/cases.yaml (issue 13).

    ./dp python bench/hidden_floor.py

For three effects whose 5-s error was near the mocap noise's floor (a 4° heading bias, a 0.3 s
mocap latency, a 0.4 skeg loss around the azimuth's 315°) and three excitations (PRBS at ±60 %
of each drive's rpm for 90 s — make-hidden's default — and at ±90 % for 45 s and 30 s): per seed,
the fall of the 5-s NRMSE summed over DOFs from the baseline model to the truth's own model (the
best any refit can do), and the largest excursion of the run in x or y (the CTO tank is 50 m × 7 m,
and the mocap volume smaller). Runs made as make-hidden makes them (the stand's noise, jitter,
invalid frames and slow disturbance); deterministic.
"""

from __future__ import annotations

import numpy as np
from machine import machine

from sim_plant.config import load_plant_model
from sim_plant.effects import REGISTRY, apply_effects
from sim_plant.environment import EnvironmentSpec
from sim_plant.validation.compare import CompareSettings, fit_metrics, predict_k_step
from sim_plant.validation.smoothing import smooth_pose
from sim_plant.validation.synthetic import AZIMUTH_PAIRS, STAND_DISTURBANCE, excitation_runs
from static_tool.vessel import builtin_vessel_path

CASES = (("heading_bias", None, {"bias_deg": 4.0}), ("mocap_latency", None, {"delay_s": 0.3}),
         ("hull_interaction", "Thr1", {"loss": 0.4, "centre_deg": 315.0, "width_deg": 30.0}))
EXCITATIONS = ((0.6, 90.0), (0.9, 45.0), (0.9, 30.0))
SEEDS = (35, 36, 37)


def main() -> None:
    print(machine("one process"))
    model = load_plant_model(builtin_vessel_path("msv_1to36").with_name("msv_1to36_cfd.yaml"))
    settings = CompareSettings(horizons_s=(5.0,))
    for fraction, duration in EXCITATIONS:
        parts, excursion = [], []
        for name, thruster, values in CASES:
            truth = apply_effects(model, [REGISTRY[name].setting(thruster, **values)])
            pairs = ((315.0, 45.0),) if thruster else AZIMUTH_PAIRS  # the loss's own sector
            falls = []
            for seed in SEEDS:
                run = excitation_runs(truth, 1, duration, seed, disturbance=STAND_DISTURBANCE, pairs=pairs,
                                      rpm_fraction=fraction)[0]
                eta = run.pose.eta_tank[run.pose.valid]
                excursion.append(float(max(np.ptp(eta[:, 0]), np.ptp(eta[:, 1]))))
                motion = smooth_pose(run.pose, settings.smoother)
                before = fit_metrics(predict_k_step(model, EnvironmentSpec(), run, motion, settings)[0])
                after = fit_metrics(predict_k_step(truth, EnvironmentSpec(), run, motion, settings)[0])
                falls.append(1.0 - sum(m["nrmse"] for m in after.values()) / sum(m["nrmse"] for m in before.values()))
            parts.append(f"{name} " + "/".join(f"{100 * f:.0f}" for f in falls) + " %")
        print(f"rpm ±{100 * fraction:.0f} %, {duration:.0f} s: truth-model fall per seed: " + "; ".join(parts)
              + f"; excursion median {np.median(excursion):.1f} m, max {max(excursion):.1f} m", flush=True)


if __name__ == "__main__":
    main()

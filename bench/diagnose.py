"""``diagnose`` figures (issue 13): its time for a 30-min run set (target <= 30 s on one core), and
its detection and false-discovery rates on freshly generated excitation runs (three 45-s runs per
trial at three azimuth pairs, truths on a 5x finer step, the stand's mocap noise and the slow
disturbance), parameters drawn uniformly from synthetic.DETECTION_CASES' ranges (the seeded test
tests/sim_plant/test_diagnose_rates.py asserts the same on other seeds). Also ``compare``'s time
per run-minute (bench/compare_speed.py has its parts).

For the null runs it also prints how the per-dataset null calibration (phase surrogates of the
residual) compares with the largest dBIC those runs actually reach: the surrogates alone are not
the whole guard (docs/model_validation.md, "How sure").

Run: ./dp python bench/diagnose.py [--trials 10] [--nulls 20]   (--trials 0 --nulls 0: the times only)
"""

from __future__ import annotations

import argparse
import time

import numpy as np
from machine import machine

from sim_plant.config import load_plant_model
from sim_plant.effects import REGISTRY, apply_effects
from sim_plant.environment import EnvironmentSpec
from sim_plant.validation.compare import compare_run
from sim_plant.validation.diagnose import DELTA_BIC_THRESHOLD, diagnose
from sim_plant.validation.synthetic import DETECTION_CASES, DETECTION_RUN_S, DETECTION_RUNS, STAND_DISTURBANCE, excitation_runs
from static_tool.vessel import builtin_vessel_path


def main() -> None:
    p = argparse.ArgumentParser()
    p.add_argument("--trials", type=int, default=10)
    p.add_argument("--nulls", type=int, default=20)
    args = p.parse_args()
    print(machine("one process, one BLAS thread"))
    model = load_plant_model(builtin_vessel_path("msv_1to36").with_name("msv_1to36_cfd.yaml"))
    env = EnvironmentSpec()
    runs = excitation_runs(model, 10, 180.0, seed=1)
    t0 = time.perf_counter()
    diagnose(model, [(r, env, 0.0) for r in runs])
    t_diag = time.perf_counter() - t0
    t0 = time.perf_counter()
    compare_run(model, env, runs[0])
    t_cmp = time.perf_counter() - t0
    print(f"diagnose of 10 runs x 3 min (30 min): {t_diag:.1f} s (target <= 30 s); "
          f"compare: {t_cmp / 3.0:.2f} s per run-minute")
    rng = np.random.default_rng(7)
    for name, thruster, main_key, (lo, hi), extra in DETECTION_CASES:
        top1 = within = 0
        stability = []
        for k in range(args.trials):
            value = float(rng.uniform(lo, hi))
            truth = apply_effects(model, [REGISTRY[name].setting(thruster, **{main_key: value}, **extra)])
            res = diagnose(model, [(r, env, 0.0) for r in excitation_runs(truth, DETECTION_RUNS, DETECTION_RUN_S, seed=100 + k,
                                                                       disturbance=STAND_DISTURBANCE)])
            best = res["findings"][0] if res["findings"] else None
            if best is not None and (best["effect"], best["thruster"]) == (name, thruster):
                top1 += 1
                within += abs(best["parameters"][main_key] - value) <= 0.2 * abs(value)
                stability.append(best["stability"])
        print(f"{name:<20} top-1 {top1}/{args.trials}, main parameter within 20 % {within}/{args.trials}, "
              f"bootstrap stability of the right finding: mean {np.mean(stability) if stability else float('nan'):.2f}")
    false = exceeded = 0
    tops, thresholds = [], []
    for k in range(args.nulls):
        res = diagnose(model, [(r, env, 0.0) for r in excitation_runs(model, DETECTION_RUNS, DETECTION_RUN_S, seed=500 + k,
                                                                       disturbance=STAND_DISTURBANCE)])
        false += not res["nothing_missing"]
        top, null = res["ranking"][0]["score"], res["null"]["threshold_delta_bic"]
        tops.append(top)
        thresholds.append(null)
        exceeded += top > null
    if not args.nulls:
        return
    print(f"nothing hidden: {false}/{args.nulls} false discoveries (threshold: the larger of the floor "
          f"{DELTA_BIC_THRESHOLD:g} and the null surrogates' 95 % point)")
    print(f"  largest dBIC on the null runs: median {np.median(tops):.1f}, max {max(tops):.1f}; the surrogates' "
          f"95 % point: median {np.median(thresholds):.1f}; runs above it without the floor: {exceeded}/{args.nulls}")


if __name__ == "__main__":
    main()

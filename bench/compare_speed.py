"""Time of ``compare`` per run-minute (issue 13's bench figure), and of its parts: the kinematic
smoother, the k-step predictions (1, 5, 20 s from every second), the residual force; on a
simulated PRBS excitation run of the MSV 1:36 with the stand's mocap noise. Median of 3.

Run: ./dp python bench/compare_speed.py [--minutes 10]
"""

from __future__ import annotations

import argparse
import statistics
import time

from machine import machine

from sim_plant.config import load_plant_model
from sim_plant.environment import EnvironmentSpec
from sim_plant.validation.compare import CompareSettings, force_residual, predict_k_step
from sim_plant.validation.smoothing import smooth_pose
from sim_plant.validation.synthetic import prbs_setpoints, simulate_run
from static_tool.vessel import builtin_vessel_path


def main() -> None:
    p = argparse.ArgumentParser()
    p.add_argument("--minutes", type=float, default=10.0)
    args = p.parse_args()
    print(machine("one process, one BLAS thread"))
    model = load_plant_model(builtin_vessel_path("msv_1to36").with_name("msv_1to36_cfd.yaml"))
    run = simulate_run(model, EnvironmentSpec(), prbs_setpoints(model, 60.0 * args.minutes, seed=1,
                                                                 azimuth_deg={"Thr1": 315.0, "Thr2": 45.0}),
                       name="bench", seed=2)
    settings = CompareSettings()
    parts: dict[str, list[float]] = {"smoother": [], "k-step predictions": [], "residual force": [], "total": []}
    for _ in range(3):
        t0 = time.perf_counter()
        motion = smooth_pose(run.pose)
        t1 = time.perf_counter()
        predict_k_step(model, EnvironmentSpec(), run, motion, settings)
        t2 = time.perf_counter()
        force_residual(model, EnvironmentSpec(), run, motion, settings)
        t3 = time.perf_counter()
        for key, dt in (("smoother", t1 - t0), ("k-step predictions", t2 - t1), ("residual force", t3 - t2),
                        ("total", t3 - t0)):
            parts[key].append(dt)
    minutes = run.duration_s / 60.0
    print(f"compare of a {minutes:.1f}-min run (horizons {settings.horizons_s}, starts every {settings.stride_s:g} s):")
    for key, values in parts.items():
        med = statistics.median(values)
        print(f"  {key:<20} {med:7.2f} s   {med / minutes:6.3f} s per run-minute")


if __name__ == "__main__":
    main()

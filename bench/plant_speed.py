"""Plant-only speed of sim_plant: a 30-min model-scale exposure in the stand's test-25 sea.

JONSWAP Hs 0.04 m, Tp 0.92 s, γ 3.3, beam seas from starboard (heading 90°, waves from tank +x),
CFD-identified MSV 1:36, dt 0.05 s (36 000 RK4 steps), first-order waves + mean + slowly varying
drift, the azimuths at the test's fixed angles (315° / 252°) with slowly varying rpm, open loop (the
heading then sweeps every tabulated wave direction: the worst case for the wave blocks). Prints the
speed as a multiple of real time for three uses: ``step()`` (an output every step), ``advance()``
with an output read at 10 Hz (what a closed loop needs), and ``advance()`` alone. One core: the
BLAS thread count is pinned to 1 before numpy loads.

    ./dp python bench/plant_speed.py [--minutes 30] [--repeat 3]
"""

from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("MKL_NUM_THREADS", "1")

import argparse  # noqa: E402
import math  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent

from machine import machine  # noqa: E402

from sim_plant.config import environment_from_mapping, load_plant_model  # noqa: E402
from sim_plant.simulator import Plant  # noqa: E402

VESSEL = ROOT / "static_tool" / "vessels" / "msv_1to36_cfd.yaml"
DT = 0.05
TEST25 = {"waves": {"hs_m": 0.04, "tp_s": 0.92, "gamma": 3.3, "direction_deg": 0.0, "seed": 25},
          "ramp_time_s": 30.0}


def commands(n: int) -> tuple[np.ndarray, np.ndarray]:
    """(n, 4) rpm set-points (slow sinusoids) and the test's fixed azimuths (port 315°, starboard 252°)."""
    t = np.arange(n) * DT
    rpm = np.stack([600 + 300 * np.sin(0.05 * t), 600 + 300 * np.cos(0.04 * t),
                    400 * np.sin(0.03 * t), -400 * np.sin(0.03 * t)], axis=1)
    az = np.tile(np.radians([315.0, 252.0, 90.0, 90.0]), (n, 1))
    return rpm, az


def run(model, env, n: int, how: str) -> tuple[float, np.ndarray]:
    rpm, az = commands(n)
    rpm_l, az_l = rpm.tolist(), az.tolist()
    t0 = time.perf_counter()
    plant = Plant(model, env, dt_s=DT, eta0=(0.0, 0.0, math.pi / 2))
    if how == "step":
        for k in range(n):
            out = plant.step(rpm_l[k], az_l[k])
    elif how == "advance+10Hz":
        for k in range(n):
            plant.advance(rpm_l[k], az_l[k])
            if k % 2:
                out = plant.output()
    else:
        for k in range(n):
            plant.advance(rpm_l[k], az_l[k])
    out = plant.output()
    return time.perf_counter() - t0, out.eta


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--minutes", type=float, default=30.0, help="exposure length, model scale [min]")
    ap.add_argument("--repeat", type=int, default=3, help="best of this many runs")
    args = ap.parse_args(argv)
    n = int(round(args.minutes * 60.0 / DT))
    t = time.perf_counter()
    model = load_plant_model(VESSEL)
    env = environment_from_mapping(TEST25, "<bench: test 25>")
    t_load = time.perf_counter() - t
    print("machine:", machine(f"one used; BLAS threads {os.environ['OPENBLAS_NUM_THREADS']}"))
    print(f"vessel: {model.vessel.name}; effects: {', '.join(e.name for e in model.effects)}")
    print(f"sea: JONSWAP Hs 0.04 m, Tp 0.92 s, gamma 3.3, beam (test 25), "
          f"{env.waves.n_components if env.waves else 0} components; dt {DT} s, {n} steps = {args.minutes:g} min")
    print(f"load vessel file + Aqwa listing: {t_load:.2f} s (once per run, not counted below)")
    sim_s = n * DT
    for how in ("step", "advance+10Hz", "advance"):
        best, eta = min((run(model, env, n, how) for _ in range(args.repeat)), key=lambda r: r[0])
        print(f"  {how:13s} {best:6.2f} s wall = {sim_s / best:7.0f} x real time "
              f"({best / n * 1e6:5.1f} us/step, incl. wave precompute); final eta "
              f"({eta[0]:+.3f} m, {eta[1]:+.3f} m, {math.degrees(eta[2]):+.1f} deg)")
    print("target: the closed loop in-process at >= 500 x real time, the plant well under half of that budget "
          f"({0.5 * sim_s / 500:.1f} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())

"""The thrust model's evidence and what it does to the stand's tests (docs/thrust_model.md).

Part 1 reads the MSV 1:36's two thrust readings from the vessel files (msv_1to36_prototype.yaml:
the prototype's a per propeller rpm and its 1200 rpm limit; msv_1to36_cfd.yaml: the azimuths' a
per motor rpm behind the 2:1 gear, every unit rated at its Froude-scaled brake power) and prints,
per thruster: a per propeller rpm², the bollard-pull thrust coefficient K_T0 = T/(ρ n² D⁴) it
implies, the thrust at 1200 and 1500 rpm, the rpm at which it reaches the static tool's nominal
thrust (DNV-ST-0111 §3.9.2 of the Froude-scaled unit) and the simulator's maximum thrust against
the static tool's. Part 2 runs stand tests 21, 29 and 30 in-process (the node graph's runners,
lockstep) with each reading, with the stand's fixed-angle allocation and with the simulator's QP,
and prints the footprint beside Table 7.4's.

    ./dp python bench/thrust_model.py [--tests 21,29,30]
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

from machine import machine

from dp_nodes.config.scenario import load_scenario, resolve_scenario
from dp_nodes.loop.inprocess import record_indicators, run_inprocess
from sim_plant.config import load_plant_model
from static_tool.thrust import rated_thrust_n

VESSELS = Path(__file__).resolve().parent.parent / "static_tool" / "vessels"
READINGS = {"prototype": VESSELS / "msv_1to36_prototype.yaml", "settled": VESSELS / "msv_1to36_cfd.yaml"}
#: Table 7.4: r_max [m], Δψ_max [deg] measured on the stand
STAND = {21: (0.03, 0.3), 29: (0.56, 21.3), 30: (0.11, 5.8)}


def evidence() -> None:
    print(f"{'reading':<10}{'unit':<6}{'a [N/rpm²]':>12}{'K_T0':>7}{'T@1200':>8}{'T@1500':>8}"
          f"{'n@T_nom':>9}{'T_nom':>7}{'T_max sim':>10}{'sim/static':>11}")
    for label, path in READINGS.items():
        model = load_plant_model(path)
        tp, v = model.thrusters, model.vessel
        for i, t in enumerate(v.thrusters):
            a = float(tp.thrust_coefficient_n_per_rpm2[i])
            kt0 = a * 3600.0 / (v.water_density_kg_m3 * t.diameter_m**4)  # T = K_T ρ (n/60)² D⁴
            t_nom = rated_thrust_n(v, i)
            t_max = a * float(tp.rpm_max[i]) ** 2
            print(f"{label:<10}{t.name:<6}{a:>12.4e}{kt0:>7.3f}{a * 1200**2:>8.2f}{a * 1500**2:>8.2f}"
                  f"{math.sqrt(t_nom / a):>9.0f}{t_nom:>7.2f}{t_max:>10.3f}{t_max / t_nom:>11.3f}")


def footprints(tests: list[int]) -> None:
    print(f"\n{'test':<6}{'reading':<11}{'allocation':<13}{'r_max [m]':>10}{'dpsi_max':>10}{'T_total [N]':>12}"
          f"{'stand r / dpsi':>16}")
    for n in tests:
        for label, path in READINGS.items():
            for method in ("fixed_angle", "qp"):
                sc = load_scenario(resolve_scenario(f"test{n}"), overrides=[f"vessel={path}", f"allocation.method={method}"])
                truth, forces = record_indicators(run_inprocess(sc).arrays(), sc.evaluation)
                thrust = forces.total_thrust_n
                r_max, d_max = truth.radius_max_m, math.degrees(truth.heading_error_max_rad)
                r, d = STAND[n]
                print(f"{n:<6}{label:<11}{method:<13}{r_max:>10.3f}{d_max:>10.1f}{thrust:>12.3f}"
                      f"{r:>10.2f} / {d:.1f}")


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--tests", default="21,29,30")
    args = p.parse_args()
    print(machine("in-process closed loop, one process"))
    evidence()
    footprints([int(x) for x in args.tests.split(",")])


if __name__ == "__main__":
    main()

"""Stand test 29 against the two properties of the stand's drives that the dissertation does not
print, and that decide it (docs/thrust_model.md, "The stand's drives"):

1. whether an azimuth held at its fixed angle runs its propeller astern (the square system of
   Eqs. 7.1–7.3 asks for negative thrust; the shipped vessel says yes, ``runs_astern``), and
2. how fast a drive changes its rpm (the shipped 360 rpm/s is the prototype simulator's
   "6 rev/s per s"; a reversal from −1200 to +1200 rpm then takes 6.7 s).

For each setting it runs test 29 (and its sea with other seeds) in-process, lockstep, as the stand
ran it (PID, fixed angles 40°/320°), and prints the true footprint over the realisation beside the
stand's 0.56 m / 21.3° (Table 7.4). The settings are written as vessel files in a temporary folder
on top of the shipped msv_1to36_cfd.yaml (its ``actuators:`` section edited); nothing shipped changes.

    ./dp python bench/stand_drives.py [--seeds 29,1,2,3] [--rates 360,450,550,1000]
"""

from __future__ import annotations

import argparse
import copy
import math
import statistics
import tempfile
from pathlib import Path

import yaml
from machine import machine

from dp_nodes.config.scenario import load_scenario
from dp_nodes.loop.inprocess import record_indicators, run_inprocess

CFD = Path(__file__).resolve().parent.parent / "static_tool" / "vessels" / "msv_1to36_cfd.yaml"
STAND = (0.56, 21.3)  # Table 7.4, test 29: r_max [m], Δψ_max [deg]


def vessel_variant(folder: Path, astern: bool, rate_rpm_s: float) -> Path:
    """A vessel file on top of the shipped one with the azimuths' ``runs_astern`` and every drive's
    rpm rate set (the actuators section replaces the base's wholesale, so it is copied whole)."""
    actuators = copy.deepcopy(yaml.safe_load(CFD.read_text())["actuators"])
    actuators["defaults"]["rpm_rate_rpm_s"] = float(rate_rpm_s)
    for entry in actuators["thrusters"]:
        if "runs_astern" in entry:
            entry["runs_astern"] = astern
    path = folder / f"msv_astern{int(astern)}_rate{int(rate_rpm_s)}.yaml"
    path.write_text(yaml.safe_dump({"base": str(CFD), "name": path.stem, "actuators": actuators}))
    return path


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", default="29,1,2,3", help="wave and noise seeds (29 is the shipped scenario's)")
    ap.add_argument("--rates", default="360,450,550,1000", help="drive rpm rates [rpm/s]")
    args = ap.parse_args()
    seeds = [int(s) for s in args.seeds.split(",")]
    rates = [float(r) for r in args.rates.split(",")]
    print(machine("in-process lockstep, one core"))
    print(f"stand (Table 7.4): r_max {STAND[0]} m, dpsi_max {STAND[1]} deg; seeds {seeds}\n")
    print(f"{'astern':<8}{'rate [rpm/s]':>13}  {'r_max [m] per seed':<34}{'dpsi_max [deg] per seed':<34}"
          f"{'median r / dpsi':>17}{'kept':>6}")
    with tempfile.TemporaryDirectory() as tmp:
        for astern in (False, True):
            for rate in rates:
                path = vessel_variant(Path(tmp), astern, rate)
                rs, ds, kept = [], [], 0
                for seed in seeds:
                    sc = load_scenario("test29", overrides=[f"vessel={path}", f"seed={seed}",
                                                            f"environment.waves.seed={seed}"])
                    truth, _ = record_indicators(run_inprocess(sc).arrays(), sc.evaluation)
                    rs.append(truth.radius_max_m)
                    ds.append(math.degrees(truth.heading_error_max_rad))
                    kept += truth.within_limits
                print(f"{'yes' if astern else 'no':<8}{rate:>13.0f}  {' '.join(f'{r:7.3f}' for r in rs):<34}"
                      f"{' '.join(f'{d:7.1f}' for d in ds):<34}"
                      f"{statistics.median(rs):>8.2f} / {statistics.median(ds):>5.1f}{kept:>4}/{len(seeds)}")
    print("\nthe MPC on the same fixed angles, shipped vessel (astern, 360 rpm/s):")
    for seed in seeds:
        sc = load_scenario("test29", overrides=["controller.method=mpc", f"seed={seed}", f"environment.waves.seed={seed}"])
        truth, _ = record_indicators(run_inprocess(sc).arrays(), sc.evaluation)
        print(f"  seed {seed:>3}: r_max {truth.radius_max_m:.3f} m, dpsi_max {math.degrees(truth.heading_error_max_rad):.1f} deg")


if __name__ == "__main__":
    main()

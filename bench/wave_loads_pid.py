"""What drives the PID's thrust in the stand's waves (docs/level3.md, "Every difference" 1).

Runs the long-wave and short-wave conditions (scenarios test30 and test29) as the thesis' simulator
did (reproduce-thesis' LEVEL3: QP, ideal position), in-process and lockstep, with four wave-load
models: everything (first order, mean and slowly varying drift: the vessel file's), the thesis'
(``environment.waves.drift: mean``, Eq. 3.13), the slowly varying drift without the first order,
and the mean drift alone. It prints the control force's mean and standard deviation over the
realisation, the share of the sway demand's variance in frequency bands (the loop's modes sit at
0.07–0.1 Hz, the waves at 0.6 and 1.1 Hz), the total mean thrust T_total and the footprint.

    ./dp python bench/wave_loads_pid.py [--controller pid|mpc]
"""

from __future__ import annotations

import argparse
import copy
import math
import tempfile
from pathlib import Path

import numpy as np
import yaml
from machine import machine

from dp_nodes.config.scenario import load_scenario
from dp_nodes.loop.inprocess import record_indicators, run_inprocess
from dp_nodes.thesis.reproduce import LEVEL3, THESIS_DRIFT

CFD = Path(__file__).resolve().parent.parent / "static_tool" / "vessels" / "msv_1to36_cfd.yaml"
BANDS_HZ = ((0.0, 0.05), (0.05, 0.2), (0.2, 0.45), (0.45, 0.8), (0.8, 5.0))


def without_first_order(folder: Path) -> Path:
    """The shipped vessel with the first-order wave loads off (hydrodynamics copied whole: a
    section replaces the base's wholesale; its file path made absolute)."""
    hydro = copy.deepcopy(yaml.safe_load(CFD.read_text())["hydrodynamics"])
    hydro["waves"]["first_order"] = False
    hydro["waves"]["aqwa_listing"] = str((CFD.parent / hydro["waves"]["aqwa_listing"]).resolve())
    path = folder / "msv_no_first_order.yaml"
    path.write_text(yaml.safe_dump({"base": str(CFD), "name": path.stem, "hydrodynamics": hydro}))
    return path


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--controller", choices=("pid", "mpc"), default="pid")
    args = ap.parse_args()
    print(machine("in-process lockstep, one core"))
    base = [*LEVEL3, f"controller.method={args.controller}"]
    with tempfile.TemporaryDirectory() as tmp:
        no_fo = f"vessel={without_first_order(Path(tmp))}"
        models = {"first order + mean + slow": [], "first order + mean (thesis)": [THESIS_DRIFT],
                  "mean + slow": [no_fo], "mean only": [no_fo, THESIS_DRIFT]}
        for name in ("test30", "test29"):
            print(f"\n{name} ({args.controller}): force over the realisation, body frame [N, N, N m]")
            print(f"{'wave loads':<29}{'mean X, Y, N':<22}{'std X, Y, N':<22}"
                  + "".join(f"{f'{lo}-{hi} Hz':>13}" for lo, hi in BANDS_HZ) + f"{'T_total':>9}{'r_max':>8}{'dpsi':>7}")
            for label, extra in models.items():
                sc = load_scenario(name, overrides=[*base, *extra])
                rec = run_inprocess(sc).arrays()
                t = rec["t"]
                tau = rec["tau_control"][t >= sc.evaluation.start_s]
                y = tau[:, 1] - tau[:, 1].mean()
                f = np.fft.rfftfreq(len(y), float(t[1] - t[0]))
                p = np.abs(np.fft.rfft(y)) ** 2
                share = [p[(f >= lo) & (f < hi)].sum() / p.sum() for lo, hi in BANDS_HZ]
                truth, forces = record_indicators(rec, sc.evaluation)
                mean = ", ".join(f"{v:.2f}" for v in tau.mean(axis=0))
                std = ", ".join(f"{v:.3f}" for v in tau.std(axis=0))
                print(f"{label:<29}{mean:<22}{std:<22}" + "".join(f"{v:>13.2f}" for v in share)
                      + f"{forces.total_thrust_n:>9.3f}{truth.radius_max_m:>8.3f}"
                      f"{math.degrees(truth.heading_error_max_rad):>7.1f}")


if __name__ == "__main__":
    main()

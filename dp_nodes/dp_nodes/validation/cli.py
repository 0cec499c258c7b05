"""``./dp compare RUN… [--model M.yaml …] [--env ENV.yaml] [--json OUT] [--out DIR]``: where a model fails.

Each RUN is a bag (a rosbag2 directory, a .mcap or .db3 file, or a run directory of this
project: :mod:`dp_nodes.bags.measured`). Several ``--model`` files are compared side by side
(before/after). Prints per run and model the k-step FIT per DOF and horizon, the actuator model's
fit and the residual force; ``--json`` writes everything (:mod:`sim_plant.validation.compare`),
``--out`` that and the figures (PNG) per run, ``--rrd`` a Rerun recording overlaying measured and
predicted motion (:mod:`dp_nodes.view.compare_rerun`). Pure Python: no ROS process is started.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path
from typing import Any

from sim_plant.validation.compare import DOFS, FORCE_DOFS, CompareResult, CompareSettings, compare_run
from static_tool.errors import InputError

from ..bags.read import BagError
from ..config.jsonable import finite
from .runs import load_case


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="./dp compare", description=__doc__.split("\n\n")[0],
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("runs", nargs="+", metavar="RUN", help="bag or run directory (several allowed)")
    p.add_argument("--model", action="append", default=[], metavar="VESSEL.yaml",
                   help="the model (vessel file); repeat to compare models side by side. Default: a project "
                        "bag's own vessel; required for a stand bag")
    p.add_argument("--env", metavar="ENV.yaml", help="environment (an environment: section); default: a project "
                                                     "bag's scenario, else calm water")
    p.add_argument("--horizons", type=float, nargs="+", default=[1.0, 5.0, 20.0], metavar="S",
                   help="prediction horizons [s] (default 1 5 20)")
    p.add_argument("--stride", type=float, default=1.0, metavar="S", help="seconds between prediction starts")
    p.add_argument("--json", type=Path, metavar="OUT", help="write the results as JSON")
    p.add_argument("--out", type=Path, metavar="DIR", help="write compare.json and PNG figures per run here")
    p.add_argument("--rrd", type=Path, metavar="FILE", help="write a Rerun recording: measured and predicted motion "
                                                            "overlaid, residual force, per run and model")
    return p


def _table(s: dict[str, Any], label: str) -> str:
    lines = [f"{s['run']}  model {label}  ({s['duration_s']:.0f} s; env: {s.get('environment_from', '?')})"]
    head = "  horizon " + "".join(f"{'FIT ' + d + ' %':>11}{'RMSE ' + d:>12}" for d in DOFS)
    lines.append(head)
    for h, per in s["k_step"].items():
        cells = ""
        for d in DOFS:
            m = per[d]
            unit = " deg" if d == "psi" else " m"
            cells += f"{_num(m['fit_percent'], '.1f'):>11}{_num(m['rmse'], '.4g'):>10}{unit:<2}"
        lines.append(f"  {h + ' s':>7} {cells}")
    fr = s["force_residual"]["rms"]
    lines.append("  residual force rms (low-passed): " + ", ".join(f"{d} {_num(fr[d], '.3g')}" for d in FORCE_DOFS)
                 + " [N, N, N·m]")
    act = s["actuators"]
    if act:
        lines.append("  actuator model (set-points -> feedback): "
                     + ", ".join(f"{n} rpm FIT {v['rpm_fit_percent']:.1f} %" if v["rpm_fit_percent"] is not None
                                 else f"{n} rpm RMSE {v['rpm_rmse']:.3g}" for n, v in act.items()))
    for note in s["notes"]:
        lines.append(f"  note: {note}")
    return "\n".join(lines)


def _num(value: float | None, fmt: str) -> str:
    return "-" if value is None else format(value, fmt)


def _figures(result: CompareResult, out: Path, label: str) -> list[Path]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    out.mkdir(parents=True, exist_ok=True)
    files = []
    run = result.run
    h5 = min(result.predictions, key=lambda p: abs(p.horizon_s - 5.0))
    fig, axes = plt.subplots(3, 1, figsize=(10, 8), sharex=True)
    pose = run.pose
    psi = pose.eta_tank[:, 2].copy()
    psi[pose.valid] = np.unwrap(psi[pose.valid])
    meas = [pose.eta_tank[:, 0], pose.eta_tank[:, 1], np.degrees(psi)]
    for j, (ax, name, unit) in enumerate(zip(axes, ("x", "y", "ψ"), ("m", "m", "deg"))):
        ax.plot(pose.t_s, meas[j], lw=0.8, color="0.2", label="measured")
        scale = math.degrees(1.0) if j == 2 else 1.0
        ax.plot(h5.start_s + h5.horizon_s, scale * h5.predicted[:, j], ".", ms=3, color="C3",
                label=f"predicted {h5.horizon_s:g} s ahead")
        fit = result.summary()["k_step"][f"{h5.horizon_s:g}"][DOFS[j]]["fit_percent"]
        ax.set_ylabel(f"{name} [{unit}]")
        ax.set_title(f"{name}: FIT {fit:.1f} % at {h5.horizon_s:g} s", fontsize=9, loc="left")
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=8, loc="upper right")
    axes[-1].set_xlabel("time [s]")
    fig.suptitle(f"{run.name}: measured and {h5.horizon_s:g}-s-ahead prediction, model {label}")
    fig.tight_layout()
    files.append(out / "prediction.png")
    fig.savefig(files[-1], dpi=120)
    plt.close(fig)

    fig, axes = plt.subplots(3, 1, figsize=(10, 7), sharex=True)
    ok = result.force_supported
    for j, (ax, name, unit) in enumerate(zip(axes, FORCE_DOFS, ("N", "N", "N·m"))):
        ax.plot(result.grid_s, result.force_residual_raw[:, j], lw=0.4, color="0.7", label="unfiltered")
        ax.plot(result.grid_s[ok], result.force_residual[ok, j], lw=1.0, color="C0",
                label=f"low-passed {result.settings.lowpass_hz:g} Hz")
        ax.axhline(0.0, color="0.3", lw=0.5)
        ax.set_ylabel(f"{name} [{unit}]")
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=8, loc="upper right")
    axes[-1].set_xlabel("time [s]")
    fig.suptitle(f"{run.name}: residual generalised force M·ν̇ − (τ_thr + loads), body frame, model {label}")
    fig.tight_layout()
    files.append(out / "force_residual.png")
    fig.savefig(files[-1], dpi=120)
    plt.close(fig)

    tests = result.summary()["residual_tests"]
    if tests and "dofs" in tests:
        fig, axes = plt.subplots(1, 3, figsize=(12, 3.5), sharey=True)
        for ax, d in zip(axes, DOFS):
            acf = tests["dofs"][d]["acf"]
            ax.bar(range(1, len(acf) + 1), acf, color="C0")
            ax.axhspan(-tests["band_99"], tests["band_99"], color="0.85")
            ax.set_title(f"{d}: Ljung–Box p = {tests['dofs'][d]['p_value']:.2g}", fontsize=9)
            ax.set_xlabel(f"lag [× {result.settings.stride_s:g} s]")
        axes[0].set_ylabel(f"ACF of {tests['horizon_s']:g}-s errors")
        fig.suptitle(f"{run.name}: residual whiteness (99 % band), model {label}")
        fig.tight_layout()
        files.append(out / "residual_acf.png")
        fig.savefig(files[-1], dpi=120)
        plt.close(fig)
    return files


def main(argv: list[str] | None = None) -> int:
    args = _parser().parse_args(argv)
    try:
        settings = CompareSettings(horizons_s=tuple(args.horizons), stride_s=args.stride)
    except ValueError as exc:
        print(f"./dp compare: {exc}", file=sys.stderr)
        return 2
    models: list[str | None] = list(args.model) or [None]
    results: list[dict[str, Any]] = []
    recorded: list[tuple[str, CompareResult]] = []
    for bag in args.runs:
        for model in models:
            try:
                case = load_case(bag, model=model, env=args.env)
                result = compare_run(case.model, case.environment, case.run, settings, env_offset_s=case.env_offset_s)
            except (BagError, InputError, ValueError) as exc:
                print(f"./dp compare: {exc}", file=sys.stderr)
                return 2
            summary = finite(dict(result.summary(), model_from=case.model_from,
                                   environment_from=case.environment_from))
            label = Path(case.model_from.split(" (")[0]).stem
            print(_table(summary, label))
            if args.out is not None:
                sub = args.out / case.run.name / label if len(models) > 1 else args.out / case.run.name
                files = _figures(result, sub, label)
                (sub / "compare.json").write_text(json.dumps(summary, indent=1, allow_nan=False))
                print(f"  figures: {', '.join(str(f) for f in files)}")
            results.append(summary)
            if args.rrd is not None:
                recorded.append((label, result))
    if args.rrd is not None:
        from ..view.compare_rerun import compare_recording  # rerun-sdk only when asked for

        compare_recording(recorded, args.rrd)
        print(f"  recording: {args.rrd} (./dp python -m rerun {args.rrd})")
    if args.json is not None:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps({"runs": results}, indent=1, allow_nan=False))
    return 0


if __name__ == "__main__":
    sys.exit(main())

"""``./dp reproduce-thesis [--out DIR] [--db DB] [--no-stand-tests] [--no-plots]``: the dissertation's
Tables 7.4 and 8.2–8.4 reproduced (dp_nodes.thesis.reproduce), printed beside the thesis' numbers;
``DIR/results.json``, ``DIR/tables.txt`` and, like Figs. 8.1–8.3, one figure per condition with each
method's mean thrust and power per thruster. ``--db`` adds the f_dyn rows to a dynamic-factor database.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
from pathlib import Path
from typing import Any

from static_tool.errors import StaticToolError

from ..config.jsonable import finite
from .reproduce import LABELS, reproduce, tables

ROOT = Path(__file__).resolve().parents[3]


def _revision() -> str:
    try:
        return subprocess.run(["git", "-C", str(ROOT), "describe", "--always", "--dirty"], capture_output=True,
                              text=True, timeout=10).stdout.strip() or "unknown"
    except (OSError, subprocess.SubprocessError):
        return "unknown"


def figures(result: dict[str, Any], names: list[str], out: Path) -> list[Path]:
    """Per condition (Figs. 8.1–8.3): mean thrust [N] and power [W] per thruster and in total, for the
    static Level 2-site allocation and each dynamic method."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    paths = []
    for k, (cond, e) in enumerate(result["conditions"].items()):
        series = {"L2-site static": (e["static"]["thrust_n"], e["static"]["power_w"])}
        for method, m in e["methods"].items():
            s = m["simulated"]
            series[LABELS[method]] = (s["mean_thrust_n"], s["mean_power_w"])
        fig, axes = plt.subplots(1, 2, figsize=(10, 4))
        labels = [*names, "total"]
        x = np.arange(len(labels))
        width = 0.8 / len(series)
        for j, (label, (thrust, power)) in enumerate(series.items()):
            for ax, v in zip(axes, (thrust, power)):
                ax.bar(x + (j - (len(series) - 1) / 2) * width, [*v, sum(v)], width, label=label)
        for ax, unit in zip(axes, ("mean thrust [N]", "mean power [W]")):
            ax.set_xticks(x, labels)
            ax.set_ylabel(unit)
            ax.grid(axis="y", alpha=0.3)
        axes[0].legend(fontsize=7)
        fig.suptitle(f"{cond.replace('_', ' ')} (scenario {e['scenario']}, model scale): thrust and power by "
                     f"method (like Fig. 8.{k + 1})", fontsize=9)
        p = out / f"fig_8_{k + 1}_{cond}.png"
        fig.savefig(p, dpi=120)
        plt.close(fig)
        paths.append(p)
    return paths


def _db_rows(result: dict[str, Any], vessel_file: Path, revision: str) -> list[Any]:
    from static_tool.dynfactor import FactorRow
    from static_tool.vessel import load_vessel

    vessel = load_vessel(vessel_file)
    rows = []
    for cond, e in result["conditions"].items():
        for method, m in e["methods"].items():
            if method == "stand_profile":
                continue
            s = m["simulated"]
            slow = method.endswith("_slow_drift")
            rows.append(FactorRow.of(vessel, condition=f"{cond}+slow_drift" if slow else cond,
                                     heading_deg=e["direction_deg"], dp_number=None,
                                     method=method.removesuffix("_slow_drift"), t_stat_n=e["static"]["t_total_n"],
                                     t_dyn_n=s["t_total_n"],
                                     kept=s["kept"], run_ref=f"reproduce-thesis {revision} {e['scenario']}"))
    return rows


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="./dp reproduce-thesis", description="The dissertation's Tables 7.4 and 8.2-8.4 "
                                "reproduced beside its numbers (docs/level3.md).")
    p.add_argument("--out", type=Path, default=ROOT / "out" / "thesis")
    p.add_argument("--db", type=Path, help="add the f_dyn rows (L3 PID, L3 MPC) to this dynamic-factor database")
    p.add_argument("--no-stand-tests", action="store_true", help="skip Table 7.4 (the nine stand tests)")
    p.add_argument("--no-plots", action="store_true")
    args = p.parse_args(argv)
    try:
        result = reproduce(stand_tests=not args.no_stand_tests)
        revision = _revision()
        result["revision"] = revision
        text = tables(result)
        print(text)
        args.out.mkdir(parents=True, exist_ok=True)
        (args.out / "results.json").write_text(json.dumps(finite(result), indent=1), encoding="utf-8")
        (args.out / "tables.txt").write_text(text + "\n", encoding="utf-8")
        written = ["results.json", "tables.txt"]
        from ..config.scenario import load_scenario

        base = load_scenario(next(iter(result["conditions"].values()))["scenario"])
        if not args.no_plots:
            written += [f.name for f in figures(result, list(base.thruster_names), args.out)]
        if args.db:
            from static_tool.dynfactor import FactorDb

            ids = FactorDb(args.db).add(_db_rows(result, base.vessel_path, revision), "reproduce-thesis")
            print(f"added {len(ids)} dynamic factors to {args.db}")
        print(f"wrote {', '.join(written)} to {args.out}")
        return 0
    except StaticToolError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())

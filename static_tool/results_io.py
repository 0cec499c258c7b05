"""Every number behind the plots, as JSON and CSV.

``capability.json`` holds ``cases`` → one entry per case (``intact``, each failure, ``worst``)
→ ``directions_deg``, ``dp_number``, ``fraction``, ``limiting_wind_m_s``, ``holds``,
``power_utilisation`` and per direction the ``allocation`` at the decisive condition. Units are
in the key names; forces and powers are at the vessel file's own scale.
"""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path
from typing import Any

import numpy as np

from .allocation import AllocationResult
from .loads import Environment, LoadBreakdown
from .sweep import CapabilityResult, CaseResult, DirectionResult


def _num(x: float) -> float | None:
    """JSON has no NaN/inf: write null."""
    return None if x is None or not math.isfinite(float(x)) else float(x)


def allocation_dict(a: AllocationResult) -> dict[str, Any]:
    """An allocation as plain data. Forces [N], moment [N·m], angle [deg] (§3.8.2), power [kW]."""
    return {
        "feasible": a.feasible,
        "demand_fx_fy_mz": [float(v) for v in a.demand],
        "total_power_kw": _num(a.total_power_kw),
        "balance_residual_fx_fy_mz": [float(v) for v in a.residual] if a.feasible else None,
        "balance_error_rel": _num(a.balance_error),
        "zones": list(a.zones),
        "subproblems_solved": a.subproblems_solved,
        "unsettled": a.unsettled,
        "solve_time_s": a.solve_time_s,
        "limits": list(a.limits),
        "power_groups": [{"name": n, "used_kw": used, "usable_kw": usable} for n, used, usable in a.power_groups],
        "thrusters": [
            {
                "name": t.name,
                "tx_n": t.tx_n,
                "ty_n": t.ty_n,
                "thrust_n": t.thrust_n,
                "angle_deg": t.angle_deg,
                "utilisation": _num(t.utilisation),
                "power_kw": _num(t.power_kw),
            }
            for t in a.thrusters
        ],
    }


def _env_dict(e: Environment) -> dict[str, float]:
    return {
        "wind_speed_m_s": e.wind_speed_m_s,
        "hs_m": e.hs_m,
        "tp_s": e.tp_s,
        "current_m_s": e.current_m_s,
    }


def _loads_dict(lb: LoadBreakdown) -> dict[str, list[float]]:
    return {k: [float(v) for v in getattr(lb, k)] for k in ("wind", "current", "waves", "total")}


def _direction_dict(d: DirectionResult) -> dict[str, Any]:
    return {
        "direction_deg": d.direction_deg,
        "dp_number": d.dp_number,
        "fraction": d.fraction,
        "holds": d.holds,
        "limiting_case": d.limiting_case,
        "environment_full_scale": _env_dict(d.environment),
        "loads_unfactored_fx_fy_mz": _loads_dict(d.loads),
        "allocation": allocation_dict(d.allocation),
    }


def case_dict(c: CaseResult) -> dict[str, Any]:
    return {
        "dead_thrusters": list(c.dead),
        "worst_of": list(c.worst_of),
        "directions_deg": [float(v) for v in c.directions_deg],
        "dp_number": [d.dp_number for d in c.directions],
        "fraction": [float(v) for v in c.fractions],
        "limiting_wind_m_s": [float(v) for v in c.limiting_wind_m_s],
        "holds": [d.holds for d in c.directions],
        "limiting_case": [d.limiting_case for d in c.directions],
        "power_utilisation": [_num(v) for v in c.power_utilisation],
        "polygon_approximation_error": c.approximation_error,
        "subproblems": c.subproblems,
        "allocation": [_direction_dict(d) for d in c.directions],
        "power_allocation": [allocation_dict(a) for a in c.power_allocations],
    }


def result_dict(r: CapabilityResult) -> dict[str, Any]:
    o = r.options
    return {
        "vessel": {"name": r.vessel.name, "file": r.vessel.source, "scale": r.vessel.scale},
        "interactions_off": list(r.vessel.interactions.off),
        "level": o.level,
        "site": None if o.site is None else {"name": o.site.name, "file": o.site.source},
        "dnv_dynamic_allowance": o.dnv_allowance,
        "f_dyn": o.f_dyn,
        "load_factor": o.load_factor,
        "power_dp_number": o.power_dp_number if o.level != "2-site" else None,
        "load_models": r.load_models,
        "notation": r.notation_text,
        "notation_values": None if r.notation is None else list(r.notation),
        "fraction_search_limit": o.max_site_factor if o.level == "2-site" else 11.0,
        "fraction_meaning": ("largest factor on the site's wind speed, current and Hs that holds"
                             if o.level == "2-site" else
                             "continuous DP number: Table 2-1 interpolated between rows, largest that holds"),
        "units": {"force": "N", "moment": "N*m", "power": "kW", "angle": "deg", "speed": "m/s",
                  "scale_note": "forces and powers at the vessel file's scale; environment_full_scale at full scale"},
        "elapsed_s": r.elapsed_s,
        "cases": {name: case_dict(c) for name, c in r.cases.items()},
    }


def write_json(r: CapabilityResult, path: Path) -> Path:
    path.write_text(json.dumps(result_dict(r), indent=1), encoding="utf-8")
    return path


def write_csv(r: CapabilityResult, out_dir: Path) -> list[Path]:
    """``capability.csv`` (one row per case and direction) and ``allocation.csv`` (one row per
    case, direction and thruster, at the decisive condition)."""
    cap = out_dir / "capability.csv"
    with cap.open("w", newline="", encoding="utf-8") as f:
        w = csv.writer(f)
        w.writerow(["case", "direction_deg", "dp_number", "fraction", "limiting_wind_m_s", "holds",
                    "power_utilisation", "limiting_case"])
        for name, c in r.cases.items():
            for d, pu in zip(c.directions, c.power_utilisation):
                w.writerow([name, d.direction_deg, "" if d.dp_number is None else d.dp_number, f"{d.fraction:.4f}",
                            f"{d.limiting_wind_m_s:.3f}", d.holds, "" if np.isnan(pu) else f"{pu:.5f}",
                            d.limiting_case])
    alloc = out_dir / "allocation.csv"
    with alloc.open("w", newline="", encoding="utf-8") as f:
        w = csv.writer(f)
        w.writerow(["case", "direction_deg", "dp_number", "feasible", "thruster", "tx_n", "ty_n", "thrust_n",
                    "angle_deg", "utilisation", "power_kw"])
        for name, c in r.cases.items():
            for d in c.directions:
                for t in d.allocation.thrusters:
                    w.writerow([name, d.direction_deg, "" if d.dp_number is None else d.dp_number,
                                d.allocation.feasible, t.name, f"{t.tx_n:.6g}", f"{t.ty_n:.6g}", f"{t.thrust_n:.6g}",
                                f"{t.angle_deg:.3f}", f"{t.utilisation:.5f}", f"{t.power_kw:.6g}"])
    return [cap, alloc]

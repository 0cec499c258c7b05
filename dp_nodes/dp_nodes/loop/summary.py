"""``summary.json`` of a run: the DNV quality indicators of the dissertation's Ch. 8.1 from the bag.

The footprint is taken from what the stand measures: the motion-capture pose (valid frames only),
relative to the reference the controller held (from its DP status), over the evaluated window
(after the load build-up). Thrust and power are the allocated ones. Also: the same footprint from
the plant's truth (simulation only) and each topic's message count against its configured rate.
Reads the bag with the mcap reader (no ROS needed).
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np

from ..bags.read import read_topics, topic_counts
from ..config.graph import GraphConfig
from ..config.scenario import Scenario
from ..core import indicators as ind
from .lockstep import NS, expected_count
from .mocap_model import usable_frame


def _ind_dict(i: ind.Indicators) -> dict[str, Any]:
    return {
        "samples": i.n_samples,
        "duration_s": i.duration_s,
        "r_max_m": i.radius_max_m,
        "dpsi_max_deg": math.degrees(i.heading_error_max_rad),
        "rms_r_m": i.rms_radius_m,
        "rms_dpsi_deg": math.degrees(i.rms_heading_error_rad),
        "position_kept": bool(i.position_kept),
        "heading_kept": bool(i.heading_kept),
    }


def summarise(bag: str | Path, scenario: Scenario, graph: GraphConfig) -> dict[str, Any]:
    """Indicators and topic statistics of one recorded run (``kept``: both DNV limits held over at
    least one valid pose; ``evaluated``: the record's last pose is at or after
    ``evaluation.start_s``, else the run is not judged and the command's exit code is 0)."""
    t_pose, t_status, t_alloc, t_truth = (graph.topic(k).name for k in ("pose", "dp_status", "allocation", "truth"))
    data = read_topics(bag, [t_pose, t_status, t_alloc, t_truth], required=[t_pose, t_alloc])
    names = scenario.thruster_names
    poses = [(t, m) for t, m in data[t_pose] if m.valid and all(map(math.isfinite, (m.x_m, m.y_m, m.yaw_rad)))]
    t = np.array([p[0] for p in poses])
    eta = np.array([[m.x_m, m.y_m, m.yaw_rad] for _, m in poses]).reshape(-1, 3)
    # the reference in force at each frame (the operator may have moved it during the run)
    ref_t = np.array([s[0] for s in data[t_status]])
    ref = np.array([list(s[1].eta_reference) for s in data[t_status]]).reshape(-1, 3)
    params = scenario.evaluation
    if len(ref_t) and np.ptp(ref, axis=0).max() > 0.0:
        idx = np.clip(np.searchsorted(ref_t, t, side="right") - 1, 0, len(ref_t) - 1)
        eta = eta.copy()
        eta[:, :2] -= ref[idx, :2] - params.eta_ref_tank[:2]
        eta[:, 2] -= ref[idx, 2] - params.eta_ref_tank[2]
    alloc_t = np.array([a[0] for a in data[t_alloc]])
    rows = {tt: {th.name: th for th in a.thrusters} for tt, a in data[t_alloc]}
    thrust = np.array([[rows[tt][n].thrust_n for n in names] for tt in alloc_t])
    power = np.array([[rows[tt][n].power_w for n in names] for tt in alloc_t])
    measured = ind.indicators(t, eta, params)
    forces = ind.indicators(alloc_t, np.zeros((len(alloc_t), 3)), params, thrust, power)
    truth_t = np.array([x[0] for x in data[t_truth]])
    truth_eta = np.array([list(x[1].eta) for x in data[t_truth]]).reshape(-1, 3)
    truth = ind.indicators(truth_t, truth_eta, params) if len(truth_t) else None
    counts = topic_counts(bag)
    end_ns = round(scenario.duration_s * NS)
    rates = {}
    for spec in graph.topics.values():
        want = expected_count(spec.rate_hz, 0, end_ns)
        rates[spec.name] = {"messages": counts.get(spec.name, 0), "expected": want, "rate_hz": spec.rate_hz}
    kept = bool(measured.within_limits) and measured.n_samples > 0
    # a record that ends before the build-up does (a quick check, an excitation run, a stand run
    # stopped early) is kept, not judged: its last pose, valid or not, is before evaluation.start_s
    evaluated = bool(data[t_pose]) and data[t_pose][-1][0] >= params.start_s
    s = _ind_dict(measured)
    if not evaluated:
        end = f"ends at {data[t_pose][-1][0]:g} s" if data[t_pose] else "has no pose"
        text = (f"{scenario.name}: not evaluated: the record {end}, the DNV indicators start at "
                f"{params.start_s:g} s (evaluation.start_s, after the load build-up)")
    elif measured.n_samples == 0:
        text = (f"{scenario.name}: FAILED: no valid motion-capture pose from {params.start_s:g} s to the "
                f"record's end at {data[t_pose][-1][0]:g} s, nothing to evaluate")
    else:
        text = (f"{scenario.name}: r_max {s['r_max_m']:.3f} m (limit {params.radius_limit_m:g} m), "
                f"dpsi_max {s['dpsi_max_deg']:.2f} deg (limit {math.degrees(params.heading_limit_rad):g} deg), "
                f"RMS_r {s['rms_r_m']:.3f} m, RMS_dpsi {s['rms_dpsi_deg']:.2f} deg, T_total "
                f"{forces.total_thrust_n:.3f} N, power {forces.power_ratio_percent:.1f} % -> "
                f"{'KEPT' if kept else 'FAILED'} (DNV, {s['duration_s']:.0f} s evaluated)")
    return {
        "scenario": scenario.name,
        "scenario_file": scenario.source,
        "vessel_file": str(scenario.vessel_path),
        "seed": scenario.seed,
        "duration_s": scenario.duration_s,
        "evaluated_from_s": params.start_s,
        "limits": {"radius_m": params.radius_limit_m, "heading_deg": round(math.degrees(params.heading_limit_rad), 9)},
        "measured": s,
        "truth": _ind_dict(truth) if truth is not None else None,
        "mean_thrust_n": dict(zip(names, map(float, forces.mean_thrust_n))),
        "t_total_n": forces.total_thrust_n,
        "mean_power_w": dict(zip(names, map(float, forces.mean_power_w))),
        "power_ratio_percent": forces.power_ratio_percent,
        "kept": kept,
        "evaluated": evaluated,
        "topics": rates,
        "text": text,
    }


def compare_prediction(bag: str | Path, graph: GraphConfig) -> dict[str, Any]:
    """Replay against the plant (use b): the predicted motion (the plant's truth) against the
    measured one (the motion capture's valid frames) at the measurement stamps, in the tank frame.
    Errors are predicted − measured: x, y [m], heading [deg]."""
    t_pose, t_truth = graph.topic("pose").name, graph.topic("truth").name
    data = read_topics(bag, [t_pose, t_truth], required=[t_pose, t_truth])
    predicted = {round(t * NS): np.array(m.eta, dtype=float) for t, m in data[t_truth]}
    rows = []
    for t, m in data[t_pose]:
        eta, valid = usable_frame(m.x_m, m.y_m, m.yaw_rad, m.valid)
        key = round(t * NS)
        if valid and key in predicted:
            rows.append((t, *(predicted[key] - eta)))
    if not rows:
        raise ValueError(f"{bag}: no valid measurement at a stamp the plant predicted")
    err = np.array(rows)
    err[:, 3] = np.degrees(np.angle(np.exp(1j * err[:, 3])))
    stats: dict[str, Any] = {"samples": len(err), "duration_s": float(err[-1, 0] - err[0, 0])}
    for i, name in ((1, "x_m"), (2, "y_m"), (3, "heading_deg")):
        stats[f"rms_{name}"] = float(np.sqrt(np.mean(err[:, i] ** 2)))
        stats[f"max_{name}"] = float(np.max(np.abs(err[:, i])))
    stats["text"] = (f"prediction vs measurement over {stats['duration_s']:.1f} s ({len(err)} frames): rms x "
                     f"{stats['rms_x_m']:.4f} m, y {stats['rms_y_m']:.4f} m, heading {stats['rms_heading_deg']:.3f} deg; "
                     f"max x {stats['max_x_m']:.4f} m, y {stats['max_y_m']:.4f} m, heading {stats['max_heading_deg']:.3f} deg")
    return stats

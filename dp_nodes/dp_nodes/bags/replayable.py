"""A stand bag made replayable in lockstep: the measured run on the graph's tick grid, as a bag of
this project with a scenario (``./dp replay STAND_BAG --model VESSEL.yaml``).

A live system stamps its samples 0–2 ms (or more) off the 0.1 s grid, from its own epoch, drops
frames and has no simulator topics. Lockstep replay hands the chain the messages of tick k (stamps
in (t_{k−1}, t_k]) at t_k, so the run is put on that grid first: each sample goes to its nearest
tick (the latest one if two land on the same tick); a tick without a pose frame gets an invalid
frame (as the camera sends when it loses the body), one without feedback holds the last (as a
drive's register does). The actuators' feedback is also written as the simulator's
``/sim/actuators`` (what the bridge reads from the plant) so that ``--use control`` drives the
bridge from the measured drives; ``/clock`` at the plant's step. The ``dp_run`` record carries the
scenario built for the run. The input bag is only read.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import numpy as np

from sim_plant.validation.measured import ActuatorSeries, MeasuredRun

from ..config.graph import GraphConfig
from .read import NS
from .stand import Stream, write_mcap


def _on_ticks(t_s: np.ndarray, step_s: float, ticks: int) -> np.ndarray:
    """For each tick 0..ticks−1 the index of its sample (the latest of those nearest to it), −1 if none."""
    k = np.rint(t_s / step_s).astype(np.int64)
    out = np.full(ticks, -1, dtype=np.int64)
    inside = (k >= 0) & (k < ticks)
    out[k[inside]] = np.nonzero(inside)[0]  # later samples overwrite earlier ones on the same tick
    return out


def _stamp(ns: int) -> dict[str, int]:
    return {"sec": ns // NS, "nanosec": ns % NS}


def _actuator_msgs(series: ActuatorSeries, names: tuple[str, ...], ticks: int, step_ns: int) -> tuple[list, int]:
    idx = _on_ticks(series.t_s, step_ns / NS, ticks)
    held = 0
    last = int(np.argmin(series.t_s))  # before the first sample: the first one
    out = []
    for k in range(ticks):
        if idx[k] >= 0:
            last = int(idx[k])
        else:
            held += 1
        items = [{"name": n, "rpm": float(series.rpm[last, i]), "azimuth_rad": float(series.azimuth_rad[last, i]),
                  "status": int(series.status[last, i])} for i, n in enumerate(names)]
        out.append((k * step_ns, {"header": {"stamp": _stamp(k * step_ns), "frame_id": "body"}, "thrusters": items}))
    return out, held


def write_lockstep_bag(run: MeasuredRun, path: Path, graph: GraphConfig, duration_s: float,
                       record: dict[str, str]) -> list[str]:
    """Write the run's first ``duration_s`` on the tick grid to ``path`` (one .mcap) with the
    ``dp_run`` ``record``; returns what was done to it, one sentence each."""
    step_ns = round(graph.step_s * NS)
    ticks = int(math.floor(duration_s / graph.step_s + 1e-9)) + 1
    notes: list[str] = []
    p = run.pose
    idx = _on_ticks(p.t_s, graph.step_s, ticks)
    pose_msgs: list[tuple[int, dict[str, Any]]] = []
    missing = 0
    frame = 0
    for k in range(ticks):
        i = int(idx[k])
        ok = i >= 0 and bool(p.valid[i])
        missing += i < 0
        frame = int(p.frame_number[i]) % (1 << 32) if i >= 0 else frame
        x, y, psi = (float(v) for v in p.eta_tank[i]) if ok else (0.0, 0.0, 0.0)
        pose_msgs.append((k * step_ns, {
            "header": {"stamp": _stamp(k * step_ns), "frame_id": "tank"}, "frame_number": frame,
            "camera_time_s": float(p.t_s[i]) if i >= 0 else k * graph.step_s, "x_m": x, "y_m": y, "z_m": 0.0,
            "roll_rad": 0.0, "pitch_rad": 0.0, "yaw_rad": psi,
            "residual_m": float(p.residual_m[i]) if i >= 0 and np.isfinite(p.residual_m[i]) else 0.0, "valid": ok}))
    offsets = np.abs(p.t_s - np.rint(p.t_s / graph.step_s) * graph.step_s)
    notes.append(f"pose put on the {graph.step_s:g} s grid (samples were up to {1e3 * float(offsets.max()):.1f} ms off it)"
                 + (f"; {missing} ticks without a frame sent as invalid frames" if missing else ""))
    fb_msgs, held = _actuator_msgs(run.feedback, run.thruster_names, ticks, step_ns)
    if held:
        notes.append(f"feedback: {held} ticks without a sample hold the last one")
    clock_ns = round(graph.plant_dt_s * NS)
    clock_msgs = [(k * clock_ns, {"clock": _stamp(k * clock_ns)}) for k in range((ticks - 1) * graph.substeps + 1)]
    streams: list[Stream] = [(graph.topic("clock"), clock_msgs), (graph.topic("pose"), pose_msgs),
                             (graph.topic("feedback"), fb_msgs), (graph.topic("plant_actuators"), fb_msgs)]
    merged = sorted(((t, j, m) for j, (_, msgs) in enumerate(streams) for t, m in msgs), key=lambda x: (x[0], x[1]))
    path.parent.mkdir(parents=True, exist_ok=True)
    write_mcap(path, streams, merged, metadata={"dp_run": record}, library="dp-stand lockstep copy of a stand bag")
    return notes


def stand_record(scenario_raw: dict[str, Any], source: str, run: MeasuredRun) -> dict[str, str]:
    """The ``dp_run`` record of a converted stand bag (what :func:`~dp_nodes.bags.read.run_record` reads)."""
    return {"scenario": str(scenario_raw.get("name", run.name)), "scenario_file": source,
            "scenario_yaml": json.dumps(scenario_raw, sort_keys=True, default=str),
            "vessel_file": str(scenario_raw.get("vessel", "")), "converted_from": run.source,
            "notes": json.dumps(list(run.notes))}

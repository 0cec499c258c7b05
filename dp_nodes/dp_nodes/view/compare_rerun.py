"""The Rerun recording of ``./dp compare --rrd FILE``: measured and predicted motion overlaid, and
the residual force, per run and model (before/after side by side).

Entities, per run ``R``, on the ``run_time`` timeline (seconds of the run as durations):

- ``/R/x``, ``/R/y``, ``/R/psi``: ``measured`` (every valid frame; ψ unwrapped, in degrees) and, per
  model ``M`` and horizon ``h``, ``M/h s``: the pose predicted h seconds ahead, at the time it
  predicts (each point a k-step prediction from the smoothed measured state h seconds earlier);
- ``/R/force/X``, ``/Y``, ``/N``: per model the residual generalised force (body frame, low-passed;
  NaN where the smoother has no support);
- ``/R/track``: the measured track seen from above (static; y negated as in ``./dp view``, so that
  tank +y is up on the screen).

No ROS import: the recording is made from :class:`sim_plant.validation.compare.CompareResult`.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import rerun as rr
import rerun.blueprint as rrb

from sim_plant.validation.compare import DOFS, FORCE_DOFS, CompareResult

from .rerun_log import APP_ID, BLUE, GREY, WHOLE_RUN

TIMELINE = "run_time"
UNITS = {"x": "m", "y": "m", "psi": "deg"}
#: Prediction colours per model (before, after, …), darker for longer horizons.
MODEL_COLOURS = ((230, 140, 30), (60, 160, 60), (150, 60, 200), (220, 60, 60))


def _colour(model: int, horizon: int, horizons: int) -> tuple[int, int, int]:
    r, g, b = MODEL_COLOURS[model % len(MODEL_COLOURS)]
    f = 1.0 - 0.45 * horizon / max(horizons - 1, 1)
    return int(r * f), int(g * f), int(b * f)


def _send(rec: rr.RecordingStream, path: str, t_s: np.ndarray, values: np.ndarray, name: str,
          colour: tuple[int, int, int]) -> int:
    rec.log(path, rr.SeriesLines(names=[name], colors=[colour]), static=True)
    rec.send_columns(path, indexes=[rr.TimeColumn(TIMELINE, duration=np.asarray(t_s, dtype=float))],
                     columns=rr.Scalars.columns(scalars=np.asarray(values, dtype=float)))
    return len(t_s)


def compare_recording(results: Sequence[tuple[str, CompareResult]], rrd: Path) -> dict[str, int]:
    """Write ``rrd`` from ``results`` ((model label, result) for every run and model, in the order
    compare made them); returns the samples logged per entity."""
    rec = rr.RecordingStream(APP_ID, recording_id=f"compare:{rrd.resolve()}")
    rec.set_log_time_enabled(False)
    counts: dict[str, int] = {}
    runs: dict[str, list[str]] = {}
    for label, result in results:
        run = result.run
        r = f"/{run.name}"
        models = runs.setdefault(run.name, [])
        k = len(models)
        models.append(label)
        if k == 0:  # the measurement once per run
            pose = run.pose
            ok = pose.valid
            psi = np.degrees(np.unwrap(pose.eta_tank[ok, 2]))
            meas = (pose.eta_tank[ok, 0], pose.eta_tank[ok, 1], psi)
            for dof, v in zip(DOFS, meas):
                counts[f"{r}/{dof}/measured"] = _send(rec, f"{r}/{dof}/measured", pose.t_s[ok], v, "measured", GREY)
            track = np.stack([pose.eta_tank[ok, 0], -pose.eta_tank[ok, 1]], axis=1)
            rec.log(f"{r}/track/measured", rr.LineStrips2D([track], colors=[GREY]), static=True)
        for j, p in enumerate(result.predictions):
            t_end = p.start_s + p.horizon_s
            for d, dof in enumerate(DOFS):
                v = np.degrees(_on_measured_turn(p.predicted[:, d], t_end, result)) if dof == "psi" else p.predicted[:, d]
                path = f"{r}/{dof}/{label}/{p.horizon_s:g}s"
                counts[path] = _send(rec, path, t_end, v, f"{label} {p.horizon_s:g} s ahead",
                                     _colour(k, j, len(result.predictions)))
        f = np.where(result.force_supported[:, None], result.force_residual, math.nan)
        for d, name in enumerate(FORCE_DOFS):
            path = f"{r}/force/{name}/{label}"
            counts[path] = _send(rec, path, result.grid_s, f[:, d], f"{label} residual {name}",
                                 BLUE if k == 0 else _colour(k, 0, 1))
    rrd.parent.mkdir(parents=True, exist_ok=True)
    rec.save(str(rrd), default_blueprint=_blueprint(runs))
    rec.flush()
    rec.disconnect()
    return counts


def _on_measured_turn(psi_rad: np.ndarray, t_s: np.ndarray, result: CompareResult) -> np.ndarray:
    """Predicted headings [rad] (each on the turn of the frame it is compared with, wrapped) moved
    by the whole turns the unwrapped measured heading has at the nearest frame."""
    pose = result.run.pose
    ok = pose.valid
    t, psi = pose.t_s[ok], pose.eta_tank[ok, 2]
    turns = np.unwrap(psi) - psi
    i = np.clip(np.searchsorted(t, t_s), 1, len(t) - 1)
    nearest = np.where(np.abs(t[i - 1] - t_s) <= np.abs(t[i] - t_s), i - 1, i)
    return np.asarray(psi_rad + turns[nearest], dtype=float)


def _blueprint(runs: dict[str, list[str]]) -> rrb.Blueprint:
    tabs = []
    for name in runs:
        r = f"/{name}"
        pose = [rrb.TimeSeriesView(name=f"{dof} [{UNITS[dof]}]: measured and predicted", origin=f"{r}/{dof}",
                                   axis_x=WHOLE_RUN) for dof in DOFS]
        force = [rrb.TimeSeriesView(name=f"residual {d}", origin=f"{r}/force/{d}", axis_x=WHOLE_RUN)
                 for d in FORCE_DOFS]
        tabs.append(rrb.Horizontal(rrb.Vertical(*pose, name="pose"), rrb.Vertical(*force, name="residual force"),
                                   rrb.Spatial2DView(name="track (from above)", origin=f"{r}/track"),
                                   column_shares=[3, 2, 2], name=name))
    return rrb.Blueprint(rrb.Tabs(*tabs), rrb.TimePanel(timeline=TIMELINE), collapse_panels=True)

"""``./dp view BAG_OR_RUN_DIR [--save out.rrd] [--web]``: a run as a Rerun recording with a blueprint.

Layout: the footprint (tank x–y seen from above, with the reference and the DNV radius circle),
the heading against its ±limit, per-thruster rpm and azimuth (command vs actual), control force vs
allocated force, observer estimate vs measurement, environment (wave elevation, current),
allocation feasibility and solve time, and the live DNV indicators of the DP status. Everything is
on the ``sim_time`` timeline (the message stamps). Reads the bag without ROS (mcap +
mcap-ros2-support) and logs column-wise, so a 30-min run converts in seconds.

Rerun's 2D views draw +y downwards: the footprint is logged with y negated so that tank +y (port
of the tank axis) is up on the screen.
"""

from __future__ import annotations

import argparse
import math
import subprocess
import sys
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import rerun as rr
import rerun.blueprint as rrb

from .bag_read import BagError, bag_of, read_topics

TOPICS = {
    "pose": "/qualisys/pose", "truth": "/sim/truth", "observer": "/observer/state", "force": "/control/force",
    "alloc": "/allocation/result", "setpoints": "/acs/setpoints", "feedback": "/acs/feedback",
    "env": "/sim/environment", "status": "/control/status",
}
APP_ID = "dp-stand"


def _times(rows: Sequence[tuple[float, object]]) -> np.ndarray:
    return np.array([t for t, _ in rows], dtype=float)


def _series(rec: rr.RecordingStream, path: str, t: np.ndarray, values: np.ndarray, names: Sequence[str],
            colors: Sequence[tuple[int, int, int]] | None = None) -> None:
    """One entity with one or more scalar series over sim time."""
    values = np.asarray(values, dtype=float).reshape(len(t), -1)
    rec.log(path, rr.SeriesLines(names=list(names), colors=list(colors) if colors else None), static=True)
    rec.send_columns(path, indexes=[rr.TimeColumn("sim_time", duration=t)],
                     columns=rr.Scalars.columns(scalars=values))


def blueprint(names: Sequence[str]) -> rrb.Blueprint:
    thr = [rrb.TimeSeriesView(name=f"{n} rpm", origin=f"/thrusters/{n}/rpm") for n in names]
    az = [rrb.TimeSeriesView(name=f"{n} azimuth", origin=f"/thrusters/{n}/azimuth_deg") for n in names]
    return rrb.Blueprint(
        rrb.Horizontal(
            rrb.Vertical(
                rrb.Spatial2DView(name="Footprint (tank, seen from above)", origin="/footprint"),
                rrb.TimeSeriesView(name="Heading vs limits", origin="/heading"),
                row_shares=[3, 2]),
            rrb.Vertical(
                rrb.Tabs(rrb.TimeSeriesView(name="Fx", origin="/force/fx"), rrb.TimeSeriesView(name="Fy", origin="/force/fy"),
                         rrb.TimeSeriesView(name="Mz", origin="/force/mz"), name="Control vs allocated force"),
                rrb.Tabs(*thr, name="rpm (command vs actual)"),
                rrb.Tabs(*az, name="azimuth (command vs actual)"),
                rrb.Tabs(rrb.TimeSeriesView(name="x", origin="/observer/x"),
                         rrb.TimeSeriesView(name="y", origin="/observer/y"),
                         rrb.TimeSeriesView(name="heading", origin="/observer/heading"), name="Observer vs measurement")),
            rrb.Vertical(
                rrb.TimeSeriesView(name="DNV indicators", origin="/dnv"),
                rrb.TimeSeriesView(name="Wave elevation", origin="/environment/wave_elevation_m"),
                rrb.TimeSeriesView(name="Current / carriage", origin="/environment/current_m_s"),
                rrb.TimeSeriesView(name="Allocation feasible", origin="/allocation/feasible"),
                rrb.TimeSeriesView(name="Allocation solve time", origin="/allocation/solve_time_ms")),
            column_shares=[3, 3, 2]),
        rrb.TimePanel(timeline="sim_time"), collapse_panels=True)


def build_recording(bag: Path, rrd: Path, *, radius_limit_m: float = 0.14, heading_limit_deg: float = 3.0) -> dict[str, int]:
    """Write ``rrd`` from ``bag``; returns the number of samples logged per entity."""
    data = read_topics(bag, TOPICS.values(), required=[TOPICS["pose"], TOPICS["status"]])
    d = {k: data[v] for k, v in TOPICS.items()}
    rec = rr.RecordingStream(APP_ID, recording_id=str(bag.resolve()))
    rec.set_log_time_enabled(False)
    counts: dict[str, int] = {}

    status = d["status"]
    ref = np.array(list(status[0][1].eta_reference))
    pose_t = _times(d["pose"])
    xy = np.array([[m.x_m, m.y_m] for _, m in d["pose"]])
    psi = np.array([m.yaw_rad for _, m in d["pose"]])
    screen = np.column_stack([xy[:, 0], -xy[:, 1]])  # y up on the screen
    circle = [[ref[0] + radius_limit_m * math.cos(a), -(ref[1] + radius_limit_m * math.sin(a))]
              for a in np.linspace(0.0, 2.0 * math.pi, 73)]
    rec.log("/footprint/dnv_radius", rr.LineStrips2D([circle], colors=[(220, 60, 60)], labels=[f"DNV r = {radius_limit_m} m"]),
            static=True)
    rec.log("/footprint/reference", rr.Points2D([[ref[0], -ref[1]]], radii=[0.004], colors=[(60, 160, 60)],
                                                labels=["reference"]), static=True)
    valid = np.all(np.isfinite(screen), axis=1)
    # the measured position at each frame, and the track so far as a growing strip
    rec.send_columns("/footprint/measured", indexes=[rr.TimeColumn("sim_time", duration=pose_t[valid])],
                     columns=rr.Points2D.columns(positions=screen[valid]))
    counts["/footprint/measured"] = int(valid.sum())
    if d["truth"]:
        tt = _times(d["truth"])[::2]
        txy = np.array([list(m.eta)[:2] for _, m in d["truth"]])[::2]
        rec.send_columns("/footprint/truth", indexes=[rr.TimeColumn("sim_time", duration=tt)],
                         columns=rr.Points2D.columns(positions=np.column_stack([txy[:, 0], -txy[:, 1]])))
        counts["/footprint/truth"] = len(tt)

    dpsi = np.degrees(np.angle(np.exp(1j * (psi - ref[2]))))
    lim = np.full(len(pose_t), heading_limit_deg)
    _series(rec, "/heading", pose_t, np.column_stack([dpsi, lim, -lim]), ["heading error [deg]", "+limit", "-limit"],
            [(40, 100, 200), (220, 60, 60), (220, 60, 60)])
    counts["/heading"] = len(pose_t)

    ft, at = _times(d["force"]), _times(d["alloc"])
    fc = np.array([[m.wrench.force.x, m.wrench.force.y, m.wrench.torque.z] for _, m in d["force"]]).reshape(-1, 3)
    fa = {t: list(m.tau_allocated) for t, m in d["alloc"]}
    common = np.array([t for t in ft if t in fa])
    fc_by_t = dict(zip(ft, fc))
    for i, axis in enumerate(("fx", "fy", "mz")):
        vals = np.array([[fc_by_t[t][i], fa[t][i]] for t in common]).reshape(-1, 2)
        _series(rec, f"/force/{axis}", common, vals, ["control", "allocated"], [(40, 100, 200), (230, 140, 30)])
        counts[f"/force/{axis}"] = len(common)

    names = [th.name for th in d["setpoints"][0][1].thrusters] if d["setpoints"] else []
    st = _times(d["setpoints"])
    fb = {t: {th.name: th for th in m.thrusters} for t, m in d["feedback"]}
    for n in names:
        cmd = {t: next(th for th in m.thrusters if th.name == n) for t, m in d["setpoints"]}
        ts = np.array([t for t in st if t in fb])
        rpm = np.array([[cmd[t].rpm, fb[t][n].rpm] for t in ts]).reshape(-1, 2)
        az = np.degrees(np.array([[cmd[t].azimuth_rad, fb[t][n].azimuth_rad] for t in ts]).reshape(-1, 2))
        _series(rec, f"/thrusters/{n}/rpm", ts, rpm, ["command", "actual"], [(40, 100, 200), (230, 140, 30)])
        _series(rec, f"/thrusters/{n}/azimuth_deg", ts, az, ["command", "actual"], [(40, 100, 200), (230, 140, 30)])
        counts[f"/thrusters/{n}/rpm"] = counts[f"/thrusters/{n}/azimuth_deg"] = len(ts)

    ot = _times(d["observer"])
    est = np.array([list(m.eta_hat) for _, m in d["observer"]]).reshape(-1, 3)
    meas = {t: (m.x_m, m.y_m, m.yaw_rad) for t, m in d["pose"]}
    mm = np.array([meas.get(t, (math.nan,) * 3) for t in ot]).reshape(-1, 3)
    for i, (axis, scale) in enumerate((("x", 1.0), ("y", 1.0), ("heading", 180.0 / math.pi))):
        _series(rec, f"/observer/{axis}", ot, np.column_stack([mm[:, i], est[:, i]]) * scale,
                ["measured", "estimate"], [(120, 120, 120), (40, 100, 200)])
        counts[f"/observer/{axis}"] = len(ot)

    et = _times(d["env"])
    _series(rec, "/environment/wave_elevation_m", et, [m.wave_elevation_m for _, m in d["env"]], ["wave elevation [m]"])
    _series(rec, "/environment/current_m_s", et,
            np.array([[m.current_speed_m_s, m.carriage_speed_m_s] for _, m in d["env"]]).reshape(-1, 2),
            ["current [m/s]", "carriage [m/s]"])
    counts["/environment/wave_elevation_m"] = counts["/environment/current_m_s"] = len(et)

    _series(rec, "/allocation/feasible", at, [1.0 if m.feasible else 0.0 for _, m in d["alloc"]], ["feasible"])
    _series(rec, "/allocation/solve_time_ms", at, [1e3 * m.solve_time_s for _, m in d["alloc"]], ["solve time [ms]"])
    counts["/allocation/feasible"] = counts["/allocation/solve_time_ms"] = len(at)

    sts = _times(status)
    ind = np.array([[m.radius_m, m.radius_max_m, m.rms_radius_m, math.degrees(m.heading_error_max_rad)]
                    for _, m in status]).reshape(-1, 4)
    _series(rec, "/dnv", sts, ind, ["r [m]", "r_max [m]", "RMS_r [m]", "|dpsi|_max [deg]"])
    counts["/dnv"] = len(sts)

    rrd.parent.mkdir(parents=True, exist_ok=True)
    rec.save(str(rrd), default_blueprint=blueprint(names))
    rec.flush()
    rec.disconnect()
    return counts


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="dp view", description="a run as a Rerun recording (with its blueprint)")
    p.add_argument("run", type=Path, help="a bag (.mcap) or a run directory")
    p.add_argument("--save", type=Path, default=None, help="the .rrd to write (default: next to the bag, run.rrd)")
    p.add_argument("--web", action="store_true", help="serve Rerun's web viewer on 127.0.0.1 only")
    p.add_argument("--web-port", type=int, default=19090)
    args = p.parse_args(argv)
    try:
        bag = bag_of(args.run)
        rrd = args.save or bag.parent.parent / "run.rrd"
        counts = build_recording(bag, rrd)
    except (BagError, OSError) as exc:
        print(f"dp view: {exc}", file=sys.stderr)
        return 2
    print(f"dp view: {rrd} ({len(counts)} entities, {sum(counts.values())} samples)")
    if args.web:
        # the CLI binds where it is told; the Python servers would bind 0.0.0.0
        cmd = [str(Path(sys.executable).with_name("rerun")), "--web-viewer", "--bind", "127.0.0.1",
               "--web-viewer-port", str(args.web_port), str(rrd)]
        print(f"dp view: web viewer on http://127.0.0.1:{args.web_port}/ (Ctrl-C ends it)")
        return subprocess.call(cmd)
    return 0


if __name__ == "__main__":
    sys.exit(main())

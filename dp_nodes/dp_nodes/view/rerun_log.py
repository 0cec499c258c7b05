"""The Rerun recording of a run, defined once: entity paths, series, blueprint, and the messages →
samples conversion, for ``./dp view`` (a whole bag, column-wise) and the live rerun node
(``./dp run … --rerun``: the same recording while the run goes).

:class:`RunFrames` takes the graph's messages one at a time, in any order across topics (a live
subscriber gets them that way), and pairs what one sample needs by message stamp: control force
with allocated force, thruster command with feedback, observer estimate with the measurement. Each
sample goes into a per-entity column buffer; :meth:`RunFrames.flush` sends the buffers with
``send_columns`` (the view once at the end, the live node a few times a second), so logging costs
one call per entity and flush, not one per sample. Everything is on the ``sim_time`` timeline, in
integer nanoseconds of the message stamps.

Rerun's 2D views draw +y downwards: the footprint is logged with y negated so that tank +y (port
of the tank axis) is up on the screen.

No ROS import here: the view reads bags without ROS (mcap-ros2-support's decoded objects have the
same field names as the rclpy messages).
"""

from __future__ import annotations

import math
import socket
import sys
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any
from urllib.parse import urlsplit

import numpy as np
import rerun as rr
import rerun.blueprint as rrb

from static_tool.fields import dump_yaml, parse_yaml
from static_tool.kinematics import wrap_pi_scalar

APP_ID = "dp-stand"
TIMELINE = "sim_time"
#: The graph topics (graph.yaml keys) the recording is made of; their ``subscribers`` list the rerun node.
TOPIC_KEYS = ("pose", "truth", "observer", "control_force", "allocation", "setpoints", "feedback", "environment",
              "dp_status")
#: Without these a bag makes no recording.
REQUIRED_KEYS = ("pose", "dp_status")
TRUTH_EVERY = 2           # the true track: every 2nd truth message, counted from the first
PAIR_HORIZON_NS = 5 * 10**9  # a sample still unpaired this long (sim time) behind the newest stamp is settled
LIVE_FILE = "live.rrd"
DEFAULT_GRPC_PORT = 9876

BLUE, ORANGE, GREY, RED, GREEN = (40, 100, 200), (230, 140, 30), (120, 120, 120), (220, 60, 60), (60, 160, 60)
CMD_ACT = (["command", "actual"], [BLUE, ORANGE])
NAN3 = (math.nan, math.nan, math.nan)

#: Scalar entities whose series do not depend on the vessel: path → (series names, colours or None).
SERIES: dict[str, tuple[list[str], list[tuple[int, int, int]] | None]] = {
    "/heading": (["heading error [deg]", "+limit", "-limit"], [BLUE, RED, RED]),
    **{f"/force/{a}": (["control", "allocated"], [BLUE, ORANGE]) for a in ("fx", "fy", "mz")},
    **{f"/observer/{a}": (["measured", "estimate"], [GREY, BLUE]) for a in ("x", "y", "heading")},
    "/environment/wave_elevation_m": (["wave elevation [m]"], None),
    "/environment/current_m_s": (["current [m/s]", "carriage [m/s]"], None),
    "/allocation/feasible": (["feasible"], None),
    "/allocation/solve_time_ms": (["solve time [ms]"], None),
    "/dnv/radius_m": (["r [m]", "r_max [m]", "RMS_r [m]", "DNV limit [m]"], [BLUE, ORANGE, GREEN, RED]),
    "/dnv/heading_deg": (["|dpsi|_max [deg]", "limit [deg]"], [BLUE, RED]),
}
POINT_ENTITIES = ("/footprint/measured", "/footprint/truth")


def thruster_entities(name: str) -> tuple[str, str]:
    return f"/thrusters/{name}/rpm", f"/thrusters/{name}/azimuth_deg"


#: The footprint shows the track up to the time cursor, not only the position at it.
TRACK = rrb.VisibleTimeRange(TIMELINE, start=rrb.TimeRangeBoundary.infinite(), end=rrb.TimeRangeBoundary.cursor_relative())
#: Time series span the whole run (the viewer's default is a window around the cursor).
WHOLE_RUN = rrb.archetypes.TimeAxis(view_range=rrb.TimeRange(start=rrb.TimeRangeBoundary.infinite(),
                                                             end=rrb.TimeRangeBoundary.infinite()))


def _series(name: str, origin: str) -> rrb.TimeSeriesView:
    return rrb.TimeSeriesView(name=name, origin=origin, axis_x=WHOLE_RUN)


def blueprint(names: Sequence[str], footprint_bounds: tuple[float, float, float, float] | None = None) -> rrb.Blueprint:
    """The layout, for the thrusters ``names``: a view per entity (the footprint's holds the
    measured and true tracks up to the cursor, the DNV circle and the reference).
    ``footprint_bounds`` (x0, x1, y0, y1) in the footprint's screen coordinates [m] frames the
    whole track (:meth:`RunFrames.footprint_bounds`); without it the viewer fits what it shows."""
    thr = [_series(f"{n} rpm", thruster_entities(n)[0]) for n in names]
    az = [_series(f"{n} azimuth", thruster_entities(n)[1]) for n in names]
    bounds = None if footprint_bounds is None else rrb.VisualBounds2D(x_range=footprint_bounds[:2],
                                                                      y_range=footprint_bounds[2:])
    return rrb.Blueprint(
        rrb.Horizontal(
            rrb.Vertical(
                rrb.Spatial2DView(name="Footprint (tank, from above; red: DNV radius)", origin="/footprint",
                                  time_ranges=[TRACK], visual_bounds=bounds),
                _series("Heading vs limits", "/heading"),
                row_shares=[3, 2]),
            rrb.Vertical(
                rrb.Tabs(_series("Fx", "/force/fx"), _series("Fy", "/force/fy"), _series("Mz", "/force/mz"),
                         name="Control vs allocated force"),
                rrb.Tabs(*thr, name="rpm (command vs actual)"),
                rrb.Tabs(*az, name="azimuth (command vs actual)"),
                rrb.Tabs(_series("x", "/observer/x"), _series("y", "/observer/y"), _series("heading", "/observer/heading"),
                         name="Observer vs measurement")),
            rrb.Vertical(
                rrb.Tabs(_series("DNV radius", "/dnv/radius_m"), _series("DNV heading", "/dnv/heading_deg"),
                         name="DNV indicators"),
                _series("Wave elevation", "/environment/wave_elevation_m"),
                _series("Current / carriage", "/environment/current_m_s"),
                _series("Allocation feasible", "/allocation/feasible"),
                _series("Allocation solve time", "/allocation/solve_time_ms")),
            column_shares=[3, 3, 2]),
        rrb.TimePanel(timeline=TIMELINE), collapse_panels=True)


def _stamp(msg: Any) -> int:
    s = msg.header.stamp
    return int(s.sec) * 1_000_000_000 + int(s.nanosec)


class RunFrames:
    """Messages (graph topic key, message) in; Rerun samples out, per entity, on ``sim_time``.

    Stateful: the reference of the footprint and the heading is the first DP status's, the
    thrusters are the first set-points', pairs wait for their partner (at most
    :data:`PAIR_HORIZON_NS`). ``counts`` holds the samples made per entity. The DNV circle and
    the heading limits are the run's (``radius_limit_m`` [m], ``heading_limit_deg`` [deg]: its
    scenario's, :func:`dp_nodes.config.sections.evaluation_limits`).
    """

    def __init__(self, *recs: rr.RecordingStream, radius_limit_m: float, heading_limit_deg: float) -> None:
        self.recs = recs  # each gets every sample (the live node: a file and a viewer, apart)
        self.radius_limit_m = radius_limit_m
        self.heading_limit_deg = heading_limit_deg
        self.counts: dict[str, int] = {}
        self.seen: dict[str, int] = {}           # messages fed per topic key
        self.names: list[str] | None = None      # thrusters, from the first set-points
        self.ref: tuple[float, float, float] | None = None
        self._cols: dict[str, tuple[list[int], list[Any]]] = {}
        self._early_poses: list[tuple[int, float]] = []  # (t, psi) before the reference is known
        self._pose: dict[int, tuple[float, float, float]] = {}
        self._obs: dict[int, Any] = {}
        self._force: dict[int, Any] = {}
        self._alloc: dict[int, Any] = {}
        self._cmd: dict[int, Any] = {}
        self._fb: dict[int, Any] = {}
        self._newest = 0
        self._extent: tuple[float, float, float, float] | None = None  # of the footprint points
        self._pruned = 0
        self._handlers = {"pose": self._on_pose, "truth": self._on_truth, "observer": self._on_observer,
                          "control_force": self._on_force, "allocation": self._on_alloc, "setpoints": self._on_cmd,
                          "feedback": self._on_fb, "environment": self._on_env, "dp_status": self._on_status}
        for path, (names, colors) in SERIES.items():
            self._style(path, names, colors)

    # ------------------------------------------------------------------------------------------ #
    def feed(self, key: str, msg: Any) -> None:
        n = self.seen.get(key, 0)
        self.seen[key] = n + 1
        t = _stamp(msg)
        self._handlers[key](t, msg, n)
        if t > self._newest:
            self._newest = t
            if t - self._pruned >= 10**9:
                self._settle(t - PAIR_HORIZON_NS)
                self._pruned = t

    def wants(self, key: str) -> bool:
        """Whether the next message of ``key`` makes a sample (else :meth:`skip` it: the view then
        need not decode it)."""
        return key != "truth" or self.seen.get(key, 0) % TRUTH_EVERY == 0

    def skip(self, key: str) -> None:
        self.seen[key] = self.seen.get(key, 0) + 1

    def finish(self) -> None:
        """No more messages: settle every pending pair, then :meth:`flush`."""
        self._settle(None)
        self.flush()

    def flush(self) -> None:
        """Send the buffered samples, one ``send_columns`` per entity."""
        for path, (times, values) in self._cols.items():
            if not times:
                continue
            t = np.array(times, dtype=np.int64)
            v = np.array(values, dtype=float)
            if len(t) > 1 and np.any(t[1:] < t[:-1]):
                order = np.argsort(t, kind="stable")
                t, v = t[order], v[order]
            index = [rr.TimeColumn(TIMELINE, duration=t.astype("timedelta64[ns]"))]
            if path in POINT_ENTITIES:
                columns = rr.Points2D.columns(positions=v.reshape(-1, 2))
            else:
                columns = rr.Scalars.columns(scalars=v.reshape(len(t), -1))
            for rec in self.recs:
                rec.send_columns(path, indexes=index, columns=columns)
            times.clear()
            values.clear()

    # ------------------------------------------------------------------------------------------ #
    def _style(self, path: str, names: Sequence[str], colors: Sequence[tuple[int, int, int]] | None) -> None:
        self._static(path, rr.SeriesLines(names=list(names), colors=list(colors) if colors else None))

    def _static(self, path: str, archetype: Any) -> None:
        for rec in self.recs:
            rec.log(path, archetype, static=True)

    def footprint_bounds(self, margin: float = 0.08) -> tuple[float, float, float, float] | None:
        """(x0, x1, y0, y1) of the footprint's screen coordinates [m] framing the tracks so far, the
        DNV circle and the reference, square (equal scale on both axes), with a ``margin`` share."""
        if self.ref is None:
            return None
        r = self.radius_limit_m
        x0, x1 = self.ref[0] - r, self.ref[0] + r
        y0, y1 = -self.ref[1] - r, -self.ref[1] + r
        if self._extent is not None:
            x0, x1 = min(x0, self._extent[0]), max(x1, self._extent[1])
            y0, y1 = min(y0, self._extent[2]), max(y1, self._extent[3])
        half = 0.5 * max(x1 - x0, y1 - y0) * (1.0 + 2.0 * margin)
        cx, cy = 0.5 * (x0 + x1), 0.5 * (y0 + y1)
        return cx - half, cx + half, cy - half, cy + half

    def _add(self, path: str, t: int, value: Any) -> None:
        if path in POINT_ENTITIES:
            x, y = value
            e = self._extent
            self._extent = (x, x, y, y) if e is None else (min(e[0], x), max(e[1], x), min(e[2], y), max(e[3], y))
        col = self._cols.get(path)
        if col is None:
            col = self._cols[path] = ([], [])
        col[0].append(t)
        col[1].append(value)
        self.counts[path] = self.counts.get(path, 0) + 1

    def _settle(self, before: int | None) -> None:
        """Pairs older than ``before`` (all with None): observer rows without a measurement get NaN,
        forces and thrusters without a partner are dropped."""
        def old(d: dict[int, Any]) -> list[int]:
            return sorted(d) if before is None else sorted(t for t in d if t < before)

        for t in old(self._obs):
            self._observer_row(t, self._obs.pop(t), NAN3)
        for d in (self._pose, self._force, self._alloc, self._cmd, self._fb):
            for t in old(d):
                del d[t]

    def _heading_row(self, t: int, psi: float) -> None:
        assert self.ref is not None
        d = psi - self.ref[2]
        lim = self.heading_limit_deg
        self._add("/heading", t, (math.degrees(wrap_pi_scalar(d)), lim, -lim))

    def _observer_row(self, t: int, est: Any, meas: tuple[float, float, float]) -> None:
        for i, (axis, scale) in enumerate((("x", 1.0), ("y", 1.0), ("heading", 180.0 / math.pi))):
            self._add(f"/observer/{axis}", t, (meas[i] * scale, float(est[i]) * scale))

    # ------------------------------------------------------------------------------------------ #
    def _on_pose(self, t: int, m: Any, _n: int) -> None:
        x, y, psi = float(m.x_m), float(m.y_m), float(m.yaw_rad)
        if math.isfinite(x) and math.isfinite(y):  # dropouts are not drawn
            self._add("/footprint/measured", t, (x, -y))
        if self.ref is None:
            self._early_poses.append((t, psi))
        else:
            self._heading_row(t, psi)
        est = self._obs.pop(t, None)
        if est is not None:
            self._observer_row(t, est, (x, y, psi))
        else:
            self._pose[t] = (x, y, psi)

    def _on_observer(self, t: int, m: Any, _n: int) -> None:
        meas = self._pose.pop(t, None)
        if meas is not None:
            self._observer_row(t, m.eta_hat, meas)
        else:
            self._obs[t] = list(m.eta_hat)

    def _on_truth(self, t: int, m: Any, n: int) -> None:
        if n % TRUTH_EVERY == 0:
            eta = m.eta
            self._add("/footprint/truth", t, (float(eta[0]), -float(eta[1])))

    def _on_force(self, t: int, m: Any, _n: int) -> None:
        w = m.wrench
        fc = (w.force.x, w.force.y, w.torque.z)
        self._meet(t, fc, self._force, self._alloc, self._force_rows, first=True)

    def _on_alloc(self, t: int, m: Any, _n: int) -> None:
        self._add("/allocation/feasible", t, (1.0 if m.feasible else 0.0,))
        self._add("/allocation/solve_time_ms", t, (1e3 * m.solve_time_s,))
        self._meet(t, list(m.tau_allocated), self._alloc, self._force, self._force_rows, first=False)

    @staticmethod
    def _meet(t: int, value: Any, own: dict[int, Any], other: dict[int, Any],
              emit: Callable[[int, Any, Any], None], first: bool) -> None:
        """Pair ``value`` with the other stream's sample of stamp ``t``: emit both once both
        have come (``value`` first or second in ``emit``'s arguments), else keep it waiting."""
        partner = other.pop(t, None)
        if partner is None:
            own[t] = value
        elif first:
            emit(t, value, partner)
        else:
            emit(t, partner, value)

    def _force_rows(self, t: int, fc: Sequence[float], fa: Sequence[float]) -> None:
        for i, axis in enumerate(("fx", "fy", "mz")):
            self._add(f"/force/{axis}", t, (float(fc[i]), float(fa[i])))

    def _on_cmd(self, t: int, m: Any, _n: int) -> None:
        if self.names is None:
            self.names = [th.name for th in m.thrusters]
            for n in self.names:
                for path in thruster_entities(n):
                    self._style(path, *CMD_ACT)
        self._meet(t, {th.name: th for th in m.thrusters}, self._cmd, self._fb, self._thruster_rows, first=True)

    def _on_fb(self, t: int, m: Any, _n: int) -> None:
        self._meet(t, {th.name: th for th in m.thrusters}, self._fb, self._cmd, self._thruster_rows, first=False)

    def _thruster_rows(self, t: int, cmd: dict[str, Any], fb: dict[str, Any]) -> None:
        for n in self.names or ():
            c, a = cmd.get(n), fb.get(n)
            rpm, az = thruster_entities(n)
            self._add(rpm, t, (c.rpm if c else math.nan, a.rpm if a else math.nan))
            self._add(az, t, (math.degrees(c.azimuth_rad) if c else math.nan, math.degrees(a.azimuth_rad) if a else math.nan))

    def _on_env(self, t: int, m: Any, _n: int) -> None:
        self._add("/environment/wave_elevation_m", t, (m.wave_elevation_m,))
        self._add("/environment/current_m_s", t, (m.current_speed_m_s, m.carriage_speed_m_s))

    def _on_status(self, t: int, m: Any, _n: int) -> None:
        if self.ref is None:
            ref = [float(v) for v in m.eta_reference]
            self.ref = (ref[0], ref[1], ref[2])
            r = self.radius_limit_m
            circle = [[ref[0] + r * math.cos(a), -(ref[1] + r * math.sin(a))] for a in np.linspace(0.0, 2.0 * math.pi, 73)]
            self._static("/footprint/dnv_radius", rr.LineStrips2D([circle], colors=[RED]))
            self._static("/footprint/reference", rr.Points2D([[ref[0], -ref[1]]], radii=[0.004], colors=[GREEN],
                                                             labels=["reference"]))
            for tp, psi in self._early_poses:
                self._heading_row(tp, psi)
            self._early_poses.clear()
        self._add("/dnv/radius_m", t, (m.radius_m, m.radius_max_m, m.rms_radius_m, self.radius_limit_m))
        self._add("/dnv/heading_deg", t, (math.degrees(m.heading_error_max_rad), self.heading_limit_deg))


# ---------------------------------------------------------------------------------------------- #
# ./dp run --rerun: where the live stream goes (used by the runner before any node starts)


def _free_port(preferred: int) -> int:
    """``preferred`` if nothing listens there on 127.0.0.1, else a free port."""
    for port in (preferred, 0):
        with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
            try:
                s.bind(("127.0.0.1", port))
            except OSError:
                continue
            return int(s.getsockname()[1])
    raise OSError("no free TCP port on 127.0.0.1")


def _check_viewer(url: str) -> None:
    """A viewer must listen at ``url`` before the run starts (Rerun's client would wait for it at
    the stop, long after the run); else ``dp run`` ends with exit code 2 before starting anything."""
    u = urlsplit(url)
    problem = None
    if u.scheme not in ("rerun", "rerun+http", "rerun+https") or not u.hostname or u.path != "/proxy":
        problem = ("not a Rerun gRPC URL (like rerun+http://127.0.0.1:9876/proxy; a scenario right after --rerun is "
                   "taken for its URL: give the scenario first)")
    else:
        port = u.port or (443 if u.scheme == "rerun+https" else DEFAULT_GRPC_PORT)
        try:
            socket.create_connection((u.hostname, port), timeout=2.0).close()
        except OSError as exc:
            problem = (f"no Rerun viewer listens at {u.hostname}:{port} ({exc.strerror or exc}); start it first "
                       "(.venv/bin/rerun), or give --rerun without a URL to serve the stream")
    if problem:
        print(f"dp run: --rerun {url}: {problem}", file=sys.stderr)
        raise SystemExit(2)


def live_setup(target: str, graph_file: Path, out: Path, nodes: Sequence[str]) -> tuple[Path, tuple[str, ...], list[str]]:
    """For ``./dp run --rerun [URL]`` (``target`` "serve" without a URL): the run's graph file
    (``graph_file`` with the rerun node added to ``nodes``, the clock driver's list of whom it
    waits for: RUN_DIR/graph.yaml), the nodes to start (the rerun node first: its start-up, Rerun's
    import, overlaps the others') and the rerun node's arguments. Prints where the stream goes."""
    live = out / LIVE_FILE
    if target == "serve":
        port = _free_port(DEFAULT_GRPC_PORT)
        url = f"rerun+http://127.0.0.1:{port}/proxy"
        args = ["--serve-port", str(port), "--save", str(live)]
        where = (f"serving it on {url} (127.0.0.1 only) while the run goes; watch with `.venv/bin/rerun {url}` or in the "
                 f"browser with `.venv/bin/rerun --web-viewer --bind 127.0.0.1 {url}`")
    else:
        url = target
        _check_viewer(url)
        args = ["--connect", url, "--save", str(live)]
        where = f"sending it to the viewer at {url}"
    raw = parse_yaml(Path(graph_file).read_text(encoding="utf-8"))
    raw["nodes"] = ["rerun", *(n for n in raw["nodes"] if n != "rerun")]
    run_graph = out / "graph.yaml"
    run_graph.write_text(f"# the graph of this run: {graph_file} with the live rerun node (./dp run --rerun)\n"
                         + dump_yaml(raw), encoding="utf-8")
    print(f"dp run: live Rerun recording: {where}; saved to {live}", file=sys.stderr)
    return run_graph, ("rerun", *[n for n in nodes if n != "rerun"]), args

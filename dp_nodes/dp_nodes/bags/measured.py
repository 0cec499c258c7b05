"""Any bag of a stand run into a :class:`sim_plant.validation.measured.MeasuredRun`, without ROS.

What a measured run needs is on three topics: ``/qualisys/pose``, ``/acs/feedback`` and (when
recorded) ``/acs/setpoints``. Everything else — the simulator's ``/sim/*``, this project's
``dp_run`` metadata — may be missing. Read with ``rosbags`` (an independent rosbag2
implementation): a rosbag2 directory (``metadata.yaml``, any file names, split files, mcap or
sqlite3 storage), a single ``.mcap`` or ``.db3`` file, or a run directory of this project
(``RUN/bag/``). The bag is opened read-only and never changed.

Times are the messages' header stamps (the time each sample was taken or received), from any
epoch: t = stamp − the first stamp of pose or feedback. Jitter is kept; out-of-order samples are
sorted and exact duplicates dropped (both reported in ``notes``); frames the camera flagged invalid
or that hold a non-finite pose stay as invalid rows.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from pathlib import Path
from typing import Any

import numpy as np

from sim_plant.validation.measured import ActuatorSeries, MeasuredRun, PoseSeries

from ..config.graph import load_graph
from .read import BagError

NS = 1_000_000_000
#: A pause in a stream longer than this is reported as a gap [s] (the stand streams at 10 Hz).
GAP_S = 0.3


def _topic(key: str) -> str:
    return load_graph().topic(key).name


def bag_location(path: str | Path) -> Path:
    """What rosbags opens for ``path``: a rosbag2 directory, or one ``.mcap`` / ``.db3`` file.

    Accepts a rosbag2 directory (with ``metadata.yaml``), a project run directory (``RUN/bag/``),
    a directory holding exactly one bag file, or the file itself.
    """
    p = Path(path)
    if p.is_file():
        if p.suffix not in (".mcap", ".db3"):
            raise BagError(f"{p}: not a bag (expected a .mcap or .db3 file, or a rosbag2 directory)")
        return p
    if not p.is_dir():
        raise BagError(f"{p}: no such bag file or directory")
    for cand in (p, p / "bag"):
        if (cand / "metadata.yaml").is_file():
            return cand
    files = sorted([*p.glob("*.mcap"), *p.glob("*.db3"), *p.glob("bag/*.mcap")])
    if len(files) == 1:
        return files[0]
    if not files:
        raise BagError(f"{p}: no metadata.yaml and no .mcap or .db3 file in this directory")
    raise BagError(f"{p}: {len(files)} bag files and no metadata.yaml (pass one file: {files[0].name}, ...)")


def _stamp_ns(msg: Any, log_time_ns: int) -> int:
    """The header stamp [ns]; the log time for a message stamped 0 (a writer that never stamped)."""
    st = msg.header.stamp
    ns = int(st.sec) * NS + int(st.nanosec)
    return ns if ns > 0 else log_time_ns


def read_messages(path: str | Path, topics: Iterable[str]) -> dict[str, list[tuple[int, Any]]]:
    """(header stamp [ns, the recording's own epoch], decoded message) per topic, as stored."""
    from rosbags.highlevel import AnyReader, AnyReaderError

    where = bag_location(path)
    wanted = list(topics)
    out: dict[str, list[tuple[int, Any]]] = {t: [] for t in wanted}
    try:
        with AnyReader([where]) as reader:
            conns = [c for c in reader.connections if c.topic in out]
            for conn, log_ns, raw in reader.messages(connections=conns):
                msg = reader.deserialize(raw, conn.msgtype)
                out[conn.topic].append((_stamp_ns(msg, log_ns), msg))
    except AnyReaderError as exc:
        text = str(exc)
        if "magic" in text.lower() or "summary" in text.lower() or "index" in text.lower():
            raise BagError(f"{where}: the bag is truncated or unindexed ({text}); "
                           f"./dp bag repair {where} writes a readable copy beside it") from exc
        raise BagError(f"{where}: cannot read the bag ({text})") from exc
    except (OSError, ValueError, KeyError) as exc:
        raise BagError(f"{where}: cannot read the bag ({type(exc).__name__}: {exc})") from exc
    return out


def _ordered(samples: list[tuple[int, Any]], label: str, notes: list[str]) -> list[tuple[int, Any]]:
    """Sorted by stamp, exact duplicate stamps dropped (the first kept); both reported."""
    stamps = [t for t, _ in samples]
    if any(b < a for a, b in zip(stamps, stamps[1:])):
        notes.append(f"{label}: stamps out of order, sorted")
    s = sorted(samples, key=lambda item: item[0])
    kept = [s[0]] if s else []
    for item in s[1:]:
        if item[0] > kept[-1][0]:
            kept.append(item)
    if len(kept) < len(s):
        notes.append(f"{label}: {len(s) - len(kept)} samples with a repeated stamp dropped")
    return kept


def _gaps(t: np.ndarray, label: str, notes: list[str]) -> None:
    d = np.diff(t)
    big = d > GAP_S
    if np.any(big):
        notes.append(f"{label}: {int(big.sum())} gaps over {GAP_S:g} s (longest {float(d.max()):.2f} s)")


def _seconds(samples: list[tuple[int, Any]], t0_ns: int) -> np.ndarray:
    return np.array([ns - t0_ns for ns, _ in samples], dtype=float) / NS


def dropped_frames(frame: np.ndarray) -> tuple[int, int]:
    """(frames missing, the stream's step) of a frame counter (u32, wraps). QTM streaming at a
    fraction of its camera rate numbers the frames it sends 10, 20, 30 …: the step is the most
    common increment, and a jump of k steps is k − 1 frames missing."""
    jumps = np.diff(frame) % (1 << 32)
    up = jumps[jumps > 0]
    if up.size == 0:
        return 0, 1
    values, counts = np.unique(up, return_counts=True)
    step = int(values[counts.argmax()])
    return int(np.sum(np.maximum(up // step - 1, 0))), step


def _pose(samples: list[tuple[int, Any]], t0_ns: int, notes: list[str]) -> PoseSeries:
    n = len(samples)
    eta = np.full((n, 3), np.nan)
    valid = np.zeros(n, dtype=bool)
    frame = np.zeros(n, dtype=np.int64)
    resid = np.full(n, np.nan)
    non_finite = 0
    for k, (_, m) in enumerate(samples):
        row = (float(m.x_m), float(m.y_m), float(m.yaw_rad))
        ok = bool(m.valid) and all(math.isfinite(v) for v in row)
        non_finite += bool(m.valid) and not ok
        valid[k] = ok
        if ok:
            eta[k] = row
        frame[k] = int(m.frame_number)
        resid[k] = float(m.residual_m)
    t = _seconds(samples, t0_ns)
    if (~valid).any():
        notes.append(f"pose: {int((~valid).sum())} of {n} frames invalid"
                     + (f" ({non_finite} flagged valid but not finite)" if non_finite else ""))
    dropped, step = dropped_frames(frame)
    if dropped and np.any(frame != 0):
        every = f"; the stream sends every {step}th camera frame" if step > 1 else ""
        notes.append(f"pose: {dropped} frames missing (frame-counter gaps{every})")
    _gaps(t, "pose", notes)
    return PoseSeries(t, eta, valid, frame, resid)


def _actuators(samples: list[tuple[int, Any]], names: tuple[str, ...], t0_ns: int, label: str, where: Path,
               notes: list[str]) -> ActuatorSeries:
    index = {name: i for i, name in enumerate(names)}
    m = len(samples)
    rpm = np.zeros((m, len(names)))
    az = np.zeros((m, len(names)))
    status = np.zeros((m, len(names)), dtype=np.int64)
    for k, (stamp, msg) in enumerate(samples):
        got = [th.name for th in msg.thrusters]
        if sorted(got) != sorted(names):
            raise BagError(f"{where}: {label} at t = {(stamp - t0_ns) / NS:.3f} s names thrusters {got}, "
                           f"the run's are {list(names)}")
        for th in msg.thrusters:
            i = index[th.name]
            rpm[k, i] = float(th.rpm)
            az[k, i] = float(th.azimuth_rad)
            status[k, i] = int(getattr(th, "status", 0))
    t = _seconds(samples, t0_ns)
    finite = np.isfinite(rpm).all(axis=1) & np.isfinite(az).all(axis=1)
    if not finite.all():
        notes.append(f"{label}: {int((~finite).sum())} samples with a non-finite rpm or angle dropped")
        t, rpm, az, status = t[finite], rpm[finite], az[finite], status[finite]
    _gaps(t, label, notes)
    return ActuatorSeries(t, rpm, az, status)


def read_measured_run(path: str | Path, *, name: str | None = None) -> MeasuredRun:
    """The measured run in a bag (see the module docstring for what is accepted).

    Raises
    ------
    BagError
        One line naming the bag and what is wrong: no pose or no actuator feedback, thrusters
        that change names, a truncated file (with the ``./dp bag repair`` command).
    """
    where = bag_location(path)
    pose_t, fb_t, sp_t = _topic("pose"), _topic("feedback"), _topic("setpoints")
    raw = read_messages(where, (pose_t, fb_t, sp_t))
    missing = [t for t in (pose_t, fb_t) if not raw[t]]
    if missing:
        raise BagError(f"{where}: no messages on {', '.join(missing)} (a measured run needs the motion-capture pose "
                       f"and the actuators' feedback)")
    notes: list[str] = []
    pose_s = _ordered(raw[pose_t], "pose", notes)
    fb_s = _ordered(raw[fb_t], "feedback", notes)
    sp_s = _ordered(raw[sp_t], "setpoints", notes) if raw[sp_t] else []
    t0 = min(pose_s[0][0], fb_s[0][0])  # [ns]
    names = tuple(th.name for th in fb_s[0][1].thrusters)
    if len(set(names)) != len(names) or not names:
        raise BagError(f"{where}: {fb_t} names thrusters {list(names)} (expected each once)")
    pose = _pose(pose_s, t0, notes)
    feedback = _actuators(fb_s, names, t0, "feedback", where, notes)
    setpoints = _actuators(sp_s, names, t0, "setpoints", where, notes) if sp_s else None
    if setpoints is None:
        notes.append(f"no {sp_t}: the actuator model cannot be checked")
    try:
        return MeasuredRun(name=name or _run_name(where), source=str(where), thruster_names=names, pose=pose,
                           feedback=feedback, setpoints=setpoints, t0_epoch_s=t0 / NS, notes=tuple(notes))
    except ValueError as exc:
        raise BagError(f"{where}: {exc}") from exc


def _run_name(where: Path) -> str:
    """RUN for RUN/bag and RUN/bag/bag_0.mcap; the directory's or the file's own name otherwise."""
    if where.is_file():
        return where.parent.parent.name if where.parent.name == "bag" else where.stem
    return where.parent.name if where.name == "bag" else where.name

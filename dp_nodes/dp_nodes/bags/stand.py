"""A measured run written as the real stand records it: a rosbag2 directory ``NAME/`` holding
``NAME_0.mcap`` (and ``NAME_1.mcap`` … when split) beside ``metadata.yaml``, with only the three
topics a stand run has (``/qualisys/pose``, ``/acs/feedback``, ``/acs/setpoints``), header stamps
on the wall clock (``epoch_s`` + t), and no metadata of this project. What
:func:`dp_nodes.bags.measured.read_measured_run` reads back; the hidden-effect datasets and the
tests use it to stand in for the stand.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

from mcap.writer import CompressionType, Writer

# the CDR encoder mcap_ros2.writer.Writer uses; that writer cannot give a channel rosbag2's QoS metadata
from mcap_ros2._dynamic import serialize_dynamic

from sim_plant.validation.measured import ActuatorSeries, MeasuredRun

from ..config.graph import TopicSpec, load_graph
from .files import TopicCount, qos_yaml, rosbag2_metadata
from .read import NS
from .schema import schema_text


def _stamp(ns: int) -> dict[str, int]:
    return {"sec": ns // NS, "nanosec": ns % NS}


def _ns(epoch_ns: int, t_s: float) -> int:
    return epoch_ns + int(round(t_s * NS))


def _pose_messages(run: MeasuredRun, epoch_ns: int) -> list[tuple[int, dict]]:
    p = run.pose
    out = []
    for k in range(p.count):
        t = _ns(epoch_ns, float(p.t_s[k]))
        valid = bool(p.valid[k])
        x, y, psi = (float(v) for v in p.eta_tank[k]) if valid else (0.0, 0.0, 0.0)
        resid = float(p.residual_m[k])
        out.append((t, {"header": {"stamp": _stamp(t), "frame_id": "tank"}, "frame_number": int(p.frame_number[k]) % (1 << 32),
                        "camera_time_s": float(p.t_s[k]), "x_m": x, "y_m": y, "z_m": 0.0, "roll_rad": 0.0,
                        "pitch_rad": 0.0, "yaw_rad": psi, "residual_m": resid if math.isfinite(resid) else 0.0,
                        "valid": valid}))
    return out


def _actuator_messages(series: ActuatorSeries, names: tuple[str, ...], epoch_ns: int,
                       feedback: bool) -> list[tuple[int, dict]]:
    out = []
    for k in range(series.count):
        t = _ns(epoch_ns, float(series.t_s[k]))
        items = []
        for i, name in enumerate(names):
            item = {"name": name, "rpm": float(series.rpm[k, i]), "azimuth_rad": float(series.azimuth_rad[k, i])}
            if feedback:
                item["status"] = int(series.status[k, i])
            items.append(item)
        out.append((t, {"header": {"stamp": _stamp(t), "frame_id": "body"}, "thrusters": items}))
    return out


Stream = tuple[TopicSpec, list[tuple[int, dict]]]


def write_mcap(path: Path, streams: list[Stream], messages: list[tuple[int, int, dict]], *,
               metadata: dict[str, dict[str, str]] | None = None, library: str = "dp-stand stand bag") -> None:
    """One MCAP file: every stream's channel (with rosbag2's QoS metadata), then ``messages`` as
    (stamp = log time [ns], stream index, message as a dict), CDR-encoded from the ros2msg schemas."""
    encoders: dict[int, Any] = {}
    with open(path, "wb") as fh:
        writer = Writer(fh, compression=CompressionType.ZSTD)
        writer.start(profile="ros2", library=library)
        channels = {}
        for j, (spec, _) in enumerate(streams):
            text = schema_text(spec.type)
            sid = writer.register_schema(spec.type, "ros2msg", text.encode())
            channels[j] = writer.register_channel(spec.name, "cdr", sid, {"offered_qos_profiles": qos_yaml(spec.qos)})
            encoders[j] = serialize_dynamic(spec.type, text)[spec.type]
        for name, record in (metadata or {}).items():
            writer.add_metadata(name, record)
        for ns, i, msg in messages:
            writer.add_message(channels[i], log_time=ns, data=encoders[i](msg), publish_time=ns)
        writer.finish()


def write_stand_bag(run: MeasuredRun, directory: str | Path, *, epoch_s: float = 1.7e9,
                    split_s: float | None = None) -> Path:
    """Write ``run`` as a stand bag directory (see the module docstring); returns the directory.

    ``split_s``: start a new file every so many seconds of the run (rosbag2's split by duration).
    The log time of each message is its stamp.
    """
    out = Path(directory)
    out.mkdir(parents=True, exist_ok=False)
    graph = load_graph()
    epoch_ns = int(round(epoch_s * NS))
    streams: list[Stream] = [
        (graph.topic("pose"), _pose_messages(run, epoch_ns)),
        (graph.topic("feedback"), _actuator_messages(run.feedback, run.thruster_names, epoch_ns, True))]
    if run.setpoints is not None:
        streams.append((graph.topic("setpoints"),
                        _actuator_messages(run.setpoints, run.thruster_names, epoch_ns, False)))
    merged = sorted(((t, i, msg) for i, (_, msgs) in enumerate(streams) for t, msg in msgs), key=lambda x: (x[0], x[1]))
    t_first = merged[0][0]
    split_ns = int(round(split_s * NS)) if split_s else 0
    parts: dict[int, list[tuple[int, int, dict]]] = {}
    for item in merged:
        parts.setdefault((item[0] - t_first) // split_ns if split_ns else 0, []).append(item)
    files: list[tuple[str, int, int, int]] = []
    for k, (_, items) in enumerate(sorted(parts.items())):
        name = f"{out.name}_{k}.mcap"
        write_mcap(out / name, streams, items)
        files.append((name, items[0][0], items[-1][0], len(items)))
    topics = [TopicCount(spec.name, spec.type, qos_yaml(spec.qos), len(msgs)) for spec, msgs in streams]
    (out / "metadata.yaml").write_text(rosbag2_metadata(files, topics, files[0][1], files[-1][2]), encoding="utf-8")
    return out

"""Bag files without ROS: rosbag2's ``metadata.yaml`` for a bag directory, and ``repair`` of an MCAP
whose writer died before its summary (``./dp bag repair BAG``).

The recorder closes a chunk every few seconds of sim time, so after a SIGKILL the file holds every
message up to its last closed chunk; ``repair`` reads those records sequentially, drops a torn
last record, and writes the same schemas, channels, messages and metadata again with a summary
and index. The damaged original is kept beside it (``*.mcap.damaged``): nothing is lost.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path

from mcap.exceptions import McapError
from mcap.reader import make_reader
from mcap.records import Channel, Message, Metadata, Schema
from mcap.stream_reader import StreamReader
from mcap.writer import CompressionType, Writer

from static_tool.fields import dump_yaml, parse_yaml

from ..config.graph import QosSpec


@dataclass(frozen=True)
class TopicCount:
    name: str
    type: str
    qos_yaml: str  # rosbag2 v9 ``offered_qos_profiles`` string
    count: int


def qos_yaml(spec: QosSpec) -> str:
    """rosbag2 (v9) ``offered_qos_profiles`` string for one publisher of ``spec``."""
    inf = "    sec: 9223372036\n    nsec: 854775807\n"
    return ("- history: keep_last\n"
            f"  depth: {spec.depth}\n"
            f"  reliability: {spec.reliability}\n"
            f"  durability: {spec.durability}\n"
            f"  deadline:\n{inf}  lifespan:\n{inf}  liveliness: automatic\n"
            f"  liveliness_lease_duration:\n{inf}  avoid_ros_namespace_conventions: false")


def rosbag2_metadata(file_name: str | Sequence[tuple[str, int, int, int]], topics: Iterable[TopicCount], start_ns: int,
                     end_ns: int) -> str:
    """rosbag2's ``metadata.yaml`` (version 9) for an MCAP bag directory: one file named
    ``file_name``, or split files given as (name, first stamp [ns], last stamp [ns], messages)."""
    topics = list(topics)
    total = sum(t.count for t in topics)
    if isinstance(file_name, str):
        files = [(file_name, start_ns, end_ns, total)]
    else:
        files = list(file_name)
    info = {
        "version": 9, "storage_identifier": "mcap",
        "duration": {"nanoseconds": end_ns - start_ns}, "starting_time": {"nanoseconds_since_epoch": start_ns},
        "message_count": total,
        "topics_with_message_count": [
            {"topic_metadata": {"name": t.name, "type": t.type, "serialization_format": "cdr",
                                "offered_qos_profiles": parse_yaml(t.qos_yaml) or [], "type_description_hash": ""},
             "message_count": t.count} for t in topics],
        "compression_format": "", "compression_mode": "",
        "relative_file_paths": [f[0] for f in files],
        "files": [{"path": name, "starting_time": {"nanoseconds_since_epoch": a},
                   "duration": {"nanoseconds": b - a}, "message_count": n} for name, a, b, n in files],
        "custom_data": {}, "ros_distro": "jazzy",
    }
    return dump_yaml({"rosbag2_bagfile_information": info})


def has_summary(path: Path) -> bool:
    with open(path, "rb") as f:
        try:
            return make_reader(f).get_summary() is not None
        except McapError:
            return False


def repair(path: Path) -> tuple[int, bool]:
    """Rewrite ``path`` with a summary from its complete records: (messages kept, was it damaged?).
    A bag that already has its summary is left as it is."""
    if has_summary(path):
        return -1, False
    schemas: dict[int, Schema] = {}
    channels: dict[int, Channel] = {}
    messages: list[Message] = []
    metadata: list[Metadata] = []
    with open(path, "rb") as f:
        try:
            for record in StreamReader(f, skip_magic=False).records:
                if isinstance(record, Schema):
                    schemas[record.id] = record
                elif isinstance(record, Channel):
                    channels[record.id] = record
                elif isinstance(record, Message):
                    messages.append(record)
                elif isinstance(record, Metadata):
                    metadata.append(record)
        except (McapError, EOFError, ValueError, OSError):
            pass  # the torn end of the file: everything before it is complete
    damaged = path.with_suffix(path.suffix + ".damaged")
    path.replace(damaged)
    with open(path, "wb") as out:
        w = Writer(out, compression=CompressionType.ZSTD)
        w.start(profile="ros2", library="dp-stand bag repair")
        sid = {k: w.register_schema(s.name, s.encoding, s.data) for k, s in schemas.items()}
        cid = {k: w.register_channel(c.topic, c.message_encoding, sid.get(c.schema_id, 0), dict(c.metadata))
               for k, c in channels.items()}
        for md in metadata:
            w.add_metadata(md.name, dict(md.metadata))
        for m in sorted(messages, key=lambda m: m.log_time):
            w.add_message(cid[m.channel_id], log_time=m.log_time, data=m.data, publish_time=m.publish_time,
                          sequence=m.sequence)
        w.finish()
    counts: dict[int, int] = {}
    for m in messages:
        counts[m.channel_id] = counts.get(m.channel_id, 0) + 1
    topics = [TopicCount(c.topic, schemas[c.schema_id].name if c.schema_id in schemas else "",
                         c.metadata.get("offered_qos_profiles", ""), counts.get(k, 0)) for k, c in channels.items()]
    times = [m.log_time for m in messages] or [0]
    (path.parent / "metadata.yaml").write_text(rosbag2_metadata(path.name, topics, min(times), max(times)),
                                               encoding="utf-8")
    return len(messages), True


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="dp bag", description="bag tools")
    sub = p.add_subparsers(dest="cmd", required=True)
    r = sub.add_parser("repair", help="give a bag whose recorder died its summary back (keeps the original)")
    r.add_argument("bag", type=Path, help="the .mcap, or its run or bag directory")
    args = p.parse_args(argv)
    bag = args.bag
    if bag.is_dir():
        bag = next((c for c in (bag / "bag" / "bag_0.mcap", bag / "bag_0.mcap") if c.is_file()), bag / "bag_0.mcap")
    if not bag.is_file():
        print(f"dp bag: {bag}: no such bag", file=sys.stderr)
        return 2
    n, damaged = repair(bag)
    if not damaged:
        print(f"dp bag: {bag} is complete (it has its summary); nothing to do")
    else:
        print(f"dp bag: {bag} repaired: {n} messages kept; the damaged original is {bag}.damaged")
    return 0


if __name__ == "__main__":
    sys.exit(main())

"""Reading a run's MCAP back without ROS: the mcap reader with mcap-ros2-support's CDR decoder.

Arrays are in sim time [s] and SI, as the messages define them."""

from __future__ import annotations

import json
from collections.abc import Iterable, Iterator
from pathlib import Path
from typing import Any

from mcap.exceptions import McapError
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory

NS = 1_000_000_000


class BagError(ValueError):
    """A bag that cannot be used: unreadable, or missing a topic the caller needs (named)."""


class TruncatedBag(BagError):
    """A bag whose writer died before its summary and index: ``./dp bag repair`` gives them back."""


def iter_decoded(path: str | Path, topics: Iterable[str] | None = None) -> Iterator[tuple[str, float, Any]]:
    """(topic, log time [s], decoded message) in log-time order."""
    p = Path(path)
    try:
        fh = open(p, "rb")
    except OSError as exc:
        raise BagError(f"{p}: cannot open the bag ({exc.strerror})") from exc
    with fh:
        reader = make_reader(fh, decoder_factories=[DecoderFactory()])
        for _, channel, message, decoded in reader.iter_decoded_messages(
                topics=list(topics) if topics is not None else None, log_time_order=True):
            yield channel.topic, message.log_time / NS, decoded


def read_topics(path: str | Path, topics: Iterable[str], *, required: Iterable[str] = ()) -> dict[str, list[tuple[float, Any]]]:
    """Every message of ``topics``; a topic in ``required`` without messages is a :class:`BagError`."""
    wanted = list(topics)
    out: dict[str, list[tuple[float, Any]]] = {t: [] for t in wanted}
    for topic, t, msg in iter_decoded(path, wanted):
        out[topic].append((t, msg))
    empty = [t for t in required if not out.get(t)]
    if empty:
        raise BagError(f"{path}: no messages on {', '.join(empty)} (the bag lacks topics this needs)")
    return out


def topic_counts(path: str | Path) -> dict[str, int]:
    """Message count per topic from the summary statistics (0 for channels without messages)."""
    with open(path, "rb") as fh:
        reader = make_reader(fh)
        summary = reader.get_summary()
        if summary is None or summary.statistics is None:
            raise BagError(f"{path}: the bag has no summary (was the recorder killed? see ./dp bag repair)")
        counts = summary.statistics.channel_message_counts
        return {ch.topic: counts.get(cid, 0) for cid, ch in summary.channels.items()}


def bag_of(path: Path) -> Path:
    """A bag file, or a run directory holding ``bag/bag_0.mcap``."""
    if path.is_dir():
        for cand in (path / "bag" / "bag_0.mcap", path / "bag_0.mcap"):
            if cand.is_file():
                return cand
        raise BagError(f"{path}: no bag/bag_0.mcap in this run directory")
    if not path.is_file():
        raise BagError(f"{path}: no such bag")
    return path


def bag_topics(bag: Path) -> list[str]:
    """The topics of a bag's channels (from its summary; none without one — ``./dp bag repair``)."""
    with open(bag, "rb") as f:
        summary = make_reader(f).get_summary()
    return sorted({ch.topic for ch in summary.channels.values()}) if summary is not None else []


def run_record(bag: Path) -> dict[str, str]:
    """The MCAP metadata record ``dp_run`` of a run (:mod:`dp_nodes.loop.run_metadata`: scenario,
    scenario file, vessel file, seed, versions), with its scenario."""
    with open(bag, "rb") as f:
        try:
            for record in make_reader(f).iter_metadata():
                if record.name == "dp_run" and "scenario_yaml" in record.metadata:
                    return dict(record.metadata)
        except (McapError, EOFError) as exc:
            raise TruncatedBag(f"{bag}: the bag is truncated or unindexed ({exc}); ./dp bag repair {bag} "
                               "writes a readable copy beside it") from exc
    raise BagError(f"{bag}: no dp_run metadata with the scenario (not a dp-stand run?)")


def project_bag(path: Path) -> Path | None:
    """The .mcap of a run this project recorded (it has the ``dp_run`` record), None for any other
    bag (a stand bag); :class:`TruncatedBag` when the file cannot say (``./dp bag repair``)."""
    try:
        bag = bag_of(Path(path))
    except BagError:
        return None
    try:
        run_record(bag)
    except TruncatedBag:
        raise
    except BagError:
        return None
    return bag


def scenario_of_bag(bag: Path) -> dict:
    """The scenario a run was made with, from its MCAP metadata record ``dp_run``."""
    return json.loads(run_record(bag)["scenario_yaml"])

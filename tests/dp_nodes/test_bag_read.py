"""dp_nodes.bags.read returns every message of a bag: message for message against an independent
reader (rosbags: its own MCAP parser, its own CDR decoder built from the bag's ros2msg schemas),
and every topic of the reference runs complete (rate × duration + 1 messages, consecutive stamps)."""

from __future__ import annotations

import dataclasses
import functools
import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from rosbags.rosbag2 import Reader
from rosbags.typesys import Stores, get_types_from_msg, get_typestore

from dp_nodes.bags.read import iter_decoded, read_topics, topic_counts
from dp_nodes.config.graph import load_graph
from dp_nodes.config.scenario import load_scenario
from dp_nodes.loop.lockstep import NS

BAGS = Path(__file__).resolve().parents[2] / "bags"


@functools.lru_cache(maxsize=3)
def rosbags_messages(bag_dir: Path) -> dict[str, list[tuple[int, Any]]]:
    """topic → [(log time [ns], decoded message)] in the order rosbags gives them (read once per
    bag for the whole module: nothing here changes them)."""
    store = get_typestore(Stores.ROS2_JAZZY)
    out: dict[str, list[tuple[int, Any]]] = {}
    with Reader(bag_dir) as r:
        types: dict[str, Any] = {}
        for c in r.connections:
            if c.msgtype.startswith("dp_msgs/"):
                types.update(get_types_from_msg(c.msgdef.data, c.msgtype))
        store.register(types)
        for c in r.connections:
            out.setdefault(c.topic, [])
        for c, t, raw in r.messages():
            out[c.topic].append((t, store.deserialize_cdr(raw, c.msgtype)))
    return out


def same(ours: Any, theirs: Any, where: str) -> None:
    """A message decoded by mcap-ros2-support (lists for arrays) equals rosbags' (dataclasses,
    numpy arrays for numeric arrays): every field, floats bit for bit (NaN equal to NaN)."""
    if dataclasses.is_dataclass(theirs):
        # rosbags' generated types list their constants (and __msgtype__) as ClassVar fields
        names = [f.name for f in dataclasses.fields(theirs) if not str(f.type).startswith("ClassVar")]
        assert names, where
        for name in names:
            same(getattr(ours, name), getattr(theirs, name), f"{where}.{name}")
    elif isinstance(theirs, np.ndarray | list | tuple):
        theirs = list(theirs)
        assert len(ours) == len(theirs), where
        for i, (a, b) in enumerate(zip(ours, theirs)):
            same(a, b, f"{where}[{i}]")
    elif isinstance(theirs, float | np.floating):
        assert isinstance(ours, float), where
        assert ours == theirs or (math.isnan(ours) and math.isnan(theirs)), f"{where}: {ours!r} != {theirs!r}"
    else:
        assert ours == theirs, f"{where}: {ours!r} != {theirs!r}"


def test_the_reader_returns_every_message_of_a_bag_as_rosbags_reads_it() -> None:
    """Test 21's bag (24 061 messages, 11 topics): iter_decoded gives the same messages, per topic
    in the same order, with the same log times and every field equal."""
    bag_dir = BAGS / "test21" / "bag"
    ref = rosbags_messages(bag_dir)
    ours: dict[str, list[tuple[float, Any]]] = {}
    times: list[float] = []
    for topic, t, msg in iter_decoded(bag_dir / "bag_0.mcap"):
        ours.setdefault(topic, []).append((t, msg))
        times.append(t)
    assert times == sorted(times)  # log-time order, as documented
    assert set(ours) == set(ref) == {s.name for s in load_graph().topics.values()}
    assert sum(map(len, ref.values())) == 24061
    for topic, msgs in ref.items():
        assert len(ours[topic]) == len(msgs), topic
        for k, ((t, m), (t_ref, m_ref)) in enumerate(zip(ours[topic], msgs)):
            assert t == t_ref / NS, f"{topic}[{k}]"
            same(m, m_ref, f"{topic}[{k}]")


@pytest.mark.parametrize("name", ["test29", "test30"])
def test_read_topics_returns_every_message_of_the_topics_asked_for(name: str) -> None:
    """read_topics (what the run summary reads) on two topics: the same log times as rosbags, and
    the poses equal field by field."""
    bag_dir = BAGS / name / "bag"
    ref = rosbags_messages(bag_dir)
    got = read_topics(bag_dir / "bag_0.mcap", ["/qualisys/pose", "/sim/truth"], required=["/qualisys/pose"])
    assert set(got) == {"/qualisys/pose", "/sim/truth"}
    for topic in got:
        assert [t for t, _ in got[topic]] == [t / NS for t, _ in ref[topic]], topic
    for k, ((_, m), (_, m_ref)) in enumerate(zip(got["/qualisys/pose"], ref["/qualisys/pose"])):
        same(m, m_ref, f"pose[{k}]")


@pytest.mark.parametrize("name", ["test21", "test29", "test30"])
def test_every_topic_of_a_reference_run_is_complete(name: str) -> None:
    """Every topic: rate × duration + 1 messages (t = 0 included), stamped k / rate for k = 0, 1, …
    with no gap and no repeat, as rosbags reads them; the summary's counts say the same."""
    bag_dir = BAGS / name / "bag"
    duration = load_scenario(name).duration_s
    ref = rosbags_messages(bag_dir)
    counts = topic_counts(bag_dir / "bag_0.mcap")
    for spec in load_graph().topics.values():
        msgs = ref[spec.name]
        n = round(duration * spec.rate_hz) + 1
        period = round(NS / spec.rate_hz)
        assert [t for t, _ in msgs] == [k * period for k in range(n)], spec.name
        assert counts[spec.name] == n, spec.name


def test_missing_frames_are_counted_in_the_streams_own_step():
    from dp_nodes.bags.measured import dropped_frames

    assert dropped_frames(np.array([1, 2, 3, 5, 6])) == (1, 1)             # one frame a step: frame 4 lost
    assert dropped_frames(np.array([10, 20, 30, 60, 70, 80])) == (2, 10)   # every tenth (QTM at 100 Hz → 10 Hz): 40, 50 lost
    assert dropped_frames(np.array([(1 << 32) - 10, 0, 10, 20])) == (0, 10)  # the u32 counter wraps
    assert dropped_frames(np.array([7, 7, 7])) == (0, 1)                    # a stale frame repeats its number

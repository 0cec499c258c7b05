"""A recorded run is complete, topic by topic: every message each node published is in the bag.

Read with rosbags (an independent MCAP reader) and checked against the graph's rates alone:
rate × duration + 1 messages per topic (t = 0 included), stamped k / rate for k = 0, 1, …
(consecutive, no gap, no repeat), each message's own header stamp equal to its log time; and the
recorder's own counts (recorder.json, the rosbag2 metadata.yaml, the bag's summary) say the same.
Every topic gets more than 100 messages, so a recorder that lost one in a hundred fails here."""

from __future__ import annotations

import json
import struct

import pytest
import yaml
from rosbags.rosbag2 import Reader

from dp_nodes.bags.read import topic_counts
from dp_nodes.config.graph import load_graph
from dp_nodes.loop.lockstep import NS

pytestmark = pytest.mark.slow
DURATION_S = 11.0
_STAMP = struct.Struct("<iI")  # builtin_interfaces/Time right after the 4-byte CDR header


def test_every_topic_of_a_lockstep_run_is_recorded_completely(run_graph):
    proc, out = run_graph("test21", "--duration", f"{DURATION_S:g}")
    assert proc.returncode in (0, 1), proc.stderr
    graph = load_graph()
    stamps: dict[str, list[int]] = {}
    with Reader(out / "bag") as r:
        for c, t, raw in r.messages():
            sec, nsec = _STAMP.unpack_from(raw, 4)
            assert sec * NS + nsec == t, c.topic
            stamps.setdefault(c.topic, []).append(t)
        meta_count = r.message_count
    recorder = json.loads((out / "recorder.json").read_text())
    meta = yaml.safe_load((out / "bag" / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    meta_topics = {m["topic_metadata"]["name"]: m["message_count"] for m in meta["topics_with_message_count"]}
    summary = topic_counts(out / "bag" / "bag_0.mcap")
    assert set(stamps) == {spec.name for spec in graph.topics.values()}
    for key, spec in graph.topics.items():
        n = round(DURATION_S * spec.rate_hz) + 1
        assert n > 100
        period = round(NS / spec.rate_hz)
        got = sorted(stamps[spec.name])
        assert got == [k * period for k in range(n)], f"{spec.name}: {len(got)} of {n}, missing " \
            f"{sorted(set(range(0, n * period, period)) - set(got))[:5]}"
        assert recorder[key]["count"] == meta_topics[spec.name] == summary[spec.name] == n, spec.name
        assert recorder[key]["last_s"] == pytest.approx(DURATION_S, abs=1e-9)
    assert meta_count == sum(round(DURATION_S * s.rate_hz) + 1 for s in graph.topics.values())

"""Our bags in Rerun's own MCAP importer: ``rerun mcap check`` finds no issue, ``rerun mcap convert
--timeline-type duration`` makes an .rrd that ``rerun rrd verify`` accepts, and the recording holds
every recorded topic as an entity with one row per message, on duration timelines equal to the
bag's log times, with the payloads decoded (ros2 reflection) to the values the mcap reader decodes.

For the reference bag bags/test29 (220 s, 28 611 messages) and for a fresh 4-s recorder bag.
Every rerun CLI call runs with CI=1 and a temporary HOME (no analytics, no state in ~)."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.compute as pc
import pytest
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
from rerun.chunk import RrdReader

REPO = Path(__file__).resolve().parents[2]
REFERENCE_BAG = REPO / "bags" / "test29" / "bag" / "bag_0.mcap"
RERUN = Path(sys.executable).with_name("rerun")
APP_ID = "dp-stand-mcap"
NS = 1_000_000_000


@pytest.fixture
def rerun_env(tmp_path):
    home = tmp_path / "home"
    home.mkdir()
    return dict(os.environ, CI="1", HOME=str(home))


def rerun_cli(env: dict[str, str], *args: str) -> subprocess.CompletedProcess:
    return subprocess.run([str(RERUN), *args], capture_output=True, text=True, env=env, timeout=120)


def bag_messages(bag: Path) -> tuple[dict[str, list[int]], dict[str, int], dict[str, list]]:
    """Per topic: every message's log time (counted by reading them all), the summary's counts, and
    the decoded payloads of two topics in log-time order."""
    log_times: dict[str, list[int]] = {}
    decoded: dict[str, list] = {"/qualisys/pose": [], "/control/force": []}
    with open(bag, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        summary = reader.get_summary()
        assert summary is not None and summary.statistics is not None, f"{bag}: no summary"
        stats = {ch.topic: summary.statistics.channel_message_counts.get(cid, 0) for cid, ch in summary.channels.items()}
        for _, channel, message in reader.iter_messages(log_time_order=False):
            log_times.setdefault(channel.topic, []).append(message.log_time)
        for _, channel, _, msg in reader.iter_decoded_messages(topics=list(decoded), log_time_order=True):
            decoded[channel.topic].append(msg)
    return log_times, stats, decoded


def check_table(stdout: str) -> dict[str, tuple[str, str]]:
    """``rerun mcap check``'s table: topic -> (status, issues)."""
    rows = {}
    for line in stdout.splitlines():
        parts = line.split()
        if len(parts) >= 5 and parts[1].isdigit() and parts[2].isdigit() and parts[3].startswith("/"):
            rows[parts[3]] = (parts[0], " ".join(parts[4:]))
    return rows


def rrd_entities(rrd: Path) -> tuple[list, dict[str, dict[str, np.ndarray]], dict[str, list[pa.RecordBatch]]]:
    """Recordings, and per entity (non-static rows): each timeline's values [ns] and the record batches."""
    reader = RrdReader(str(rrd))
    times: dict[str, dict[str, list[np.ndarray]]] = {}
    batches: dict[str, list[pa.RecordBatch]] = {}
    for ch in reader.stream().to_chunks():
        if ch.is_static:
            continue
        entity = str(ch.entity_path)
        rb = ch.to_record_batch()
        batches.setdefault(entity, []).append(rb)
        for name in ch.timeline_names:
            col = rb.column(name)
            assert pa.types.is_duration(col.type), f"{entity}: timeline {name} is {col.type}, not a duration"
            times.setdefault(entity, {}).setdefault(name, []).append(col.cast(pa.int64()).to_numpy(zero_copy_only=False))
    flat = {e: {n: np.concatenate(v) for n, v in tl.items()} for e, tl in times.items()}
    return reader.recordings(), flat, batches


def field(batches: list[pa.RecordBatch], component: str, log_key: str, path: tuple[str, ...]) -> np.ndarray:
    """A reflected message field, row by row, in the order of the rows' ``log_key`` timeline."""
    t, vals = [], []
    for rb in batches:
        t.append(rb.column(log_key).cast(pa.int64()).to_numpy(zero_copy_only=False))
        col = rb.column(component)
        assert all(len(row) == 1 for row in col.to_pylist()), f"{component}: not one message per row"
        flat = pc.list_flatten(col)
        for key in path:
            flat = pc.struct_field(flat, key)
        vals.append(flat.to_numpy(zero_copy_only=False))
    tt, vv = np.concatenate(t), np.concatenate(vals)
    return vv[np.argsort(tt, kind="stable")]


def check_bag_in_rerun(bag: Path, tmp_path: Path, env: dict[str, str], *, duration_s: float) -> None:
    log_times, stats, decoded = bag_messages(bag)
    counts = {topic: len(ts) for topic, ts in log_times.items()}
    assert counts == {t: n for t, n in stats.items() if n}, "messages read differ from the summary's statistics"
    assert len(counts) >= 2 and counts["/qualisys/pose"] == round(10 * duration_s) + 1
    assert counts["/clock"] == round(20 * duration_s) + 1

    # `rerun mcap check` exits 0 even when it finds problems (it prints PROBLEM rows): read its table
    for extra in ([], ["--full"]):
        check = rerun_cli(env, "mcap", "check", *extra, str(bag))
        assert check.returncode == 0, check.stdout + check.stderr
        table = check_table(check.stdout)
        assert set(table) == set(stats), check.stdout
        bad = {t: v for t, v in table.items() if v != ("ok", "—")}
        assert not bad, f"{' '.join(['rerun mcap check', *extra])} reports issues: {bad}\n{check.stdout}"

    rrd = tmp_path / f"{bag.parent.parent.name}.rrd"
    conv = rerun_cli(env, "mcap", "convert", str(bag), "--timeline-type", "duration", "--application-id", APP_ID,
                     "-o", str(rrd))
    assert conv.returncode == 0, conv.stdout + conv.stderr
    assert rrd.stat().st_size > 0
    verify = rerun_cli(env, "rrd", "verify", str(rrd))
    assert verify.returncode == 0, verify.stdout + verify.stderr

    recordings, times, batches = rrd_entities(rrd)
    assert [r.application_id for r in recordings] == [APP_ID]
    # every topic an entity, one row per message, its log-time timeline the bag's log times
    assert set(counts) <= set(times), f"topics missing as entities: {set(counts) - set(times)}"
    for topic, n in counts.items():
        tl = times[topic]
        assert len(tl["message_log_time"]) == n, topic
        np.testing.assert_array_equal(np.sort(tl["message_log_time"]), np.sort(np.array(log_times[topic])), topic)
        if "ros2_timestamp" in tl:  # header stamp == log time: the recorder logs at the message's sim time
            np.testing.assert_array_equal(tl["ros2_timestamp"], tl["message_log_time"], topic)
    assert times["/qualisys/pose"]["message_log_time"].max() == round(duration_s * NS)
    assert "ros2_timestamp" in times["/qualisys/pose"] and "ros2_timestamp" not in times["/clock"]

    # payloads: the reflection decoder reads our schemas to the values mcap_ros2 decodes
    pose = batches["/qualisys/pose"]
    for name in ("x_m", "y_m", "yaw_rad"):
        got = field(pose, "dp_msgs.msg.MocapPose:message", "message_log_time", (name,))
        want = np.array([getattr(m, name) for m in decoded["/qualisys/pose"]])
        np.testing.assert_array_equal(got, want, name)
    fx = field(batches["/control/force"], "geometry_msgs.msg.WrenchStamped:message", "message_log_time",
               ("wrench", "force", "x"))
    np.testing.assert_array_equal(fx, np.array([m.wrench.force.x for m in decoded["/control/force"]]))
    assert np.ptp(fx) > 0  # real, varying numbers, not a column of zeros


def test_reference_bag_imports_into_rerun(tmp_path, rerun_env):
    check_bag_in_rerun(REFERENCE_BAG, tmp_path, rerun_env, duration_s=220.0)


@pytest.mark.slow
def test_fresh_recorder_bag_imports_into_rerun(run_graph, tmp_path, rerun_env):
    proc, out = run_graph("test29", "--duration", "4")
    assert proc.returncode in (0, 1), proc.stderr
    check_bag_in_rerun(out / "bag" / "bag_0.mcap", tmp_path, rerun_env, duration_s=4.0)

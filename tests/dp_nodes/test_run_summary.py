"""A run's summary when the record ends before the evaluation starts, or has no valid pose in the
evaluated window: recorded and said so, not a verdict made of NaNs."""

from __future__ import annotations

import math
from pathlib import Path

from mcap.reader import make_reader
from mcap.writer import Writer

from dp_nodes.config.graph import load_graph
from dp_nodes.config.scenario import load_scenario
from dp_nodes.loop.lockstep import NS
from dp_nodes.loop.summary import summarise

BAG = Path(__file__).resolve().parents[2] / "bags" / "test21" / "bag" / "bag_0.mcap"


def _copy(dst: Path, end_s: float, invalid_after_s: float = math.inf) -> Path:
    """The reference bag up to ``end_s`` (log time); poses after ``invalid_after_s`` re-encoded as
    frames without the rigid body (valid = False), as QTM reports a lost marker set."""
    from mcap_ros2.decoder import DecoderFactory
    from mcap_ros2.writer import Writer as Ros2Writer

    with open(BAG, "rb") as src, open(dst, "wb") as out:
        reader = make_reader(src, decoder_factories=[DecoderFactory()])
        if invalid_after_s == math.inf:
            w = Writer(out)
            w.start("ros2", "dp-stand test")
            schemas: dict[int, int] = {}
            channels: dict[int, int] = {}
            for schema, channel, message in reader.iter_messages(log_time_order=True):
                if message.log_time > end_s * NS:
                    break
                if channel.id not in channels:
                    if schema.id not in schemas:
                        schemas[schema.id] = w.register_schema(schema.name, schema.encoding, schema.data)
                    channels[channel.id] = w.register_channel(channel.topic, channel.message_encoding,
                                                              schemas[schema.id], channel.metadata)
                w.add_message(channels[channel.id], message.log_time, message.data, message.publish_time)
            w.finish()
            return dst
        rw = Ros2Writer(out)
        ros_schemas = {}
        for schema, channel, message, decoded in reader.iter_decoded_messages(log_time_order=True):
            if message.log_time > end_s * NS:
                break
            if schema.name not in ros_schemas:
                ros_schemas[schema.name] = rw.register_msgdef(schema.name, schema.data.decode())
            if channel.topic == "/qualisys/pose" and message.log_time > invalid_after_s * NS:
                decoded.valid = False
            rw.write_message(channel.topic, ros_schemas[schema.name], decoded, message.log_time,
                             message.publish_time)
        rw.finish()
    return dst


def test_a_record_ending_before_the_evaluation_is_not_judged(tmp_path):
    sc = load_scenario("test21", duration_s=10.0)
    assert sc.evaluation.start_s > 10.0
    s = summarise(_copy(tmp_path / "short.mcap", 10.0), sc, load_graph())
    assert s["evaluated"] is False and s["kept"] is False
    assert s["measured"]["samples"] == 0
    assert "not evaluated" in s["text"] and "nan" not in s["text"]
    assert "ends at 10 s" in s["text"] and f"start at {sc.evaluation.start_s:g} s" in s["text"]


def test_no_valid_pose_in_the_evaluated_window_fails_and_says_why(tmp_path):
    sc = load_scenario("test21", duration_s=30.0)
    s = summarise(_copy(tmp_path / "lost.mcap", 30.0, invalid_after_s=15.0), sc, load_graph())
    assert s["evaluated"] is True and s["kept"] is False and s["measured"]["samples"] == 0
    assert s["text"].startswith(f"{sc.name}: FAILED: no valid motion-capture pose") and "nan" not in s["text"]


def test_a_record_past_the_evaluation_start_is_judged(tmp_path):
    sc = load_scenario("test21", duration_s=30.0)
    s = summarise(_copy(tmp_path / "judged.mcap", 30.0), sc, load_graph())
    assert s["evaluated"] is True and s["measured"]["samples"] > 0
    assert s["kept"] is True and s["text"].endswith("s evaluated)") and "KEPT" in s["text"]

"""./dp view draws the run's own DNV limits: the circle, the heading limit lines and the limit series
come from the scenario in the bag's ``dp_run`` record; a bag without one (the real stand's) gets
the model-scale defaults."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
from mcap.reader import make_reader
from mcap.writer import Writer
from rerun.chunk import RrdReader

from dp_nodes.bags.read import scenario_of_bag
from dp_nodes.config.sections import MODEL_HEADING_LIMIT_DEG, MODEL_RADIUS_LIMIT_M
from dp_nodes.view.cli import build_recording

REFERENCE = Path(__file__).resolve().parents[2] / "bags" / "test21" / "bag" / "bag_0.mcap"
END_NS = 3 * 10**9


def _copy_bag(dst: Path, scenario: dict | None) -> Path:
    """The first 3 s of the reference run of test 21, with ``scenario`` as its dp_run record (none: no record)."""
    with open(REFERENCE, "rb") as f, open(dst, "wb") as out:
        reader = make_reader(f)
        summary = reader.get_summary()
        assert summary is not None
        w = Writer(out)
        w.start(profile="ros2", library="test")
        schemas = {sid: w.register_schema(s.name, s.encoding, s.data) for sid, s in summary.schemas.items()}
        channels = {cid: w.register_channel(c.topic, c.message_encoding, schemas[c.schema_id], c.metadata)
                    for cid, c in summary.channels.items()}
        for _, ch, m in reader.iter_messages(ending_at=END_NS, log_time_order=True):
            w.add_message(channels[ch.id], m.log_time, m.data, m.publish_time, m.sequence)
        if scenario is not None:
            w.add_metadata("dp_run", {"scenario": str(scenario.get("name")), "scenario_yaml": json.dumps(scenario)})
        w.finish()
    return dst


def _drawn_limits(rrd: Path) -> tuple[float, float, set[float], set[float], set[tuple[float, float]]]:
    """(largest and smallest radius of the DNV circle about the reference [m] (float32 points), the radius limit series'
    values [m], the heading limit series' values [deg], the heading lines (+limit, −limit) [deg])."""
    circle = None
    ref = None
    cols: dict[str, list[tuple[float, ...]]] = {}
    for ch in RrdReader(str(rrd)).stream().to_chunks():
        rb = ch.to_record_batch()
        entity = str(ch.entity_path)
        if entity == "/footprint/dnv_radius" and "LineStrips2D:strips" in rb.schema.names:
            circle = np.array(rb.column("LineStrips2D:strips").to_pylist()[0][0], dtype=float)
        if entity == "/footprint/reference" and "Points2D:positions" in rb.schema.names:
            ref = np.array(rb.column("Points2D:positions").to_pylist()[0][0], dtype=float)
        if not ch.is_static and "Scalars:scalars" in rb.schema.names:
            cols.setdefault(entity, []).extend(tuple(v) for v in rb.column("Scalars:scalars").to_pylist())
    assert circle is not None and ref is not None
    r = np.hypot(*(circle - ref).T)
    return (float(r.max()), float(r.min()), {v[3] for v in cols["/dnv/radius_m"]},
            {v[1] for v in cols["/dnv/heading_deg"]}, {(v[1], v[2]) for v in cols["/heading"]})


def test_view_draws_the_limits_of_the_runs_scenario(tmp_path: Path) -> None:
    scenario = scenario_of_bag(REFERENCE)
    scenario["evaluation"] = dict(scenario.get("evaluation") or {}, radius_limit_m=0.3, heading_limit_deg=5.0)
    bag = _copy_bag(tmp_path / "bag_0.mcap", scenario)
    build_recording(bag, tmp_path / "run.rrd")
    r_max, r_min, radius_series, heading_series, heading_lines = _drawn_limits(tmp_path / "run.rrd")
    assert r_max == pytest.approx(0.3, rel=1e-6) and r_min == pytest.approx(0.3, rel=1e-6)
    assert radius_series == {0.3} and heading_series == {5.0} and heading_lines == {(5.0, -5.0)}


def test_view_of_a_bag_without_a_scenario_draws_the_model_scale_limits(tmp_path: Path) -> None:
    bag = _copy_bag(tmp_path / "bag_0.mcap", None)
    build_recording(bag, tmp_path / "run.rrd")
    r_max, r_min, radius_series, heading_series, heading_lines = _drawn_limits(tmp_path / "run.rrd")
    assert (MODEL_RADIUS_LIMIT_M, MODEL_HEADING_LIMIT_DEG) == (0.14, 3.0)  # dissertation Table 7.3, model scale
    assert r_max == pytest.approx(0.14, rel=1e-6) and r_min == pytest.approx(0.14, rel=1e-6)
    assert radius_series == {0.14} and heading_series == {3.0} and heading_lines == {(3.0, -3.0)}


def test_a_scenario_without_limits_gets_the_defaults(tmp_path: Path) -> None:
    bag = _copy_bag(tmp_path / "bag_0.mcap", scenario_of_bag(REFERENCE))  # test 21 sets only start_s
    build_recording(bag, tmp_path / "run.rrd")
    r_max, _, radius_series, heading_series, _ = _drawn_limits(tmp_path / "run.rrd")
    assert r_max == pytest.approx(0.14, rel=1e-6) and radius_series == {0.14} and heading_series == {3.0}
    assert math.isclose(r_max, MODEL_RADIUS_LIMIT_M, rel_tol=1e-6)

"""The graph configuration and the lockstep bookkeeping (pure Python, no ROS)."""

from __future__ import annotations

import pytest
import yaml

from dp_nodes.config.graph import GRAPH_FILE, load_graph
from dp_nodes.loop.lockstep import NS, AnswerBook, TickInputs, expected_count
from static_tool.errors import InputError

STEP = NS // 10


def test_graph_rates_divide_the_plant_step_and_every_topic_has_a_known_publisher():
    g = load_graph()
    assert g.substeps == 2
    assert g.every_n_plant_steps("truth") == 1 and g.every_n_plant_steps("pose") == 2
    assert {t.publisher for t in g.topics.values()} <= set(g.nodes)
    assert all("recorder" in t.subscribers for t in g.topics.values())
    assert g.nodes[-1] == "plant"  # the plant starts the clock, so it is started last


def _broken_graph(tmp_path, edit):
    raw = yaml.safe_load(GRAPH_FILE.read_text(encoding="utf-8"))
    edit(raw)
    p = tmp_path / "graph.yaml"
    p.write_text(yaml.safe_dump(raw), encoding="utf-8")
    return p


@pytest.mark.parametrize("edit, field, value", [
    (lambda g: g["topics"]["pose"].update(rate_hz=7.0), "topics.pose.rate_hz", 7.0),
    (lambda g: g["topics"]["pose"].update(publisher="nobody"), "topics.pose.publisher", "nobody"),
    (lambda g: g["lockstep"].update(step_s=0.07), "lockstep.step_s", 0.07),
    (lambda g: g["topics"]["truth"].update(qos="fast"), "topics.truth.qos", "fast"),
])
def test_graph_errors_name_the_field(tmp_path, edit, field, value):
    with pytest.raises(InputError) as info:
        load_graph(_broken_graph(tmp_path, edit))
    assert info.value.field == field and info.value.value == value


def test_tick_waits_for_the_side_input_of_the_previous_tick_in_lockstep():
    ti = TickInputs(STEP, lockstep=True, offsets={"alloc": -1})
    # tick 0 needs nothing before the start
    assert [t for t, _, _ in ti.add_trigger(0, "pose0")] == [0]
    # tick 1 arrives before the allocation of tick 0: it must wait, whatever the delivery order
    assert ti.add_trigger(STEP, "pose1") == []
    assert ti.add_trigger(2 * STEP, "pose2") == []
    ready = ti.add_side("alloc", 0, "alloc0")
    assert [(t, m, s["alloc"]) for t, m, s in ready] == [(STEP, "pose1", "alloc0")]
    ready = ti.add_side("alloc", STEP, "alloc1")
    assert [(t, s["alloc"]) for t, _, s in ready] == [(2 * STEP, "alloc1")]


def test_realtime_takes_the_latest_side_input_and_never_waits():
    ti = TickInputs(STEP, lockstep=False, offsets={"alloc": -1})
    assert [s["alloc"] for _, _, s in ti.add_trigger(STEP, "p")] == [None]
    ti.add_side("alloc", 5 * STEP, "late")
    assert [s["alloc"] for _, _, s in ti.add_trigger(2 * STEP, "p")] == ["late"]


def test_answer_book_and_expected_counts():
    book = AnswerBook(("a", "b"))
    book.answer("a", 3)
    assert book.missing(3) == ["b"]
    book.answer("b", 4)
    book.answer("stranger", 9)
    assert book.missing(3) == [] and book.missing(4) == ["a"]
    # 20 Hz topic over [0, 1 s]: 21 messages; 10 Hz at t = 0.15 s (between ticks): 2
    assert expected_count(20.0, 0, NS) == 21
    assert expected_count(10.0, 0, 150_000_000) == 2
    assert expected_count(10.0, NS, 0) == 0

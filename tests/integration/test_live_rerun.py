"""``./dp run … --rerun``: the rerun node streams the recording ``./dp view`` makes from the bag
while the run goes, serving it on 127.0.0.1 only and saving it to RUN_DIR/live.rrd; the file is
complete (footer; ``rerun rrd verify``), has the view's blueprint, and every blueprint entity holds
one sample per message of its topic from the first message on (the clock driver waits for the
node), equal, sample for sample, to the view's conversion of the run's bag. A rerun node that dies
fails the run, named, like any other node."""

from __future__ import annotations

import json
import math
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import psutil
import pytest
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
from rerun.chunk import RrdReader

from dp_nodes.config.graph import load_graph
from dp_nodes.view.rerun_log import TOPIC_KEYS, TRUTH_EVERY
from tests.rrd_blueprint import blueprint_origins

REPO = Path(__file__).resolve().parents[2]
RERUN = Path(sys.executable).with_name("rerun")
DURATION_S = 20
RADIUS_LIMIT_M, HEADING_LIMIT_DEG = 0.3, 5.0  # not the model-scale defaults (0.14 m, 3 deg)


def test_the_graph_lists_the_rerun_node_on_exactly_the_topics_it_reads():
    g = load_graph()
    assert {k for k, t in g.topics.items() if "rerun" in t.subscribers} == set(TOPIC_KEYS)
    assert "rerun" not in g.nodes and "rerun" not in g.answer_from  # started only with --rerun; never waited for


def _start(out: Path, env: dict[str, str], *args: str) -> tuple[subprocess.Popen, Path]:
    err = out.parent / f"{out.name}.stderr"
    out.parent.mkdir(parents=True, exist_ok=True)
    with open(err, "w") as fh:
        proc = subprocess.Popen([sys.executable, "-m", "dp_nodes.launch.runner", "test21", "--out", str(out), "--rerun", *args],
                                stdout=subprocess.PIPE, stderr=fh, text=True, env=env, cwd=REPO)
    return proc, err


def _wait_for(cond, proc: subprocess.Popen, what: str, timeout: float = 60.0) -> None:
    deadline = time.monotonic() + timeout
    while not cond():
        assert proc.poll() is None, f"the run ended before {what}"
        assert time.monotonic() < deadline, f"no {what} within {timeout} s"
        time.sleep(0.02)


def _samples(rrd: Path) -> dict[str, list[tuple[int, tuple[float, ...]]]]:
    """Time-indexed samples per entity: (sim_time ns, values), sorted by time."""
    out: dict[str, list[tuple[int, tuple[float, ...]]]] = {}
    for ch in RrdReader(str(rrd)).stream().to_chunks():
        if ch.is_static:
            continue
        rb = ch.to_record_batch()
        assert "sim_time" in rb.schema.names, ch.entity_path
        col = next(c for c in rb.schema.names if c in ("Scalars:scalars", "Points2D:positions"))
        t = rb.column("sim_time").cast("int64").to_numpy()
        rows = out.setdefault(str(ch.entity_path), [])
        rows.extend((int(ti), tuple(np.asarray(v, dtype=float).ravel())) for ti, v in zip(t, rb.column(col).to_pylist()))
    return {e: sorted(r, key=lambda x: x[0]) for e, r in out.items()}


def _circle_radius(rrd: Path) -> float:
    """The largest distance of the DNV circle's points from the reference [m]."""
    found: dict[str, np.ndarray] = {}
    for ch in RrdReader(str(rrd)).stream().to_chunks():
        rb = ch.to_record_batch()
        for entity, col in (("/footprint/dnv_radius", "LineStrips2D:strips"), ("/footprint/reference", "Points2D:positions")):
            if str(ch.entity_path) == entity and col in rb.schema.names:
                found[entity] = np.array(rb.column(col).to_pylist()[0][0], dtype=float)
    return float(np.max(np.hypot(*(found["/footprint/dnv_radius"] - found["/footprint/reference"]).T)))


def _same(a: tuple[float, ...], b: tuple[float, ...]) -> bool:
    return len(a) == len(b) and all(x == y or (math.isnan(x) and math.isnan(y)) for x, y in zip(a, b))


def test_dp_run_rerun_streams_the_view_recording_live_and_saves_it(tmp_path, graph_env):
    env = dict(graph_env, CI="1", HOME=str(tmp_path / "home"))
    (tmp_path / "home").mkdir()
    out = tmp_path / "run"
    # the run's own limits (not the model-scale defaults) are what both recordings draw
    proc, err = _start(out, env, "--duration", str(DURATION_S), "--set", f"evaluation.radius_limit_m={RADIUS_LIMIT_M}",
                       "--set", f"evaluation.heading_limit_deg={HEADING_LIMIT_DEG}")
    try:
        _wait_for(lambda: "rerun+http://127.0.0.1:" in err.read_text(), proc, "stream URL")
        port = int(re.search(r"rerun\+http://127\.0\.0\.1:(\d+)/proxy", err.read_text()).group(1))
        _wait_for(lambda: (out / "pids.json").exists(), proc, "pids.json")
        node = psutil.Process(json.loads((out / "pids.json").read_text())["rerun"])

        def listening():
            return [c.laddr for c in node.net_connections(kind="inet") if c.status == psutil.CONN_LISTEN]

        _wait_for(lambda: any(a.port == port for a in listening()), proc, f"gRPC server on port {port}")
        assert all(a.ip == "127.0.0.1" for a in listening()), listening()  # nothing beyond loopback
        stdout, _ = proc.communicate(timeout=120)
    finally:
        if proc.poll() is None:
            proc.send_signal(signal.SIGINT)
            proc.wait(timeout=20)
    assert proc.returncode in (0, 1), err.read_text()
    log = (out / "logs" / "rerun.log").read_text()
    assert "Traceback" not in log, log

    live = out / "live.rrd"
    check = subprocess.run([str(RERUN), "rrd", "verify", str(live)], capture_output=True, text=True, env=env, timeout=120)
    assert check.returncode == 0, check.stderr + check.stdout
    reader = RrdReader(str(live))
    assert len(reader.recordings()) == 1 and len(reader.blueprints()) == 1
    reader.store()  # a clean stop: the file has its footer (a killed writer's has not)

    # the bag of the same run: messages per topic
    graph = load_graph()
    with open(out / "bag" / "bag_0.mcap", "rb") as f:
        r = make_reader(f, decoder_factories=[DecoderFactory()])
        s = r.get_summary()
        n = {ch.topic: s.statistics.channel_message_counts.get(cid, 0) for cid, ch in s.channels.items()}
        f.seek(0)
        poses = [m for _, _, _, m in make_reader(f, decoder_factories=[DecoderFactory()]).iter_decoded_messages(
            topics=[graph.topic("pose").name])]
    ticks = DURATION_S * 10 + 1
    k = {key: n[graph.topic(key).name] for key in TOPIC_KEYS}
    assert all(k[key] == ticks for key in TOPIC_KEYS if key != "truth") and k["truth"] == 2 * ticks - 1, k
    expected = {
        "/footprint/measured": sum(1 for m in poses if math.isfinite(m.x_m) and math.isfinite(m.y_m)),
        "/footprint/truth": (k["truth"] + TRUTH_EVERY - 1) // TRUTH_EVERY,
        "/heading": k["pose"],
        **{f"/force/{a}": k["control_force"] for a in ("fx", "fy", "mz")},
        **{f"/observer/{a}": k["observer"] for a in ("x", "y", "heading")},
        **{f"/thrusters/Thr{i}/{q}": k["setpoints"] for i in range(1, 5) for q in ("rpm", "azimuth_deg")},
        "/environment/wave_elevation_m": k["environment"], "/environment/current_m_s": k["environment"],
        "/allocation/feasible": k["allocation"], "/allocation/solve_time_ms": k["allocation"],
        "/dnv/radius_m": k["dp_status"], "/dnv/heading_deg": k["dp_status"],
    }
    got = _samples(live)
    origins = blueprint_origins(live)
    # every view of the blueprint shows entities of the recording, and every entity is in a view
    assert all(any(e == o or e.startswith(o + "/") for e in got) for o in origins), origins - set(got)
    assert all(any(e == o or e.startswith(o + "/") for o in origins) for e in got)
    assert {e: len(v) for e, v in got.items()} == expected
    # on sim time: the stamps of the messages, from t = 0 on the 10 Hz grid
    assert [t for t, _ in got["/dnv/radius_m"]] == [i * 100_000_000 for i in range(ticks)]
    assert {v[3] for _, v in got["/dnv/radius_m"]} == {RADIUS_LIMIT_M}
    assert {v[1] for _, v in got["/dnv/heading_deg"]} == {HEADING_LIMIT_DEG}
    assert {v[1:] for _, v in got["/heading"]} == {(HEADING_LIMIT_DEG, -HEADING_LIMIT_DEG)}
    assert _circle_radius(live) == pytest.approx(RADIUS_LIMIT_M, rel=1e-6)  # float32 points

    # the same recording as ./dp view makes from the bag: blueprint, entities, times and values
    view = tmp_path / "view.rrd"
    v = subprocess.run([sys.executable, "-m", "dp_nodes.view.cli", str(out), "--save", str(view)], capture_output=True,
                       text=True, env=env, cwd=REPO, timeout=120)
    assert v.returncode == 0, v.stderr
    assert blueprint_origins(view) == origins
    from_bag = _samples(view)
    assert from_bag.keys() == got.keys()
    for e in got:
        assert [t for t, _ in got[e]] == [t for t, _ in from_bag[e]], e
        assert all(_same(a, b) for (_, a), (_, b) in zip(got[e], from_bag[e])), e
    assert _circle_radius(view) == pytest.approx(RADIUS_LIMIT_M, rel=1e-6)


def test_a_rerun_node_that_dies_fails_the_run_named(tmp_path, graph_env):
    env = dict(graph_env, CI="1", HOME=str(tmp_path / "home"))
    (tmp_path / "home").mkdir()
    out = tmp_path / "run"
    proc, err = _start(out, env, "--duration", "600")
    try:
        plant_log = out / "logs" / "plant.log"
        _wait_for(lambda: plant_log.exists() and "starting the clock" in plant_log.read_text(), proc, "the clock")
        os.kill(json.loads((out / "pids.json").read_text())["rerun"], signal.SIGKILL)
        proc.communicate(timeout=15)
    finally:
        if proc.poll() is None:
            proc.send_signal(signal.SIGINT)
            proc.wait(timeout=20)
    assert proc.returncode == 2 and "node 'rerun'" in err.read_text(), err.read_text()

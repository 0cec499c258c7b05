"""./dp view: a recorded run as a Rerun recording that Rerun itself accepts, with every entity of
the blueprint holding one sample per recorded message."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest
from mcap.reader import make_reader
from rerun.chunk import RrdReader

pytestmark = pytest.mark.slow
REPO = Path(__file__).resolve().parents[2]


def test_view_writes_a_verified_rrd_with_every_blueprint_entity(run_graph, tmp_path, graph_env):
    proc, out = run_graph("test29", "--duration", "4")
    assert proc.returncode in (0, 1), proc.stderr
    rrd = tmp_path / "run.rrd"
    env = dict(graph_env, CI="1")
    v = subprocess.run([sys.executable, "-m", "dp_nodes.view.cli", str(out), "--save", str(rrd)], capture_output=True,
                       text=True, env=env, cwd=REPO)
    assert v.returncode == 0, v.stderr
    rerun_cli = Path(sys.executable).with_name("rerun")
    check = subprocess.run([str(rerun_cli), "rrd", "verify", str(rrd)], capture_output=True, text=True, env=env)
    assert check.returncode == 0, check.stderr + check.stdout
    reader = RrdReader(str(rrd))
    assert len(reader.recordings()) == 1 and len(reader.blueprints()) == 1
    rows: dict[str, int] = {}
    for ch in reader.stream().to_chunks():
        if not ch.is_static:
            rows[str(ch.entity_path)] = rows.get(str(ch.entity_path), 0) + ch.num_rows
    with open(out / "bag" / "bag_0.mcap", "rb") as f:
        s = make_reader(f).get_summary()
        n = {ch.topic: s.statistics.channel_message_counts.get(cid, 0) for cid, ch in s.channels.items()}
    ticks = n["/qualisys/pose"]
    assert ticks == 41
    for entity in ("/heading", "/force/fx", "/force/fy", "/force/mz", "/observer/x", "/observer/heading",
                   "/dnv/radius_m", "/dnv/heading_deg",
                   "/allocation/feasible", "/allocation/solve_time_ms", "/environment/wave_elevation_m",
                   *(f"/thrusters/Thr{i}/{k}" for i in range(1, 5) for k in ("rpm", "azimuth_deg"))):
        assert rows.get(entity) == ticks, entity
    assert rows["/footprint/truth"] == (n["/sim/truth"] + 1) // 2
    # dropouts are not drawn: one point per valid frame
    assert ticks - 2 <= rows["/footprint/measured"] <= ticks

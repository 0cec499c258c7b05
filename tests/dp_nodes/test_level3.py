"""The Level 3 / 3-site sweep (dp_nodes.level3): cells built from DNV Table 2-1 at model scale, the
bisection against a grid, resuming a killed sweep from its cache, and the same sweep on a 2-worker
Dask cluster on 127.0.0.1."""

from __future__ import annotations

import dataclasses
import json
import math
import subprocess
import sys

import pytest

from dp_nodes.level3 import cells as cl
from dp_nodes.level3 import sweep as sw
from static_tool.vessel import builtin_vessel_path

VESSEL = str(builtin_vessel_path("msv_1to36").with_name("msv_1to36_cfd.yaml"))
SPEC = cl.CellSpec(VESSEL, 90.0, 6, None, "pid", None, exposure_s=20.0, radius_limit_m=0.14, heading_limit_deg=3.0,
                   seed=1)


def test_a_cell_is_table_2_1_froude_scaled_from_its_direction_with_the_build_up():
    sc, ramp, env = cl.scenario(SPEC)
    root = 6.0  # √36
    # DNV Table 2-1, DP 6: wind 13.8 m/s, Hs 3.1 m, Tp 8.5 s, current 0.75 m/s (full scale)
    assert env["wind_m_s"] == pytest.approx(13.8 / root) and env["hs_m"] == pytest.approx(3.1 / 36.0)
    assert env["tp_s"] == pytest.approx(8.5 / root) and env["current_m_s"] == pytest.approx(0.75 / root)
    assert ramp == pytest.approx(180.0 * (1.0 + 1.0 + (13.8 / 32.6) ** 2) / root)
    assert sc.duration_s == pytest.approx(ramp + 20.0) and sc.evaluation.start_s == pytest.approx(ramp)
    # heading 0, α = 90° (from starboard): everything comes from tank −y, α = ψ − from
    w = sc.environment
    assert sc.reference_eta[2] == 0.0
    assert math.degrees(w.waves.going_to_rad) % 360.0 == pytest.approx(90.0)  # from 270°, going to 90°
    assert w.current.velocity_tank_m_s[1] == pytest.approx(0.75 / root) and abs(w.current.velocity_tank_m_s[0]) < 1e-12
    assert sc.qualisys.position_noise_m == 0.0 and sc.allocation.method == "qp" and sc.mpc is None
    lost = cl.scenario(dataclasses.replace(SPEC, failed="Thr1"))[0]
    assert [(f.thruster, f.at_s) for f in lost.drive_faults] == [("Thr1", pytest.approx(ramp))]
    assert cl.scenario(dataclasses.replace(SPEC, controller="mpc"))[0].mpc is not None


def test_the_cell_key_follows_every_input(tmp_path):
    assert SPEC.key() == dataclasses.replace(SPEC).key()
    assert SPEC.key() != dataclasses.replace(SPEC, seed=2).key()
    assert SPEC.key() != dataclasses.replace(SPEC, controller="mpc").key()


class _Fake:
    """A stand-in for run_cell: kept up to a threshold per direction; counts the runs."""

    def __init__(self, threshold: dict[float, int], fail_after: int | None = None) -> None:
        self.threshold, self.fail_after, self.runs = threshold, fail_after, []

    def __call__(self, spec: cl.CellSpec) -> cl.CellResult:
        if self.fail_after is not None and len(self.runs) >= self.fail_after:
            raise KeyboardInterrupt("killed")
        self.runs.append((spec.direction_deg, spec.dp_number))
        kept = spec.dp_number <= self.threshold[spec.direction_deg]
        return cl.CellResult(spec.key(), spec.direction_deg, spec.dp_number, spec.failed, kept, 0.0, 0.0, 0.0, 0.0,
                             0.0, 0.0, {})


def test_bisection_finds_what_the_grid_finds_in_four_runs_a_direction(tmp_path, monkeypatch):
    threshold = {0.0: 7, 90.0: 4, 180.0: -1, 270.0: 11}
    fake = _Fake(threshold)
    monkeypatch.setattr(sw, "run_cell", fake)
    dirs = list(threshold)
    with sw.Executor(1) as ex:
        bis = sw.sweep(SPEC, dirs, list(range(12)), [None], tmp_path / "b", ex, first_guess={0.0: 9}, progress=lambda s: None)
    assert [bis[0].capability(d) for d in dirs] == [7, 4, None, 11]
    # 13 outcomes (none, 0..11): 4 runs; one more where a first guess (the static number) missed
    assert [sum(1 for d, _ in fake.runs if d == dd) for dd in dirs] == [5, 4, 3, 4]
    fake.runs.clear()
    with sw.Executor(1) as ex:
        grid = sw.sweep(SPEC, dirs, list(range(12)), [None], tmp_path / "g", ex, search="grid", progress=lambda s: None)
    assert [grid[0].capability(d) for d in dirs] == [7, 4, None, 11] and len(fake.runs) == 48


def test_a_killed_sweep_resumes_without_redoing_finished_cells(tmp_path, monkeypatch):
    threshold = {0.0: 5, 90.0: 3}
    killed = _Fake(threshold, fail_after=3)
    monkeypatch.setattr(sw, "run_cell", killed)
    with pytest.raises(KeyboardInterrupt), sw.Executor(1) as ex:
        sw.sweep(SPEC, [0.0, 90.0], list(range(12)), [None], tmp_path, ex, progress=lambda s: None)
    done = set(killed.runs)
    assert len(list((tmp_path / "cells").glob("*.json"))) == 3
    again = _Fake(threshold)
    monkeypatch.setattr(sw, "run_cell", again)
    with sw.Executor(1) as ex:
        res = sw.sweep(SPEC, [0.0, 90.0], list(range(12)), [None], tmp_path, ex, progress=lambda s: None)
    assert not done & set(again.runs)  # nothing finished is run again
    assert [res[0].capability(d) for d in (0.0, 90.0)] == [5, 3]


def test_the_sweep_on_a_two_worker_dask_cluster_gives_the_local_result(tmp_path):
    distributed = pytest.importorskip("distributed")
    spec = dataclasses.replace(SPEC, exposure_s=10.0)
    with sw.Executor(1) as ex:
        local = sw.sweep(spec, [0.0, 90.0], [2, 6, 10], [None], tmp_path / "local", ex, search="grid",
                         progress=lambda s: None)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
                                  dashboard_address=None) as cluster:
        assert cluster.scheduler_address.startswith("tcp://127.0.0.1:")
        with sw.Executor(address=cluster.scheduler_address) as ex:
            remote = sw.sweep(spec, [0.0, 90.0], [2, 6, 10], [None], tmp_path / "dask", ex, search="grid",
                              progress=lambda s: None)
    for d in (0.0, 90.0):
        for k in (2, 6, 10):
            a, b = local[0].cells[d][k], remote[0].cells[d][k]
            assert (a.kept, a.r_max_m, a.t_dyn_n) == (b.kept, b.r_max_m, b.t_dyn_n)  # deterministic, bit for bit
    assert local[0].cells[0.0][2].kept and not local[0].cells[90.0][10].kept


def test_the_command_line_refuses_a_bad_failure_in_one_line_and_writes_the_static_layout(tmp_path):
    bad = subprocess.run([sys.executable, "-m", "dp_nodes.level3.cli", VESSEL, "--failure", "Thr9", "--out",
                          str(tmp_path)], capture_output=True, text=True)
    assert bad.returncode == 2 and len(bad.stderr.strip().splitlines()) == 1 and "Thr9" in bad.stderr
    ok = subprocess.run([sys.executable, "-m", "dp_nodes.level3.cli", VESSEL, "--directions", "90", "--dp-numbers",
                         "2,4", "--search", "grid", "--exposure-s", "10", "--jobs", "1", "--no-plots", "--out",
                         str(tmp_path)], capture_output=True, text=True)
    assert ok.returncode == 0, ok.stderr
    res = json.loads((tmp_path / "capability.json").read_text())
    assert res["level"] == "3" and res["cases"]["intact"]["directions_deg"] == [90.0]
    assert res["static"]["L1"]["dp_number"][0] is not None and len(res["cases"]["intact"]["cells"]) == 2

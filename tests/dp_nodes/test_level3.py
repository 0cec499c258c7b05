"""The Level 3 / 3-site sweep (dp_nodes.level3): cells built from DNV Table 2-1 at model scale, a lost
cell ended where it is lost, the guided search and the bisection against a grid, resuming a killed
sweep from its cache, and the same sweep on a 2-worker Dask cluster on 127.0.0.1."""

from __future__ import annotations

import dataclasses
import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from dp_nodes.core import indicators as ind
from dp_nodes.level3 import cells as cl
from dp_nodes.level3 import sweep as sw
from dp_nodes.loop.inprocess import run_inprocess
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
    assert SPEC.key() != dataclasses.replace(SPEC, full_exposure=True).key()
    # the bytes of the vessel file and of its base: a changed base, or another base, is a new cell
    top, base = Path(VESSEL), Path(VESSEL).with_name("msv_1to36.yaml")
    (tmp_path / top.name).write_bytes(top.read_bytes())
    (tmp_path / base.name).write_bytes(base.read_bytes())
    spec = dataclasses.replace(SPEC, vessel=str(tmp_path / top.name))
    first = spec.key()
    assert spec.key() == first
    with (tmp_path / base.name).open("a") as f:
        f.write("\n# a comment\n")
    second = spec.key()
    assert second != first
    (tmp_path / "other.yaml").write_bytes(base.read_bytes())
    text = (tmp_path / top.name).read_text().replace(f"base: {base.name}", "base: other.yaml")
    assert "base: other.yaml" in text
    (tmp_path / top.name).write_text(text)
    assert spec.key() not in (first, second)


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
        bis = sw.sweep(SPEC, dirs, list(range(12)), [None], tmp_path / "b", ex, search="bisect", first_guess={0.0: 9},
                       progress=lambda s: None)
    assert [bis[0].capability(d) for d in dirs] == [7, 4, None, 11]
    # 13 outcomes (none, 0..11): 4 runs; one more where a first guess (the static number) missed
    assert [sum(1 for d, _ in fake.runs if d == dd) for dd in dirs] == [5, 4, 3, 4]
    fake.runs.clear()
    with sw.Executor(1) as ex:
        grid = sw.sweep(SPEC, dirs, list(range(12)), [None], tmp_path / "g", ex, search="grid", progress=lambda s: None)
    assert [grid[0].capability(d) for d in dirs] == [7, 4, None, 11] and len(fake.runs) == 48


def _runs_per_direction(fake: _Fake, dirs: list[float]) -> list[int]:
    return [sum(1 for d, _ in fake.runs if d == dd) for dd in dirs]


def test_the_guided_search_costs_two_runs_where_the_guess_is_right_and_its_neighbours_guess_the_rest(tmp_path,
                                                                                                    monkeypatch):
    dirs = [float(d) for d in range(0, 360, 10)]
    fake = _Fake(dict.fromkeys(dirs, 5))
    monkeypatch.setattr(sw, "run_cell", fake)
    with sw.Executor(1) as ex:
        res = sw.sweep(SPEC, dirs, list(range(12)), [None], tmp_path / "a", ex, first_guess=dict.fromkeys(dirs, 5),
                       progress=lambda s: None)
    assert [res[0].capability(d) for d in dirs] == [5] * 36
    assert _runs_per_direction(fake, dirs) == [2] * 36          # 5 kept, 6 lost
    fake.runs.clear()
    with sw.Executor(1) as ex:  # a static guess 2 too high: 7, 6 lost, 5 kept; the neighbours' guess is right
        sw.sweep(SPEC, dirs, list(range(12)), [None], tmp_path / "b", ex, first_guess=dict.fromkeys(dirs, 7),
                 progress=lambda s: None)
    assert _runs_per_direction(fake, dirs) == [3, 2] * 18
    fake.runs.clear()
    with sw.Executor(1) as ex:  # the same miss with bisection: 7 lost, 3, 5 kept, 6 lost
        sw.sweep(SPEC, dirs, list(range(12)), [None], tmp_path / "c", ex, search="bisect",
                 first_guess=dict.fromkeys(dirs, 7), progress=lambda s: None)
    assert _runs_per_direction(fake, dirs) == [4] * 36
    # Level 3 one below a static number that varies with the direction: the neighbours' shift of −1
    # applied to each direction's own static number is right where their mean capability is not
    static = {d: 3 + i % 5 for i, d in enumerate(dirs)}
    fake = _Fake({d: k - 1 for d, k in static.items()})
    monkeypatch.setattr(sw, "run_cell", fake)
    with sw.Executor(1) as ex:
        res = sw.sweep(SPEC, dirs, list(range(12)), [None], tmp_path / "d", ex, first_guess=static,
                       progress=lambda s: None)
    assert [res[0].capability(d) for d in dirs] == [k - 1 for k in static.values()]
    assert _runs_per_direction(fake, dirs) == [2] * 36


def test_failure_cases_run_side_by_side_each_from_its_own_guess(tmp_path, monkeypatch):
    dirs = [float(d) for d in range(0, 360, 30)]
    intact = {d: 4 + i % 3 for i, d in enumerate(dirs)}
    lost = {d: k - 2 for d, k in intact.items()}

    class Two(_Fake):
        def __call__(self, spec: cl.CellSpec) -> cl.CellResult:
            self.threshold = intact if spec.failed is None else lost
            return super().__call__(spec)

    fake = Two(intact)
    monkeypatch.setattr(sw, "run_cell", fake)
    order: list[str | None] = []
    with _Shuffled(3) as ex:
        res = sw.sweep(SPEC, dirs, list(range(12)), [None, "Thr1"], tmp_path, ex,
                       case_guesses={None: intact, "Thr1": lost},
                       progress=lambda line: order.append("Thr1" if "Thr1 lost" in line else None))
    assert [c.name for c in res] == ["intact", "Thr1 lost"]
    assert [res[0].capability(d) for d in dirs] == list(intact.values())
    assert [res[1].capability(d) for d in dirs] == list(lost.values())
    assert len(fake.runs) == 2 * 2 * len(dirs)  # every guess right: 2 runs a direction and case
    # the two cases' cells interleave (one case's tail does not wait for the other to end)
    first_lost, last_intact = order.index("Thr1"), len(order) - 1 - order[::-1].index(None)
    assert first_lost < last_intact


def test_directions_go_round_the_circle_only_when_they_cover_it():
    assert sw._neighbours([0.0, 90.0, 180.0, 270.0])[0.0] == [270.0, 90.0]
    half = sw._neighbours([0.0, 30.0, 60.0, 90.0])  # an arc: its ends have one neighbour
    assert half[0.0] == [30.0] and half[90.0] == [60.0] and half[30.0] == [0.0, 60.0]
    assert sw._neighbours([350.0, 0.0, 10.0])[350.0] == [0.0]  # an arc through 0
    assert sw._neighbours([0.0, 120.0, 240.0])[0.0] == [240.0, 120.0]


class _Shuffled(sw.Executor):
    """Jobs 1, but the queued cells finish in a seeded random order (as on a pool or cluster)."""

    def __init__(self, seed: int) -> None:
        super().__init__(1)
        self.rng = np.random.default_rng(seed)

    def next_finished(self) -> tuple[cl.CellSpec, cl.CellResult]:
        self._queued.rotate(-int(self.rng.integers(len(self._queued))))
        return super().next_finished()


@pytest.mark.parametrize(("seed", "count", "step"), [(0, 12, 30), (1, 12, 30), (2, 1, 10), (3, 2, 10), (4, 3, 10),
                                                  (5, 5, 20), (6, 36, 10), (7, 7, 30)])
def test_every_search_finds_the_grids_capability_and_runs_the_same_cells_in_any_order(tmp_path, monkeypatch, seed,
                                                                                      count, step):
    rng = np.random.default_rng(seed)
    dirs = [float(d) for d in range(0, count * step, step)]
    numbers = [1, 2, 4, 5, 6, 8, 9, 11]  # not contiguous: only these are run
    threshold = {d: int(rng.integers(-2, 13)) for d in dirs}
    truth = [max((k for k in numbers if k <= threshold[d]), default=None) for d in dirs]
    guess = {d: int(rng.integers(-3, 16)) for d in dirs if rng.random() < 0.8}
    for search in ("guided", "bisect", "grid"):
        runs = []
        for order in (None, seed, seed + 100):
            fake = _Fake(threshold)
            monkeypatch.setattr(sw, "run_cell", fake)
            out = tmp_path / f"{search}{order}"
            if order == seed + 100:  # half the first run's cells cached: they come back mixed with run ones
                out = tmp_path / f"{search}None"
                cached = sorted((out / "cells").glob("*.json"))
                for f in cached[::2]:
                    f.unlink()
                assert len(cached) == len(runs[0])
            with (sw.Executor(1) if order is None else _Shuffled(order)) as ex:
                res = sw.sweep(SPEC, dirs + dirs[:1], numbers + [numbers[0]], [None], out, ex, search=search,
                               first_guess=guess, progress=lambda s: None)
            assert [res[0].capability(d) for d in dirs] == truth, search
            assert {k for _, k in fake.runs} <= set(numbers)
            assert len(fake.runs) == len(set(fake.runs))  # no cell twice, a direction given twice included
            runs.append(sorted(fake.runs) if order != seed + 100 else None)
            if order == seed + 100:  # only the deleted half ran again; the search saw every cell of the first run
                assert len(fake.runs) == (len(runs[0]) + 1) // 2
                assert {(c.direction_deg, c.dp_number) for cs in res[0].cells.values() for c in cs.values()} == \
                    set(runs[0])
        assert runs[0] == runs[1], search


def test_a_lost_cell_ends_at_its_first_pose_outside_the_limits_as_a_prefix_of_the_full_run():
    spec = dataclasses.replace(SPEC, dp_number=10, direction_deg=60.0, exposure_s=30.0)
    sc, ramp, _ = cl.scenario(spec)
    full = run_inprocess(sc).arrays()
    cut = run_inprocess(sc, until_lost=sc.evaluation)
    e = sc.evaluation
    r, dpsi = ind.deviation(full["eta_truth"], e.eta_ref_tank)
    outside = (full["t_truth"] >= e.start_s) & ~((r <= e.radius_limit_m) & (np.abs(dpsi) <= e.heading_limit_rad))
    first = int(np.flatnonzero(outside)[0])
    assert cut.lost_at_s == full["t_truth"][first]
    part = cut.arrays()
    assert len(part["t_truth"]) == first + 1
    for k, v in part.items():
        np.testing.assert_array_equal(v, full[k][: len(v)], err_msg=k)
    lost, whole = cl.run_cell(spec), cl.run_cell(dataclasses.replace(spec, full_exposure=True))
    assert not lost.kept and not whole.kept and lost.key != whole.key
    assert lost.lost_at_s == cut.lost_at_s and whole.lost_at_s is None
    evaluated = full["t_truth"][: first + 1] >= e.start_s
    assert lost.r_max_m == float(np.max(r[: first + 1][evaluated]))


def test_a_kept_cell_runs_its_whole_exposure_with_the_same_result_as_without_the_stop():
    spec = dataclasses.replace(SPEC, dp_number=2, direction_deg=0.0, exposure_s=10.0)
    a, b = cl.run_cell(spec), cl.run_cell(dataclasses.replace(spec, full_exposure=True))
    assert a.kept and a.lost_at_s is None
    assert dataclasses.replace(a, key="") == dataclasses.replace(b, key="")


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
            # deterministic, bit for bit (JSON: a cell lost before its exposure's first tick has T_dyn NaN)
            assert json.dumps(dataclasses.asdict(a)) == json.dumps(dataclasses.asdict(b))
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

"""The dynamic-factor database (static_tool.dynfactor): round trip, refusals, concurrent writers,
the interpolation of f_dyn and the corrected prognosis."""

from __future__ import annotations

import dataclasses
import json
import math
import multiprocessing
import sqlite3
import subprocess
import sys

import pytest

from static_tool import dynfactor as df
from static_tool.errors import InputError
from static_tool.sweep import CapabilityOptions, capability
from static_tool.vessel import builtin_vessel_path, load_vessel

MSV = load_vessel(builtin_vessel_path("msv_1to36"))


def _row(**kw) -> df.FactorRow:
    base = dict(condition="current", heading_deg=90.0, dp_number=None, method="pid", t_stat_n=0.2, t_dyn_n=0.19,
                kept=True, run_ref="test21", current_m_s=0.03)
    base.update(kw)
    return df.FactorRow.of(MSV, **base)


def test_rows_round_trip_with_every_field(tmp_path):
    db = df.FactorDb(tmp_path / "f.db")
    rows = [_row(), _row(condition="short_wave", method="mpc", t_dyn_n=0.5, t_stat_n=0.4, kept=False, hs_m=0.04,
                         tp_s=0.92, current_m_s=None), _row(condition="DP", dp_number=6, heading_deg=0.0, run_ref="s/1")]
    ids = db.add(rows)
    back = db.query()
    assert [r.id for r in back] == ids
    for r, b in zip(rows, back):
        assert dataclasses.replace(b, id=None) == r
    assert back[1].f_dyn == pytest.approx(0.5 / 0.4, rel=1e-15) and back[1].kept is False
    assert [r.run_ref for r in db.query(method="pid", vessel=MSV.name)] == ["test21", "s/1"]
    assert [r.condition for r in db.query(dp_number=6)] == ["DP"]
    # another connection (another program) reads the same rows: the file is plain SQLite
    with sqlite3.connect(tmp_path / "f.db") as con:
        assert con.execute("SELECT count(*), sum(kept) FROM dynamic_factor").fetchone() == (3, 2)


@pytest.mark.parametrize("change, field, says", [
    (dict(f_dyn=0.5), "f_dyn", "is not T_dyn / T_stat"),
    (dict(t_stat_n=0.0), "t_stat_n", "> 0"),
    (dict(t_dyn_n=math.nan), "t_dyn_n", "finite"),
    (dict(heading_deg=360.0), "heading_deg", "[0, 360)"),
    (dict(dp_number=12), "dp_number", "0..11"),
    (dict(dp_number=6.5), "dp_number", "whole"),
    (dict(method="lqr"), "method", "pid, mpc, experiment"),
    (dict(run_ref=" "), "run_ref", "non-empty"),
    (dict(hs_m=-0.1), "hs_m", ">= 0"),
    (dict(heading_deg="90"), "heading_deg", "a number"),
    (dict(kept="yes"), "kept", "true or false"),
    (dict(tp_s="long"), "tp_s", ">= 0"),
])
def test_an_inconsistent_row_is_refused_naming_field_and_value_and_nothing_is_written(tmp_path, change, field, says):
    db = df.FactorDb(tmp_path / "f.db")
    good = _row(run_ref="ok")
    bad = dataclasses.replace(_row(run_ref="bad"), **change)
    with pytest.raises(InputError) as e:
        db.add([good, bad], "rows.json")
    assert (e.value.source, e.value.field) == ("rows.json 1", field) and says in str(e.value)
    assert db.query() == []  # all or nothing


def test_a_duplicate_key_and_a_vessel_with_other_particulars_are_refused(tmp_path):
    db = df.FactorDb(tmp_path / "f.db")
    db.add([_row()])
    with pytest.raises(InputError, match="already in f.db"):
        db.add([_row(t_dyn_n=0.1)])
    other = dataclasses.replace(_row(run_ref="x"), lpp_m=3.0)
    with pytest.raises(InputError) as e:
        db.add([other])
    assert e.value.field == "vessel" and "Lpp" in str(e.value)
    assert len(db.query()) == 1


def _writer(path: str, tag: str, n: int) -> None:
    db = df.FactorDb(path)
    for k in range(n):  # many small transactions: they interleave with the other writer's
        db.add([_row(run_ref=f"{tag}/{k}", heading_deg=float(k % 36) * 10.0)])


def test_two_sweeps_writing_at_once_lose_no_row(tmp_path):
    path = str(tmp_path / "f.db")
    df.FactorDb(path)
    ctx = multiprocessing.get_context("spawn")
    procs = [ctx.Process(target=_writer, args=(path, tag, 120)) for tag in ("a", "b")]
    for p in procs:
        p.start()
    for p in procs:
        p.join(120)
        assert p.exitcode == 0
    refs = sorted(r.run_ref for r in df.FactorDb(path).query())
    assert refs == sorted([f"a/{k}" for k in range(120)] + [f"b/{k}" for k in range(120)])


def test_f_dyn_is_interpolated_periodically_in_direction_and_linearly_in_dp_number():
    rows = [dataclasses.replace(_row(condition="DP", dp_number=n, heading_deg=h, t_stat_n=1.0, t_dyn_n=f,
                                     run_ref=f"{n}/{h}"), id=i)
            for i, (n, h, f) in enumerate([(4, 0.0, 0.8), (4, 90.0, 1.0), (8, 0.0, 0.6), (8, 90.0, 0.7)])]
    got = df.interpolate(rows, 45.0, 4)
    assert got.f_dyn == pytest.approx(0.9) and got.rows == (0, 1)
    got = df.interpolate(rows, 45.0, 6)   # halfway in DP number: (0.9 + 0.65) / 2
    assert got.f_dyn == pytest.approx(0.775) and got.rows == (0, 1, 2, 3)
    # periodic: 315° lies between 90° and 360° = 0°: a quarter of the way from 0° back towards 90°
    assert df.interpolate(rows, 315.0, 4).f_dyn == pytest.approx(0.8 + (1.0 - 0.8) * (45.0 / 270.0))
    assert df.interpolate(rows, 0.0, 11).f_dyn == pytest.approx(0.6)  # beyond the rows: the nearest number


def test_the_corrected_prognosis_is_the_static_sweep_with_f_dyn_on_the_loads():
    rows = [dataclasses.replace(_row(condition="DP", dp_number=n, heading_deg=0.0, t_stat_n=1.0, t_dyn_n=0.7,
                                     run_ref=str(n)), id=n) for n in (2, 9)]
    opts = CapabilityOptions(directions_deg=(0.0, 90.0))
    res = df.correct(MSV, opts, rows)
    direct = capability(MSV, dataclasses.replace(opts, f_dyn=0.7)).cases["intact"]
    assert res.corrected.cases["intact"].dp_numbers.tolist() == direct.dp_numbers.tolist()
    assert all(f.f_dyn == pytest.approx(0.7) for f in res.factors)
    # a smaller load can only hold as much or more
    assert all(c >= s for c, s in zip(res.corrected.cases["intact"].dp_numbers, res.static.cases["intact"].dp_numbers))


def test_the_command_line_adds_queries_and_refuses_in_one_line(tmp_path):
    db = tmp_path / "f.db"
    run = [sys.executable, "-m", "static_tool", "dynfactor"]
    ok = subprocess.run(run + ["add", "--db", str(db), "--vessel", "msv_1to36", "--condition", "current", "--heading",
                               "90", "--method", "pid", "--t-stat", "0.2", "--t-dyn", "0.19", "--kept", "--run", "t21"],
                        capture_output=True, text=True)
    assert ok.returncode == 0, ok.stderr
    bad = subprocess.run(run + ["add", "--db", str(db), "--vessel", "msv_1to36", "--condition", "current", "--heading",
                                "90", "--method", "pid", "--t-stat", "0.2", "--t-dyn", "0.19", "--f-dyn", "2",
                                "--kept", "--run", "t21b"], capture_output=True, text=True)
    assert bad.returncode == 2 and len(bad.stderr.strip().splitlines()) == 1 and "f_dyn" in bad.stderr
    q = subprocess.run(run + ["query", "--db", str(db), "--json"], capture_output=True, text=True)
    rows = json.loads(q.stdout)
    assert [r["run_ref"] for r in rows] == ["t21"] and rows[0]["f_dyn"] == pytest.approx(0.95)


@pytest.mark.parametrize("content, field", [("{bad json", "<file>"), ('{"a": 1}', "<top>"), ("[1]", "[0]"),
                                            ('[{"vessel": "x"}]', "[0]")])
def test_a_bad_rows_file_is_refused_in_one_line_and_the_database_is_untouched(tmp_path, content, field):
    rows = tmp_path / "rows.json"
    rows.write_text(content)
    db = tmp_path / "f.db"
    bad = subprocess.run([sys.executable, "-m", "static_tool", "dynfactor", "add", "--db", str(db), "--rows", str(rows)],
                         capture_output=True, text=True)
    assert bad.returncode == 2 and len(bad.stderr.strip().splitlines()) == 1, bad.stderr
    assert "rows.json" in bad.stderr and field in bad.stderr
    assert df.FactorDb(db).query() == []

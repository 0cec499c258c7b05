"""``./dp compare --rrd``: the Rerun recording holds, per run and model, exactly the measured pose,
the k-step predictions at the times they predict and the residual force that compare computed,
and a blueprint with a view for each (read back with rerun's own chunk reader)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
from rerun.chunk import RrdReader

from dp_nodes.bags.measured import read_measured_run
from dp_nodes.validation.cli import main
from dp_nodes.validation.hidden import make_hidden
from sim_plant.config import load_plant_model
from sim_plant.environment import EnvironmentSpec
from sim_plant.validation.compare import CompareSettings, compare_run
from tests.rrd_blueprint import blueprint_origins


def _series(rrd: Path) -> tuple[dict[str, tuple[np.ndarray, np.ndarray]], set[str]]:
    """(entity → (run_time [s], values) of every time series, static entities)."""
    out: dict[str, tuple[list[float], list[float]]] = {}
    static = set()
    for ch in RrdReader(str(rrd)).stream().to_chunks():
        if ch.is_static:
            static.add(str(ch.entity_path))
            continue
        rb = ch.to_record_batch()
        t = rb.column("run_time").cast("int64").to_numpy() / 1e9
        v = [x[0] for x in rb.column("Scalars:scalars").to_pylist()]
        ts, vs = out.setdefault(str(ch.entity_path), ([], []))
        ts.extend(t.tolist())
        vs.extend(v)
    return {e: (np.array(t), np.array(v, dtype=float)) for e, (t, v) in out.items()}, static


def test_the_recording_overlays_what_compare_computed(tmp_path):
    out = tmp_path / "hid"
    make_hidden("thrust_coefficient", "Thr1", {"kappa": -0.3}, seed=4, out=out, runs=1, duration_s=40.0)
    bag = out / "runs" / "run_00"
    rrd = tmp_path / "compare.rrd"
    assert main([str(bag), "--model", str(out / "baseline.yaml"), "--model", str(out / "truth.yaml"),
                 "--horizons", "1", "5", "--rrd", str(rrd)]) == 0
    series, static = _series(rrd)
    run = read_measured_run(bag)
    ok = run.pose.valid
    t, x = series["/run_00/x/measured"]
    np.testing.assert_allclose(t, run.pose.t_s[ok], atol=1e-9)
    np.testing.assert_array_equal(x, run.pose.eta_tank[ok, 0])
    settings = CompareSettings(horizons_s=(1.0, 5.0))
    for label in ("baseline", "truth"):
        result = compare_run(load_plant_model(out / f"{label}.yaml"), EnvironmentSpec(), run, settings)
        p5 = result.horizon(5.0)
        t, y = series[f"/run_00/y/{label}/5s"]
        np.testing.assert_allclose(t, p5.start_s + 5.0, atol=1e-9)
        np.testing.assert_array_equal(y, p5.predicted[:, 1])
        t, psi = series[f"/run_00/psi/{label}/1s"]
        measured_deg = np.degrees(np.unwrap(run.pose.eta_tank[ok, 2]))
        near = np.interp(t, run.pose.t_s[ok], measured_deg)
        assert np.max(np.abs(psi - near)) < 5.0  # on the measured curve's turn, within the prediction's error
        t, fx = series[f"/run_00/force/X/{label}"]
        np.testing.assert_allclose(t, result.grid_s, atol=1e-9)
        expected = np.where(result.force_supported, result.force_residual[:, 0], math.nan)
        np.testing.assert_array_equal(np.isnan(fx), np.isnan(expected))
        np.testing.assert_allclose(fx[~np.isnan(fx)], expected[~np.isnan(expected)], rtol=1e-6)
    assert "/run_00/track/measured" in static
    views = {"/run_00/x", "/run_00/y", "/run_00/psi", "/run_00/force/X", "/run_00/force/N", "/run_00/track"}
    assert views <= blueprint_origins(rrd)

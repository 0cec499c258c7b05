"""Level 3 speed (issue 15): one 30-min model-scale exposure in-process with the PID and with the MPC
(targets ≥ 1000× and ≥ 100× real time on one core), and a Level 3 sweep on this machine's cores and
through a 2-worker Dask LocalCluster on 127.0.0.1 (target for the full 36 × 11 plot: ≤ 20 min on
2 cores).

The exposure is a Level 3 cell (dp_nodes.level3.cells): the MSV 1:36 (CFD hull, settled thrust),
DP number 6 from 90°, the QP allocation, build-up then 1800 s. Wall time of the whole closed loop
(plant, mocap model, observer, controller, allocator, bridge), one process, BLAS on one thread; the
per-runner split is measured by timing each runner's calls.

    ./dp python bench/level3.py                       # the two exposures
    ./dp python bench/level3.py --lost-cell           # a lost cell run out: the allocator's paths per tick
    ./dp python bench/level3.py --sweep [--directions 36] [--search guided|bisect|grid] [--full-exposure]
                                        [--exposure-s S] [--dask]

The sweep is the command a user runs, timed from outside: ``./dp capability-l3
msv_1to36_cfd.yaml --no-plots`` (36 directions × DP 0–11, PID, intact, the DNV exposure, 2 local
processes; its static Level 1 capability is the first guess), in a fresh output directory so that
no cell is cached; with ``--dask`` also through a 2-worker LocalCluster on 127.0.0.1.
"""

from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")

import argparse  # noqa: E402
import dataclasses  # noqa: E402
import json  # noqa: E402
import subprocess  # noqa: E402
import sys  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

from machine import machine  # noqa: E402

from dp_nodes.level3 import cells as cl  # noqa: E402
from dp_nodes.level3 import sweep as sw  # noqa: E402
from dp_nodes.loop import inprocess  # noqa: E402
from dp_nodes.loop import runners as rn  # noqa: E402
from static_tool.vessel import builtin_vessel_path  # noqa: E402

VESSEL = str(builtin_vessel_path("msv_1to36").with_name("msv_1to36_cfd.yaml"))
SPEC = cl.CellSpec(VESSEL, 90.0, 6, None, "pid", None, exposure_s=1800.0, radius_limit_m=0.14,
                   heading_limit_deg=3.0, seed=1)


def _timed_runners() -> dict[str, list[float]]:
    """Wrap the runners' per-tick methods with timers (the split of the loop's time)."""
    spent: dict[str, list[float]] = {}
    for cls, methods in ((rn.PlantRunner, ("step",)), (rn.ObserverRunner, ("step",)),
                         (rn.ControllerRunner, ("dp_step",)), (rn.AllocatorRunner, ("step",)),
                         (rn.BridgeRunner, ("setpoints",))):
        for m in methods:
            if not hasattr(cls, m):
                continue
            orig = getattr(cls, m)
            acc = spent.setdefault(cls.__name__, [0.0])

            def wrapped(self, *a, __orig=orig, __acc=acc, **k):  # type: ignore[no-untyped-def]
                t0 = time.perf_counter()
                try:
                    return __orig(self, *a, **k)
                finally:
                    __acc[0] += time.perf_counter() - t0

            setattr(cls, m, wrapped)
    return spent


def exposure(controller: str, spent: dict[str, list[float]]) -> None:
    spec = dataclasses.replace(SPEC, controller=controller)
    sc, ramp, _ = cl.scenario(spec)
    for v in spent.values():
        v[0] = 0.0
    t0 = time.perf_counter()
    inprocess.run_inprocess(sc)
    wall = time.perf_counter() - t0
    split = ", ".join(f"{k.replace('Runner', '')} {v[0]:.1f} s" for k, v in spent.items())
    print(f"{controller.upper():>4}: {sc.duration_s:.0f} s of model time ({ramp:.0f} s build-up + 1800 s exposure) in "
          f"{wall:.1f} s = {sc.duration_s / wall:.0f}x real time  [{split}]")


def sweep(directions: int, search: str, full_exposure: bool, use_dask: bool, exposure_s: float | None) -> None:
    step = 360 // directions
    cmd = [sys.executable, "-m", "dp_nodes.level3.cli", VESSEL, "--directions", f"0-{360 - step}:{step}",
           "--search", search, "--no-plots"] + (["--full-exposure"] if full_exposure else []) + \
        ([] if exposure_s is None else ["--exposure-s", str(exposure_s)])
    runs: list[tuple[str, list[str]]] = [("2 local processes", ["--jobs", "2"])]
    cluster = None
    if use_dask:
        from distributed import LocalCluster

        cluster = LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
                               dashboard_address=None)
        runs.append(("Dask LocalCluster, 2 workers", ["--executor", cluster.scheduler_address]))
    try:
        for label, extra in runs:
            with tempfile.TemporaryDirectory() as tmp:
                t0 = time.perf_counter()
                subprocess.run(cmd + extra + ["--out", tmp], check=True, stdout=subprocess.DEVNULL)
                wall = time.perf_counter() - t0
                res = json.loads((Path(tmp) / "capability.json").read_text())
            cells = res["cases"]["intact"]["cells"]
            lost = [c for c in cells if c["lost_at_s"] is not None]
            model = sum(c["buildup_s"] + res["exposure_s"] if c["lost_at_s"] is None else c["lost_at_s"] for c in cells)
            print(f"./dp capability-l3 on {label}: {directions} directions x DP 0-11, {search} search, "
                  f"{len(cells)} cells ({sum(c['kept'] for c in cells)} kept, {len(lost)} ended where lost), "
                  f"{model / 3600:.1f} h of model time, in {wall / 60:.1f} min")
            print(f"  capability {res['cases']['intact']['dp_number']}")
            if lost:
                into = sorted(c["lost_at_s"] - c["buildup_s"] for c in lost)
                print(f"  lost cells ended {into[len(into) // 2]:.1f} s into the exposure (median; "
                      f"{sum(t < 0.1 for t in into)} of {len(lost)} at its first pose, the last at {into[-1]:.0f} s)")
    finally:
        if cluster is not None:
            cluster.close()


def lost_cell_methods(direction_deg: float, dp_number: int, exposure_s: float) -> None:
    """One lost cell run to its end: how often the allocator took each path, and the speed."""
    from collections import Counter

    from dp_nodes.core import dynamic_allocation as da

    count: Counter[str] = Counter()
    orig = da.DynamicAllocator.step

    def step(self, *a, **k):  # type: ignore[no-untyped-def]
        out = orig(self, *a, **k)
        count[out[0].method.split(" (")[0]] += 1
        return out

    da.DynamicAllocator.step = step  # type: ignore[method-assign]
    spec = dataclasses.replace(SPEC, direction_deg=direction_deg, dp_number=dp_number, exposure_s=exposure_s)
    sc, ramp, _ = cl.scenario(spec)
    t0 = time.perf_counter()
    rec = inprocess.run_inprocess(sc).arrays()
    wall = time.perf_counter() - t0
    r = (rec["eta_truth"][:, 0] ** 2 + rec["eta_truth"][:, 1] ** 2) ** 0.5
    print(f"a lost cell run to its end ({direction_deg:g} deg, DP {dp_number}, {ramp:.0f} s build-up + {exposure_s:.0f} s): "
          f"{sc.duration_s / wall:.0f}x real time, r_max {r.max():.1f} m; allocator paths per tick {dict(count)}")


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--sweep", action="store_true")
    p.add_argument("--directions", type=int, default=36)
    p.add_argument("--search", choices=sw.SEARCHES, default="guided")
    p.add_argument("--full-exposure", action="store_true")
    p.add_argument("--exposure-s", type=float, help="the sweep's exposure (default the CLI's: DNV 3 h full scale)")
    p.add_argument("--dask", action="store_true")
    p.add_argument("--lost-cell", action="store_true", help="one lost cell (350 deg, DP 9) run to its end")
    args = p.parse_args()
    print(machine("one process" if not args.sweep else "sweep"))
    if args.lost_cell:
        lost_cell_methods(350.0, 9, 300.0)
    elif args.sweep:
        sweep(args.directions, args.search, args.full_exposure, args.dask, args.exposure_s)
    else:
        spent = _timed_runners()
        exposure("pid", spent)
        exposure("mpc", spent)


if __name__ == "__main__":
    main()

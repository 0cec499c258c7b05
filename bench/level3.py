"""Level 3 speed (issue 15): one 30-min model-scale exposure in-process with the PID and with the MPC
(targets ≥ 1000× and ≥ 100× real time on one core), and a Level 3 sweep on this machine's cores and
through a 2-worker Dask LocalCluster on 127.0.0.1 (target for the full 36 × 11 plot: ≤ 20 min on
2 cores).

The exposure is a Level 3 cell (dp_nodes.level3.cells): the MSV 1:36 (CFD hull, settled thrust),
DP number 6 from 90°, the QP allocation, build-up then 1800 s. Wall time of the whole closed loop
(plant, mocap model, observer, controller, allocator, bridge), one process, BLAS on one thread; the
per-runner split is measured by timing each runner's calls.

    ./dp python bench/level3.py                       # the two exposures
    ./dp python bench/level3.py --sweep --directions 36 [--exposure-s 1800] [--dask]
"""

from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")

import argparse  # noqa: E402
import dataclasses  # noqa: E402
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


def sweep(directions: int, exposure_s: float, use_dask: bool) -> None:
    dirs = [float(d) for d in range(0, 360, 360 // directions)][:directions]
    spec = dataclasses.replace(SPEC, exposure_s=exposure_s)
    for label, kw in (("2 local processes", {"jobs": 2}),) + ((("Dask LocalCluster, 2 workers", {}),) if use_dask else ()):
        with tempfile.TemporaryDirectory() as tmp:
            t0 = time.perf_counter()
            if kw:
                with sw.Executor(**kw) as ex:
                    cases = sw.sweep(spec, dirs, list(range(12)), [None], Path(tmp), ex, progress=lambda s: None)
            else:
                from distributed import LocalCluster

                with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
                                  dashboard_address=None) as cluster, sw.Executor(address=cluster.scheduler_address) as ex:
                    cases = sw.sweep(spec, dirs, list(range(12)), [None], Path(tmp), ex, progress=lambda s: None)
            wall = time.perf_counter() - t0
            n = sum(len(c) for c in cases[0].cells.values())
            caps = [cases[0].capability(d) for d in dirs]
            print(f"sweep on {label}: {len(dirs)} directions x DP 0-11 (bisection: {n} cells, exposure "
                  f"{exposure_s:.0f} s) in {wall / 60:.1f} min; capability {caps}")


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--sweep", action="store_true")
    p.add_argument("--directions", type=int, default=36)
    p.add_argument("--exposure-s", type=float, default=1800.0)
    p.add_argument("--dask", action="store_true")
    args = p.parse_args()
    print(machine("one process" if not args.sweep else "sweep"))
    if args.sweep:
        sweep(args.directions, args.exposure_s, args.dask)
    else:
        spent = _timed_runners()
        exposure("pid", spent)
        exposure("mpc", spent)


if __name__ == "__main__":
    main()

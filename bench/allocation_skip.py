"""The per-tick QP's SLSQP fallback with and without OSQP's infeasibility certificate trusted
(docs/level3.md, Speed): the Level 3 PID exposure of bench/level3.py run twice, back to back, with
the allocator's time, its SLSQP calls, and whether the two runs' records are identical.

    ./dp python bench/allocation_skip.py [--exposure-s 1800]
"""

from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")

import argparse  # noqa: E402
import dataclasses  # noqa: E402
import time  # noqa: E402
from typing import Any  # noqa: E402

import numpy as np  # noqa: E402
from level3 import SPEC  # noqa: E402
from machine import machine  # noqa: E402

import dp_nodes.core.dynamic_allocation as da  # noqa: E402
from dp_nodes.level3 import cells  # noqa: E402
from dp_nodes.loop.inprocess import run_inprocess  # noqa: E402


def run(sc: Any, trust: bool) -> tuple[dict[str, np.ndarray], float, float, int]:
    """(records, wall [s], allocator time [s], SLSQP calls) with the certificate trusted or not."""
    slsqp, solve, step = da.DynamicAllocator._least_squares_slsqp, da._Problem.solve, da.DynamicAllocator.step
    calls, spent = [0], [0.0]

    def counted(self: Any, *a: Any) -> Any:
        calls[0] += 1
        return slsqp(self, *a)

    def solve_as_told(self: Any, *a: Any) -> Any:
        x = solve(self, *a)
        self.infeasible = self.infeasible and trust
        return x

    def timed(self: Any, *a: Any, **k: Any) -> Any:
        t0 = time.perf_counter()
        try:
            return step(self, *a, **k)
        finally:
            spent[0] += time.perf_counter() - t0

    da.DynamicAllocator._least_squares_slsqp, da._Problem.solve, da.DynamicAllocator.step = counted, solve_as_told, timed
    try:
        t0 = time.perf_counter()
        rec = run_inprocess(sc).arrays()
        return rec, time.perf_counter() - t0, spent[0], calls[0]
    finally:
        da.DynamicAllocator._least_squares_slsqp, da._Problem.solve, da.DynamicAllocator.step = slsqp, solve, step


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--exposure-s", type=float, default=1800.0)
    args = p.parse_args()
    print(machine("one process, the two runs back to back"))
    sc, ramp, _ = cells.scenario(dataclasses.replace(SPEC, exposure_s=args.exposure_s))
    out = {}
    for trust in (False, True):
        rec, wall, alloc, calls = run(sc, trust)
        out[trust] = rec
        print(f"certificate {'trusted' if trust else 'ignored'}: {sc.duration_s:.0f} s model time in {wall:.1f} s "
              f"({sc.duration_s / wall:.0f}x real time), allocator {alloc:.1f} s, SLSQP calls {calls}")
    same = all(np.array_equal(out[True][k], out[False][k], equal_nan=True) for k in out[False])
    print(f"records identical: {same}")


if __name__ == "__main__":
    main()

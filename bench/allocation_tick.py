"""Benchmark of the rate-limited per-tick allocation (dp_nodes.core.dynamic_allocation) on one core.

Run: ``./dp python bench/allocation_tick.py`` (about a minute). Prints the machine first, then the
median / p99 wall time of one control tick (``DynamicAllocator.step``, everything included:
reachable zone combinations, OSQP update + solve, checks, DNV power) for the 1:36 MSV at
dt = 0.1 s with the prototype's rate limits (slew 90°/s, full thrust in 3.33 s), over

1. a slowly rotating demand: |F| = 2 N turning once in 120 s, Mz = 0.3 N·m·sin(2·angle);
2. a random walk of the demand (seeded), kept within 3.5 N / 1 N·m;
3. for reference, the same random walk with the rate limits off (all 16 zone combinations,
   static_tool's stage-1 QP) and static_tool's ``QpAllocator.allocate`` (stage 1) on the same demands.

Target (issue: dynamic allocation): median well under 0.3 ms per tick.
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import math  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from collections import Counter  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]

from machine import machine  # noqa: E402

from dp_nodes.core.dynamic_allocation import (  # noqa: E402
    AllocatorState,
    DynamicAllocationParams,
    DynamicAllocator,
)
from static_tool import QpAllocator, builtin_vessel_path, load_vessel  # noqa: E402

DT = 0.1
TICKS = 3000


def rotating(n: int) -> np.ndarray:
    t = np.arange(n) * DT
    ang = 2.0 * math.pi * t / 120.0
    return np.column_stack([2.0 * np.cos(ang), 2.0 * np.sin(ang), 0.3 * np.sin(2.0 * ang)])


def random_walk(n: int, seed: int = 1) -> np.ndarray:
    rng = np.random.default_rng(seed)
    out = np.zeros((n, 3))
    d = np.array([1.0, 0.0, 0.0])
    for k in range(n):
        d = d + rng.normal(0.0, [0.05, 0.05, 0.015])
        f = math.hypot(d[0], d[1])
        if f > 3.5:
            d[:2] *= 3.5 / f
        d[2] = min(max(d[2], -1.0), 1.0)
        out[k] = d
    return out


def run(allocator: DynamicAllocator, demands: np.ndarray) -> tuple[np.ndarray, Counter[int], float]:
    state = AllocatorState.zero(allocator.n)
    times = np.empty(len(demands))
    combos: Counter[int] = Counter()
    met = 0
    for k, demand in enumerate(demands):
        t0 = time.perf_counter()
        res, state = allocator.step(state, demand, DT)
        times[k] = time.perf_counter() - t0
        combos[res.combos_solved] += 1
        met += res.feasible
    return times, combos, met / len(demands)


def report(name: str, times: np.ndarray, combos: Counter[int] | None = None, met: float | None = None) -> None:
    warm = times[50:]  # the first ticks set problems up and ramp the thrust from zero
    line = f"  {name:<44} median {np.median(warm) * 1e3:6.3f} ms   p99 {np.percentile(warm, 99) * 1e3:6.3f} ms"
    if met is not None:
        line += f"   demand met {100 * met:5.1f} %"
    print(line)
    if combos is not None:
        share = ", ".join(f"{k}: {100 * v / sum(combos.values()):.0f} %" for k, v in sorted(combos.items()))
        print(f"  {'':<44} zone combinations solved per tick: {share}")


def main() -> int:
    if hasattr(os, "sched_setaffinity"):
        os.sched_setaffinity(0, {sorted(os.sched_getaffinity(0))[-1]})
    print(machine("pinned to 1"))
    vessel = load_vessel(builtin_vessel_path("msv_1to36"))
    params = DynamicAllocationParams.for_vessel(vessel)
    print(f"MSV 1:36, dt {DT} s, slew {math.degrees(params.slew_rad_s[0]):.0f} deg/s, thrust rate "
          f"{', '.join(f'{r:.2f}' for r in params.thrust_rate_n_s)} N/s, {TICKS} ticks per sequence")
    sequences = {"slowly rotating demand": rotating(TICKS), "random-walk demand": random_walk(TICKS)}
    for name, demands in sequences.items():
        alloc = DynamicAllocator(vessel, params)
        alloc.warm_up()
        times, combos, met = run(alloc, demands)
        report(f"{name}, rate-limited", times, combos, met)
    free = DynamicAllocator(vessel, DynamicAllocationParams.unlimited(len(vessel.thrusters)))
    free.warm_up()
    times, combos, met = run(free, sequences["random-walk demand"])
    report("random walk, no rate limits (16 combinations)", times, None, met)
    qp = QpAllocator(free.case().regions, refine_candidates=0)
    scale = np.array(vessel.load_scale)
    t_static = []
    for demand in sequences["random-walk demand"]:
        t0 = time.perf_counter()
        qp.allocate(demand * scale)
        t_static.append(time.perf_counter() - t0)
    report("random walk, static_tool QpAllocator stage 1", np.array(t_static))
    return 0


if __name__ == "__main__":
    sys.exit(main())

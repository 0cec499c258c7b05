"""Benchmark of static_tool on one core: sweep time, single-allocation time, QP vs exact reference.

Run: ``./dp python bench/static_sweep.py`` (about two minutes). Prints the machine first.
Figures (targets from issue 2):
  1. RV Level 1 sweep, 36 directions x DP 0-11, intact, every DNV loss on:
     (a) the DP-number sweep itself (target <= 0.3 s; the best open Level 1 code ~0.9 s),
     (b) the whole capability run as the CLI does it (+ fractional capability by bisection,
         least-power allocations at the DP held and at the power-polar DP number).
  2. Median time of one least-power allocation over all its zone combinations (target <= 1 ms):
     on the sweep's own demands and on random feasible demands; stage 1 (the dissertation's QP
     over all sub-problems, with the branch and bound that skips those its power bound rules
     out) and with the refinement on DNV power; and stage 1 solving every sub-problem.
  3. Speed ratio QP / exact nonlinear reference on the same demands (target >= 50x), with the
     power ratio QP / exact.
  4. The power plant (issue 16): the sweep time of 1a on the RV with its power plant
     (static_tool/vessels/rescue_vessel_power.yaml), its capability run with every failure, and
     per direction the DP number of each switchboard failure thrust-limited (rescue_vessel.yaml,
     the same failure groups as lost thrusters) and power-limited, and how much lower the
     continuous capability is with the power plant. The time of
     1a without a plant is the figure to hold within 10 % of the tree before the power plant.
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import math  # noqa: E402
import statistics  # noqa: E402
import time  # noqa: E402

import numpy as np  # noqa: E402
from machine import machine  # noqa: E402

from static_tool import (  # noqa: E402
    CapabilityOptions,
    ExactAllocator,
    QpAllocator,
    build_regions,
    builtin_vessel_path,
    capability,
    load_vessel,
)
from static_tool.environment import dp_environment  # noqa: E402
from static_tool.reference import sample_feasible_demands  # noqa: E402
from static_tool.sweep import CaseEvaluator, load_model_for  # noqa: E402


def dp_sweep(vessel_full, options: CapabilityOptions, lost: frozenset[str] = frozenset()) -> list[int]:
    """The DNV stepping of §2.2.2 for every direction: DP 1, 2, … until the first failure."""
    ev = CaseEvaluator(vessel_full, frozenset(), options, load_model_for(vessel_full, options.level), lost)
    out = []
    for d in options.directions_deg:
        beta = math.radians(d)
        dp = 0
        for k in range(1, 12):
            if not ev.holds(dp_environment(k), beta):
                break
            dp = k
        out.append(dp)
    return out


def sweep_demands(vessel_full, options: CapabilityOptions, result) -> list[tuple[np.ndarray, np.ndarray]]:
    """(demand, ventilation) of the capability run ``result``'s own allocations: each direction at
    the DP number held and at the power polar's."""
    ev = CaseEvaluator(vessel_full, frozenset(), options, load_model_for(vessel_full, options.level))
    demands = []
    for d, dp in zip(options.directions_deg, result.cases["intact"].dp_numbers):
        for k in (int(dp), options.power_dp_number):
            tau, vent, _ = ev.demand(dp_environment(k), math.radians(d))
            demands.append((tau, vent))
    return demands


def best_of(fn, repeat: int) -> tuple[float, float, object]:
    times, value = [], None
    for _ in range(repeat):
        t0 = time.perf_counter()
        value = fn()
        times.append(time.perf_counter() - t0)
    return min(times), statistics.median(times), value


def main() -> None:
    if hasattr(os, "sched_setaffinity"):
        os.sched_setaffinity(0, {sorted(os.sched_getaffinity(0))[0]})
    print("machine:", machine("pinned to 1"))
    rv = load_vessel(builtin_vessel_path("rescue_vessel"))
    full = rv.full_scale()
    opts = CapabilityOptions()

    t_min, t_med, dps = best_of(lambda: dp_sweep(full, opts), 5)
    print(f"1a RV L1 DP-number sweep 36 x 12 intact, all losses: best {t_min:.3f} s, median {t_med:.3f} s "
          f"(target <= 0.3 s; ratio to the ~0.9 s open code: {0.9 / t_min:.1f}x)  DP = {dps}")
    t_min, t_med, res = best_of(lambda: capability(rv, opts), 3)
    print(f"1b RV L1 full capability run (sweep + fractions + 72 least-power allocations): best {t_min:.3f} s, "
          f"median {t_med:.3f} s  -> {res.notation_text}")

    # 2: single allocations
    regions = build_regions(full)
    demands = sweep_demands(full, opts, res)
    rand = sample_feasible_demands(regions, 200, seed=11)
    # a demand that turns slowly, as a DP controller's does between 10 Hz ticks
    track_dir = np.deg2rad(np.arange(0.0, 360.0, 1.0))
    track = [np.array([1.2e5 * np.cos(a), 1.6e5 * np.sin(a), 2.0e6 * np.sin(2 * a)]) for a in track_dir]
    for label, kw in (("stage 1 (QP over all sub-problems)", dict(refine_candidates=0)),
                      ("with DNV-power refinement (default)", {})):
        qp = QpAllocator(regions, **kw)
        sweep_results = [qp.allocate(tau, vent) for tau, vent in demands]
        ts_sweep = [r.solve_time_s for r in sweep_results]
        qp = QpAllocator(regions, **kw)
        ts_rand = [qp.allocate(tau).solve_time_s for tau in rand]
        qp = QpAllocator(regions, **kw)
        ts_track = [qp.allocate(tau).solve_time_s for tau in track]
        print(f"2  median single allocation, {label}: sweep demands {1e3 * statistics.median(ts_sweep):.2f} ms, "
              f"random demands {1e3 * statistics.median(ts_rand):.2f} ms, slowly turning demand "
              f"{1e3 * statistics.median(ts_track):.2f} ms (L = {qp.n_subproblems} zone combinations, "
              f"{statistics.mean(r.subproblems_solved for r in sweep_results):.1f} QP solves per allocation "
              f"on the sweep demands after the bound; target <= 1 ms per allocation)")
    qp_all = QpAllocator(regions, refine_candidates=0, prune=False)
    ts_all = [qp_all.allocate(tau, vent) for tau, vent in demands]
    print(f"2  the same stage 1 without the branch and bound: sweep demands "
          f"{1e3 * statistics.median(r.solve_time_s for r in ts_all):.2f} ms, "
          f"{statistics.mean(r.subproblems_solved for r in ts_all):.1f} QP solves per allocation")

    # 3: QP vs exact reference on the same demands
    for name in ("rescue_vessel", "msv"):
        regs = build_regions(load_vessel(builtin_vessel_path(name)).full_scale())
        qp = QpAllocator(regs)
        ex = ExactAllocator(regs, starts=3, seed=3)
        tq, te, ratio = [], [], []
        for tau in sample_feasible_demands(regs, 60, seed=21):
            a = qp.allocate(tau)
            b = ex.allocate(tau, qp_result=a)
            tq.append(a.solve_time_s)
            te.append(b.solve_time_s)
            ratio.append(a.total_power_kw / b.total_power_kw)
        print(f"3  {name}: QP {1e3 * statistics.median(tq):.2f} ms vs exact {1e3 * statistics.median(te):.0f} ms per "
              f"allocation -> speed ratio {statistics.median(te) / statistics.median(tq):.0f}x (target >= 50x); "
              f"power QP/exact median {statistics.median(ratio):.4f}, max {max(ratio):.4f}")


def power_plant(opts: CapabilityOptions) -> None:
    """Section 4 (see the module doc)."""
    plant = load_vessel(builtin_vessel_path("rescue_vessel").with_name("rescue_vessel_power.yaml"))
    full = plant.full_scale()
    t_min, t_med, dps = best_of(lambda: dp_sweep(full, opts), 3)
    print(f"4a RV with its power plant, DP-number sweep 36 x 12 intact: best {t_min:.3f} s, median {t_med:.3f} s"
          f"  DP = {dps}")
    t_min, t_med, dps = best_of(lambda: dp_sweep(full, opts, frozenset({"SB_stbd"})), 3)
    print(f"4b the same with SB_stbd lost (power-limited): best {t_min:.3f} s, median {t_med:.3f} s  DP = {dps}")
    t0 = time.perf_counter()
    res = capability(plant, CapabilityOptions(failure="all"))
    print(f"4c its capability run, --failure all ({len(res.cases)} cases): {time.perf_counter() - t0:.1f} s "
          f"-> {res.notation_text}")
    thrust = capability(load_vessel(builtin_vessel_path("rescue_vessel")), CapabilityOptions(failure="all"))
    print("4d DP number per direction (0..350 deg), thrust-limited (rescue_vessel.yaml) / power-limited:")
    for case in ("intact", "port_switchboard", "starboard_switchboard"):
        a, b = thrust.cases[case], res.cases[case]
        print(f"   {case:<22} thrust {' '.join(f'{x:>2}' for x in a.dp_numbers)}")
        print(f"   {'':<22} power  {' '.join(f'{x:>2}' for x in b.dp_numbers)}")
        drop = a.fractions - b.fractions
        print(f"   {'':<22} continuous capability lower in {int(np.sum(drop > 0.01))} of 36 directions "
              f"(by up to {float(np.max(drop)):.2f}, mean {float(np.mean(drop)):.2f} DP numbers)")


if __name__ == "__main__":
    main()
    power_plant(CapabilityOptions())

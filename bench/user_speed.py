"""The speed a user feels (issue 17): whole commands as a designer or a stand engineer types them,
timed from outside, medians of ``--runs`` runs (default 5), the machine printed first.

1. Static capability end to end, ``./dp capability rescue_vessel --level 1``: with plots and PDF
   (target <= 1.5 s), ``--no-plots`` (<= 0.8 s), ``--failure all`` (<= 4 s, with plots, as run by
   default; also without); and the DP-number sweep itself in-process (<= 0.1 s).
2. One least-power allocation with the refinement on DNV power (<= 1 ms median): the Rescue
   Vessel and the MSV, on the capability sweep's own demands and on random feasible demands.
3. ``./dp run test21 --duration 10``: start-up, from the command to the plant's first step (the
   first /clock message's publish time in the bag, the plant's wall clock), target <= 3 s; and
   shutdown, from its last step (the last /clock) to the command's exit, target <= 1 s.

Run: ``./dp python bench/user_speed.py [--runs 5] [--only 1,2,3]`` (about three minutes).
Commands run through ``./dp`` as a user runs them; each writes into a temporary directory.
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
DP = str(REPO / "dp")

from machine import machine  # noqa: E402


def timed(cmd: list[str], runs: int) -> list[float]:
    """Wall times [s] of ``runs`` runs of ``cmd``; a failing command stops the bench."""
    times = []
    for _ in range(runs):
        t0 = time.perf_counter()
        proc = subprocess.run(cmd, capture_output=True, text=True)
        times.append(time.perf_counter() - t0)
        if proc.returncode not in (0, 1):  # 1: capability or station keeping not met is a result
            sys.exit(f"{' '.join(cmd)} failed ({proc.returncode}):\n{proc.stderr[-2000:]}")
    return times


def verdict(value: float, target: float) -> str:
    return f"(target <= {target:g}: {'met' if value <= target else 'MISSED'})"


def static_cli(runs: int, tmp: Path) -> None:
    base = [DP, "capability", "rescue_vessel", "--level", "1"]
    for label, extra, target in (("plots + PDF", [], 1.5), ("--no-plots", ["--no-plots"], 0.8),
                                 ("--failure all, plots + PDF", ["--failure", "all"], 4.0),
                                 ("--failure all --no-plots", ["--failure", "all", "--no-plots"], None),
                                 ("--failure all --jobs 1 (one process, as before), plots + PDF",
                                  ["--failure", "all", "--jobs", "1"], None)):
        ts = timed([*base, *extra, "--out", str(tmp / "cap")], runs)
        med = statistics.median(ts)
        print(f"1  ./dp capability rescue_vessel --level 1 {label}: median {med:.2f} s, best {min(ts):.2f} s "
              f"{verdict(med, target) if target else ''}")
    from static_sweep import dp_sweep

    from static_tool import CapabilityOptions, builtin_vessel_path, load_vessel
    full = load_vessel(builtin_vessel_path("rescue_vessel")).full_scale()
    opts = CapabilityOptions()
    ts = []
    for _ in range(runs):
        t0 = time.perf_counter()
        dp_sweep(full, opts)
        ts.append(time.perf_counter() - t0)
    med = statistics.median(ts)
    print(f"1  the DP-number sweep itself (36 directions x DP 1-11, intact, in-process): median {med:.3f} s, "
          f"best {min(ts):.3f} s {verdict(med, 0.1)}")
    osqp_floor(runs)


def osqp_floor(runs: int) -> None:
    """What of ``capability()`` is OSQP's own solving: the part no Python-side change can take
    away while the results stay bit for bit (the same solves, in the same order, warm-started
    from the same points)."""
    from static_tool import CapabilityOptions, builtin_vessel_path, capability, load_vessel
    from static_tool.qp import Osqp

    vessel = load_vessel(builtin_vessel_path("rescue_vessel"))
    solve = Osqp.solve
    spent = [0.0, 0]

    def timed_solve(self: Osqp):  # type: ignore[no-untyped-def]
        t0 = time.perf_counter()
        try:
            return solve(self)
        finally:
            spent[0] += time.perf_counter() - t0
            spent[1] += 1

    walls, inside = [], []
    Osqp.solve = timed_solve  # type: ignore[method-assign]
    try:
        for _ in range(runs):
            spent[:] = [0.0, 0]
            t0 = time.perf_counter()
            capability(vessel, CapabilityOptions(), jobs=1)
            walls.append(time.perf_counter() - t0)
            inside.append(spent[0])
    finally:
        Osqp.solve = solve  # type: ignore[method-assign]
    print(f"1  capability() in-process, RV Level 1 intact (what --no-plots computes): median "
          f"{statistics.median(walls):.2f} s, of which OSQP solving {statistics.median(inside):.2f} s in {spent[1]} "
          f"solves ({1e3 * statistics.median(inside) / spent[1]:.2f} ms each)")


def allocation(runs: int) -> None:
    from static_sweep import sweep_demands

    from static_tool import CapabilityOptions, QpAllocator, build_regions, builtin_vessel_path, capability, load_vessel
    from static_tool.reference import sample_feasible_demands
    opts = CapabilityOptions()
    for name in ("rescue_vessel", "msv"):
        vessel = load_vessel(builtin_vessel_path(name))
        full = vessel.full_scale()
        res = capability(vessel, opts)
        sweep = sweep_demands(full, opts, res)
        regions = build_regions(full)
        rand = [(tau, None) for tau in sample_feasible_demands(regions, 200, seed=11)]
        for label, demands in (("sweep", sweep), ("random", rand)):
            meds = []
            for _ in range(runs):
                qp = QpAllocator(regions)
                meds.append(statistics.median(qp.allocate(tau, vent).solve_time_s for tau, vent in demands))
            med = statistics.median(meds)
            print(f"2  {name}: refined least-power allocation, {label} demands ({len(demands)}): median "
                  f"{1e3 * med:.2f} ms (per-run medians {', '.join(f'{1e3 * m:.2f}' for m in meds)}) "
                  f"{verdict(1e3 * med, 1.0)}")


def first_last_clock_ns(bag: Path) -> tuple[int, int]:
    """Publish times [ns, the plant's wall clock] of the first and the last /clock message."""
    from mcap.reader import make_reader

    first = last = None
    with open(bag, "rb") as fh:
        for _, _, msg in make_reader(fh).iter_messages(topics=["/clock"]):
            first = msg.publish_time if first is None else min(first, msg.publish_time)
            last = msg.publish_time if last is None else max(last, msg.publish_time)
    if first is None or last is None:
        sys.exit(f"{bag}: no /clock message")
    return first, last


def node_graph(runs: int, tmp: Path) -> None:
    env = dict(os.environ)
    env.pop("ROS_DOMAIN_ID", None)  # ./dp picks one per run
    starts, stops, totals = [], [], []
    for k in range(runs):
        out = tmp / f"run{k}"
        t0 = time.time_ns()
        proc = subprocess.run([DP, "run", "test21", "--duration", "10", "--out", str(out), "--quiet"],
                              capture_output=True, text=True, env=env)
        t1 = time.time_ns()
        if proc.returncode not in (0, 1):
            sys.exit(f"./dp run failed ({proc.returncode}):\n{proc.stderr[-2000:]}")
        first, last = first_last_clock_ns(out / "bag" / "bag_0.mcap")
        starts.append((first - t0) / 1e9)
        stops.append((t1 - last) / 1e9)
        totals.append((t1 - t0) / 1e9)
    for label, ts, target in (("start-up (command -> first step)", starts, 3.0),
                              ("shutdown (last step -> exit)", stops, 1.0)):
        med = statistics.median(ts)
        print(f"3  ./dp run test21 --duration 10, {label}: median {med:.2f} s, runs "
              f"{', '.join(f'{t:.2f}' for t in ts)} {verdict(med, target)}")
    print(f"3  ./dp run test21 --duration 10, whole command: median {statistics.median(totals):.2f} s")


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--runs", type=int, default=5)
    p.add_argument("--only", default="1,2,3", help="sections to run, e.g. 1,3")
    args = p.parse_args()
    sections = set(args.only.split(","))
    print("machine:", machine(f"{os.cpu_count()} cores, not pinned: whole commands as a user runs them"))
    with tempfile.TemporaryDirectory(prefix="dp-user-speed-") as d:
        tmp = Path(d)
        if "1" in sections:
            static_cli(args.runs, tmp)
        if "2" in sections:
            allocation(args.runs)
        if "3" in sections:
            node_graph(args.runs, tmp)


if __name__ == "__main__":
    main()

"""Speed of the DP node graph for a 30-min model-scale exposure with waves (stand test 29:
JONSWAP Hs 0.04 m, Tp 0.92 s, beam, after a 20 s build-up), as issue 3 asks:

1. lockstep, every node its own process over DDS: sim time / wall time (target >= 20x);
2. the same closed loop in one process without DDS (dp_nodes.loop.inprocess): target >= 500x;
3. --realtime: measurement -> set-point latency p50 / p99 over a 60 s run (target p99 < 5 ms),
   from the bag's publish times (the senders' wall clocks) of the motion-capture frame and of the
   actuator set-points of the same tick; as ./dp run --realtime runs it (CPU wake-up latency
   request held, dp_nodes/cpu_latency.py) and once more with --no-cpu-latency-request.

Run: ./dp python bench/graph_speed.py [--minutes 30] [--realtime-s 60]
The dissertation's prototype ran a 3-minute simulation in about 7 minutes (0.43x real time).
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
from mcap.reader import make_reader

REPO = Path(__file__).resolve().parents[1]

from machine import machine  # noqa: E402

from dp_nodes.config.scenario import load_scenario  # noqa: E402
from dp_nodes.launch.ros_env import child_env  # noqa: E402
from dp_nodes.loop.inprocess import run_inprocess  # noqa: E402

PROTOTYPE_SPEED = 3.0 / 7.0
RAMP_S = 20.0


def run_graph(out: Path, duration_s: float, *extra: str) -> dict:
    env = child_env(dict(os.environ), domain_id=90)
    env.setdefault("OPENBLAS_NUM_THREADS", "1")
    t0 = time.monotonic()
    proc = subprocess.run([sys.executable, "-m", "dp_nodes.launch.runner", "test29", "--duration", repr(duration_s),
                           "--out", str(out), "--quiet", *extra], env=env, capture_output=True, text=True)
    wall = time.monotonic() - t0
    if proc.returncode not in (0, 1):
        sys.exit(f"graph run failed ({proc.returncode}):\n{proc.stderr}")
    timing = json.loads((out / "plant_timing.json").read_text())
    timing["total_wall_s"] = wall
    return timing


def latencies_ms(bag: Path) -> np.ndarray:
    sent: dict[str, dict[int, int]] = {"/qualisys/pose": {}, "/acs/setpoints": {}}
    with open(bag, "rb") as f:
        for _, ch, m in make_reader(f).iter_messages(topics=list(sent)):
            sent[ch.topic][m.log_time] = m.publish_time
    pose, setp = sent["/qualisys/pose"], sent["/acs/setpoints"]
    return np.array([(setp[t] - pose[t]) / 1e6 for t in pose if t in setp])


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--minutes", type=float, default=30.0, help="exposure after the build-up [min]")
    p.add_argument("--realtime-s", type=float, default=60.0)
    p.add_argument("--out", type=Path, default=REPO / "out" / "bench")
    args = p.parse_args()
    duration = RAMP_S + 60.0 * args.minutes
    print("machine:", machine("7 node processes share them"))

    sc = load_scenario("test29", duration_s=duration)
    t0 = time.perf_counter()
    run_inprocess(sc, record=False)
    t_in = time.perf_counter() - t0
    print(f"2  in-process closed loop, no DDS: {duration:.0f} s of sim in {t_in:.2f} s -> {duration / t_in:.0f}x "
          f"real time (target >= 500x)")

    lock = run_graph(args.out / "lockstep", duration)
    speed = lock["sim_s"] / lock["wall_s"]
    print(f"1  lockstep, 7 node processes over DDS: {lock['sim_s']:.0f} s of sim in {lock['wall_s']:.1f} s of stepping "
          f"-> {speed:.1f}x real time (target >= 20x); {lock['sim_s'] / lock['total_wall_s']:.1f}x with start-up "
          f"and shutdown ({lock['total_wall_s']:.1f} s); {speed / PROTOTYPE_SPEED:.0f}x the prototype's 0.43x")

    for name, extra, what in (("realtime", (), "as ./dp run --realtime"),
                              ("realtime_idle", ("--no-cpu-latency-request",), "idle CPUs allowed to sleep")):
        rt = run_graph(args.out / name, args.realtime_s, "--realtime", *extra)
        lat = latencies_ms(args.out / name / "bag" / "bag_0.mcap")
        request = json.loads((args.out / name / "summary.json").read_text())["cpu_latency_request"]
        print(f"3  realtime ({what}; CPU wake-up latency request: {request}): {rt['sim_s']:.0f} s of sim in "
              f"{rt['wall_s']:.1f} s; measurement -> set-point latency over {len(lat)} ticks: "
              f"p50 {np.percentile(lat, 50):.2f} ms, p99 {np.percentile(lat, 99):.2f} ms, max {lat.max():.2f} ms "
              "(target p99 < 5 ms)")


if __name__ == "__main__":
    main()

"""Wall-clock figures of replay and supervision, the targets the integration tests no longer assert
(a loaded 2-core CI machine misses them for no fault of the code):

1. plain playback (``./dp replay BAG --topics …``) at x1 and x2: lateness of each arrival at an
   independent subscriber, (arrival − stamp / rate) − the smallest such offset: p50 / p99 / max
   (target p99 < 5 ms), the drift over the span, and the replayer's own p99;
2. looped playback at x10: the replayer's own lateness p99 (target < 5 ms);
3. ``./dp replay RUN --rate 2``: the chain's answers per measurement (target >= 95 %) and the
   playback's own lateness p99 (target < 5 ms);
4. ``./dp run test21 --realtime --duration 3``: set-points answered of the 31 ticks (target >= 25);
5. a node killed mid-run: the seconds until the runner exits 2 naming it (target < 2 s).

Run: ./dp python bench/replay_timing.py [--out DIR]
"""

from __future__ import annotations

import argparse
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
from mcap.reader import make_reader

REPO = Path(__file__).resolve().parents[1]

from machine import machine  # noqa: E402

from dp_nodes.launch.ros_env import child_env  # noqa: E402
from dp_nodes.loop.lockstep import NS  # noqa: E402
from dp_nodes.nodes.replay_node import PLAYBACK_WAIT_S  # noqa: E402

BAG = REPO / "bags" / "test21" / "bag" / "bag_0.mcap"
RUN29 = REPO / "bags" / "test29"
LISTENER = REPO / "tests" / "integration" / "stamp_listener.py"
TOPICS = {"/qualisys/pose": "dp_msgs/msg/MocapPose", "/sim/truth": "dp_msgs/msg/PlantTruth",
          "/clock": "rosgraph_msgs/msg/Clock"}
CHAIN = ["/observer/state", "/control/force", "/control/status", "/acs/setpoints"]
SECONDS = 8.0


def env(domain: int) -> dict[str, str]:
    e = child_env(dict(os.environ), domain_id=domain)
    e["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    return e


def runner(*args: str, domain: int, timeout: float = 300.0) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "dp_nodes.launch.runner", *args], capture_output=True, text=True,
                          env=env(domain), timeout=timeout, cwd=REPO)


def playback(out: Path, rate: float) -> None:
    got = out / f"got_{rate:g}.json"
    topics = [f"{k}={v}" for k, v in TOPICS.items()]
    listener = subprocess.Popen([sys.executable, str(LISTENER), "--out", str(got), *topics],
                                stdout=subprocess.PIPE, text=True, env=env(73), cwd=REPO)
    try:
        assert listener.stdout is not None and listener.stdout.readline().strip() == "ready"
        play = out / f"play_{rate:g}"
        proc = subprocess.run([sys.executable, "-m", "dp_nodes.launch.runner", "--replay", str(BAG), "--topics",
                               "/qualisys/pose", "/sim/truth", "--rate", repr(rate), "--duration", repr(SECONDS),
                               "--out", str(play)], capture_output=True, text=True, env=env(73), timeout=120, cwd=REPO)
        if proc.returncode != 0:
            sys.exit(f"replay_timing: playback failed: {proc.stderr}")
        listener.wait(timeout=30)
    finally:
        if listener.poll() is None:
            listener.kill()
    rows = json.loads(got.read_text())
    own = json.loads((play / "playback_timing.json").read_text())
    arrival = np.array([a for _, a, _ in rows])
    ideal = np.array([s for _, _, s in rows]) / 1e9 / rate
    late_ms = 1e3 * ((arrival - ideal) - np.min(arrival - ideal))
    drift_ms = 1e3 * abs((arrival[-1] - arrival[0]) - (ideal[-1] - ideal[0]))
    p50, p99, top = np.percentile(late_ms, [50, 99, 100])
    print(f"1  playback x{rate:g}, {len(rows)} messages at a subscriber: lateness p50 {p50:.2f} ms, p99 {p99:.2f} ms, "
          f"max {top:.2f} ms (target p99 < 5 ms); drift over {SECONDS:g} s {drift_ms:.2f} ms; "
          f"replayer's own p99 {1e3 * own['lateness_p99_s']:.2f} ms")


def looped(out: Path) -> None:
    loop = out / "loop"
    proc = subprocess.Popen([sys.executable, "-m", "dp_nodes.launch.runner", "--replay", str(BAG), "--topics",
                             "/qualisys/pose", "--rate", "10", "--duration", "2", "--loop", "--out", str(loop)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env(74), cwd=REPO)
    try:
        log, deadline = loop / "logs" / "replay.log", time.monotonic() + PLAYBACK_WAIT_S + 120.0
        while not (log.exists() and "playback started" in log.read_text(errors="replace")):
            if proc.poll() is not None or time.monotonic() > deadline:
                break
            time.sleep(0.05)
        time.sleep(10.0)  # 50 passes of 2 s at x10
    finally:
        proc.send_signal(signal.SIGINT)
        _, err = proc.communicate(timeout=60)
    if not (loop / "playback_timing.json").is_file():
        sys.exit(f"replay_timing: looped playback wrote no timing (exit {proc.returncode}): {err}")
    t = json.loads((loop / "playback_timing.json").read_text())
    print(f"2  looped playback x10: {t['loops']} passes, {t['messages']} messages, replayer's own lateness p99 "
          f"{1e3 * t['lateness_p99_s']:.2f} ms (target < 5 ms)")


def chain_at_rate(out: Path) -> None:
    rt = out / "rate2"
    proc = runner("--replay", str(RUN29), "--rate", "2", "--duration", repr(SECONDS), "--out", str(rt), domain=75)
    if proc.returncode not in (0, 1):
        sys.exit(f"replay_timing: replay --rate 2 failed: {proc.stderr}")
    counts: dict[str, int] = {}
    with open(rt / "bag" / "bag_0.mcap", "rb") as f:
        for _, ch, _ in make_reader(f).iter_messages(topics=[*CHAIN, "/qualisys/pose"], ending_at=round(SECONDS * NS)):
            counts[ch.topic] = counts.get(ch.topic, 0) + 1
    poses = counts.get("/qualisys/pose", 0)
    share = ", ".join(f"{t} {100.0 * counts.get(t, 0) / poses:.0f} %" for t in CHAIN)
    own = json.loads((rt / "playback_timing.json").read_text())
    print(f"3  replay --rate 2 into the chain, {poses} measurements: answered {share} (target >= 95 %); "
          f"playback lateness p99 {1e3 * own['lateness_p99_s']:.2f} ms (target < 5 ms)")


def realtime(out: Path) -> None:
    rt = out / "realtime"
    proc = runner("test21", "--realtime", "--duration", "3", "--out", str(rt), domain=76)
    if proc.returncode not in (0, 1):
        sys.exit(f"replay_timing: realtime run failed: {proc.stderr}")
    s = json.loads((rt / "summary.json").read_text())
    n = s["topics"]["/acs/setpoints"]["messages"]
    print(f"4  ./dp run test21 --realtime --duration 3: {n} of 31 ticks answered with set-points (target >= 25)")


def node_death(out: Path) -> None:
    run = out / "killed"
    proc = subprocess.Popen([sys.executable, "-m", "dp_nodes.launch.runner", "test25", "--out", str(run)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env(77), cwd=REPO)
    try:
        deadline = time.monotonic() + 60
        log = run / "logs" / "plant.log"
        while not (log.exists() and "starting the clock" in log.read_text()):
            if time.monotonic() > deadline or proc.poll() is not None:
                sys.exit("replay_timing: the graph did not start")
            time.sleep(0.05)
        time.sleep(0.5)
        pids = json.loads((run / "pids.json").read_text())
        t_kill = time.monotonic()
        os.kill(pids["observer"], signal.SIGKILL)
        _, err = proc.communicate(timeout=60)
        elapsed = time.monotonic() - t_kill
    finally:
        if proc.poll() is None:
            proc.send_signal(signal.SIGINT)
            proc.wait(timeout=20)
    named = "'observer'" in err
    print(f"5  observer killed mid-run: runner exit {proc.returncode} {'naming it' if named else 'NOT naming it'} "
          f"after {elapsed:.2f} s (target < 2 s)")


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--out", type=Path, default=REPO / "out" / "bench" / "replay_timing")
    args = p.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)
    print("machine:", machine("replayer, subscriber and node processes share them"))
    for rate in (1.0, 2.0):
        playback(args.out, rate)
    looped(args.out)
    chain_at_rate(args.out)
    realtime(args.out)
    node_death(args.out)


if __name__ == "__main__":
    main()

"""The stand's loop against both emulators, in real time (issue 14): QTM frame → Modbus write.

``./dp run test21 --profile stand-emulated`` for ``--seconds`` (default 600: ten minutes), every
node its own process with the real-stand backends, the QTM and ACS emulators on 127.0.0.1 with
the vessel behind them. The emulated stand logs (emulated_stand.json) the wall-clock time of
every frame QTM sent and of every set-point write the ACS took; the frame's latency is the time
to the first write after it, before the next frame (one frame, one chain, one write: the ACS link
writes when the chain gives new set-points). A period with no write is a missed period. The
frames counted are those from the chain's first write to its last (before: the nodes are still
matching; after: the chain has stopped).
Targets: p99 < 10 ms, no missed periods.

Run: ./dp python bench/live_loop.py [--seconds 600] [--out DIR]
"""

from __future__ import annotations

import argparse
import bisect
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
from machine import machine

REPO = Path(__file__).resolve().parents[1]


def latencies(frames_ns: list[int], writes_ns: list[int]) -> tuple[np.ndarray, int]:
    """Per frame (but the last): ms from its send to the first write before the next frame; and
    how many periods had no write."""
    writes = sorted(writes_ns)
    out, missed = [], 0
    for t, t_next in zip(frames_ns, frames_ns[1:]):
        k = bisect.bisect_left(writes, t)
        if k < len(writes) and writes[k] < t_next:
            out.append((writes[k] - t) / 1e6)
        else:
            missed += 1
    return np.array(out), missed


def report(timing: dict, what: str) -> None:
    writes = timing["acs_writes_ns"]
    # the loop runs from the chain's first set-points to the nodes' stop: frames QTM sent before
    # (the nodes still matching) or after (the chain has stopped, the emulator not yet) are not its
    frames = [ns for _, ns in timing["frames_sent"] if writes and writes[0] - 100_000_000 <= ns <= writes[-1]]
    print(f"{what}: {len(frames)} QTM frames, {len(writes)} Modbus writes")
    # and once more without the first second: the chain's start-up (the first frames, the first solves)
    steady = [ns for ns in frames if ns >= frames[0] + 1_000_000_000]
    for label, fs in (("the whole run", frames), ("after its first second", steady)):
        lat, missed = latencies(fs, writes)
        print(f"  {label}: QTM frame -> Modbus write p50 {np.percentile(lat, 50):.2f} ms, "
              f"p99 {np.percentile(lat, 99):.2f} ms, max {lat.max():.2f} ms (target p99 < 10 ms); "
              f"missed 100 ms periods: {missed} of {len(fs) - 1} (target 0)")


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--seconds", type=float, default=600.0)
    p.add_argument("--out", type=Path, default=REPO / "out" / "bench" / "live_loop")
    p.add_argument("--timing", type=Path, default=None, metavar="emulated_stand.json",
                   help="analyse this earlier run's timing instead of running (its machine line is not this one's)")
    args = p.parse_args()
    if args.timing is not None:
        report(json.loads(args.timing.read_text()), f"{args.timing} (an earlier run)")
        return
    print(machine())
    proc = subprocess.run([sys.executable, "-m", "dp_nodes.launch.runner", "test21", "--profile", "stand-emulated",
                           "--duration", repr(args.seconds), "--out", str(args.out), "--quiet"],
                          capture_output=True, text=True, env=dict(os.environ), cwd=REPO)
    if proc.returncode not in (0, 1):
        sys.exit(f"live_loop: the run failed ({proc.returncode}):\n{proc.stdout}{proc.stderr}")
    report(json.loads((args.out / "emulated_stand.json").read_text()),
           f"stand-emulated test21, {args.seconds:g} s real time")
    print(proc.stdout.strip().splitlines()[0] if proc.stdout.strip() else "")


if __name__ == "__main__":
    main()

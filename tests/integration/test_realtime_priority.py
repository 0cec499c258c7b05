"""--realtime: the control-chain nodes run at the real-time priority, their DDS threads included
(they receive each message and wake the executor; at normal priority they wait behind the plant
and the recorder), and the recorder does not; the runner holds the CPU wake-up latency request
(dp_nodes/launch/cpu_latency.py) while the run lasts."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

from conftest import REPO, runner_env

from dp_nodes.launch.cpu_latency import DEVICE

CHAIN = ("qualisys", "observer", "controller", "allocator", "actuator_bridge")


def _policies(pid: int) -> set[int]:
    """Scheduling policies of a process's main thread and its DDS threads (named dds.*; the
    ones that receive messages and wake the executor)."""
    out = set()
    for tid in os.listdir(f"/proc/{pid}/task"):
        try:
            name = Path(f"/proc/{pid}/task/{tid}/comm").read_text().strip()
            if int(tid) == pid or name.startswith("dds."):
                out.add(os.sched_getscheduler(int(tid)))
        except (ProcessLookupError, FileNotFoundError):
            pass
    return out


def _fifo_allowed() -> bool:
    probe = subprocess.run([sys.executable, "-c", "import os; os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(1))"],
                           capture_output=True)
    return probe.returncode == 0


def test_chain_threads_are_real_time_in_realtime_mode(tmp_path: Path) -> None:
    out = tmp_path / "run"
    proc = subprocess.Popen([sys.executable, "-m", "dp_nodes.launch.runner", "test21", "--realtime", "--duration", "10",
                             "--out", str(out), "--quiet"], env=runner_env(), cwd=REPO,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        # every node up, its DDS participant and threads created: the plant starts the clock only
        # once each node has reported ready (a sleep instead raced a loaded machine)
        deadline = time.monotonic() + 120.0
        plant_log = out / "logs" / "plant.log"
        while not (plant_log.exists() and "starting the clock" in plant_log.read_text()):
            assert time.monotonic() < deadline and proc.poll() is None, "the graph did not start"
            time.sleep(0.1)
        pids = json.loads((out / "pids.json").read_text())
        policies = {name: _policies(pid) for name, pid in pids.items()}
        runner_files = {os.path.realpath(f"/proc/{proc.pid}/fd/{fd}") for fd in os.listdir(f"/proc/{proc.pid}/fd")}
        _, err = proc.communicate(timeout=120)
    finally:
        if proc.poll() is None:
            proc.send_signal(signal.SIGINT)
            proc.communicate(timeout=120)
    assert proc.returncode in (0, 1), err
    if _fifo_allowed():
        for name in CHAIN:
            assert policies[name] == {os.SCHED_FIFO}, (name, policies[name])
    else:  # no CAP_SYS_NICE: each chain node says so, and runs normally
        for name in CHAIN:
            log = (out / "logs" / f"{name}.log").read_text()
            assert "real-time priority not available" in log, name
    assert os.SCHED_FIFO not in policies["recorder"], policies["recorder"]
    status = json.loads((out / "summary.json").read_text())["cpu_latency_request"]
    if os.access(DEVICE, os.W_OK):
        assert status == "held at 0 us" and DEVICE in runner_files, (status, runner_files)
    else:
        assert status.startswith("refused") and DEVICE not in runner_files, status

"""Integration tests: the node graph through the runner, every node its own process.

Each test gets its own ROS_DOMAIN_ID (LOCALHOST discovery always), so runs cannot cross-talk."""

from __future__ import annotations

import itertools
import os
import shlex
import signal
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
_DOMAINS = itertools.count(20 + os.getpid() % 40)


def runner_env() -> dict[str, str]:
    from dp_nodes.launch.ros_env import child_env

    env = child_env(dict(os.environ), domain_id=next(_DOMAINS))
    env["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    return env


@pytest.fixture
def graph_env():
    """A runner environment with a fresh ROS_DOMAIN_ID."""
    return runner_env()


@pytest.fixture
def run_graph(tmp_path):
    """run_graph(scenario, *args, out=...) -> (CompletedProcess, out dir)."""

    def run(scenario: str | None, *args: str, out: Path | None = None, timeout: float = 600.0):
        out = out or tmp_path / "run"
        first = [] if scenario is None else [scenario]
        proc = subprocess.run([sys.executable, "-m", "dp_nodes.launch.runner", *first, "--out", str(out), *args],
                              capture_output=True, text=True, env=runner_env(), timeout=timeout, cwd=REPO)
        return proc, out

    return run


def wait_for_line(log: Path, text: str, proc: subprocess.Popen, timeout_s: float) -> None:
    """Wait until ``text`` appears in the log file ``log`` of the running ``proc``: a condition, not
    a sleep that a loaded machine outlasts. Fails when ``proc`` ends first or after ``timeout_s``."""
    import time

    deadline = time.monotonic() + timeout_s
    while not (log.exists() and text in log.read_text(errors="replace")):
        if proc.poll() is not None:
            pytest.fail(f"the process ended ({proc.returncode}) before {log.name} said {text!r}")
        if time.monotonic() > deadline:
            pytest.fail(f"{log.name} did not say {text!r} within {timeout_s:.0f} s")
        time.sleep(0.05)


def command_line(pid: int) -> list[str]:
    """The command line of ``pid`` as ``ps`` shows it: its argv, or, for a node the runner forked
    from itself, the title it set (the ``python -m`` command that would have started it)."""
    parts = Path(f"/proc/{pid}/cmdline").read_bytes().rstrip(b"\0").decode().split("\0")
    return shlex.split(parts[0]) if len(parts) == 1 else parts


def listening_on(pid: int) -> list[str]:
    """Local addresses (hex ip:port of /proc/net/tcp*) of the TCP sockets ``pid`` listens on."""
    inodes = set()
    for fd in Path(f"/proc/{pid}/fd").iterdir():
        try:
            target = str(fd.readlink())
        except OSError:
            continue
        if target.startswith("socket:["):
            inodes.add(target[8:-1])
    found = []
    for table in ("/proc/net/tcp", "/proc/net/tcp6"):
        for line in Path(table).read_text().splitlines()[1:]:
            f = line.split()
            if f[3] == "0A" and f[9] in inodes:  # state LISTEN
                found.append(f[1])
    return found


def stop_runner(proc: subprocess.Popen) -> None:
    """End a runner a test started and left running (a failed assertion): SIGINT first, so that it
    stops its nodes as on a clean stop, then SIGKILL (its nodes then get SIGTERM from the kernel:
    the runner's children die with it)."""
    if proc.poll() is not None:
        return
    proc.send_signal(signal.SIGINT)
    try:
        proc.communicate(timeout=60)
    except subprocess.TimeoutExpired:
        proc.kill()
        proc.wait()


def bag_messages(bag: Path, topics: list[str] | None = None) -> dict[str, list]:
    """Every message of an MCAP bag, decoded, by topic (in the file's order)."""
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    out: dict[str, list] = {}
    with open(bag, "rb") as fh:
        for _, channel, _, msg in make_reader(fh, decoder_factories=[DecoderFactory()]).iter_decoded_messages(topics=topics):
            out.setdefault(channel.topic, []).append(msg)
    return out


def stand_run(out: Path, *args: str) -> subprocess.Popen:
    """``./dp run test21 --profile stand-emulated`` for as long as a test needs it (400 s: the test
    ends it), into ``out``, output piped."""
    return subprocess.Popen([sys.executable, "-m", "dp_nodes.launch.runner", "test21", "--profile", "stand-emulated",
                             "--duration", "400", *args, "--out", str(out), "--no-cpu-latency-request"],
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, env=runner_env(), cwd=REPO)


def panel_url(log: Path) -> str:
    """The address the panel node printed in its log ("panel on http://127.0.0.1:PORT/")."""
    return next(line.split("panel on ")[1].strip() for line in log.read_text().splitlines()
                if line.startswith("panel on "))

"""Node processes forked from one warm parent: the runner imports the pure modules every node needs
(numpy, scipy, osqp, mcap, sim_plant, static_tool, dp_nodes' cores and configuration) once, then
forks each node from itself. A child imports only ``rclpy``, the messages and its node module,
calls ``rclpy.init`` and so creates its own DDS participant: the processes stay as separate as
the stand's computers, only their start-up is shared.

Why: seven interpreters each importing ~0.9 s of the same modules on a 2-core machine took about
six seconds from ``./dp run`` to the first step (bench/user_speed.py).

Why not ``rclpy`` itself in the parent: importing it loads Fast DDS, whose static initialisers
start threads, and a fork keeps only the calling thread. So the parent must stay single-threaded
and ROS-free; :func:`warm_up` checks both, and :func:`can_fork` falls back to a plain
``python -m`` start when they do not hold, when ``DP_NODE_START=exec`` asks for it, or when the
runner's own environment is not the children's (the dynamic loader reads ``LD_LIBRARY_PATH`` only
when a process starts).
"""

from __future__ import annotations

import ctypes
import gc
import importlib
import os
import shlex
import signal
import sys
import threading
from collections.abc import Mapping, Sequence
from pathlib import Path

import setproctitle

# setproctitle finds the memory of argv (where a forked node writes its own command line) by
# walking environ from there: it must look before the runner or a child changes the environment
setproctitle.getproctitle()

#: What the node modules import that needs no ROS (tests/dp_nodes/test_warm.py keeps it complete).
WARM_MODULES = (
    "numpy", "scipy.sparse", "scipy.linalg", "scipy.optimize", "scipy.spatial", "scipy.special", "osqp",
    "yaml", "mcap.writer", "mcap.reader", "asyncio", "pymodbus.client", "qtm_rt",
    "static_tool", "sim_plant",
    "dp_nodes.bags.files", "dp_nodes.bags.schema",
    "dp_nodes.config.excitation", "dp_nodes.config.graph", "dp_nodes.config.scenario", "dp_nodes.config.stand",
    "dp_nodes.core.dynamic_allocation", "dp_nodes.core.excitation", "dp_nodes.core.failsafe",
    "dp_nodes.core.fixed_angle", "dp_nodes.core.indicators", "dp_nodes.core.mpc", "dp_nodes.core.observer",
    "dp_nodes.core.pid", "dp_nodes.loop.lockstep", "dp_nodes.loop.mocap_model", "dp_nodes.loop.run_metadata",
    "dp_nodes.loop.runners", "dp_nodes.loop.summary",
    "dp_nodes.stand.acs_client", "dp_nodes.stand.acs_map", "dp_nodes.stand.qtm_client", "dp_nodes.stand.qtm_frames",
)
#: Modules the parent must not import (see the module docstring).
ROS_MODULES = ("rclpy", "dp_msgs", "geometry_msgs", "diagnostic_msgs")
#: The path lists of a child's environment the parent must already have (in any order: the wheels'
#: bootstrapper reorders LD_LIBRARY_PATH) for a fork to be the child's.
PROCESS_START_ENV = ("LD_LIBRARY_PATH", "PYTHONPATH")
PR_SET_PDEATHSIG = 1  # prctl(2)
#: Set to ``exec`` to start every node with ``python -m`` as before (e.g. to compare).
START_ENV = "DP_NODE_START"


def warm_up(modules: Sequence[str] = WARM_MODULES) -> str | None:
    """Import ``modules`` into this process; returns why a fork would not be safe, or None."""
    for name in modules:
        importlib.import_module(name)
    ros = [m for m in ROS_MODULES if m in sys.modules]
    if ros:
        return f"{', '.join(ros)} imported in the parent"
    if threading.active_count() > 1 or _os_threads() > 1:
        return f"{_os_threads()} threads in the parent"
    return None


def _os_threads() -> int:
    try:
        return len(os.listdir("/proc/self/task"))
    except OSError:
        return 1


def can_fork(env: Mapping[str, str]) -> str | None:
    """Why the nodes cannot be forked from this process with environment ``env``, or None."""
    if not hasattr(os, "fork"):
        return "no fork on this platform"
    if os.environ.get(START_ENV) == "exec":
        return f"{START_ENV}=exec"
    have = {"LD_LIBRARY_PATH": os.environ.get("LD_LIBRARY_PATH", "").split(os.pathsep), "PYTHONPATH": sys.path}
    lacks = [k for k in PROCESS_START_ENV if not set(env.get(k, "").split(os.pathsep)) - {""} <= set(have[k])]
    if lacks:
        return f"the runner's {', '.join(lacks)} lacks the nodes' paths"
    return None


class ForkedProcess:
    """A forked child, with the part of :class:`subprocess.Popen` the runner uses: ``pid``,
    ``returncode``, :meth:`poll`, :meth:`wait`, :meth:`send_signal`."""

    def __init__(self, pid: int) -> None:
        self.pid = pid
        self.returncode: int | None = None

    def poll(self) -> int | None:
        if self.returncode is None:
            pid, status = os.waitpid(self.pid, os.WNOHANG)
            if pid == self.pid:
                self.returncode = os.waitstatus_to_exitcode(status)
        return self.returncode

    def wait(self) -> int:
        if self.returncode is None:
            _, status = os.waitpid(self.pid, 0)
            self.returncode = os.waitstatus_to_exitcode(status)
        return self.returncode

    def send_signal(self, sig: int) -> None:
        if self.poll() is None:  # never a PID that may have been reused
            os.kill(self.pid, sig)


def die_with_the_parent() -> None:
    """In a child before it runs (Linux): SIGTERM when the runner dies, however it dies. The
    nodes stop as on a clean stop (the bridge's last write zero rpm); no node is left running a
    stand, or holding a ROS domain, after its runner was killed."""
    try:
        ctypes.CDLL(None, use_errno=True).prctl(PR_SET_PDEATHSIG, signal.SIGTERM)
    except (OSError, AttributeError):
        pass


def fork_node(module: str, argv: Sequence[str], log: Path, env: Mapping[str, str]) -> ForkedProcess:
    """Fork a child that runs ``module``'s ``main(argv)`` (``argv[0]`` the program name) as
    ``python -m module`` would: its own session, SIGTERM when the parent dies, stdout and stderr
    to ``log``, environment ``env``, and that command as its title (``ps``, /proc/PID/cmdline; as
    much of it as the runner's own command line and environment leave room for). The child exits
    with main's return value and never returns here."""
    sys.stdout.flush()
    sys.stderr.flush()
    parent = os.getpid()
    pid = os.fork()
    if pid:
        return ForkedProcess(pid)
    code = 2
    try:
        signal.signal(signal.SIGINT, signal.default_int_handler)  # as a fresh interpreter has them
        signal.signal(signal.SIGTERM, signal.SIG_DFL)
        os.setsid()
        die_with_the_parent()
        if os.getppid() != parent:  # the runner died before the request was in place
            os._exit(2)
        fd = os.open(log, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o644)
        os.dup2(fd, 1)
        os.dup2(fd, 2)
        # the parent's other files (other logs, the CPU-latency request) are not the child's; the
        # objects that hold them stay alive and are never collected, so no stale fd is closed later
        gc.freeze()
        os.closerange(3, fd)
        os.closerange(fd + 1, os.sysconf("SC_OPEN_MAX"))
        os.close(fd)
        os.environ.clear()
        os.environ.update(env)
        sys.argv = list(argv)
        # what `ps` and /proc/PID/cmdline show: the command that would have started this node
        setproctitle.setproctitle(shlex.join([sys.executable, "-m", module, *argv[1:]]))
        setproctitle.setthreadtitle(module.rsplit(".", 1)[-1][:15])  # top's and ps -o comm's name
        code = int(importlib.import_module(module).main(list(argv)) or 0)
    except SystemExit as exc:
        code = exc.code if isinstance(exc.code, int) else (0 if exc.code is None else 2)
        if isinstance(exc.code, str):
            print(exc.code, file=sys.stderr)
    except BaseException:  # a child must never go back into the runner's code
        import traceback

        traceback.print_exc()
    finally:
        try:
            sys.stdout.flush()
            sys.stderr.flush()
        finally:
            os._exit(code)

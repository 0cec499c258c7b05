"""Capability work on several processes: the cases of a sweep (static_tool.sweep, ``jobs``) and the
figures (static_tool.plot_jobs). Both must give what one process gives, and fail loudly."""

from __future__ import annotations

import math
import multiprocessing
import subprocess
import sys
import textwrap
from pathlib import Path
from typing import Any

import pytest

from static_tool import CapabilityOptions, builtin_vessel_path, capability, failure_cases, load_vessel
from static_tool.environment import dp_environment
from static_tool.errors import StaticToolError
from static_tool.plot_jobs import FIGURES, PlotJobs
from static_tool.results_io import case_dict, result_dict
from static_tool.sweep import CapabilityResult, Demands, _Sweep, load_model_for

#: A few directions (the bow among them, for the notation): every failure case, in seconds.
OPTIONS = CapabilityOptions(directions_deg=(0.0, 90.0, 200.0), failure="all")
TIMES = ("elapsed_s", "solve_time_s")


def _untimed(o: Any) -> Any:
    if isinstance(o, dict):
        return {k: _untimed(v) for k, v in o.items() if k not in TIMES}
    if isinstance(o, list):
        return [_untimed(v) for v in o]
    return o


@pytest.fixture(scope="module")
def serial() -> CapabilityResult:
    return capability(load_vessel(builtin_vessel_path("rescue_vessel")), OPTIONS, jobs=1)


def test_cases_on_processes_are_the_serial_result(serial: CapabilityResult) -> None:
    parallel = capability(load_vessel(builtin_vessel_path("rescue_vessel")), OPTIONS, jobs=2)
    assert len(serial.cases) >= 4 and list(parallel.cases) == list(serial.cases)
    # every number, allocations included, equal: a case depends on nothing another case did
    assert _untimed(result_dict(parallel)) == _untimed(result_dict(serial))
    assert not multiprocessing.active_children()


def test_plot_jobs_draw_every_figure_in_order(serial: CapabilityResult, tmp_path: Path) -> None:
    files = PlotJobs(2).draw_all(serial, tmp_path)
    stems = [p.stem if p.suffix != ".pdf" else "report" for p in files]
    assert sorted(set(stems), key=stems.index) == list(FIGURES)
    assert all(p.stat().st_size > 0 for p in files)
    assert {p.name for p in files} == {p.name for p in tmp_path.iterdir()}
    assert not multiprocessing.active_children()


def test_a_figure_that_fails_in_a_worker_fails_the_command(serial: CapabilityResult, tmp_path: Path) -> None:
    with pytest.raises(StaticToolError, match="drawing .* failed"):
        PlotJobs(2).draw_all(serial, tmp_path / "no" / "such" / "folder")
    assert not multiprocessing.active_children()



def test_shared_demands_are_what_a_case_computes_alone(serial: CapabilityResult) -> None:
    """A failure case with the demands the other cases filled in equals the same case computed
    with none shared; a hit gives the caller its own arrays; keys are the floats' bits."""
    full = serial.vessel.full_scale()
    loads = load_model_for(full, OPTIONS.level)
    name = list(serial.cases)[2]
    spec = next(s for s in failure_cases(full, "all") if s[0] == name)
    alone = _Sweep(serial.vessel, full, OPTIONS, loads, Demands(full, OPTIONS, loads)).case(spec)
    assert _untimed(case_dict(alone)) == _untimed(case_dict(serial.cases[name]))

    demands = Demands(full, OPTIONS, loads)
    env, beta = dp_environment(5.5), math.radians(30.0)
    tau, vent, _ = demands(env, beta)
    tau[:] = 0.0
    vent[:] = 0.0
    again, vent_again, _ = demands(env, beta)
    fresh, vent_fresh, _ = Demands(full, OPTIONS, loads)(env, beta)
    assert again.any() and again.tobytes() == fresh.tobytes() and vent_again.tobytes() == vent_fresh.tobytes()
    demands(env, 0.0)
    demands(env, -0.0)
    assert len(demands._known) == 3


def test_plot_workers_end_when_their_parent_is_killed(tmp_path: Path) -> None:
    """SIGKILL to the command leaves no plotting worker behind: each sees its pipe close."""
    script = tmp_path / "killed_parent.py"
    script.write_text(textwrap.dedent("""
        import os, signal, sys, time
        from static_tool.plot_jobs import PlotJobs
        pid = os.fork()
        if pid == 0:
            jobs = PlotJobs(2)
            time.sleep(1.0)  # the first worker has forked the second by now, or will
            os.kill(os.getpid(), signal.SIGKILL)
        os.waitpid(pid, 0)

        def cmdline(p):  # b'' for a process that ended between listdir and open (any on the machine)
            try:
                with open(f'/proc/{p}/cmdline', 'rb') as f:
                    return f.read()
            except OSError:
                return b''

        for _ in range(300):  # the workers' ends, polled (no time bound asserted)
            others = [p for p in os.listdir('/proc') if p.isdigit() and int(p) != os.getpid()
                      and sys.argv[0].encode() in cmdline(p)]
            if not others:
                break
            time.sleep(0.1)
        print(others)
    """), encoding="utf-8")
    out = subprocess.run([sys.executable, str(script)], capture_output=True, text=True, timeout=120, check=False)
    assert out.returncode == 0, out.stderr[-2000:]
    assert out.stdout.strip() == "[]", f"plotting workers left running: {out.stdout}"

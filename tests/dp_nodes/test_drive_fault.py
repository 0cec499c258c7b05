"""A drive that faults mid-run (scenario ``drive_faults``): the simulated drive reports FAULT_DRIVE
from its time on and runs down whatever it is told; the allocator given the feedback's mask
allocates exactly as for a vessel with that unit failed from the start; a bad entry is refused."""

from __future__ import annotations

import numpy as np
import pytest

from dp_nodes.config.scenario import load_scenario
from dp_nodes.loop.runners import AllocatorRunner, PlantRunner, dropped_by_feedback
from dp_nodes.stand.acs_map import FAULT_DRIVE
from static_tool.errors import InputError

FAULT = ["drive_faults=[{thruster: Thr2, at_s: 1.0}]"]


def test_the_simulated_drive_faults_at_its_time_and_runs_down():
    sc = load_scenario("test21", overrides=FAULT, duration_s=5.0)
    p = PlantRunner(sc, 0.05)
    rpm = np.full(4, 600.0)
    for _ in range(19):
        p.step(rpm, np.zeros(4))
    assert not p.faulted().any() and not any(s & FAULT_DRIVE for s in p.status(p.output()))
    p.step(rpm, np.zeros(4))  # t = 1.0 s
    assert p.faulted().tolist() == [False, True, False, False]
    running = p.output().rpm[1]
    for _ in range(100):
        p.step(rpm, np.zeros(4))
    out = p.output()
    assert p.status(out)[1] & FAULT_DRIVE and not p.status(out)[1] & 1  # faulted, not ready
    assert abs(out.rpm[1]) < 0.05 * abs(running) and out.rpm[0] > 0.9 * 600.0


@pytest.mark.parametrize("method", ["qp", "fixed_angle"])
def test_a_unit_dropped_by_its_feedback_is_allocated_as_a_failed_one(method):
    over = [f"allocation.method={method}"]
    faulted = AllocatorRunner(load_scenario("test21", overrides=over), 0.1)
    failed = AllocatorRunner(load_scenario("test21", overrides=[*over, "failed_thrusters=[Thr2]"]), 0.1)
    tau = np.array([0.8, -0.4, 0.3])
    for _ in range(5):
        a = faulted.step(tau, 1.0, dropped_by_feedback([3, FAULT_DRIVE | 2, 3, 1]))
        b = failed.step(tau, 1.0)
        assert np.array_equal(a.tx_n, b.tx_n) and np.array_equal(a.ty_n, b.ty_n)
        assert a.tx_n[1] == 0.0 and a.ty_n[1] == 0.0
        assert a.method == f"{b.method}; without Thr2 (drive fault)"
    healthy = faulted.step(tau, 1.0, dropped_by_feedback([3, 3, 3, 1]))  # the fault cleared: Thr2 again
    assert "without" not in healthy.method


def test_a_dead_unit_of_the_scenario_is_not_reported_as_a_new_fault():
    runner = AllocatorRunner(load_scenario("test21", overrides=["allocation.method=qp", "failed_thrusters=[Thr2]"]), 0.1)
    a = runner.step(np.array([0.5, 0.0, 0.0]), 1.0, dropped_by_feedback([3, 2048, 3, 3]))
    assert "without" not in a.method and a.tx_n[1] == 0.0


@pytest.mark.parametrize("entry, field", [("[{thruster: Thr9, at_s: 1}]", "drive_faults[0].thruster"),
                                          ("[{thruster: Thr1, at_s: -1}]", "drive_faults[0].at_s"),
                                          ("[{thruster: Thr1, when: 1}]", "drive_faults[0]")])
def test_a_bad_drive_fault_is_refused_naming_its_field(entry, field):
    with pytest.raises(InputError) as e:
        load_scenario("test21", overrides=[f"drive_faults={entry}"])
    assert field in str(e.value)

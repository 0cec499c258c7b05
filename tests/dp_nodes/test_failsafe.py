"""The controller's reaction to a lost position (dp_nodes.core.failsafe) against the times worked
by hand, and the closed loop in one process with the stand test's marker losses of 0.5 s and 3 s
(qualisys.outages_s): the short one is bridged by the observer, the long one holds the force and
then ramps it to zero, and DP resumes when frames come back."""

from __future__ import annotations

import numpy as np
import pytest

from dp_nodes.config.scenario import load_scenario
from dp_nodes.core import failsafe as fs
from dp_nodes.loop.inprocess import run_inprocess
from static_tool.errors import InputError

P = fs.FailSafeParams(position_timeout_s=0.5, hold_s=1.0, ramp_s=2.0)


def _run(times_usable):
    s = fs.FailSafeState.initial()
    outs = []
    for t, usable in times_usable:
        out, s = fs.assess(s, t, usable, P)
        if not out.lost:
            s = fs.passed(s, np.array([1.0, -2.0, 0.5]))
        outs.append((t, out, fs.held(s, out)))
    return outs


def test_a_lost_position_holds_the_force_then_ramps_it_to_zero_and_dp_resumes():
    ticks = [(round(0.1 * k, 1), not (11 <= k < 60)) for k in range(70)]  # frames lost from 1.1 s to 5.9 s
    outs = {t: (o, tau) for t, o, tau in _run(ticks)}
    # last usable 1.0 s: lost once more than 0.5 s has passed (1.6 s); held to 2.6 s; zero at 4.6 s
    assert not outs[1.5][0].lost and outs[1.6][0].lost
    assert outs[1.6][0].scale == 1.0 and outs[2.5][0].scale == 1.0 and "holding" in outs[2.5][0].alarm
    assert outs[3.0][0].scale == pytest.approx(1.0 - (3.0 - 1.0 - 0.5 - 1.0) / 2.0)   # 0.75
    assert outs[3.0][1] == pytest.approx(0.75 * np.array([1.0, -2.0, 0.5]))
    assert "ramping" in outs[3.0][0].alarm and outs[4.6][0].scale == 0.0 and "zero" in outs[4.6][0].alarm
    assert not outs[6.0][0].lost and outs[6.0][0].alarm is None                      # a frame again: DP


def test_a_loss_shorter_than_the_timeout_changes_nothing_and_before_any_frame_the_start_counts():
    outs = _run([(0.0, True), (0.1, False), (0.2, False), (0.3, False), (0.4, False), (0.5, False), (0.6, True)])
    assert not any(o.lost for _, o, _ in outs)
    start = _run([(round(0.1 * k, 1), False) for k in range(8)])  # no frame yet: lost 0.5 s after the first tick
    assert [o.lost for _, o, _ in start] == [False] * 6 + [True] * 2


def _loop(outages):
    sc = load_scenario("test21", duration_s=16.0, overrides=[f"qualisys.outages_s={outages}"])
    return run_inprocess(sc).arrays()


def test_in_the_closed_loop_a_half_second_loss_is_bridged_and_three_seconds_hold_then_ramp():
    base = run_inprocess(load_scenario("test21", duration_s=16.0)).arrays()
    short = _loop("[[10.0, 10.5]]")
    t = short["t"]
    lost = (t >= 10.0 - 1e-9) & (t < 10.5 - 1e-9)
    assert np.all(~short["valid"][lost]) and np.all(short["valid"][~lost] == base["valid"][~lost])
    assert np.array_equal(short["tau_control"][t < 10.0 - 1e-9], base["tau_control"][t < 10.0 - 1e-9])
    assert not np.array_equal(short["tau_control"][lost], base["tau_control"][lost])  # the PID on the coasting estimate
    long = _loop("[[10.0, 13.0]]")
    tau = long["tau_control"]
    k = {round(v, 1): i for i, v in enumerate(long["t"])}
    last_dp = tau[k[10.4]]       # the last frame at 9.9 s: the position is lost from 10.5 s
    for s in (10.5, 11.0, 11.4):
        assert np.array_equal(tau[k[s]], last_dp)                       # held
    for s in (11.5, 12.0, 12.9):
        scale = max(0.0, 1.0 - (s - 9.9 - 0.5 - 1.0) / 2.0)
        assert tau[k[s]] == pytest.approx(scale * last_dp, rel=1e-12, abs=1e-15)  # ramping
    assert not np.array_equal(tau[k[13.0]], tau[k[12.9]])              # frames again: the PID steers


def test_bad_outages_and_failsafe_fields_are_refused_naming_the_field():
    for override, field in (("qualisys.outages_s=[[3, 2]]", "qualisys.outages_s[0]"),
                            ("qualisys.outages_s=[5]", "qualisys.outages_s[0]"),
                            ("failsafe.hold_s=-1", "failsafe.hold_s"),
                            ("failsafe.ramp=2", "failsafe.ramp")):
        with pytest.raises(InputError, match=field.replace("[", r"\[").replace("]", r"\]")):
            load_scenario("test21", overrides=[override])


def test_a_value_that_is_not_finite_is_rejected_at_every_link_never_passed_on():
    from dp_nodes.loop.runners import AllocatorRunner, BridgeRunner, ControllerRunner

    sc = load_scenario("test21")
    c = ControllerRunner(sc, 0.1)
    tau = c.dp_step(0.0, True, np.array([0.01, 0.0, 1.57]), np.zeros(3))
    bad = c.dp_step(0.1, True, np.array([np.nan, 0.0, 1.57]), np.zeros(3))
    assert np.array_equal(bad, tau) and "not finite" in c.failsafe_alarm                  # the last force held
    a = AllocatorRunner(sc, 0.1).step(np.array([0.1, np.inf, 0.0]))
    assert a.method.startswith("rejected") and not a.feasible and not np.any(a.tx_n) and not np.any(a.ty_n)
    b = BridgeRunner(sc)
    _, az0 = b.setpoints(np.array([0.5, 0.5, 0.0, 0.0]), np.array([0.5, -0.5, 0.3, 0.3]))
    rpm, az = b.setpoints(np.array([np.nan, 0.5, 0.0, 0.0]), np.zeros(4))
    assert np.array_equal(rpm, np.zeros(4)) and np.array_equal(az, az0)                  # zero rpm, angles held

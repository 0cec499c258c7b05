"""The MPC (dp_nodes.core.mpc, Eqs. 5.18–5.21): its prediction model against the analytic surge
solution, its QP against the closed-form optimum, its bounds, and the closed loop on the stand's tests."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from dp_nodes.config.scenario import load_scenario
from dp_nodes.config.sections import read_mpc
from dp_nodes.core import indicators as ind
from dp_nodes.core import mpc
from dp_nodes.loop.inprocess import run_inprocess
from dp_nodes.loop.runners import allocation_force_box
from static_tool.errors import InputError
from tests.msv_model import MSV_DAMPING, MSV_MASS

PARAMS = mpc.MpcParams(mass=MSV_MASS, damping=MSV_DAMPING)


def test_the_discrete_model_is_the_exact_zero_order_hold_in_surge():
    """Surge alone (M and D_L have no surge coupling): m ν̇ = −d ν + u gives, over h with u held,
    ν(h) = e^{−ah} ν0 + (1 − e^{−ah}) u/d and e(h) = e0 + (1 − e^{−ah}) ν0/a + (u/d)(h − (1 − e^{−ah})/a), a = d/m."""
    assert MSV_MASS[0, 1:].tolist() == [0.0, 0.0] and MSV_DAMPING[0, 1:].tolist() == [0.0, 0.0]
    ad, bd = mpc.discrete_model(PARAMS)
    m, d, h = MSV_MASS[0, 0], MSV_DAMPING[0, 0], PARAMS.step_s
    a = d / m
    g = 1.0 - math.exp(-a * h)
    e0, nu0, u = 0.1, -0.02, 3.0
    x = np.zeros(6)
    x[0], x[3] = e0, nu0
    nxt = ad @ x + bd @ np.array([u, 0.0, 0.0])
    assert nxt[3] == pytest.approx(math.exp(-a * h) * nu0 + g * u / d, rel=1e-12)
    assert nxt[0] == pytest.approx(e0 + g * nu0 / a + (u / d) * (h - g / a), rel=1e-12)
    assert np.allclose(nxt[[1, 2, 4, 5]], 0.0)


def test_the_stacked_prediction_is_the_step_by_step_recursion():
    sx, su = mpc.prediction_matrices(PARAMS)
    ad, bd = mpc.discrete_model(PARAMS)
    rng = np.random.default_rng(3)
    x0, uu, d = rng.normal(size=6), rng.normal(size=(PARAMS.horizon, 3)), rng.normal(size=3)
    x, stacked = x0.copy(), sx @ x0 + su @ (uu + d).ravel()
    for j in range(PARAMS.horizon):
        x = ad @ x + bd @ (uu[j] + d)
        np.testing.assert_allclose(stacked[6 * j: 6 * j + 6], x, rtol=1e-10, atol=1e-12)


def _closed_form_u0(p: mpc.MpcParams, x0: np.ndarray, u_prev: np.ndarray) -> np.ndarray:
    """The unconstrained minimiser of Eq. (5.19) (Q = diag(state_weight), R = diag(λ)) by normal equations."""
    n = p.horizon
    sx, su = mpc.prediction_matrices(p)
    q = np.tile(p.state_weight, n)
    r = np.tile(p.delta_weight, n)
    t = np.eye(3 * n) - np.eye(3 * n, k=-3)
    b = np.zeros(3 * n)
    b[:3] = u_prev
    lhs = su.T @ (q[:, None] * su) + t.T @ (r[:, None] * t)
    rhs = -su.T @ (q * (sx @ x0)) + t.T @ (r * b)
    return np.linalg.solve(lhs, rhs)[:3]


def test_with_loose_bounds_the_qp_gives_the_closed_form_optimum():
    p = dataclasses.replace(PARAMS, eps=1e-9, max_iter=50000, disturbance_time_s=math.inf,
                            force_max=np.full(3, 1e3), position_max=np.full(3, 1e3), speed_max=np.full(3, 1e3))
    c = mpc.MpcController(p, 0.1, -np.full(3, 1e3), np.full(3, 1e3))
    ref = np.array([1.0, -0.5, 0.3])
    eta, nu = np.array([1.05, -0.52, 0.31]), np.array([0.01, -0.004, 0.002])
    u0 = c.step(eta, nu, ref)
    expected = _closed_form_u0(p, c.error_state(eta, nu, ref), np.zeros(3))
    np.testing.assert_allclose(u0, expected, rtol=1e-5, atol=1e-6 * np.abs(expected).max())
    assert np.abs(expected).max() > 0.01  # a real force, not a trivial zero


def test_the_force_box_holds_and_a_state_far_outside_its_bounds_still_solves():
    c = mpc.MpcController(PARAMS, 0.1, np.array([-1.0, -2.0, -0.5]), np.array([1.5, 2.0, 0.5]))
    ref = np.zeros(3)
    for _ in range(30):  # 3 m off, 40° off: the soft bounds are far exceeded
        u = c.step(np.array([3.0, -3.0, math.radians(40.0)]), np.zeros(3), ref)
        assert np.all(u >= [-1.0, -2.0, -0.5]) and np.all(u <= [1.5, 2.0, 0.5])
    assert c.state.fallbacks == 0 and c.state.solves == 30
    # pushed back towards the reference: body frame at ψ = 40°, error (3, −3) rotated
    e = c.error_state(np.array([3.0, -3.0, math.radians(40.0)]), np.zeros(3), ref)
    assert np.sign(u[0]) == -np.sign(e[0]) and np.sign(u[1]) == -np.sign(e[1]) and u[2] < 0.0


def test_the_fixed_angle_box_is_the_support_of_the_fixed_directions():
    """Test 21's allocation: azimuths at 315° / 252° (forward only), tunnels both ways: by hand."""
    sc = load_scenario("test21")
    lo, hi = allocation_force_box(sc.allocation)
    fa, v = sc.allocation.fixed_angle, sc.allocation.vessel
    b = fa.angles_rad
    x = np.array([t.x_m for t in v.thrusters])
    y = np.array([t.y_m for t in v.thrusters])
    tmax = np.minimum(fa.max_thrust_n, allocation_capacity(sc))
    tmin = np.maximum(fa.min_thrust_n, -allocation_capacity(sc))
    fx = np.cos(b)
    fy = np.sin(b)
    mz = x * np.sin(b) - y * np.cos(b)
    for axis, f in enumerate((fx, fy, mz)):
        assert hi[axis] == pytest.approx(np.sum(np.maximum(f * tmin, f * tmax)), rel=1e-12)
        assert lo[axis] == pytest.approx(np.sum(np.minimum(f * tmin, f * tmax)), rel=1e-12)
    assert hi[0] > 0.0 and lo[2] < 0.0 < hi[2]
    lo2, hi2 = allocation_force_box(sc.allocation, ("Thr1",))
    assert hi2[0] < hi[0]  # a failed azimuth takes its share off


def allocation_capacity(sc) -> np.ndarray:
    from dp_nodes.core.dynamic_allocation import capacities_n
    return capacities_n(sc.allocation.vessel)


def test_the_controller_section_chooses_the_mpc_and_refuses_a_stray_mpc_section():
    p = read_mpc({"method": "mpc", "mpc": {"horizon": 10, "heading_max_deg": 5}}, "s.yaml", mass=MSV_MASS,
                 damping=MSV_DAMPING)
    assert p is not None and p.horizon == 10 and p.position_max[2] == pytest.approx(math.radians(5.0))
    assert read_mpc({}, "s.yaml", mass=MSV_MASS, damping=MSV_DAMPING) is None
    with pytest.raises(InputError) as e:
        read_mpc({"mpc": {"horizon": 10}}, "s.yaml", mass=MSV_MASS, damping=MSV_DAMPING)
    assert e.value.field == "controller.mpc"
    with pytest.raises(InputError) as e:
        read_mpc({"method": "mpc", "mpc": {"horizon": 2.5}}, "s.yaml", mass=MSV_MASS, damping=MSV_DAMPING)
    assert (e.value.field, e.value.value) == ("controller.mpc.horizon", 2.5)


def _truth_footprint(sc, rec) -> ind.Indicators:
    return ind.indicators(rec["t_truth"], rec["eta_truth"], sc.evaluation)


def test_the_mpc_keeps_test_21_and_cancels_the_current_on_average():
    sc = load_scenario("test21", overrides=["controller.method=mpc", "allocation.method=qp"])
    rec = run_inprocess(sc).arrays()
    kept = _truth_footprint(sc, rec)
    assert kept.within_limits and kept.radius_max_m < 0.05
    # offset-free: over the last minute the position error is a few millimetres
    last = rec["t_truth"] >= sc.duration_s - 60.0
    assert np.max(np.hypot(*(rec["eta_truth"][last, :2] - sc.reference_eta[:2]).T)) < 0.01


def test_the_mpc_rides_out_test_29s_build_up_without_losing_control():
    """The prototype's MPC diverged while the short-wave load built up (§6.2). Here the footprint
    stays bounded through the 20-s build-up and the whole run (the PID with the same allocation
    loses the heading by tens of degrees: docs/mpc.md)."""
    sc = load_scenario("test29", overrides=["controller.method=mpc", "allocation.method=qp"])
    rec = run_inprocess(sc).arrays()
    fp = _truth_footprint(sc, rec)
    assert fp.radius_max_m < 0.3 and math.degrees(fp.heading_error_max_rad) < 5.0
    assert np.all(np.isfinite(rec["tau_control"]))


def test_a_dropped_drive_takes_its_share_off_the_mpcs_force_box():
    from dp_nodes.loop.runners import ControllerRunner

    sc = load_scenario("test21", overrides=["controller.method=mpc", "allocation.method=qp"])
    c = ControllerRunner(sc, 0.1)
    full = (c.mpc.u_lo.copy(), c.mpc.u_hi.copy())
    c.drives_dropped(np.array([False, False, False, False]))
    assert np.array_equal(c.mpc.u_hi, full[1])
    c.drives_dropped(np.array([True, False, False, False]))
    lo, hi = allocation_force_box(sc.allocation, ("Thr1",))
    expected_hi = np.minimum(hi, sc.mpc.force_max)
    assert np.array_equal(c.mpc.u_hi, expected_hi) and c.mpc.u_hi[0] < full[1][0]
    c.drives_dropped(np.array([False, False, False, False]))  # the drive back: the whole box again
    assert np.array_equal(c.mpc.u_hi, full[1])

"""MIMO PID: zero steady-state error, the prototype-gain reading, anti-windup, heading wrap, reference rate."""

from __future__ import annotations

import math

import numpy as np
import pytest
import yaml
from msv_model import MSV_DAMPING, MSV_MASS

from dp_nodes.config.sections import read_controller
from dp_nodes.core import pid
from static_tool.errors import InputError
from static_tool.kinematics import R_tank_from_body, wrap_pi

DT = 0.1
MINV = np.linalg.inv(MSV_MASS)


def closed_loop(params: pid.PidParams, ref: np.ndarray, x0: np.ndarray, duration: float,
                disturbance_tank=lambda t: np.zeros(3)):
    """The 1:36 model as a linear mass-damper (M ν̇ = −D ν + Rᵀ b + τ, η̇ = R ν) under the PID with
    perfect state feedback; RK4, two steps per control tick. Returns (times, states, outputs)."""
    def f(x: np.ndarray, tau: np.ndarray, t: float) -> np.ndarray:
        R = R_tank_from_body(x[2])
        return np.concatenate([R @ x[3:], MINV @ (-MSV_DAMPING @ x[3:] + R.T @ disturbance_tank(t) + tau)])

    x = x0.astype(float).copy()
    state = pid.PidState.initial()
    ts, xs, outs = [], [], []
    h = DT / 2
    for k in range(int(round(duration / DT))):
        t = k * DT
        out, state = pid.step(state, pid.PidInput(x[:3], x[3:], ref), DT, params)
        for j in range(2):
            tj = t + j * h
            k1 = f(x, out.tau_body, tj)
            k2 = f(x + h / 2 * k1, out.tau_body, tj + h / 2)
            k3 = f(x + h / 2 * k2, out.tau_body, tj + h / 2)
            k4 = f(x + h * k3, out.tau_body, tj + h)
            x = x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        ts.append(t + DT)
        xs.append(x.copy())
        outs.append(out)
    return np.array(ts), np.array(xs), outs


def pose_error(xs: np.ndarray, ref: np.ndarray) -> np.ndarray:
    e = xs[:, :3] - ref
    e[:, 2] = wrap_pi(e[:, 2])
    return e


def test_zero_steady_state_error_under_a_constant_disturbance() -> None:
    """With integral action the pose converges to the reference although a constant tank-frame
    force pushes the vessel, and the control force ends up cancelling it: τ = −Rᵀ b."""
    params = pid.PidParams(Kp=[80.0, 80.0, 80.0], Ki=[8.0, 8.0, 8.0], Kd=[150.0, 150.0, 150.0])
    b = np.array([0.25, -0.4, 0.08])
    ref = np.array([0.5, -0.2, math.pi / 2])
    _, xs, outs = closed_loop(params, ref, np.array([0.4, -0.1, math.pi / 2 + 0.05, 0, 0, 0]), 400.0,
                              lambda t: b)
    e = pose_error(xs, ref)
    assert np.max(np.abs(e[-50:])) < 1e-4
    assert np.allclose(outs[-1].tau_body, -R_tank_from_body(xs[-1, 2]).T @ b, atol=1e-3)
    # a P-D controller alone leaves the offset b/Kp
    params_pd = pid.PidParams(Kp=[80.0, 80.0, 80.0], Ki=[0.0, 0.0, 0.0], Kd=[150.0, 150.0, 150.0])
    _, xs_pd, _ = closed_loop(params_pd, ref, np.array([0.5, -0.2, math.pi / 2, 0, 0, 0]), 200.0, lambda t: b)
    assert np.allclose(pose_error(xs_pd, ref)[-1], b / 80.0, rtol=0.02)


def test_prototype_gains_read_as_kp_kd_ki_are_stable_and_the_literal_order_is_not() -> None:
    """Our reading of msv_1to36.md's [80, 70, 0.3], [80, 100, 0.3], [80, 100, 0.1] per axis as
    [Kp, Kd, Ki] stabilises the 1:36 model; the literal [Kp, Ki, Kd] order does not (Routh)."""
    ref = np.zeros(3)
    x0 = np.array([0.05, -0.05, 0.03, 0, 0, 0])
    _, xs, _ = closed_loop(pid.PidParams.prototype(), ref, x0, 300.0)
    e = np.abs(pose_error(xs, ref))
    assert np.all(e[-1] < 0.02 * np.abs(x0[:3]))
    literal = pid.PidParams(Kp=[80.0, 80.0, 80.0], Ki=[70.0, 100.0, 100.0], Kd=[0.3, 0.3, 0.1])
    _, xs_lit, _ = closed_loop(literal, ref, x0, 60.0)
    assert np.max(np.abs(pose_error(xs_lit, ref)[-1])) > 10 * np.max(np.abs(x0[:3]))


def test_anti_windup_bounds_the_integrator_while_saturated() -> None:
    """A disturbance twice the force limit: the integral force never exceeds the limit on any
    axis and stops growing; once the disturbance is gone the vessel comes back without the long
    overshoot a wound-up integrator gives."""
    limit = np.array([1.0, 1.0, 0.5])
    params = pid.PidParams(Kp=[80.0, 80.0, 80.0], Ki=[8.0, 8.0, 8.0], Kd=[150.0, 150.0, 150.0], tau_max_body=limit)
    ref = np.zeros(3)

    def dist(t: float) -> np.ndarray:
        return np.array([2.0, 0.0, 0.0]) if t < 100.0 else np.zeros(3)

    ts, xs, outs = closed_loop(params, ref, np.zeros(6), 250.0, dist)
    f_int = np.array([o.integral_force_body for o in outs])
    assert np.all(np.abs(f_int) <= limit + 1e-12)
    assert np.all(np.abs([o.tau_body for o in outs]) <= limit + 1e-12)
    sat = [o for t, o in zip(ts, outs) if 20.0 < t < 100.0]
    assert all(o.saturated[0] for o in sat)
    assert abs(sat[-1].integral_force_body[0] - sat[0].integral_force_body[0]) < 1e-9
    # after release: the overshoot to −x is bounded by what the clamped integral (≤ 1 N) can cause
    overshoot = -np.min(xs[ts > 100.0, 0])
    assert overshoot < 1.0 / 80.0 + 0.01


def test_heading_error_is_taken_the_short_way_round() -> None:
    params = pid.PidParams(Kp=[80.0, 80.0, 50.0], Ki=[0.0, 0.0, 0.0], Kd=[0.0, 0.0, 0.0])
    inp = pid.PidInput(np.array([0.0, 0.0, -math.pi + 0.05]), np.zeros(3), np.array([0.0, 0.0, math.pi - 0.05]))
    out, _ = pid.step(pid.PidState.initial(), inp, DT, params)
    assert out.error_tank[2] == pytest.approx(0.1, abs=1e-12)
    assert out.tau_body[2] == pytest.approx(-50.0 * 0.1, abs=1e-9)
    # and in closed loop across ±π
    ref = np.array([0.0, 0.0, math.pi - 0.02])
    _, xs, _ = closed_loop(pid.PidParams(Kp=[80.0] * 3, Ki=[2.0] * 3, Kd=[150.0] * 3), ref,
                           np.array([0.0, 0.0, -math.pi + 0.03, 0, 0, 0]), 120.0)
    e = pose_error(xs, ref)
    assert np.max(np.abs(e[:, 2])) < 0.06  # never went the long way (2π − 0.05)
    assert abs(e[-1, 2]) < 1e-3


def test_force_is_rotated_into_the_body_frame() -> None:
    """An x error in the tank frame at ψ = 90° is a sway (−y body) force for a vessel facing +y."""
    params = pid.PidParams(Kp=[10.0, 10.0, 10.0], Ki=[0.0] * 3, Kd=[0.0] * 3)
    out, _ = pid.step(pid.PidState.initial(),
                      pid.PidInput(np.array([0.1, 0.0, math.pi / 2]), np.zeros(3), np.array([0.0, 0.0, math.pi / 2])),
                      DT, params)
    assert np.allclose(out.tau_body, [0.0, 1.0, 0.0], atol=1e-12)


def test_reference_rate_limit_and_first_reference() -> None:
    params = pid.PidParams(Kp=[1.0] * 3, Ki=[0.0] * 3, Kd=[0.0] * 3, reference_rate=[0.05, 0.05, math.radians(2.0)])
    s = pid.PidState.initial()
    eta = np.array([0.0, 0.0, math.pi - 0.01])
    out, s = pid.step(s, pid.PidInput(eta, np.zeros(3), eta), DT, params)
    assert np.allclose(out.eta_ref_tank, eta)  # the first reference is taken as it is
    target = np.array([1.0, 0.0, -math.pi + 0.09])
    refs = []
    for _ in range(30):
        out, s = pid.step(s, pid.PidInput(eta, np.zeros(3), target), DT, params)
        refs.append(out.eta_ref_tank)
    refs = np.array(refs)
    assert np.allclose(np.diff(refs[:, 0]), 0.005)
    dpsi = wrap_pi(np.diff(refs[:, 2]))
    assert np.all(dpsi >= 0) and np.all(dpsi <= math.radians(2.0) * DT + 1e-12)  # +0.1 rad through ±π
    assert refs[-1][2] == pytest.approx(target[2], abs=1e-12)


def test_from_mapping() -> None:
    raw = yaml.safe_load("kp: 50\nki: [1, 2, 3]\ntau_max: [3.0, 3.0, .inf]\nreference_rate_deg_s: 2.0\n")
    p = read_controller(raw, "scenario.yaml")
    assert p.Kp.tolist() == [50.0] * 3 and p.Ki.tolist() == [1.0, 2.0, 3.0]
    assert p.Kd.tolist() == list(pid.PROTOTYPE_KD)
    assert p.tau_max_body[2] == math.inf and p.reference_rate[2] == pytest.approx(math.radians(2.0))
    with pytest.raises(InputError) as exc:
        read_controller({"kd": [70, -1, 100]}, "scenario.yaml")
    assert exc.value.field == "controller.kd[1]" and exc.value.value == -1
    with pytest.raises(InputError):
        read_controller({"kp_x": 1}, "scenario.yaml")


def test_conditional_integration_stops_the_integral_in_the_saturated_direction() -> None:
    """pid.py's rule: on a saturated body axis the integral does not advance in the direction that
    drives that axis further into saturation. Here the P term alone saturates body x (the integral
    force stays far below the limit, so the clamp does not bind): the x integral must not move,
    while the unsaturated y axis integrates e·dt every tick."""
    limit = np.array([1.0, 100.0, 100.0])
    params = pid.PidParams(Kp=[80.0] * 3, Ki=[8.0] * 3, Kd=[0.0] * 3, tau_max_body=limit)
    eta = np.array([0.1, 0.02, 0.0])  # ψ = 0: body and tank axes coincide
    s = pid.PidState.initial()
    for k in range(1, 21):
        out, s = pid.step(s, pid.PidInput(eta, np.zeros(3), np.zeros(3)), DT, params)
        assert out.saturated == (True, False, False)
        assert out.tau_body[0] == -1.0  # pushed back towards the reference, at the limit
        assert s.integral[0] == 0.0
        assert s.integral[1] == pytest.approx(k * 0.02 * DT, rel=1e-12)
    # the same rule in the body frame: at ψ = 90° a tank-x error is a body-y force
    params_y = pid.PidParams(Kp=[80.0] * 3, Ki=[8.0] * 3, Kd=[0.0] * 3, tau_max_body=[100.0, 1.0, 100.0])
    eta_90 = np.array([0.1, 0.0, math.pi / 2])
    out, s = pid.step(pid.PidState.initial(), pid.PidInput(eta_90, np.zeros(3), np.array([0.0, 0.0, math.pi / 2])),
                      DT, params_y)
    assert out.saturated == (False, True, False) and out.tau_body[1] == 1.0
    assert np.allclose(s.integral, 0.0, rtol=0.0, atol=1e-15)  # round-off of cos 90°; e·dt would be 0.01


def test_conditional_integration_lets_the_integral_unwind() -> None:
    """An increment that drives a saturated axis back out of saturation is integrated: here the
    damping term saturates body x positive while the small position error (e > 0) asks for a
    negative integral force, so the integral advances by e·dt exactly."""
    params = pid.PidParams(Kp=[80.0] * 3, Ki=[8.0] * 3, Kd=[150.0] * 3, tau_max_body=[1.0, 100.0, 100.0])
    eta = np.array([0.001, 0.0, 0.0])
    nu = np.array([-0.1, 0.0, 0.0])  # −Kd ν = +15 N ≫ 1 N
    out, s = pid.step(pid.PidState.initial(), pid.PidInput(eta, nu, np.zeros(3)), DT, params)
    assert out.saturated[0] and out.tau_body[0] == 1.0
    assert s.integral[0] == pytest.approx(0.001 * DT, rel=1e-12)


@pytest.mark.parametrize("dt", [0.0, -0.1, math.nan, math.inf])
def test_a_step_needs_a_finite_positive_dt(dt: float) -> None:
    inp = pid.PidInput(np.zeros(3), np.zeros(3), np.zeros(3))
    with pytest.raises(ValueError, match="dt"):
        pid.step(pid.PidState.initial(), inp, dt, pid.PidParams.prototype())


def test_the_state_is_read_only() -> None:
    """The explicit-step shape: the node owns the state and nothing may change it in place."""
    _, s = pid.step(pid.PidState.initial(), pid.PidInput(np.array([0.1, 0.0, 0.0]), np.zeros(3), np.zeros(3)), DT,
                    pid.PidParams.prototype())
    for a in (s.integral, s.eta_ref_tank):
        with pytest.raises(ValueError):
            a[0] = 1.0


@pytest.mark.parametrize("axis", [0, 1, 2])
def test_conditional_integration_decides_on_the_law_with_this_ticks_integral(axis: int) -> None:
    """pid.py's rule, tick by tick around the limit: the saturation that stops the integrator is
    that of the law with the trial integral z + e·dt, on each body axis (ψ = 0: body = tank).
    Integral forces stay far below the limit (the clamp does not bind); the expected integral is
    computed from the rule by hand."""
    kp, ki, kd, limit, dt = 80.0, 8.0, 150.0, 1.0, DT
    lim = np.full(3, 100.0)
    lim[axis] = limit
    params = pid.PidParams(Kp=[kp] * 3, Ki=[ki] * 3, Kd=[kd] * 3, tau_max_body=lim)
    e = -0.01  # behind the reference: P pushes +0.8 and the integral increment pushes + too
    decided = set()
    for z_force in np.linspace(0.10, 0.30, 41):  # −Ki z0 [N]
        z = np.zeros(3)
        z[axis] = -z_force / ki
        eta = np.zeros(3)
        eta[axis] = e
        out, s = pid.step(pid.PidState(z, np.zeros(3)), pid.PidInput(eta, np.zeros(3), np.zeros(3)), dt, params)
        trial = -kp * e - ki * (z[axis] + e * dt)
        d = -ki * e * dt
        stopped = abs(trial) > limit and np.sign(d) == np.sign(trial)
        decided.add(stopped)
        assert s.integral[axis] == pytest.approx(z[axis] if stopped else z[axis] + e * dt, rel=1e-12, abs=1e-15), z_force
        want = -kp * e - ki * s.integral[axis]
        assert out.tau_unsaturated_body[axis] == pytest.approx(want, rel=1e-12)
        assert out.tau_body[axis] == pytest.approx(min(max(want, -limit), limit), rel=1e-12)
        assert out.saturated[axis] == (abs(want) > limit)
    assert decided == {True, False}  # the sweep crossed the limit


def test_the_allocators_capacity_replaces_the_configured_saturation() -> None:
    """A per-call tau_max_body (the allocator's reported capacity; its sign is dropped) limits the
    force instead of the parameters' saturation."""
    params = pid.PidParams(Kp=[80.0] * 3, Ki=[0.0] * 3, Kd=[0.0] * 3, tau_max_body=[100.0, 100.0, 100.0])
    inp = pid.PidInput(np.array([0.1, -0.1, 0.0]), np.zeros(3), np.array([0.0, 0.0, -0.1]),
                       tau_max_body=np.array([2.0, -3.0, 0.5]))  # ψ̂ = 0: body = tank
    out, s = pid.step(pid.PidState.initial(), inp, DT, params)
    assert out.tau_body.tolist() == pytest.approx([-2.0, 3.0, -0.5])
    assert out.saturated == (True, True, True) and out.tau_unsaturated_body.tolist() == pytest.approx([-8.0, 8.0, -8.0])
    assert np.array_equal(s.integral, np.zeros(3))  # Ki = 0: no integral on any axis


def test_the_reference_rate_limit_holds_in_both_directions() -> None:
    params = pid.PidParams(Kp=[1.0] * 3, Ki=[0.0] * 3, Kd=[0.0] * 3, reference_rate=[0.05, 0.02, 0.1])
    eta = np.zeros(3)
    s = pid.step(pid.PidState.initial(), pid.PidInput(eta, np.zeros(3), eta), DT, params)[1]
    out, s = pid.step(s, pid.PidInput(eta, np.zeros(3), np.array([-1.0, -1.0, -1.0])), DT, params)
    assert out.eta_ref_tank.tolist() == pytest.approx([-0.005, -0.002, -0.01], abs=1e-15)


@pytest.mark.parametrize("bad", [math.nan, -1.0])
@pytest.mark.parametrize("name", ["Kp", "Ki", "Kd", "tau_max_body", "reference_rate"])
def test_parameters_refuse_negative_or_nan_values(name: str, bad: float) -> None:
    values = {"Kp": [80.0] * 3, "Ki": [0.3] * 3, "Kd": [70.0] * 3}
    values[name] = [1.0, bad, 1.0]
    with pytest.raises(ValueError, match=name):
        pid.PidParams(**values)

"""Passive observer: wave-filter design, convergence on a known truth, dropouts, heading wrap, bypass."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from msv_model import MSV_DAMPING, MSV_MASS

from dp_nodes.config.sections import read_observer
from dp_nodes.core import observer as ob
from static_tool.errors import InputError
from static_tool.kinematics import R_tank_from_body, wrap_pi

DT = 0.1        # Qualisys rate, 10 Hz
SUB = 4         # RK4 steps of the truth per sample
BIAS = np.array([0.2, -0.3, 0.05])   # constant environmental force in the tank frame [N, N, N·m]

MSV = {"mass": MSV_MASS, "damping": MSV_DAMPING}  # the vessel file's, as the scenario reader gives them


def wave_motion(t: float) -> np.ndarray:
    """First-order wave motion around ω0 = 5 rad/s (x, y [m], ψ [rad])."""
    return np.array([0.02 * math.sin(5.0 * t) + 0.01 * math.sin(4.3 * t + 1.0),
                     0.02 * math.sin(5.4 * t + 2.0),
                     math.radians(1.0) * math.sin(4.8 * t)])


def simulate(params: ob.ObserverParams, duration: float, *, psi0: float = 1.0, psi_ref: float | None = None,
             wave: bool = True, noise: bool = True, dropout: tuple[float, float] | None = None, seed: int = 1):
    """A linear vessel (the observer's own M, D) with a tank-frame bias, held near a reference by a
    PD law on the truth plus slow excitation; measured with wave motion and noise at 10 Hz.

    Returns per sample: time, truth (η, ν), wave motion, measurement, observer output, observer state.
    """
    Minv, D = np.linalg.inv(params.mass), params.damping
    psi_ref = psi0 if psi_ref is None else psi_ref
    ref = np.array([0.0, 0.0, psi_ref])
    rng = np.random.default_rng(seed)

    def f(x: np.ndarray, tau: np.ndarray) -> np.ndarray:
        R = R_tank_from_body(x[2])
        return np.concatenate([R @ x[3:], Minv @ (-D @ x[3:] + R.T @ BIAS + tau)])

    x = np.array([0.0, 0.0, psi0, 0.0, 0.0, 0.0])
    state = ob.ObserverState.initial()
    rows = []
    h = DT / SUB
    for k in range(int(round(duration / DT))):
        t0 = k * DT
        e = x[:3] - ref
        e[2] = wrap_pi(e[2])
        tau = -R_tank_from_body(x[2]).T @ (20.0 * e) - 40.0 * x[3:] + np.array(
            [0.5 * math.sin(0.2 * t0), 0.5 * math.cos(0.13 * t0), 0.1 * math.sin(0.1 * t0)])
        for _ in range(SUB):
            k1 = f(x, tau)
            k2 = f(x + h / 2 * k1, tau)
            k3 = f(x + h / 2 * k2, tau)
            k4 = f(x + h * k3, tau)
            x = x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        t = t0 + DT
        ew = wave_motion(t) if wave else np.zeros(3)
        y = x[:3] + ew + (rng.normal(0.0, [0.0005, 0.0005, math.radians(0.05)]) if noise else 0.0)
        y[2] = wrap_pi(y[2])  # the mocap reports heading in (-π, π]
        valid = True
        if dropout is not None and dropout[0] <= t < dropout[1]:
            if k % 2:
                y = np.full(3, np.nan)
            else:
                valid = False
        out, state = ob.step(state, ob.ObserverInput(y, tau, valid), DT, params)
        rows.append((t, x.copy(), ew, y, out, state))
    return rows


def errors(rows, t_from: float, t_to: float = math.inf):
    sel = [r for r in rows if t_from <= r[0] < t_to]
    eta_err = np.array([np.r_[r[4].eta_hat_tank[:2] - r[1][:2], wrap_pi(r[4].eta_hat_tank[2] - r[1][2])] for r in sel])
    nu_err = np.array([r[4].nu_hat_body - r[1][3:] for r in sel])
    bias_err = np.array([r[4].bias_hat_tank - BIAS for r in sel])
    wave_err = np.array([r[4].eta_w_hat_tank - r[2] for r in sel])
    wave = np.array([r[2] for r in sel])
    return eta_err, nu_err, bias_err, wave_err, wave


def rms(a: np.ndarray) -> np.ndarray:
    return np.sqrt(np.mean(a * a, axis=0))


def test_wave_filter_poles_are_the_notch_and_low_pass_design() -> None:
    """Per DOF, without the ν and bias loops (K3 = K4 = 0), the (ξ̂, η̂_w, η̂) error dynamics have
    the characteristic polynomial (s² + 2ζ_n ω0 s + ω0²)(s + ω_c) (Fossen 2021 gain design)."""
    lam, w0, zeta, ratio = 0.1, 4.0, 0.8, 1.23
    p = ob.ObserverParams.design(**MSV, wave_damping=lam, wave_peak_rad_s=w0, notch_damping=zeta, cutoff_ratio=ratio,
                                 K3=0.0, K4=0.0)
    A, _ = ob.continuous_system(p, 0.7, inject=True)
    for i in range(3):
        idx = [i, 3 + i, 6 + i]
        got = np.poly(A[np.ix_(idx, idx)])
        want = np.polymul([1.0, 2 * zeta * w0, w0**2], [1.0, ratio * w0])
        assert np.allclose(got, want, rtol=1e-10, atol=1e-10)


def test_notch_depth_at_the_wave_peak() -> None:
    """|η̂/y| at ω0 is ω_c λ / (ζ_n √(ω0² + ω_c²)) and → 1 at low frequency (K3 = K4 = 0)."""
    lam, w0, zeta, ratio = 0.1, 5.0, 1.0, 1.23
    p = ob.ObserverParams.design(**MSV, wave_damping=lam, wave_peak_rad_s=w0, notch_damping=zeta, cutoff_ratio=ratio,
                                 K3=0.0, K4=0.0)
    A, B = ob.continuous_system(p, 0.0, inject=True)
    idx = [0, 3, 6]
    a, b = A[np.ix_(idx, idx)], B[idx, 0]

    def gain(w: float) -> float:
        return float(abs(np.linalg.solve(1j * w * np.eye(3) - a, b)[2]))

    wc = ratio * w0
    assert gain(w0) == pytest.approx(wc * lam / (zeta * math.hypot(w0, wc)), rel=1e-9)
    assert gain(1e-4) == pytest.approx(1.0, abs=1e-6)


@pytest.mark.parametrize("valid", [True, False])
def test_a_step_is_the_trapezoidal_rule_of_the_continuous_system(valid: bool) -> None:
    """The step eliminates the tank-frame states to a 3×3 solve; it must equal the plain 15×15
    implicit trapezoidal rule x⁺ = (I − A dt/2)⁻¹((I + A dt/2) x + dt B u) with ψ frozen at the
    measured heading (valid) or the estimated one (dead reckoning), for any state and heading."""
    rng = np.random.default_rng(7)
    # and a mass matrix coupled in every pair of axes (the MSV's couples only sway and yaw), so that
    # every entry of the 3×3 elimination counts
    coupled = {"mass": MSV_MASS + np.array([[0.0, 9.0, -4.0], [9.0, 0.0, 2.0], [-4.0, 2.0, 0.0]]),
               "damping": MSV_DAMPING + np.array([[0.0, 0.4, 0.1], [0.4, 0.0, 0.0], [0.1, 0.0, 0.0]])}
    assert np.all(np.linalg.eigvalsh(coupled["mass"]) > 0)
    for p in (ob.ObserverParams.design(**MSV), ob.ObserverParams.design(**MSV, K3=(300.0, 900.0, 50.0), K4=(800.0, 2500.0, 90.0),
                                                                   wave_peak_rad_s=(4.0, 5.5, 6.0)),
              ob.ObserverParams.design(**coupled, K4=(800.0, 2500.0, 90.0))):
        for dt in (0.1, 0.37):
            for _ in range(20):
                x = rng.normal(size=15) * np.repeat([0.02, 0.02, 0.3, 1.0, 0.05], 3)
                x[8] = rng.uniform(-2.5, 2.5)  # ψ̂, away from ±π so that no wrap is involved
                y = x[6:9] + x[3:6] + rng.normal(size=3) * 0.01
                tau = rng.normal(size=3) * 5.0
                state = ob.ObserverState(x[0:3], x[3:6], x[6:9], x[9:12], x[12:15], initialised=True)
                _, new = ob.step(state, ob.ObserverInput(y, tau, valid), dt, p)
                psi = float(y[2]) if valid else float(x[8] + x[5])
                A, B = ob.continuous_system(p, psi, inject=valid)
                u = np.concatenate([y if valid else np.zeros(3), tau])
                half = 0.5 * dt * A
                want = np.linalg.solve(np.eye(15) - half, (np.eye(15) + half) @ x + dt * B @ u)
                assert np.allclose(new.vector(), want, rtol=1e-11, atol=1e-13)


def test_converges_on_a_known_truth_and_separates_the_wave_motion() -> None:
    p = ob.ObserverParams.design(**MSV)
    rows = simulate(p, 200.0)
    eta_err, nu_err, bias_err, wave_err, wave = errors(rows, 100.0)
    wave_rms = rms(wave)
    # the low-frequency estimate carries less than a third of the wave motion the measurement has
    assert np.all(rms(eta_err) < 0.3 * wave_rms)
    # the wave-frequency estimate reproduces it to 40 % of its size (two of the three components
    # are off the filter's peak frequency)
    assert np.all(rms(wave_err) < 0.4 * wave_rms)
    assert np.all(rms(nu_err) < [0.008, 0.008, 0.008])
    assert np.all(np.abs(np.mean(bias_err, axis=0)) < [0.03, 0.03, 0.01])
    # and it is a filter, not a pass-through: the measurement itself is off by the whole wave motion
    meas_err = np.array([np.r_[r[3][:2] - r[1][:2], wrap_pi(r[3][2] - r[1][2])] for r in rows if r[0] >= 100.0])
    assert np.all(rms(meas_err) > 0.9 * wave_rms)


def test_bias_estimate_converges_without_waves() -> None:
    p = ob.ObserverParams.design(**MSV)
    rows = simulate(p, 150.0, wave=False, noise=False)
    _, nu_err, bias_err, _, _ = errors(rows, 100.0)
    assert np.all(np.max(np.abs(bias_err), axis=0) < [0.02, 0.02, 0.003])
    assert np.all(np.max(np.abs(nu_err), axis=0) < 1e-3)


def test_dead_reckons_over_dropouts_and_no_nan_enters_the_state() -> None:
    p = ob.ObserverParams.design(**MSV)
    rows = simulate(p, 160.0, dropout=(120.0, 123.0))
    during = [r for r in rows if 120.0 <= r[0] < 123.0]
    assert during and all(not r[4].measurement_used and r[4].dead_reckoning for r in during)
    assert during[-1][4].time_since_measurement_s == pytest.approx(3.0, abs=1e-9)
    assert all(np.all(np.isfinite(r[5].vector())) for r in rows)
    eta_err, _, _, _, wave = errors(rows, 120.0, 123.0)
    # 3 s on the model alone: the error grows no faster than the velocity error allows (~1 cm/s)
    drift = np.max(np.abs(eta_err[:, :2]), axis=1)
    assert np.all(drift <= drift[0] + 0.015 * DT * np.arange(1, len(drift) + 1) + 0.005)
    after, _, _, _, wave_after = errors(rows, 133.0)
    assert np.all(rms(after) < 0.3 * rms(wave_after))
    assert all(r[4].measurement_used for r in rows if r[0] >= 123.0)


def test_heading_wraps_through_plus_minus_pi() -> None:
    """The vessel holds a heading of 180° ± 3°: the measured ψ jumps between +π and −π every
    few seconds; the estimate must follow the short way round, without velocity spikes."""
    p = ob.ObserverParams.design(**MSV)
    rows = simulate(p, 120.0, psi0=math.pi - 0.02, psi_ref=math.pi, wave=False)
    jumps = sum(1 for a, b in zip(rows[:-1], rows[1:]) if abs(b[3][2] - a[3][2]) > math.pi)
    assert jumps >= 1
    late = [r for r in rows if r[0] > 30.0]
    psi_err = np.array([wrap_pi(r[4].eta_hat_tank[2] - r[1][2]) for r in late])
    assert np.max(np.abs(psi_err)) < 0.01
    assert max(abs(r[4].nu_hat_body[2] - r[1][5]) for r in late) < 0.01
    assert all(-math.pi < r[4].eta_hat_tank[2] <= math.pi for r in rows)


def test_nan_tau_is_not_used() -> None:
    p = ob.ObserverParams.design(**MSV)
    s = ob.ObserverState.initial()
    _, s = ob.step(s, ob.ObserverInput(np.zeros(3), np.zeros(3)), DT, p)
    out, s = ob.step(s, ob.ObserverInput(np.array([0.01, 0.0, 0.0]), np.array([np.nan, 1.0, 0.0])), DT, p)
    assert not out.tau_valid and out.measurement_used
    assert np.all(np.isfinite(s.vector()))


def test_state_is_not_changed_in_place() -> None:
    p = ob.ObserverParams.design(**MSV)
    s0 = ob.ObserverState.initial()
    _, s1 = ob.step(s0, ob.ObserverInput(np.array([0.1, 0.2, 0.3]), np.zeros(3)), DT, p)
    before = s1.vector().copy()
    ob.step(s1, ob.ObserverInput(np.array([0.2, 0.2, 0.3]), np.ones(3)), DT, p)
    assert np.array_equal(s1.vector(), before)
    with pytest.raises(ValueError):
        s1.eta[0] = 1.0
    # a stepped state holds one read-only vector, its fields views of it: the same guarantees
    _, s2 = ob.step(s1, ob.ObserverInput(np.array([0.2, 0.2, 0.3]), np.ones(3)), DT, p)
    assert s2.packed is not None and np.array_equal(s2.vector(), s2.packed)
    assert set(vars(s2)) == {f.name for f in dataclasses.fields(ob.ObserverState)}
    before = s2.vector().copy()
    out, _ = ob.step(s2, ob.ObserverInput(np.array([0.3, 0.2, 0.3]), np.ones(3)), DT, p)
    assert np.array_equal(s2.vector(), before)
    for a in (s2.packed, s2.xi, s2.eta_w, s2.eta, s2.bias, s2.nu, out.eta_hat_tank, out.nu_hat_body, out.bias_hat_body):
        with pytest.raises(ValueError):
            a[0] = 1.0
    again = dataclasses.replace(s2, time_since_measurement_s=1.0)  # an ordinary instance again
    assert again.packed is None and np.array_equal(again.vector(), before)


def test_bypass_passes_the_measurement_through_with_a_filtered_velocity() -> None:
    """Observer off (test 27): η̂ is the measurement; ν̂ → Rᵀ(ψ)·η̇ for a steady drift, also
    across a heading wrap and a dropout."""
    p = ob.ObserverParams.design(**MSV, enabled=False, bypass_velocity_time_s=0.3)
    v_tank = np.array([0.02, -0.01, 0.004])
    s = ob.ObserverState.initial()
    psi0 = math.pi - 0.02
    for k in range(200):
        t = k * DT
        y = np.array([0.1, 0.2, psi0]) + v_tank * t
        y[2] = wrap_pi(y[2])
        valid = not (100 <= k < 105)
        out, s = ob.step(s, ob.ObserverInput(y, np.zeros(3), valid), DT, p)
        if valid:
            assert np.allclose(out.eta_hat_tank, y, atol=1e-15)
        assert out.measurement_used == valid
    want = R_tank_from_body(float(y[2])).T @ v_tank
    assert np.allclose(out.nu_hat_body, want, atol=1e-6)
    assert np.allclose(out.bias_hat_tank, 0.0) and np.allclose(out.eta_w_hat_tank, 0.0)


def test_from_mapping_reads_the_section_and_refuses_the_printed_sign(tmp_path) -> None:
    p = read_observer({"wave_peak_rad_s": 4.0, "K4": [1000, 1200, 900], "enabled": False}, "scenario.yaml", "observer", **MSV)
    assert not p.enabled and p.K4.tolist() == [1000.0, 1200.0, 900.0]
    k11, k12, k2 = ob.wave_filter_gains(ob.DEFAULT_WAVE_DAMPING, 4.0, 1.23 * 4.0)
    assert np.allclose(p.K11, k11) and np.allclose(p.K12, k12) and np.allclose(p.K2, k2)
    with pytest.raises(InputError) as exc:
        read_observer({"damping_matrix": [-1.457, -1.333, -3.495]}, "scenario.yaml", "observer", **MSV)
    assert exc.value.source == "scenario.yaml" and exc.value.field == "observer.damping_matrix"
    with pytest.raises(InputError) as exc:
        read_observer({"notch_damping": 0.2, "wave_damping": 0.3}, "s.yaml", "observer", **MSV)
    assert exc.value.field == "observer.notch_damping"
    with pytest.raises(InputError) as exc:
        read_observer({"K3": [1, 2]}, "s.yaml", "observer", **MSV)
    assert exc.value.field == "observer.K3"
    with pytest.raises(InputError):
        read_observer({"K2x": 1.0}, "s.yaml", "observer", **MSV)


def _biased_state(psi: float, bias_tank: np.ndarray) -> ob.ObserverState:
    """An initialised observer at rest at heading ``psi`` holding the tank-frame bias ``bias_tank``."""
    z = np.zeros(3)
    return ob.ObserverState(z, z, np.array([0.0, 0.0, psi]), bias_tank, z, initialised=True)


def test_the_published_bias_is_in_the_body_frame() -> None:
    """dp_msgs/ObserverState.bias_hat is documented body frame: at ψ = 90° a tank-frame bias along +x
    (the tank's x axis) is a force to starboard, −y, in the body frame: Rᵀ(ψ̂) b̂ through the runner
    that the observer node publishes and through the message conversion."""
    from types import SimpleNamespace

    from dp_nodes.loop.runners import ObserverRunner

    p = ob.ObserverParams.design(**MSV)
    psi = math.pi / 2
    bias_tank = np.array([10.0, 0.0, 2.0])
    runner = ObserverRunner(SimpleNamespace(observer=p), DT)
    runner.state = _biased_state(psi, bias_tank)
    eta_hat_tank, _, bias_hat_body, _ = runner.step(np.array([0.0, 0.0, psi]), True, np.zeros(3))
    psi_hat = float(eta_hat_tank[2])
    assert abs(psi_hat - psi) < 1e-3  # the bias moment turns it a little over the step
    # the state keeps the tank-frame bias (Eq. 5.11); the output rotates it with the estimate's heading
    np.testing.assert_allclose(runner.state.bias, bias_tank, rtol=0, atol=1e-2)
    np.testing.assert_allclose(bias_hat_body, R_tank_from_body(psi_hat).T @ runner.state.bias, rtol=0, atol=1e-12)
    np.testing.assert_allclose(bias_hat_body, [0.0, -10.0, 2.0], rtol=0, atol=1e-2)

    from dp_nodes.nodes import conversions as cv  # the message: the same body-frame numbers

    m = cv.observer_msg(0, eta_hat_tank, np.zeros(3), bias_hat_body, np.zeros(3))
    assert list(m.bias_hat) == bias_hat_body.tolist()
    assert cv.arrays_of_observer(m)[2].tolist() == bias_hat_body.tolist()


@pytest.mark.parametrize("psi_deg", [0.0, 90.0, -135.0, 180.0])
def test_output_has_the_bias_in_both_frames(psi_deg: float) -> None:
    p = ob.ObserverParams.design(**MSV)
    psi = math.radians(psi_deg)
    bias_tank = np.array([3.0, -4.0, 0.5])
    out, _ = ob.step(_biased_state(psi, bias_tank), ob.ObserverInput(np.array([0.0, 0.0, psi]), np.zeros(3)), DT, p)
    np.testing.assert_allclose(out.bias_hat_body, R_tank_from_body(float(out.eta_hat_tank[2])).T @ out.bias_hat_tank,
                               rtol=0, atol=1e-12)
    np.testing.assert_allclose(np.hypot(*out.bias_hat_body[:2]), 5.0, rtol=1e-3)  # a rotation: the size stays
    with pytest.raises(ValueError):
        out.bias_hat_body[0] = 1.0


@pytest.mark.parametrize("valid", [True, False])
@pytest.mark.parametrize("enabled", [True, False])
def test_a_nan_tau_is_replaced_by_zero_exactly(valid: bool, enabled: bool) -> None:
    """τ with a NaN: the step is exactly the step with τ = 0 (the module docstring: zero is used),
    reported by ``tau_valid`` False; a finite τ is reported valid and does move the state. With
    the measurement injected and dead-reckoning, observer on and bypassed."""
    p = ob.ObserverParams.design(**MSV, enabled=enabled)
    s = ob.ObserverState.initial()
    for k in range(5):  # an initialised state with some velocity and wave estimate
        _, s = ob.step(s, ob.ObserverInput(np.array([0.01 * k, -0.005 * k, 0.3 + 0.01 * k]), np.array([0.2, -0.1, 0.05])),
                       DT, p)
    y = np.array([0.06, -0.02, 0.36])
    zero_out, zero = ob.step(s, ob.ObserverInput(y, np.zeros(3), valid), DT, p)
    assert zero_out.tau_valid
    for tau in ([np.nan, 1.0, 0.0], [0.5, np.nan, -0.2], [np.nan] * 3, [np.inf, 0.0, 0.0]):
        out, new = ob.step(s, ob.ObserverInput(y, np.array(tau), valid), DT, p)
        assert not out.tau_valid and out.measurement_used == valid
        assert np.array_equal(new.vector(), zero.vector()), tau
        assert np.array_equal(out.eta_hat_tank, zero_out.eta_hat_tank) and np.array_equal(out.nu_hat_body, zero_out.nu_hat_body)
    if enabled:  # (the bypass ignores τ altogether)
        _, pushed = ob.step(s, ob.ObserverInput(y, np.array([1.0, 1.0, 1.0]), valid), DT, p)
        assert not np.array_equal(pushed.vector(), zero.vector())


def test_bypass_velocity_is_the_first_order_filter_of_the_finite_difference_step_by_step() -> None:
    """Observer off, by hand: v_k = v_(k−1) + α (Δη / gap − v_(k−1)) with α = 1 − exp(−dt/T) and
    v = 0 before the second frame; ν̂ = Rᵀ(ψ) v. Over a dropout η̂ is dead-reckoned with the last v
    (ν̂ held), the time since the last frame grows, and the first difference after it spans the
    whole gap. Before any valid frame nothing is initialised."""
    T = 0.3
    p = ob.ObserverParams.design(**MSV, enabled=False, bypass_velocity_time_s=T)
    out, s = ob.step(ob.ObserverState.initial(), ob.ObserverInput(np.full(3, np.nan), np.zeros(3), False), DT, p)
    assert not out.initialised and not s.initialised and not out.measurement_used
    alpha = 1.0 - math.exp(-DT / T)
    v = np.zeros(3)
    last = None
    gap = 0.0
    eta_dr = None
    rng = np.random.default_rng(3)
    for k in range(40):
        y = np.array([0.1 + 0.02 * k * DT, -0.05 * k * DT, 0.3 + 0.01 * k * DT]) + rng.normal(size=3) * 1e-4
        valid = not (20 <= k < 24)
        out, s = ob.step(s, ob.ObserverInput(y, np.zeros(3), valid), DT, p)
        if valid:
            gap += DT
            if last is not None:
                v = v + alpha * ((y - last) / gap - v)
            last, gap, eta_dr = y, 0.0, None
            assert np.allclose(out.eta_hat_tank, y, rtol=0.0, atol=1e-15)  # ψ through the wrap onto (−π, π]
            assert out.time_since_measurement_s == 0.0
        else:
            gap += DT
            eta_dr = (last if eta_dr is None else eta_dr) + v * DT
            assert np.allclose(out.eta_hat_tank, eta_dr, rtol=0.0, atol=1e-15)
            assert out.time_since_measurement_s == pytest.approx(gap, abs=1e-12)
        psi = float(y[2]) if valid else float(last[2])
        assert np.allclose(out.nu_hat_body, R_tank_from_body(psi).T @ v, rtol=0.0, atol=1e-12), k
        assert out.initialised and out.measurement_used == valid


def test_the_outputs_flags_and_innovation() -> None:
    """Before the first valid frame nothing happens (state returned as it was, not initialised);
    the first valid frame initialises η̂ to it; then ỹ = y − η̂ − η̂_w of the state before the step
    (Eq. 5.1), and zero (3,) while dead-reckoning."""
    p = ob.ObserverParams.design(**MSV)
    s0 = ob.ObserverState.initial()
    for meas in (ob.ObserverInput(np.zeros(3), np.zeros(3), False), ob.ObserverInput(np.array([np.nan, 0.0, 0.0]), np.zeros(3))):
        out, s = ob.step(s0, meas, DT, p)
        assert s is s0 and not out.initialised and not out.measurement_used and out.dead_reckoning
        assert np.array_equal(out.innovation_tank, np.zeros(3))
    y0 = np.array([0.02, -0.01, 0.4])
    out, s = ob.step(s0, ob.ObserverInput(y0, np.zeros(3)), DT, p)
    assert out.initialised and out.measurement_used and not out.dead_reckoning
    assert np.allclose(out.eta_hat_tank, y0, rtol=0.0, atol=1e-15) and np.array_equal(out.innovation_tank, np.zeros(3))
    for k in range(1, 8):
        y = y0 + 0.003 * np.array([math.sin(k), math.cos(k), 0.5 * math.sin(2 * k)])
        valid = k != 5
        before = s
        out, s = ob.step(s, ob.ObserverInput(y, np.array([0.1, 0.0, 0.0]), valid), DT, p)
        assert out.initialised and out.measurement_used == valid and out.dead_reckoning == (not valid)
        want = y - before.eta - before.eta_w if valid else np.zeros(3)
        assert out.innovation_tank.shape == (3,)
        assert np.allclose(out.innovation_tank, want, rtol=0.0, atol=1e-15)


@pytest.mark.parametrize("dt", [0.0, -0.1, math.nan, math.inf])
def test_a_step_needs_a_finite_positive_dt(dt: float) -> None:
    p = ob.ObserverParams.design(**MSV)
    _, s = ob.step(ob.ObserverState.initial(), ob.ObserverInput(np.zeros(3), np.zeros(3)), DT, p)
    with pytest.raises(ValueError, match="dt"):
        ob.step(s, ob.ObserverInput(np.zeros(3), np.zeros(3)), dt, p)

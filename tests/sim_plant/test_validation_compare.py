"""Model validation's pure parts: the kinematic smoother against analytic motion, the comparison
against runs whose truth is known (the model itself, and models with one thing wrong)."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from sim_plant.config import load_plant_model
from sim_plant.environment import EnvironmentSpec
from sim_plant.validation.compare import CompareSettings, compare_run, thruster_order
from sim_plant.validation.measured import MeasuredRun, PoseSeries
from sim_plant.validation.smoothing import smooth_pose
from sim_plant.validation.synthetic import SamplingSpec, Setpoints, SlowDisturbance, prbs_setpoints, simulate_run
from static_tool.kinematics import R_tank_from_body
from tests.msv_model import MSV_CFD_PATH

SETTINGS = CompareSettings(horizons_s=(1.0, 5.0), stride_s=1.0)


@pytest.fixture(scope="module")
def model():
    return load_plant_model(MSV_CFD_PATH)


@pytest.fixture(scope="module")
def run(model) -> MeasuredRun:
    sp = prbs_setpoints(model, 60.0, seed=3, azimuth_deg={"Thr1": 315.0, "Thr2": 45.0})
    return simulate_run(model, EnvironmentSpec(), sp, name="prbs", seed=4)


def _pose(t, eta, valid=None) -> PoseSeries:
    n = len(t)
    valid = np.ones(n, bool) if valid is None else valid
    return PoseSeries(t, np.where(valid[:, None], eta, np.nan), valid, np.arange(n), np.zeros(n))


def test_the_smoother_recovers_velocity_and_acceleration_of_a_known_track():
    """x = a sin(ωt), y = c t, ψ = b sin(ω₂t) near ±180° (wrapping), 1 mm / 0.1° noise, 0–2 ms jitter,
    2 % invalid frames: η̇ and η̈ within a few times the noise-limited accuracy, ψ unwrapped."""
    rng = np.random.default_rng(1)
    t = np.arange(0.0, 120.0, 0.1) + rng.uniform(0.0, 0.002, 1200)
    a, w, c, b, w2 = 0.02, 0.3, 0.005, 0.3, 0.1
    truth = np.stack([a * np.sin(w * t), c * t, math.pi - 0.05 + b * np.sin(w2 * t)], axis=1)
    meas = truth + rng.normal(0.0, 1.0, truth.shape) * [1e-3, 1e-3, math.radians(0.1)]
    meas[:, 2] = (meas[:, 2] + math.pi) % (2 * math.pi) - math.pi
    valid = rng.uniform(size=len(t)) > 0.02
    m = smooth_pose(_pose(t, meas, valid))
    inner = slice(50, -50)
    vel = np.stack([a * w * np.cos(w * t), np.full_like(t, c), b * w2 * np.cos(w2 * t)], axis=1)
    acc = np.stack([-a * w * w * np.sin(w * t), np.zeros_like(t), -b * w2 * w2 * np.sin(w2 * t)], axis=1)
    assert np.all(np.abs(m.eta[inner] - truth[inner]).max(axis=0) < [1.5e-3, 1.5e-3, math.radians(0.15)])
    assert np.all(np.sqrt(np.mean((m.eta_dot[inner] - vel[inner]) ** 2, axis=0)) < [3e-4, 3e-4, 1e-3])
    assert np.all(np.sqrt(np.mean((m.eta_ddot[inner] - acc[inner]) ** 2, axis=0)) < [3e-4, 1e-4, 3e-4])
    assert m.supported.all()


def test_body_velocity_of_a_straight_track_at_a_heading_is_pure_surge():
    """Moving 0.1 m/s along direction ψ₀ with heading ψ₀: u = 0.1, v = 0, r = 0, ν̇ = 0."""
    psi0 = math.radians(120.0)
    t = np.arange(0.0, 30.0, 0.1)
    eta = np.stack([0.1 * t * math.cos(psi0), 0.1 * t * math.sin(psi0), np.full_like(t, psi0)], axis=1)
    m = smooth_pose(_pose(t, eta))
    np.testing.assert_allclose(m.nu[5:-5], np.tile([0.1, 0.0, 0.0], (len(t) - 10, 1)), atol=1e-6)
    np.testing.assert_allclose(m.nu_dot[5:-5], 0.0, atol=1e-5)


def test_a_long_gap_is_not_supported_and_widens_the_uncertainty():
    """3 s without valid frames in a manoeuvring track with 1 mm noise: no estimate there counts as
    supported, and the position's 1σ in the gap exceeds three times its typical value (measured
    0.83 mm against 0.24 mm)."""
    rng = np.random.default_rng(0)
    t = np.arange(0.0, 40.0, 0.1)
    eta = np.stack([0.001 * t + 0.01 * np.sin(0.5 * t), np.zeros_like(t), np.zeros_like(t)], axis=1)
    eta += rng.normal(0.0, 1.0, eta.shape) * [1e-3, 1e-3, 1e-3]
    valid = ~((t > 15.0) & (t < 18.0))
    m = smooth_pose(_pose(t, eta, valid))
    assert not m.supported[~valid].any() and m.supported[valid].all()
    assert m.sigma_eta[~valid, 0].max() > 3.0 * np.median(m.sigma_eta[valid, 0])


def test_the_true_model_predicts_a_run_of_its_own_almost_exactly(model, run):
    """Noise and jitter only: FIT > 98.5 % at 1 s and 5 s in every DOF; the drives' model fits."""
    s = compare_run(model, EnvironmentSpec(), run, SETTINGS).summary()
    for h in ("1", "5"):
        for dof in ("x", "y", "psi"):
            assert s["k_step"][h][dof]["fit_percent"] > 98.5, (h, dof, s["k_step"][h][dof])
            assert s["k_step"][h][dof]["n"] >= 50
    assert all(v["rpm_fit_percent"] > 99.0 for v in s["actuators"].values())


def test_a_wrong_thrust_coefficient_shows_in_prediction_and_residual_force(model, run):
    """The same run against a model with 70 % of the thrust: the 5-s NRMSE grows at least threefold
    in every DOF (3.8–9.8× over seeds 3, 5, 7), the residual force in every DOF and at least
    threefold in one (the smoother's acceleration noise sets its floor), while the actuator check
    (which has nothing to do with thrust) does not change."""
    tp = model.thrusters
    wrong = dataclasses.replace(model, thrusters=dataclasses.replace(
        tp, thrust_coefficient_n_per_rpm2=0.7 * tp.thrust_coefficient_n_per_rpm2,
        reverse_thrust_coefficient_n_per_rpm2=0.7 * tp.reverse_thrust_coefficient_n_per_rpm2))
    good = compare_run(model, EnvironmentSpec(), run, SETTINGS).summary()
    bad = compare_run(wrong, EnvironmentSpec(), run, SETTINGS).summary()
    for dof in ("x", "y", "psi"):
        assert bad["k_step"]["5"][dof]["nrmse"] > 3.0 * good["k_step"]["5"][dof]["nrmse"], dof
    growth = [bad["force_residual"]["rms"][d] / good["force_residual"]["rms"][d] for d in ("X", "Y", "N")]
    assert min(growth) > 1.3 and max(growth) > 3.0, growth
    assert bad["actuators"] == good["actuators"]


def test_slow_drives_show_in_the_actuator_check_only(model, run):
    tp = model.thrusters
    slow = dataclasses.replace(model, thrusters=dataclasses.replace(tp, rpm_time_constant_s=4.0 * tp.rpm_time_constant_s))
    good = compare_run(model, EnvironmentSpec(), run, SETTINGS).summary()
    bad = compare_run(slow, EnvironmentSpec(), run, SETTINGS).summary()
    for name in tp.names:
        assert bad["actuators"][name]["rpm_rmse"] > 10.0 * good["actuators"][name]["rpm_rmse"], name
    assert bad["k_step"] == good["k_step"]  # predictions take the measured rpm, not the model's drives


def test_heading_errors_are_wrapped_and_a_turned_frame_changes_nothing(model):
    """A run that turns through ±180° compares as well as one that does not: the same run with the
    heading offset by a full turn gives identical results."""
    sp = prbs_setpoints(model, 40.0, seed=8, azimuth_deg={"Thr1": 0.0, "Thr2": 0.0})
    run = simulate_run(model, EnvironmentSpec(), sp, name="turning", seed=2, eta0=(0.0, 0.0, math.pi - 0.02),
                       sampling=SamplingSpec(invalid_probability=0.0))
    turned = dataclasses.replace(run, pose=dataclasses.replace(
        run.pose, eta_tank=run.pose.eta_tank + [0.0, 0.0, 2.0 * math.pi]))
    a = compare_run(model, EnvironmentSpec(), run, SETTINGS).summary()
    b = compare_run(model, EnvironmentSpec(), turned, SETTINGS).summary()
    for h in ("1", "5"):
        assert a["k_step"][h]["psi"]["fit_percent"] > 95.0  # a wrapping error would put it far below 0
        assert b["k_step"][h]["psi"]["rmse"] == pytest.approx(a["k_step"][h]["psi"]["rmse"], rel=1e-6)


def test_thrusters_the_model_lacks_are_refused_by_name(model, run):
    renamed = dataclasses.replace(run, thruster_names=("Thr1", "Thr2", "Thr3", "BowX"))
    with pytest.raises(ValueError, match="BowX.*lacks.*Thr4 are not in the run"):
        thruster_order(renamed, model)


def test_the_residual_force_is_the_thrust_the_model_has_too_much_of(model):
    """Truth: Thr1 gives 30 % less thrust. The baseline's mean residual force in Thr1's sector
    (its fixed 315°, mid-sector) is −0.3·T̄₁·b(315°) in X and Y (b = (cos β, sin β)) within 25 %
    — the smoothing and the low-pass take a little of it — and its sign says which way."""
    from sim_plant.effects import REGISTRY, apply_effects
    from sim_plant.thrusters import thrust_from_rpm

    truth = apply_effects(model, [REGISTRY["thrust_coefficient"].setting("Thr1", kappa=-0.3)])
    sp = prbs_setpoints(model, 120.0, seed=9, azimuth_deg={"Thr1": 315.0, "Thr2": 45.0})
    run = simulate_run(truth, EnvironmentSpec(), sp, name="loss", seed=10)
    s = compare_run(model, EnvironmentSpec(), run, SETTINGS).summary()
    (sector,) = s["force_residual"]["azimuth_sectors"]["Thr1"]
    assert sector["centre_deg"] == 315 and sector["sector_deg"] == [292.5, 337.5]
    t1 = float(np.mean(thrust_from_rpm(run.feedback.rpm, truth.thrusters)[:, 0]))
    b = np.array([math.cos(math.radians(315.0)), math.sin(math.radians(315.0))])
    expected = -(0.3 / 0.7) * t1 * b  # the model's thrust is 1/0.7 of the truth's
    got = np.array([sector["mean_X"], sector["mean_Y"]])
    np.testing.assert_allclose(got, expected, rtol=0.25)


def test_the_array_residual_force_is_the_plants_own_sum(model):
    """thruster_forces_series and load_sum_series (what compare and diagnose use) equal the
    simulator's scalar path — ActuatorBank.forces and plant_derivative — sample by sample, with a
    current ramping up, a wind, Coriolis terms, a loss curve, an azimuth offset and an astern thrust
    coefficient of its own (a tunnel's) all on."""
    from sim_plant.dynamics import load_sum_series, plant_derivative
    from sim_plant.effects import REGISTRY, apply_effects
    from sim_plant.environment import CurrentSpec, WindSpec
    from sim_plant.simulator import Plant
    from sim_plant.thrusters import thruster_forces_series

    m = apply_effects(model, [REGISTRY["coriolis"].setting(), REGISTRY["azimuth_offset"].setting("Thr2", offset_deg=5.0),
                              REGISTRY["hull_interaction"].setting("Thr1", loss=0.4, centre_deg=300.0),
                              REGISTRY["reverse_thrust"].setting("Thr3", kappa=-0.3)])
    env = EnvironmentSpec(current=CurrentSpec(0.03, 1.0), wind=WindSpec(3.0, 0.7), ramp_time_s=20.0)
    plant = Plant(m, env, mode="imposed", t0_s=-3.0)
    rng = np.random.default_rng(5)
    t = np.linspace(-3.0, 40.0, 300)
    x = rng.normal(0.0, 1.0, (300, 6)) * [1.0, 1.0, 2.0, 0.1, 0.05, 0.1]
    rpm = rng.uniform(-800.0, 800.0, (300, 4)) * [0.0, 0.0, 1.0, 1.0] + rng.uniform(0.0, 900.0, (300, 4)) * [1, 1, 0, 0]
    az = np.column_stack([rng.uniform(-math.pi, math.pi, (300, 2)), np.full((300, 2), math.pi / 2)])
    tau = thruster_forces_series(rpm, az, plant.thruster_params)
    loads = load_sum_series(t, x, plant.params)
    mass = m.mass_matrix
    for k in range(300):
        _, tau_k = plant.bank.forces(rpm[k].tolist(), az[k].tolist())
        np.testing.assert_allclose(tau[k], tau_k, rtol=1e-12, atol=1e-15)
        d = plant_derivative(float(t[k]), x[k].tolist(), tau_k, plant.params)
        np.testing.assert_allclose(mass @ np.array(d[3:]), np.array(tau_k) + loads[k], rtol=1e-9, atol=1e-12)


def test_the_slow_disturbance_is_the_gauss_markov_process_it_says():
    """Stationary 1σ and autocorrelation e^{−τ/T} at lag τ = T, on a long sample."""
    d = SlowDisturbance(force_n=0.004, moment_nm=0.002, time_constant_s=10.0)
    x = d.sample(400_000, 0.1, np.random.default_rng(0))
    np.testing.assert_allclose(x.std(axis=0), [0.004, 0.004, 0.002], rtol=0.05)
    lag = 100  # T / dt
    rho = [float(np.corrcoef(x[lag:, j], x[:-lag, j])[0, 1]) for j in range(3)]
    np.testing.assert_allclose(rho, math.exp(-1.0), atol=0.03)


def test_the_disturbance_pushes_the_hull_along_its_tank_frame_direction(model):
    """At rest, thrusters stopped, heading 90°: a (nearly) constant tank-frame force F moves the
    hull by ½ R(ψ) M⁻¹ R(ψ)ᵀ F t² over the first seconds (damping negligible at that speed)."""
    d = SlowDisturbance(force_n=0.01, moment_nm=0.0, time_constant_s=1e9)
    n = model.thrusters.count
    sp = Setpoints(np.array([0.0, 2.0]), np.zeros((2, n)), np.zeros((2, n)))
    run = simulate_run(model, EnvironmentSpec(), sp, name="push", seed=3, dt_s=0.01, eta0=(0.0, 0.0, math.pi / 2),
                       sampling=SamplingSpec(position_noise_m=0.0, heading_noise_rad=0.0, jitter_s=0.0,
                                             invalid_probability=0.0), disturbance=d)
    force = d.sample(200, 0.01, np.random.default_rng([3, 1]))[0]
    r = R_tank_from_body(math.pi / 2)
    expected = 0.5 * r @ np.linalg.solve(model.mass_matrix, r.T @ force) * 2.0**2
    moved = run.pose.eta_tank[-1] - run.pose.eta_tank[0]
    np.testing.assert_allclose(moved[:2], expected[:2], rtol=0.03)

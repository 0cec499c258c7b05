"""Thrusters: thrust ↔ rpm, rate-limited drives, thrust vector and moment, losses, replay mode."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from sim_plant.environment import EnvironmentSpec
from sim_plant.model import interaction_loss_factors
from sim_plant.simulator import Plant
from sim_plant.thrusters import (
    ActuatorBank,
    actuator_step,
    rate_limited_lag,
    rpm_for_thrust,
    thrust_from_rpm,
    thruster_forces,
)
from static_tool.interactions import skeg_loss

CALM = EnvironmentSpec()


def test_thrust_rpm_round_trip(cfd_model):
    tp = cfd_model.thrusters
    rng = np.random.default_rng(0)
    for _ in range(50):
        rpm = rng.uniform(tp.rpm_min, tp.rpm_max)
        np.testing.assert_allclose(rpm_for_thrust(thrust_from_rpm(rpm, tp), tp), rpm, rtol=1e-12, atol=1e-9)
        thrust = rng.uniform(-3.0, 3.0, tp.count)
        np.testing.assert_allclose(thrust_from_rpm(rpm_for_thrust(thrust, tp), tp), thrust, rtol=1e-12)
    # Eq. (3.9) at 1200 rpm with the settled coefficients (the azimuths' per propeller rpm: 4 x the
    # prototype's per motor rpm), and the saturation of the inverse at each unit's rpm limits
    np.testing.assert_allclose(thrust_from_rpm([1200, 1200, -1200, 0], tp),
                               [4 * 8.632e-7 * 1.44e6, 4 * 8.632e-7 * 1.44e6, -2.204e-6 * 1.44e6, 0.0])
    np.testing.assert_allclose(rpm_for_thrust([-1.0, 100.0, -100.0, 0.5], tp, saturate=True),
                               [-math.sqrt(1.0 / (4 * 8.632e-7)), tp.rpm_max[1], tp.rpm_min[2], math.sqrt(0.5 / 2.121e-6)])
    np.testing.assert_allclose(rpm_for_thrust([-100.0, 0.0, 0.0, 0.0], tp, saturate=True)[0], tp.rpm_min[0])
    assert tp.rpm_min[2] == -tp.rpm_max[2] < -1400.0


def test_forward_and_astern_coefficients_each_where_they_belong(cfd_model):
    """A unit whose astern coefficient is its own (κ⁻ = −0.3 on tunnel Thr3): model-scale thrusts
    of either sign (well under 1 N) invert with the coefficient of their sign, in the array and
    scalar paths, and the series thrust equals the per-sample one at negative rpm."""
    from sim_plant.effects import REGISTRY, apply_effects
    from sim_plant.thrusters import thruster_forces_series

    tp = apply_effects(cfd_model, [REGISTRY["reverse_thrust"].setting("Thr3", kappa=-0.3)]).thrusters
    a_fwd, a_rev = tp.thrust_coefficient_n_per_rpm2[2], tp.reverse_thrust_coefficient_n_per_rpm2[2]
    assert a_rev == pytest.approx(0.7 * a_fwd)
    bank = ActuatorBank(tp, (False,) * 4, 0.05)
    for t3 in (0.05, 0.4, -0.05, -0.4):
        thrust = np.array([0.1, 0.1, t3, 0.0])
        expected = math.copysign(math.sqrt(abs(t3) / (a_fwd if t3 > 0 else a_rev)), t3)
        assert rpm_for_thrust(thrust, tp)[2] == pytest.approx(expected, rel=1e-12)
        assert bank.rpm_for_thrust(thrust.tolist())[2] == pytest.approx(expected, rel=1e-12)
        rpm = rpm_for_thrust(thrust, tp)
        assert thrust_from_rpm(rpm, tp)[2] == pytest.approx(t3, rel=1e-12)
        az = np.array([0.2, -0.2, math.pi / 2, math.pi / 2])
        np.testing.assert_allclose(thruster_forces_series(rpm[None, :], az[None, :], tp)[0],
                                   thruster_forces(rpm, az, tp)[1], rtol=1e-13)


def test_rate_limited_lag_regimes():
    """Small steps follow the first-order lag exactly; large ones slew at the rate limit, never faster."""
    dt, tc = 0.05, 0.2
    x = 0.0
    for k in range(1, 41):
        x = float(rate_limited_lag(x, 10.0, dt, tc, 360.0))
        assert x == pytest.approx(10.0 * (1.0 - math.exp(-k * dt / tc)), rel=1e-12)
    xs = [0.0]
    for _ in range(100):
        xs.append(float(rate_limited_lag(xs[-1], 1200.0, dt, tc, 360.0)))
    steps = np.diff(xs)
    assert np.all(steps <= 18.0 + 1e-12)
    assert np.sum(np.isclose(steps, 18.0)) > 50    # mostly on the rate limit
    assert xs[-1] == pytest.approx(1200.0, abs=1.0)


def test_plant_drives_respect_limits(cfd_model):
    """rpm within ±max and ≤ 360 rpm/s; azimuths ≤ 90°/s and the short way round; tunnels stay at 90°."""
    plant = Plant(cfd_model, CALM, azimuth0_rad=[math.radians(170.0), 0.0, 0.0, 0.0])
    rpm_cmd = np.array([2000.0, -500.0, -1500.0, 700.0])
    az_cmd = np.array([math.radians(-170.0), math.radians(120.0), 0.3, -0.3])
    rpm, az = [plant.output().rpm.copy()], [plant.output().azimuth_rad.copy()]
    for _ in range(200):
        out = plant.step(rpm_cmd, az_cmd)
        rpm.append(out.rpm.copy())
        az.append(out.azimuth_rad.copy())
    rpm, az = np.array(rpm), np.array(az)
    assert np.all(np.abs(np.diff(rpm, axis=0)) <= 360.0 * 0.05 + 1e-9)
    np.testing.assert_allclose(rpm[-1], [cfd_model.thrusters.rpm_max[0], -500.0, cfd_model.thrusters.rpm_min[2], 700.0],
                               atol=1e-6)  # the commands clipped to each drive's range (the azimuths run astern)
    daz = np.angle(np.exp(1j * np.diff(az, axis=0)))
    assert np.all(np.abs(daz) <= math.radians(90.0) * 0.05 + 1e-12)
    assert np.all(daz[:, 0] >= 0.0)                     # 170° → −170° through 180°, not back through 0
    np.testing.assert_allclose(az[-1, :2], az_cmd[:2], atol=1e-9)
    assert np.all(az[:, 2:] == math.pi / 2)


def test_scalar_bank_matches_vectorised_functions(cfd_model):
    tp = replace(cfd_model.thrusters, loss_factor=interaction_loss_factors(cfd_model.vessel, (False,) * 4))
    bank = ActuatorBank(tp, (False,) * 4, 0.05)
    rng = np.random.default_rng(5)
    for _ in range(200):
        rpm = rng.uniform(tp.rpm_min, tp.rpm_max)
        az = np.where(tp.azimuthing, rng.uniform(-math.pi, math.pi, 4), tp.fixed_azimuth_rad)
        cmd_n, cmd_b = rng.uniform(-1500, 1500, 4), rng.uniform(-4, 4, 4)
        n1, b1 = actuator_step(rpm, az, cmd_n, cmd_b, 0.05, tp)
        n2, b2 = bank.step(rpm.tolist(), az.tolist(), cmd_n.tolist(), cmd_b.tolist())
        np.testing.assert_allclose(n2, n1, rtol=1e-13, atol=1e-9)
        np.testing.assert_allclose(np.angle(np.exp(1j * (np.array(b2) - b1))), 0.0, atol=1e-12)
        t1, tau1 = thruster_forces(rpm, az, tp)
        t2, tau2 = bank.forces(rpm.tolist(), az.tolist())
        np.testing.assert_allclose(t2, t1, rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(tau2, tau1, rtol=1e-12, atol=1e-12)
        thrust = rng.uniform(-3.0, 3.0, 4) * rng.choice([0.0, 1.0, 100.0], 4)
        assert bank.rpm_for_thrust(thrust.tolist()) == rpm_for_thrust(thrust, tp, saturate=True).tolist()
    nan_rpm = bank.rpm_for_thrust([math.nan, 0.0, -0.0, 1.0])
    assert math.isnan(nan_rpm[0]) and nan_rpm[1:3] == [0.0, 0.0] and nan_rpm[3] > 0.0


def test_thrust_vector_and_moment(cfd_model):
    """A bow tunnel at +rpm pushes to port with moment x·T; an azimuth at β pushes along β at its (x, y)."""
    tp = cfd_model.thrusters
    t, tau = thruster_forces([0.0, 0.0, 1000.0, 0.0], tp.fixed_azimuth_rad, tp)
    np.testing.assert_allclose(tau, [0.0, t[2], 1.07333 * t[2]], atol=1e-15)
    beta = math.radians(315.0)
    t, tau = thruster_forces([1000.0, 0.0, 0.0, 0.0], [beta, 0.0, math.pi / 2, math.pi / 2], tp)
    fx, fy = t[0] * math.cos(beta), t[0] * math.sin(beta)
    np.testing.assert_allclose(tau, [fx, fy, -1.37083 * fy - 0.19444 * fx], rtol=1e-12)


def test_dnv_skeg_loss_applies_when_switched_on(cfd_model):
    """With interaction_losses the starboard azimuth loses thrust where its race hits the skeg, exactly by
    static_tool's skeg loss factor; without, it does not."""
    v = cfd_model.vessel
    loss = skeg_loss(v, 1, v.skegs[0])
    assert loss is not None
    grid = np.linspace(0, 2 * math.pi, 721)
    beta = float(grid[np.argmin(loss.evaluate(grid))])
    factor = float(loss.evaluate(np.array([beta]))[0])
    assert factor < 0.9
    thrust = {}
    for on in (False, True):
        model = replace(cfd_model, interaction_losses=on)
        plant = Plant(model, CALM, mode="imposed")
        thrust[on] = plant.step([0.0, 1000.0, 0.0, 0.0], [0.0, beta, 0.0, 0.0]).thrust_n[1]
    assert thrust[True] == pytest.approx(factor * thrust[False], rel=1e-3)


def test_imposed_mode_and_failed_thrusters(cfd_model):
    """Imposed: the given rpm/azimuth act at once; failed units give no thrust in either mode."""
    plant = Plant(cfd_model, CALM, mode="imposed", failed=("Thr3",))
    out = plant.step([800.0, 900.0, 1000.0, -600.0], [0.4, -0.2, 0.0, 0.0])
    np.testing.assert_allclose(out.rpm, [800.0, 900.0, 0.0, -600.0])
    np.testing.assert_allclose(out.azimuth_rad, [0.4, -0.2, math.pi / 2, math.pi / 2])
    _, tau = thruster_forces(out.rpm, out.azimuth_rad, cfd_model.thrusters)
    np.testing.assert_allclose(out.tau_thrusters, tau, rtol=1e-12)
    assert out.failed.tolist() == [False, False, True, False]
    commanded = Plant(cfd_model, CALM, failed=("Thr1",))
    for _ in range(50):
        out = commanded.step([1000.0] * 4, [0.0] * 4)
    assert out.rpm[0] == 0.0 and out.thrust_n[0] == 0.0 and out.rpm[1] > 500.0
    with pytest.raises(ValueError, match="Thr9"):
        Plant(cfd_model, CALM, failed=("Thr9",))


def test_actuator_state_between_samples_is_linear_in_rpm_and_turns_the_short_way():
    from sim_plant.thrusters import actuator_state_between

    rpm0, rpm1 = np.array([100.0, -50.0]), np.array([200.0, 50.0])
    az0, az1 = np.radians([170.0, 10.0]), np.radians([-170.0, 30.0])  # across ±180 deg: 20 deg, not 340
    for f in (0.0, 0.25, 1.0):
        rpm, az = actuator_state_between(rpm0, az0, rpm1, az1, f)
        np.testing.assert_allclose(rpm, rpm0 + f * (rpm1 - rpm0))
        expect = np.radians([170.0 + 20.0 * f, 10.0 + 20.0 * f])
        np.testing.assert_allclose(np.angle(np.exp(1j * (az - expect))), 0.0, atol=1e-12)
        assert np.all((az >= -np.pi) & (az < np.pi))
    with pytest.raises(ValueError, match="fraction 1.5"):
        actuator_state_between(rpm0, az0, rpm1, az1, 1.5)

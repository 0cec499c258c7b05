"""Hull dynamics: free decay against closed forms, an independent integrator, and invariants."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from sim_plant.environment import EnvironmentSpec
from sim_plant.hull import (
    AddedMass,
    RigidBody,
    coriolis_added_mass_load,
    coriolis_rigid_body_load,
    damping_load,
)
from sim_plant.simulator import Plant

CALM = EnvironmentSpec()
DT = 0.05


def decay(a: float, b: float, mass: float, v0: float, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Closed form of M v' = −(a v + b|v|v): velocity and travelled distance at times t (v0 ≠ 0)."""
    s, w0 = math.copysign(1.0, v0), abs(v0)
    e = np.exp(-a * t / mass)
    v = a * w0 * e / (a + b * w0 * (1.0 - e))
    x = mass / b * np.log1p(b * w0 / a * (1.0 - e))
    return s * v, s * x


def run_free(model, nu0, n_steps, eta0=(0.0, 0.0, 0.0)):
    plant = Plant(model, CALM, dt_s=DT, eta0=eta0, nu0=nu0)
    zero = np.zeros(model.thrusters.count)
    outs = [plant.output()] + [plant.step(zero, zero) for _ in range(n_steps)]
    return np.array([o.t for o in outs]), np.array([o.eta for o in outs]), np.array([o.nu for o in outs])


@pytest.mark.parametrize("u0", [0.4, -0.25])
def test_surge_free_decay_matches_closed_form(cfd_model, u0):
    """Surge decouples from sway and yaw (Eq. 3.8): u and x follow the closed form to RK4 accuracy."""
    d, m = cfd_model.damping, cfd_model.mass_matrix[0, 0]
    t, eta, nu = run_free(cfd_model, (u0, 0.0, 0.0), 2400)
    v_ref, x_ref = decay(-d.x_u, -d.x_uu, m, u0, t)
    np.testing.assert_allclose(nu[:, 0], v_ref, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(eta[:, 0], x_ref, rtol=1e-9, atol=1e-12)
    assert np.all(eta[:, 1] == 0.0) and np.all(eta[:, 2] == 0.0)
    assert abs(nu[-1, 0]) < 0.5 * abs(u0)  # it did decay: the check is not vacuous


def test_sway_and_yaw_free_decay_match_closed_form(test_model):
    """The test-identified hull has no sway–yaw coupling (A26, Y_r, N_v all 0): each DOF decays alone."""
    d, mm = test_model.damping, test_model.mass_matrix
    assert mm[1, 2] == 0.0 and d.y_r == d.n_v == d.y_rr == d.n_vv == 0.0
    t, eta, nu = run_free(test_model, (0.0, 0.2, 0.0), 2000)
    v_ref, y_ref = decay(-d.y_v, -d.y_vv, mm[1, 1], 0.2, t)
    np.testing.assert_allclose(nu[:, 1], v_ref, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(eta[:, 1], y_ref, rtol=1e-9, atol=1e-12)
    r0 = math.radians(15.0)
    t, eta, nu = run_free(test_model, (0.0, 0.0, r0), 2000)
    r_ref, psi_ref = decay(-d.n_r, -d.n_rr, mm[2, 2], r0, t)
    # the quadratic yaw damping acts on a 2 s time scale: RK4's truncation error is ~1e-9 here
    np.testing.assert_allclose(nu[:, 2], r_ref, rtol=2e-8, atol=1e-13)
    np.testing.assert_allclose(eta[:, 2], psi_ref, rtol=0, atol=1e-8)
    assert np.all(eta[:, :2] == 0.0)


def test_rk4_is_fourth_order(test_model):
    """Halving dt divides the yaw free-decay error at t = 10 s by 2⁴ (within 15 %)."""
    d, mm = test_model.damping, test_model.mass_matrix
    r0 = math.radians(15.0)
    errors = []
    for dt in (0.05, 0.025, 0.0125):
        plant = Plant(test_model, CALM, dt_s=dt, nu0=(0.0, 0.0, r0))
        for _ in range(int(round(10.0 / dt))):
            out = plant.step(np.zeros(4), np.zeros(4))
        _, psi_ref = decay(-d.n_r, -d.n_rr, mm[2, 2], r0, np.array([out.t]))
        errors.append(abs(out.eta[2] - psi_ref[0]))
    for coarse, fine in zip(errors, errors[1:]):
        assert 16.0 / 1.15 < coarse / fine < 16.0 * 1.15


def test_coupled_decay_matches_independent_integrator(cfd_model):
    """CFD hull (A26, Y_r, N_v, N_|v|v coupled): RK4 vs scipy's adaptive DOP853, with M and D built
    here from the dissertation's printed numbers (Tables 3.1, 3.2, 3.4; r per deg/s)."""
    k = 180.0 / math.pi
    M = np.array([[239.1 + 13.0, 0, 0], [0, 239.1 + 157.0, 24.0], [0, 24.0, 132.0 + 72.0]])
    Minv = np.linalg.inv(M)

    def rhs(_t, s):
        x, y, psi, u, v, r = s
        fx = -1.457 * u - 5.067 * abs(u) * u
        fy = -1.333 * v - 145.613 * abs(v) * v + 0.033 * k * r - 0.034 * k * k * abs(r) * r
        fn = -4.502 * v + 67.308 * abs(v) * v - 0.061 * k * r - 0.067 * k * k * abs(r) * r
        c, sn = math.cos(psi), math.sin(psi)
        return [c * u - sn * v, sn * u + c * v, r, *(Minv @ [fx, fy, fn])]

    nu0 = (0.1, 0.15, math.radians(6.0))
    t, eta, nu = run_free(cfd_model, nu0, 1200, eta0=(0.5, -0.2, 0.3))
    ref = solve_ivp(rhs, (0.0, t[-1]), [0.5, -0.2, 0.3, *nu0], method="DOP853", t_eval=t, rtol=1e-12, atol=1e-14)
    np.testing.assert_allclose(eta, ref.y[:3].T, rtol=0, atol=1e-9)
    np.testing.assert_allclose(nu, ref.y[3:].T, rtol=0, atol=1e-10)
    assert abs(eta[-1, 2] - 0.3) > 0.05  # the yaw coupling acted


def test_coriolis_terms_do_no_work():
    """C_RB and C_A are skew-symmetric (Eq. 3.5, Fossen's form): ν·C(ν)ν = 0 for any ν, x_g and A26."""
    rng = np.random.default_rng(3)
    nu = rng.normal(size=(200, 3))
    rb = RigidBody(239.1, 132.0, cog_x_m=-0.056)
    am = AddedMass(13.0, 157.0, 24.0, 72.0)
    for load in (coriolis_rigid_body_load(nu, rb), coriolis_added_mass_load(nu, am)):
        assert np.max(np.abs(np.einsum("ij,ij->i", load, nu))) < 1e-9
        assert np.max(np.abs(load)) > 1.0
    # the Munk moment: pure oblique motion (u, v) in yaw is −(A22 − A11) u v
    np.testing.assert_allclose(coriolis_added_mass_load([0.2, 0.1, 0.0], am), [0.0, 0.0, -(157.0 - 13.0) * 0.02])


def test_damping_signs_and_deg_per_s_reading(cfd_model):
    """−D(ν)ν opposes pure surge, sway and yaw; the yaw-rate terms are the printed ones × 180/π (or squared)."""
    d = cfd_model.damping
    assert d.y_r == pytest.approx(0.033 * 180 / math.pi) and d.n_rr == pytest.approx(-0.067 * (180 / math.pi) ** 2)
    for nu, axis in (([0.3, 0, 0], 0), ([0, 0.3, 0], 1), ([0, 0, 0.2], 2), ([-0.3, 0, 0], 0), ([0, -0.3, 0], 1)):
        f = damping_load(nu, d)
        assert f[axis] * nu[axis] < 0.0


def test_zero_input_stays_exactly_at_rest(cfd_model):
    """No environment, no thrust, at rest: every state stays exactly 0 (no spurious forcing)."""
    plant = Plant(cfd_model, CALM, eta0=(1.0, -2.0, 0.7))
    zero = np.zeros(4)
    for _ in range(2000):
        out = plant.step(zero, zero)
    assert tuple(out.eta) == (1.0, -2.0, 0.7)
    assert tuple(out.nu) == (0.0, 0.0, 0.0) and tuple(out.nu_dot) == (0.0, 0.0, 0.0)
    assert all(np.all(v == 0.0) for v in out.loads.values())

"""The simulator as a whole: invariances, reproducibility, state, outputs, and the stand's magnitudes."""

from __future__ import annotations

import math

import numpy as np
import pytest

from sim_plant.config import environment_from_mapping
from sim_plant.dynamics import plant_derivative
from sim_plant.hull import damping_xyz
from sim_plant.simulator import Plant

RPM = np.array([700.0, 500.0, 300.0, -200.0])
AZ = np.array([math.radians(40.0), math.radians(-30.0), 0.0, 0.0])


def full_env(rotate_deg: float = 0.0, seed: int = 25) -> dict:
    return {
        "current": {"speed_m_s": 0.03, "direction_deg": 20.0 + rotate_deg},
        "waves": {"hs_m": 0.04, "tp_s": 0.92, "gamma": 3.3, "direction_deg": 10.0 + rotate_deg, "seed": seed,
                  "components": 80},
        "wind": {"speed_m_s": 2.0, "direction_deg": 200.0 + rotate_deg},
        "ramp_time_s": 5.0,
    }


def run(model, env: dict, n: int, psi0: float = 1.2, **kw) -> list:
    plant = Plant(model, environment_from_mapping(env, "<test>"), eta0=(0.0, 0.0, psi0), **kw)
    return [plant.step(RPM, AZ) for _ in range(n)]


def test_rotating_the_scenario_rotates_the_trajectory(cfd_model):
    """Heading and every environment direction turned by the same angle, thrust fixed in the body frame:
    the tank trajectory turns by that angle and the body-frame motion is unchanged."""
    delta = math.radians(37.0)
    a = run(cfd_model, full_env(), 600)
    b = run(cfd_model, full_env(math.degrees(delta)), 600, psi0=1.2 + delta)
    c, s = math.cos(delta), math.sin(delta)
    for oa, ob in zip(a[::50], b[::50]):
        x, y = oa.eta[0], oa.eta[1]
        np.testing.assert_allclose(ob.eta[:2], [c * x - s * y, s * x + c * y], atol=1e-9)
        assert ob.eta[2] == pytest.approx(oa.eta[2] + delta, abs=1e-9)
        np.testing.assert_allclose(ob.nu, oa.nu, atol=1e-9)
        for name in oa.loads:
            np.testing.assert_allclose(ob.loads[name], oa.loads[name], atol=1e-8)
    assert np.hypot(*a[-1].eta[:2]) > 0.05  # it moved


def test_same_seed_bit_identical_different_seed_different(cfd_model):
    a = run(cfd_model, full_env(seed=3), 400)
    b = run(cfd_model, full_env(seed=3), 400)
    c = run(cfd_model, full_env(seed=4), 400)
    for oa, ob in zip(a, b):
        for f in ("eta", "nu", "nu_dot", "rpm", "azimuth_rad", "tau_thrusters"):
            assert np.array_equal(getattr(oa, f), getattr(ob, f))
        assert oa.wave_elevation_m == ob.wave_elevation_m
    assert not np.array_equal(a[-1].eta, c[-1].eta)
    assert a[-1].wave_elevation_m != c[-1].wave_elevation_m


def test_state_restore_replays_bit_identically(cfd_model):
    plant = Plant(cfd_model, environment_from_mapping(full_env(), "<test>"), eta0=(0.0, 0.0, 1.2))
    for _ in range(300):
        plant.step(RPM, AZ)
    saved = plant.state
    first = [plant.step(RPM * 0.5, AZ[::-1]) for _ in range(1500)]    # crosses wave blocks
    plant.restore(saved)
    again = [plant.step(RPM * 0.5, AZ[::-1]) for _ in range(1500)]
    for oa, ob in zip(first, again):
        assert np.array_equal(oa.eta, ob.eta) and np.array_equal(oa.nu, ob.nu) and np.array_equal(oa.rpm, ob.rpm)
    fresh = Plant(cfd_model, environment_from_mapping(full_env(), "<test>"), eta0=(0.0, 0.0, 1.2))
    fresh.restore(saved)
    assert np.array_equal(fresh.step(RPM * 0.5, AZ[::-1]).eta, first[0].eta)
    assert saved.step == 300 and saved.t_s == pytest.approx(15.0)


def test_outputs_are_consistent(cfd_model):
    """M ν̇ = τ_thr + Σ loads; the loads are the enabled effects; the ramp and directions are reported."""
    outs = run(cfd_model, full_env(), 200)
    m = cfd_model.mass_matrix
    assert set(outs[0].loads) == {e.name for e in cfd_model.effects}
    for o in outs[::20]:
        total = o.tau_thrusters + np.sum(list(o.loads.values()), axis=0)
        np.testing.assert_allclose(m @ o.nu_dot, total, rtol=1e-9, atol=1e-12)
    assert outs[49].load_ramp == pytest.approx(0.5 * (1 - math.cos(math.pi * 2.5 / 5.0)))
    assert outs[-1].load_ramp == 1.0 and outs[-1].current_speed_m_s == pytest.approx(0.03)
    assert outs[-1].current_direction_rad == pytest.approx(math.radians(20.0))
    assert outs[-1].wind_direction_rad == pytest.approx(math.radians(20.0))  # from 200° goes to 20°
    assert outs[0].t == pytest.approx(0.05) and outs[-1].t == pytest.approx(10.0)


def test_outputs_are_consistent_with_the_coriolis_terms_on(cfd_model):
    """The same with C_RB and C_A switched on (the shipped files keep them off): both appear in the
    loads, M ν̇ = τ_thr + Σ loads still holds, and C_RB's load is the hand-written −C_RB(ν) ν of the
    rigid body, (m (v r + x_g r²), −m u r, −m x_g u r), which does no work (νᵀ load = 0)."""
    import dataclasses

    model = dataclasses.replace(cfd_model, coriolis_rigid_body=True, coriolis_added_mass=True)
    outs = run(model, full_env(), 200)
    assert {"coriolis_rigid_body", "coriolis_added_mass"} <= set(outs[0].loads)
    m, xg = model.rigid_body.mass_kg, model.rigid_body.cog_x_m
    for o in outs[::20]:
        total = o.tau_thrusters + np.sum(list(o.loads.values()), axis=0)
        np.testing.assert_allclose(model.mass_matrix @ o.nu_dot, total, rtol=1e-9, atol=1e-12)
        u, v, r = o.nu
        want = [m * (v * r + xg * r * r), -m * u * r, -m * xg * u * r]
        np.testing.assert_allclose(o.loads["coriolis_rigid_body"], want, rtol=1e-12, atol=1e-15)
        assert abs(float(np.dot(o.nu, o.loads["coriolis_rigid_body"]))) < 1e-15
    assert np.max(np.abs([o.loads["coriolis_added_mass"] for o in outs])) > 0.0


def test_ramp_scales_environmental_loads(cfd_model):
    """During the ramp the wave and wind loads are the ramp factor times the full ones."""
    plant = Plant(cfd_model, environment_from_mapping(full_env(), "<test>"), eta0=(0.0, 0.0, 1.2))
    p = plant.params
    x = (0.0, 0.0, 1.2, 0.0, 0.0, 0.0)
    t = 1.5
    ramp, _ = p.ramp(t)
    assert 0.0 < ramp < 1.0
    j = int(round(t / 0.025))
    np.testing.assert_allclose(p.waves.load(j, 1.2, ramp), ramp * np.array(p.waves.load(j, 1.2, 1.0)), rtol=1e-12)
    np.testing.assert_allclose(p.wind.load(1.2, ramp), ramp * np.array(p.wind.load(1.2, 1.0)), rtol=1e-12)
    assert p.ramp(0.0) == (0.0, 0.0) and p.ramp(6.0) == (1.0, 0.0)
    assert plant_derivative(0.0, x, (0.0, 0.0, 0.0), p) == (0.0,) * 6   # nothing acts at t0


def test_free_drift_in_current_reaches_the_water_speed(test_model):
    """With no thrust a current carries the hull along until ν_r = 0 (current only through ν_r)."""
    env = environment_from_mapping({"current": {"speed_m_s": 0.03, "direction_deg": 90.0}}, "<test>")
    plant = Plant(test_model, env, eta0=(0.0, 0.0, 0.0))
    for _ in range(12000):
        out = plant.step(np.zeros(4), np.zeros(4))
    np.testing.assert_allclose(out.nu, [0.0, 0.03, 0.0], atol=2e-4)
    assert out.eta[1] > 10.0


def test_carriage_speed_is_a_current_in_the_carriage_frame(test_model):
    a = environment_from_mapping({"carriage_speed_m_s": 0.05}, "<test>")
    b = environment_from_mapping({"current": {"speed_m_s": 0.05, "direction_deg": 180.0}}, "<test>")
    pa, pb = Plant(test_model, a, eta0=(0, 0, 0.3)), Plant(test_model, b, eta0=(0, 0, 0.3))
    for _ in range(100):
        oa, ob = pa.step(RPM, AZ), pb.step(RPM, AZ)
    np.testing.assert_allclose(oa.eta, ob.eta, atol=1e-12)
    assert oa.carriage_speed_m_s == 0.05 and ob.carriage_speed_m_s == 0.0


def test_magnitudes_against_the_stand(cfd_model):
    """Order-of-magnitude check against the dissertation's static totals at model scale (msv_1to36.md):
    current 0.03 m/s ≈ 0.2 N; mean wave drift, beam seas, Hs 0.04 m: ≈ 3.4 N (Tp 0.92 s) and ≈ 0.96 N
    (Tp 1.60 s). The static totals include DNV allowances, so agreement within a factor 2 is expected."""
    current = -damping_xyz(0.0, 0.03, 0.0, cfd_model.damping)[1]
    assert 0.1 < current < 0.4
    for tp, static_total in ((0.92, 3.38), (1.60, 0.96)):
        env = environment_from_mapping({"waves": {"hs_m": 0.04, "tp_s": tp, "direction_deg": 0.0}}, "<test>")
        plant = Plant(cfd_model, env, eta0=(0.0, 0.0, math.pi / 2))   # beam seas from starboard
        mean = plant.output().loads["wave_drift_mean"]
        assert 0.5 < mean[1] / static_total < 2.0
        assert abs(mean[0]) < 0.2 * mean[1]


def test_environment_directions_push_the_right_way(cfd_model):
    """Heading 90° (bow to +y): waves and wind from 0° (from +x) come from starboard and push to port
    (+y body); a current going to +x carries the hull to starboard (−y body)."""
    env = environment_from_mapping({"waves": {"hs_m": 0.04, "tp_s": 0.92, "direction_deg": 0.0},
                                    "wind": {"speed_m_s": 5.0, "direction_deg": 0.0},
                                    "current": {"speed_m_s": 0.03, "direction_deg": 0.0}}, "<test>")
    plant = Plant(cfd_model, env, eta0=(0.0, 0.0, math.pi / 2))
    loads = plant.output().loads
    assert loads["wave_drift_mean"][1] > 0.5 and loads["wind"][1] > 0.01
    assert loads["damping"][1] < -0.1     # the water goes to +x = to starboard and drags the hull along

"""Effects as terms (sim_plant.effects): each does to the model what its equation says, the vessel
file's ``effects:`` section switches them on (or refuses in one line), and a model with the right
effect added predicts a run made with it as the truth far better than the one without."""

from __future__ import annotations

import dataclasses
import math
import textwrap

import numpy as np
import pytest

from sim_plant.config import load_plant_model
from sim_plant.dynamics import WaveTerm, plant_loads
from sim_plant.effects import REGISTRY, apply_effects
from sim_plant.effects.base import ACTS_ON
from sim_plant.effects.hull_interaction import loss
from sim_plant.environment import CurrentSpec, EnvironmentSpec, WaveSpec, WindSpec
from sim_plant.measurement import MeasurementModel
from sim_plant.simulator import Plant
from sim_plant.thrusters import ActuatorBank, thruster_forces, thruster_forces_series
from sim_plant.validation.compare import CompareSettings, compare_run, predictable
from sim_plant.validation.synthetic import SamplingSpec, prbs_setpoints, simulate_run
from sim_plant.waves import WaveExcitation, wave_components
from sim_plant.wind import wind_load
from static_tool.errors import InputError
from tests.msv_model import MSV_CFD_PATH, MSV_PROTOTYPE_PATH

NAMES = {"current", "coriolis", "coupled_damping", "added_mass", "damping", "thrust_coefficient", "reverse_thrust",
         "hull_interaction", "thruster_lag", "azimuth_offset", "mocap_latency", "lever_arm", "heading_bias", "wind",
         "ventilation", "thruster_interaction", "wave_drift"}


@pytest.fixture(scope="module")
def model():
    return load_plant_model(MSV_CFD_PATH)


def _with(model, name, thruster=None, **values):
    return apply_effects(model, [REGISTRY[name].setting(thruster, **values)])


def test_the_registry_holds_every_effect_module_with_sound_declarations():
    assert NAMES <= set(REGISTRY)
    for name, e in REGISTRY.items():
        assert e.name == name and e.acts_on in ACTS_ON and e.catalogue and e.doc.strip()
        assert e.main in {p.key for p in e.parameters}
        for p in e.parameters:
            assert p.low <= p.default <= p.high and p.unit, (name, p.key)
        with pytest.raises(ValueError):
            e.setting(None if e.per_thruster else "Thr1")  # thruster where none belongs, or none where one must be
        with pytest.raises(ValueError, match="outside its range"):
            e.setting("Thr1" if e.per_thruster else None, **{e.parameters[0].key: e.parameters[0].high + 1.0})


def test_thrust_coefficient_scales_one_thrusters_thrust_both_ways(model):
    m = _with(model, "thrust_coefficient", "Thr3", kappa=-0.25)
    rpm = np.array([500.0, 600.0, -700.0, 800.0])
    az = np.array([0.3, -1.0, math.pi / 2, math.pi / 2])
    t0, _ = thruster_forces(rpm, az, model.thrusters)
    t1, _ = thruster_forces(rpm, az, m.thrusters)
    np.testing.assert_array_equal(t1[[0, 1, 3]], t0[[0, 1, 3]])
    assert t1[2] == pytest.approx(0.75 * t0[2], rel=1e-15)


def test_reverse_thrust_changes_astern_only_and_only_for_units_that_reverse(model):
    m = _with(model, "reverse_thrust", "Thr4", kappa=0.2)
    for n, factor in ((-600.0, 1.2), (600.0, 1.0)):
        rpm = np.array([0.0, 0.0, 0.0, n])
        az = np.array([0.0, 0.0, math.pi / 2, math.pi / 2])
        assert thruster_forces(rpm, az, m.thrusters)[0][3] == pytest.approx(
            factor * thruster_forces(rpm, az, model.thrusters)[0][3], rel=1e-15)
    # the prototype's azimuths run ahead only (the shipped ones run astern: runs_astern)
    with pytest.raises(ValueError, match="does not reverse"):
        _with(load_plant_model(MSV_PROTOTYPE_PATH), "reverse_thrust", "Thr1", kappa=0.2)


def test_hull_interaction_is_a_bump_of_the_given_depth_centre_and_width(model):
    lam, centre, width = 0.4, 225.0, 20.0
    m = _with(model, "hull_interaction", "Thr1", loss=lam, centre_deg=centre, width_deg=width)
    b = np.radians([centre, centre + width, centre - width, centre + 180.0])
    expected = 1.0 - lam * np.exp((np.cos(np.radians([0.0, width, width, 180.0])) - 1.0) / math.radians(width) ** 2)
    rpm = np.array([800.0, 0.0, 0.0, 0.0])
    got = [thruster_forces(rpm, np.array([bb, 0.0, math.pi / 2, math.pi / 2]), m.thrusters)[0][0]
           / thruster_forces(rpm, np.array([bb, 0.0, math.pi / 2, math.pi / 2]), model.thrusters)[0][0] for bb in b]
    np.testing.assert_allclose(got, expected, atol=2e-4)  # the loss curve is sampled every 0.25 deg
    assert got[0] == pytest.approx(1.0 - lam, abs=1e-9) and got[3] == pytest.approx(1.0, abs=1e-6)
    assert expected[1] == pytest.approx(1.0 - lam * math.exp(-0.5), abs=2e-3)  # the width's meaning
    np.testing.assert_array_equal(m.thrusters.loss_factor[1:], model.thrusters.loss_factor[1:])
    assert loss(np.array([math.radians(centre)]), lam, math.radians(centre), 0.3)[0] == pytest.approx(lam)


def test_an_azimuth_offset_turns_the_thrust_the_drive_reports(model):
    m = _with(model, "azimuth_offset", "Thr2", offset_deg=7.0)
    rpm = np.array([0.0, 900.0, 0.0, 0.0])
    beta = 1.1
    _, tau1 = thruster_forces(rpm, np.array([0.0, beta, math.pi / 2, math.pi / 2]), m.thrusters)
    _, tau0 = thruster_forces(rpm, np.array([0.0, beta + math.radians(7.0), math.pi / 2, math.pi / 2]),
                              model.thrusters)
    np.testing.assert_allclose(tau1, tau0, rtol=1e-14)
    # the simulator's scalar path agrees
    p0 = Plant(m, EnvironmentSpec(), mode="imposed")
    _, tau_bank = p0.bank.forces(rpm.tolist(), [0.0, beta, math.pi / 2, math.pi / 2])
    np.testing.assert_allclose(tau_bank, tau1, rtol=1e-14)


def test_thruster_lag_and_the_hull_retunes_change_exactly_their_coefficients(model):
    m = _with(model, "thruster_lag", "Thr1", rpm_time_factor=3.0, azimuth_time_factor=2.0, rpm_rate_factor=0.5)
    tp0, tp1 = model.thrusters, m.thrusters
    assert tp1.rpm_time_constant_s[0] == 3.0 * tp0.rpm_time_constant_s[0]
    assert tp1.azimuth_time_constant_s[0] == 2.0 * tp0.azimuth_time_constant_s[0]
    assert tp1.rpm_rate_rpm_s[0] == 0.5 * tp0.rpm_rate_rpm_s[0]
    np.testing.assert_array_equal(tp1.rpm_time_constant_s[1:], tp0.rpm_time_constant_s[1:])
    d = _with(model, "damping", y_vv_factor=1.6, x_u_factor=0.5).damping
    assert d.y_vv == 1.6 * model.damping.y_vv and d.x_u == 0.5 * model.damping.x_u and d.n_r == model.damping.n_r
    c = _with(model, "coupled_damping", n_v_kg_m_s=-2.0, y_abs_v_r_kg=5.0).damping
    assert c.n_v == model.damping.n_v - 2.0 and c.y_vr == model.damping.y_vr + 5.0 and c.y_r == model.damping.y_r
    a = _with(model, "added_mass", a66_factor=0.33).added_mass
    assert a.a66_kg_m2 == 0.33 * model.added_mass.a66_kg_m2 and a.a11_kg == model.added_mass.a11_kg
    on = _with(model, "coriolis")
    assert on.coriolis_rigid_body and on.coriolis_added_mass and not model.coriolis_rigid_body


def test_the_models_own_current_acts_as_the_environments_would(model):
    """A model holding the current (0.02, −0.01) m/s moves as the plain model in that current."""
    m = _with(model, "current", x_m_s=0.02, y_m_s=-0.01)
    speed, to = math.hypot(0.02, -0.01), math.atan2(-0.01, 0.02)
    a = Plant(m, EnvironmentSpec(), eta0=(0.0, 0.0, 0.4))
    b = Plant(model, EnvironmentSpec(current=CurrentSpec(speed, to)), eta0=(0.0, 0.0, 0.4))
    for _ in range(200):
        a.advance([300.0, 300.0, 100.0, -100.0], [0.2, -0.2, 0.0, 0.0])
        b.advance([300.0, 300.0, 100.0, -100.0], [0.2, -0.2, 0.0, 0.0])
    np.testing.assert_allclose(a.state.eta, b.state.eta, rtol=0, atol=1e-12)
    assert a.state.eta[0] > 0.01  # it moved


def test_the_models_own_wind_acts_as_the_environments_would(model):
    """A fan wind of q = ½ρV² from 120° moves the model exactly as the plain model in a wind of V
    from 120°; with both, the loads add (the wind table's load at each relative direction)."""
    rho = model.wind.air_density_kg_m3
    speed = 3.0
    m = _with(model, "wind", pressure_pa=0.5 * rho * speed**2, from_deg=120.0)
    env = EnvironmentSpec(wind=WindSpec(speed, math.radians(120.0)))
    a, b = Plant(m, EnvironmentSpec(), eta0=(0.0, 0.0, 0.4)), Plant(model, env, eta0=(0.0, 0.0, 0.4))
    for _ in range(200):
        a.advance([100.0, 100.0, 0.0, 0.0], [0.0, 0.0, 0.0, 0.0])
        b.advance([100.0, 100.0, 0.0, 0.0], [0.0, 0.0, 0.0, 0.0])
    np.testing.assert_allclose(a.state.eta, b.state.eta, rtol=1e-12, atol=1e-15)
    assert math.hypot(*a.state.eta[:2]) > 1e-3  # it moved
    both = Plant(m, EnvironmentSpec(wind=WindSpec(2.0, math.radians(10.0)), ramp_time_s=0.0))
    psi = 0.4
    expected = (wind_load(model.wind, speed, psi - math.radians(120.0))
                + wind_load(model.wind, 2.0, psi - math.radians(10.0)))
    np.testing.assert_allclose(both.params.wind.load(psi, 1.0), expected, rtol=1e-3)
    with pytest.raises(ValueError, match="one fan wind"):
        _with(m, "wind", pressure_pa=1.0)


def _no_drift(model):
    return dataclasses.replace(model, waves=dataclasses.replace(model.waves, mean_drift=False, slow_drift=False))


def test_wave_drift_adds_scale_times_the_tabulated_drift(model):
    """On a model without drift, ``wave_drift`` at scale s gives the mean drift s·Σ a_k² D(ω_k, α)
    (the table's QTF diagonal at the components, worked out here on its own) and s times the
    model-with-drift's slow drift; on a model with drift it adds s to what the table gives."""
    spec = WaveSpec(0.04, 0.92, seed=3, n_components=60)
    env = EnvironmentSpec(waves=spec)
    psi = math.radians(90.0)   # α = 90°: a tabulated direction, no interpolation
    x = (0.0, 0.0, psi, 0.0, 0.0, 0.0)
    c = wave_components(spec)
    _, drift = model.waves.table.at_frequencies(c.omega_rad_s)
    n_d = len(model.waves.table.directions_rad)
    assert n_d % 4 == 0
    k = n_d // 4
    by_hand = np.einsum("k,km->m", c.amplitude_m**2, drift[k])
    for t in (0.0, 7.3):
        full = plant_loads(t, x, Plant(model, env, eta0=(0.0, 0.0, psi)).params)
        for s in (0.6, 1.4):
            m = _with(_no_drift(model), "wave_drift", scale=s)
            got = plant_loads(t, x, Plant(m, env, eta0=(0.0, 0.0, psi)).params)
            np.testing.assert_allclose(got["wave_drift_mean"], s * by_hand, rtol=1e-9)
            np.testing.assert_allclose(got["wave_drift_slow"], s * np.array(full["wave_drift_slow"]), rtol=1e-9, atol=1e-15)
            np.testing.assert_allclose(got["wave_first_order"], full["wave_first_order"], rtol=0, atol=0)
            assert abs(full["wave_drift_slow"][1]) > 0.0
    more = _with(model, "wave_drift", scale=0.5)
    assert more.waves.drift_gain == 1.5 and more.waves.mean_drift and more.waves.slow_drift
    with pytest.raises(ValueError, match="wave_drift: the model has no wave-load table"):
        _with(dataclasses.replace(model, waves=None), "wave_drift", scale=1.0)


def test_compare_predicts_the_mean_drift_only_and_the_fast_path_agrees(model):
    """What compare's plant keeps of a sea state: the mean drift (from H_s, T_p and α alone), the
    same through the mean-only path as through the excitation's blocks with only the mean weighted."""
    env = EnvironmentSpec(waves=WaveSpec(0.04, 0.92, seed=3, n_components=60))
    m = _with(_no_drift(model), "wave_drift", scale=1.3)
    pm, pe = predictable(m, env)
    assert pe.waves is not None and not pm.waves.first_order and not pm.waves.slow_drift and pm.waves.drift_gain == 1.3
    term = Plant(pm, pe).params.waves
    assert term.mean_only
    # the blocks' weighted total with only the mean in it
    exc = WaveExcitation(wave_components(pe.waves), pm.waves.table, reference_m=(0.0, 0.0), probe_m=(0.0, 0.0),
                         t0_s=0.0, half_step_s=0.025, weights=(0.0, 1.3, 0.0))
    slow_path = WaveTerm(exc, pe.waves.from_rad, ("wave_first_order", "wave_drift_mean"))
    assert not slow_path.mean_only
    for j, psi, ramp in ((0, 0.3, 1.0), (511, 1.234, 0.7), (4000, -2.0, 1.0)):
        np.testing.assert_allclose(term.load(j, psi, ramp), slow_path.load(j, psi, ramp), rtol=1e-12, atol=1e-15)
    # no mean drift in the model or no waves in the environment: no wave loads at all
    assert predictable(_no_drift(model), env)[1].waves is None
    assert predictable(model, EnvironmentSpec())[1].waves is None


def test_ventilation_takes_its_share_above_the_onset_only(model):
    """Thr1 ventilating above 0.8 n_max loses 40 %: the same in the vector, series and scalar paths."""
    m = _with(model, "ventilation", "Thr1", loss=0.4, onset_fraction=0.8)
    n_max = float(model.thrusters.rpm_max[0])
    az = np.array([0.3, -1.0, math.pi / 2, math.pi / 2])
    for n1, factor in ((0.79 * n_max, 1.0), (0.81 * n_max, 0.6), (-0.9 * n_max, 0.6)):
        if n1 < model.thrusters.rpm_min[0]:
            continue
        rpm = np.array([n1, 0.9 * n_max, 300.0, -300.0])
        t0, _ = thruster_forces(rpm, az, model.thrusters)
        t1, tau = thruster_forces(rpm, az, m.thrusters)
        assert t1[0] == pytest.approx(factor * t0[0], rel=1e-15)
        np.testing.assert_array_equal(t1[1:], t0[1:])  # Thr2 at 0.9 n_max does not ventilate: not its effect
        np.testing.assert_allclose(thruster_forces_series(rpm[None, :], az[None, :], m.thrusters)[0], tau, rtol=1e-13)
        bank = ActuatorBank(m.thrusters, (False,) * 4, 0.05)
        thrust, tau_s = bank.forces(rpm.tolist(), az.tolist())
        np.testing.assert_allclose(thrust, t1, rtol=1e-13)
        np.testing.assert_allclose(tau_s, tau, rtol=1e-12)


def test_a_slipstream_on_a_thruster_takes_its_share_of_that_thrust(model):
    """Thr1 (port azimuth) pushing to port sends its jet straight at Thr2 (starboard, same x):
    Thr2 keeps (1 − λ g₁) of its thrust, g₁ = T₁/T_max; turned the other way, all of it. The
    vector, series and scalar paths agree."""
    m = _with(model, "thruster_interaction", "Thr2", loss=0.5, width_deg=20.0)
    tp = model.thrusters
    n1 = 0.6 * float(tp.rpm_max[0])
    g1 = (tp.thrust_coefficient_n_per_rpm2[0] * n1**2) / (tp.thrust_coefficient_n_per_rpm2[0] * tp.rpm_max[0] ** 2)
    rpm = np.array([n1, 0.5 * float(tp.rpm_max[1]), 0.0, 0.0])
    for beta1, factor in ((math.pi / 2, 1.0 - 0.5 * g1), (-math.pi / 2, 1.0)):
        az = np.array([beta1, 0.0, math.pi / 2, math.pi / 2])
        t0, _ = thruster_forces(rpm, az, tp)
        t1, tau = thruster_forces(rpm, az, m.thrusters)
        assert t1[1] == pytest.approx(factor * t0[1], rel=1e-6)
        assert t1[0] == t0[0]  # only the unit named loses thrust
        np.testing.assert_allclose(thruster_forces_series(rpm[None, :], az[None, :], m.thrusters)[0], tau, rtol=1e-13)
        thrust, tau_s = ActuatorBank(m.thrusters, (False,) * 4, 0.05).forces(rpm.tolist(), az.tolist())
        np.testing.assert_allclose(thrust, t1, rtol=1e-13)
        np.testing.assert_allclose(tau_s, tau, rtol=1e-12)
    with pytest.raises(ValueError, match="has one already"):
        _with(m, "thruster_interaction", "Thr2")


def test_measurement_model_round_trip_and_a_lever_arm_circle():
    mm = MeasurementModel(lever_arm_m=(0.3, -0.1), heading_bias_rad=0.05)
    eta = np.array([[1.0, 2.0, 0.7], [-0.5, 0.1, -2.9]])
    nu = np.array([[0.1, -0.02, 0.05], [0.0, 0.03, -0.1]])
    # the measured point's velocity: ν + r(−l_y, l_x), in axes turned by δ
    lx, ly = mm.lever_arm_m
    point = np.stack([nu[:, 0] - nu[:, 2] * ly, nu[:, 1] + nu[:, 2] * lx, nu[:, 2]], axis=1)
    c, s = math.cos(0.05), math.sin(0.05)
    turned = np.stack([c * point[:, 0] + s * point[:, 1], -s * point[:, 0] + c * point[:, 1], point[:, 2]], axis=1)
    e2, n2 = mm.state_of(mm.measured(eta), turned)
    np.testing.assert_allclose(e2, eta, atol=1e-14)
    np.testing.assert_allclose(n2, nu, atol=1e-14)
    psi = np.linspace(0.0, 2 * math.pi, 50)
    ring = MeasurementModel(lever_arm_m=(0.3, -0.1)).measured(np.stack([np.zeros(50), np.zeros(50), psi], axis=1))
    np.testing.assert_allclose(np.hypot(ring[:, 0], ring[:, 1]), math.hypot(0.3, 0.1), rtol=1e-14)


def test_a_simulated_run_shows_the_pose_d_seconds_late_with_mocap_latency(model):
    sp = prbs_setpoints(model, 20.0, seed=5, azimuth_deg={"Thr1": 0.0, "Thr2": 0.0})
    quiet = SamplingSpec(position_noise_m=0.0, heading_noise_rad=0.0, jitter_s=0.0, invalid_probability=0.0)
    late = simulate_run(_with(model, "mocap_latency", delay_s=0.3), EnvironmentSpec(), sp, name="l", seed=1,
                        sampling=quiet)
    now = simulate_run(model, EnvironmentSpec(), sp, name="n", seed=1, sampling=quiet)
    np.testing.assert_allclose(late.pose.eta_tank[3:], now.pose.eta_tank[:-3], atol=1e-12)  # 3 frames of 0.1 s


def _vessel_file(tmp_path, effects_yaml: str, base=MSV_CFD_PATH):
    f = tmp_path / "v.yaml"
    f.write_text(f"base: {base}\n" + textwrap.dedent(effects_yaml), encoding="utf-8")
    return f


def test_the_vessel_files_effects_section_switches_effects_on(tmp_path, model):
    f = _vessel_file(tmp_path, """\
        effects:
          - {name: thrust_coefficient, thruster: Thr1, kappa: -0.2}
          - {name: mocap_latency, delay_s: 0.15}
          - {name: hull_interaction, thruster: Thr2, loss: 0.5, centre_deg: 135}
        """)
    m = load_plant_model(f)
    assert m.thrusters.thrust_coefficient_n_per_rpm2[0] == pytest.approx(0.8 * model.thrusters.thrust_coefficient_n_per_rpm2[0])
    assert m.measurement.latency_s == 0.15
    assert [s.name for s in m.effect_settings] == ["thrust_coefficient", "mocap_latency", "hull_interaction"]
    assert dict(m.effect_settings[2].values) == pytest.approx({"loss": 0.5, "centre_rad": math.radians(135.0),
                                                               "width_rad": math.radians(30.0)})


@pytest.mark.parametrize("entry, field, message", [
    ("{name: thrust_coefficent, thruster: Thr1}", "effects[0].name", "must be one of"),
    ("{name: thrust_coefficient, kappa: 0.1}", "effects[0].thruster", "required"),
    ("{name: thrust_coefficient, thruster: Thr9, kappa: 0.1}", "effects[0].thruster", "no thruster 'Thr9'"),
    ("{name: mocap_latency, delay_s: 3.0}", "effects[0].delay_s", "outside the physical range"),
    ("{name: mocap_latency, delay: 0.1}", "effects[0]", "delay"),
    ("{name: reverse_thrust, thruster: Thr1, kappa: 0.1}", "effects[0].thruster", "does not reverse"),
])
def test_a_wrong_effects_entry_is_refused_naming_file_field_and_value(tmp_path, entry, field, message):
    # on the prototype's file: its azimuths do not run astern (the reverse_thrust entry's refusal)
    f = _vessel_file(tmp_path, f"effects:\n  - {entry}\n", base=MSV_PROTOTYPE_PATH)
    with pytest.raises(InputError) as err:
        load_plant_model(f)
    text = str(err.value)
    assert str(f) in text and field in text and message in text and "\n" not in text


@pytest.mark.parametrize("name, thruster, values", [
    ("thrust_coefficient", "Thr1", {"kappa": -0.3}),
    ("mocap_latency", None, {"delay_s": 0.3}),
    ("hull_interaction", "Thr1", {"loss": 0.5, "centre_deg": 315.0, "width_deg": 30.0}),
])
def test_adding_the_missing_effect_makes_the_prediction_error_fall(model, name, thruster, values):
    """A run made by the model with one effect (the truth), with the stand's mocap noise (0.5 mm,
    0.05 deg), against the model without it and with it: the 5-s NRMSE falls in every DOF and the
    20-s NRMSE by at least half in two DOFs. (At 5 s the noise floor — the smoothed initial
    velocity — limits the fall to 35–50 %; measured at 20 s: thrust 0.15–0.24, hull interaction
    0.09–0.15, latency 0.3 s 0.23/0.71/0.42: it shows at thrust changes, least in y.)"""
    truth = _with(model, name, thruster, **values)
    sp = prbs_setpoints(model, 90.0, seed=21, azimuth_deg={"Thr1": 315.0, "Thr2": 45.0})
    run = simulate_run(truth, EnvironmentSpec(), sp, name=name, seed=22)
    settings = CompareSettings(horizons_s=(5.0, 20.0))
    before = compare_run(model, EnvironmentSpec(), run, settings).summary()["k_step"]
    after = compare_run(truth, EnvironmentSpec(), run, settings).summary()["k_step"]
    falls = {h: {d: after[h][d]["nrmse"] / before[h][d]["nrmse"] for d in ("x", "y", "psi")} for h in ("5", "20")}
    assert max(falls["5"].values()) < 0.95, falls
    assert sorted(falls["20"].values())[1] < 0.5, falls


def test_effects_keep_a_model_without_them_bit_identical(model):
    """No effect: the plant steps exactly as before the effects existed (the reference bags depend on it)."""
    assert model.effect_settings == () and model.thrusters.azimuth_offset_rad is None
    assert model.measurement.ideal and model.current_tank_m_s == (0.0, 0.0)
    same = dataclasses.replace(model)
    a, b = Plant(model, EnvironmentSpec()), Plant(same, EnvironmentSpec())
    for _ in range(50):
        a.advance([400.0, 400.0, 0.0, 0.0], [0.0, 0.0, 0.0, 0.0])
        b.advance([400.0, 400.0, 0.0, 0.0], [0.0, 0.0, 0.0, 0.0])
    assert a.state == b.state

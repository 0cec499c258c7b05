"""The excitation schedule (issue 13 item 5): reference steps and PRBS, an azimuth sweep and manual
thrust, read from the scenario and honoured by the controller and allocator runners in the
in-process loop (the node graph runs the same runners: tests/integration/test_graph_runs.py)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from dp_nodes.config.scenario import load_scenario
from dp_nodes.core.excitation import prbs_steps
from dp_nodes.loop.inprocess import run_inprocess
from dp_nodes.loop.runners import AllocatorRunner, BridgeRunner, ControllerRunner
from sim_plant.config import load_plant_model
from static_tool.errors import InputError

TICK = 0.1


def _ticks(rec, t0, t1):
    t = rec["t"]
    return (t >= t0 - 1e-9) & (t < t1 - 1e-9)


@pytest.mark.parametrize("name", ["excite_steps", "excite_sweep", "excite_manual"])
def test_the_shipped_excitation_scenarios_load_with_their_schedules(name):
    s = load_scenario(name)
    e = s.excitation
    assert not e.empty
    assert {"excite_steps": len(e.reference_steps) >= 6, "excite_sweep": len(e.angle_steps) == 3,
            "excite_manual": len(e.manual) == 5}[name]


def test_a_reference_step_applies_from_its_tick_and_the_vessel_follows_it():
    s = load_scenario("excite_steps", duration_s=60.0, overrides=["excitation.reference_prbs=null"])
    ctrl = ControllerRunner(s, TICK)
    seen = []
    for k in range(0, 600):
        t = k * TICK   # the loop's tick times, in floating point
        ctrl.at(t)
        seen.append(float(ctrl.reference[0]))
    seen = np.array(seen)
    k20 = int(round(20.0 / TICK))
    assert np.all(seen[:k20] == 0.0) and np.all(seen[k20:] == pytest.approx(0.10))
    rec = run_inprocess(s).arrays()
    held = (rec["t_truth"] >= 40.0) & (rec["t_truth"] < 60.0)
    assert np.mean(rec["eta_truth"][held, 0]) == pytest.approx(0.10, abs=0.01)   # followed (10 mm/s) and held
    assert np.max(np.abs(rec["eta_truth"][held, 0] - 0.10)) < 0.03
    k = int(np.searchsorted(rec["t_truth"], 19.9))
    assert abs(rec["eta_truth"][k, 0]) < 0.01                        # not before


def test_a_prbs_takes_plus_or_minus_its_amplitude_each_bit_seeded_and_returns():
    base, amp = (0.0, 0.0, math.pi / 2), (0.04, 0.0, math.radians(3.0))
    a = prbs_steps(base, amp, 250.0, 330.0, 10.0, seed=31)
    assert a == prbs_steps(base, amp, 250.0, 330.0, 10.0, seed=31)
    assert a != prbs_steps(base, amp, 250.0, 330.0, 10.0, seed=32)
    assert [s.t_s for s in a] == [250.0 + 10.0 * k for k in range(8)] + [330.0]
    for s in a[:-1]:
        assert abs(s.eta[0]) == pytest.approx(0.04) and s.eta[1] == 0.0
        assert abs(s.eta[2] - base[2]) == pytest.approx(math.radians(3.0))
    assert a[-1].eta == base
    x = [s.eta[0] for s in a[:-1]]
    assert min(x) < 0.0 < max(x)


def test_the_sweep_sets_the_fixed_angles_of_each_window():
    s = load_scenario("excite_sweep", duration_s=220.0)
    rec = run_inprocess(s).arrays()
    windows = [(20.0, 80.0, (315.0, 252.0)), (82.0, 140.0, (315.0, 237.0)), (142.0, 200.0, (315.0, 225.0)),
               (202.0, 220.0, (330.0, 265.0))]
    for t0, t1, (a1, a2) in windows:
        az = rec["azimuth_cmd"][_ticks(rec, t0, t1)][:, :2]
        want = np.radians([a1, a2])
        np.testing.assert_allclose(np.mod(az - want + math.pi, 2 * math.pi) - math.pi, 0.0, atol=1e-9)
    # the azimuths carry the current's load at each pair (else the sweep shows nothing) ...
    for t0, t1, _ in windows:
        assert np.all(rec["thrust_n"][_ticks(rec, t0, t1)][:, :2].max(axis=0) > 0.01)
    # ... and the allocator's thrust vectors point along the angles in force
    alloc = AllocatorRunner(s, TICK)
    for t, want in ((50.0, (315.0, 252.0)), (150.0, (315.0, 225.0))):
        a = alloc.step(np.array([0.0, -0.5, 0.0]), t)   # to starboard: both units pull
        assert np.all(np.hypot(a.tx_n[:2], a.ty_n[:2]) > 0.0)
        np.testing.assert_allclose(np.degrees(np.arctan2(a.ty_n[:2], a.tx_n[:2])) % 360.0, want, atol=1e-9)


def test_manual_thrust_turns_dp_off_and_gives_the_set_thrust_and_its_force():
    s = load_scenario("excite_manual", duration_s=110.0)
    rec = run_inprocess(s).arrays()
    bridge = BridgeRunner(s)
    seg = _ticks(rec, 100.0, 103.0)                     # tunnels 0.3 N + 0.3 N to port
    assert seg.sum() == 30
    assert np.all(rec["tau_control"][seg] == 0.0)       # DP off: the controller holds
    np.testing.assert_allclose(rec["thrust_n"][seg], np.tile([0.0, 0.0, 0.3, 0.3], (30, 1)), atol=1e-12)
    xs = [t.x_m for t in s.allocation.vessel.thrusters]
    np.testing.assert_allclose(rec["tau_allocated"][seg], np.tile([0.0, 0.6, 0.3 * xs[2] + 0.3 * xs[3]], (30, 1)),
                               atol=1e-12)
    rpm, _ = bridge.setpoints(np.zeros(4), np.array([0.0, 0.0, 0.3, 0.3]))
    np.testing.assert_allclose(rec["rpm_cmd"][seg][:, 2:], np.tile(rpm[2:], (30, 1)), rtol=1e-12)
    # before and after: DP on, and the first tick after the segment is the controller's again
    after = int(np.argmax(rec["t"] >= 103.0 - 1e-9))
    assert np.any(rec["tau_control"][after] != 0.0) and np.any(rec["tau_control"][_ticks(rec, 90.0, 100.0)] != 0.0)
    # the push moves the vessel as its force points (body +y is tank −x at heading 90°; the tunnels
    # ahead of the origin turn it CCW), against the same run whose segment sets zero thrust: DP is off
    # for the same 3 s in both, so the difference is the tunnels' force alone (a baseline with DP on
    # measured the controller's own action, whose sign follows where the noise had left the vessel)
    zero = run_inprocess(load_scenario("excite_manual", duration_s=110.0, overrides=[
        "excitation.manual_thrust=[{t_s: 20, duration_s: 2, thrust_n: {Thr1: 0.3, Thr2: 0.3}, azimuth_deg: {Thr1: 0, Thr2: 0}},"
        " {t_s: 60, duration_s: 2, thrust_n: {Thr1: 0.3, Thr2: 0.3}, azimuth_deg: {Thr1: 180, Thr2: 180}},"
        " {t_s: 100, duration_s: 3, thrust_n: {Thr3: 0, Thr4: 0}}]"])).arrays()
    k0, k = (int(np.searchsorted(rec["t_truth"], t)) for t in (100.0, 103.0))
    assert k0 > 0 and np.array_equal(rec["eta_truth"][:k0], zero["eta_truth"][:k0])   # the same run up to the push
    dx, dy, dpsi = rec["eta_truth"][k] - zero["eta_truth"][k]
    assert dx < -0.001 and abs(dy) < abs(dx) / 5 and dpsi > 0.0
    # yaw against sway as M⁻¹ (rigid body + added mass, a26 coupling) gives for this force pair from rest;
    # the damping's N_v v turns it a little less
    m = load_plant_model(s.vessel_path).mass_matrix
    _, v_dot, r_dot = np.linalg.solve(m, [0.0, 0.6, 0.3 * xs[2] + 0.3 * xs[3]])
    assert dpsi / -dx == pytest.approx(r_dot / v_dot, rel=0.1)
    # and DP holds the vessel near the start between the pushes
    assert np.max(np.abs(rec["eta_truth"][:, :2])) < 0.05


@pytest.mark.parametrize("override, field, says", [
    ("allocation.method=qp", "excitation.azimuth_schedule", "needs allocation.method fixed_angle"),
    ("excitation.azimuth_schedule=[{t_s: 80, angles_deg: {Thr1: 315}}]", "excitation.azimuth_schedule[0].angles_deg.Thr2",
     "required for every thruster"),
    ("excitation.azimuth_schedule=[{t_s: 80, angles_deg: {Thr1: 1, Thr2: 2}}, {t_s: 70, angles_deg: {Thr1: 1, Thr2: 2}}]",
     "excitation.azimuth_schedule[1].t_s", "must be after"),
    ("excitation.azimuth_schedule=[{t_s: 900, angles_deg: {Thr1: 1, Thr2: 2}}]", "excitation.azimuth_schedule[0].t_s",
     "past the run's end"),
    ("excitation.spin=1", "excitation.spin", ""),
])
def test_a_wrong_excitation_is_refused_naming_file_field_and_value(override, field, says):
    with pytest.raises(InputError) as err:
        load_scenario("excite_sweep", overrides=[override])
    msg = str(err.value)
    assert field in msg and says in msg and "excite_sweep.yaml" in msg and "\n" not in msg


@pytest.mark.parametrize("segment, field, says", [
    ("{t_s: 20, duration_s: 2, thrust_n: {Thr1: 6.0}}", "thrust_n.Thr1", "within [0, 5.53"),
    ("{t_s: 20, duration_s: 2, thrust_n: {Thr1: -0.2}}", "thrust_n.Thr1", "turns instead of reversing"),
    ("{t_s: 20, duration_s: 2, azimuth_deg: {Thr3: 10}}", "azimuth_deg.Thr3", "along its axis"),
    ("{t_s: 215, duration_s: 10}", "duration_s", "ends past the run's end"),
])
def test_a_wrong_manual_segment_is_refused(segment, field, says):
    with pytest.raises(InputError) as err:
        load_scenario("excite_manual", overrides=[f"excitation.manual_thrust=[{segment}]"])
    assert field in str(err.value) and says in str(err.value)


def test_overlapping_manual_segments_and_a_step_inside_the_prbs_are_refused():
    with pytest.raises(InputError, match=r"manual_thrust\[1\].t_s.*before the previous segment ends"):
        load_scenario("excite_manual", overrides=[
            "excitation.manual_thrust=[{t_s: 20, duration_s: 5}, {t_s: 22, duration_s: 2}]"])
    with pytest.raises(InputError, match="falls inside reference_prbs"):
        load_scenario("excite_steps", overrides=["excitation.reference_steps=[{t_s: 260, x_m: 0.1}]"])


def test_after_manual_thrust_the_qp_rate_limits_start_from_where_the_drives_are():
    s = load_scenario("excite_manual")                  # QP allocation
    alloc = AllocatorRunner(s, TICK)
    a = alloc.step(np.zeros(3), 20.0)                   # ahead on both azimuths, 0.3 N each
    np.testing.assert_allclose(a.tx_n, [0.3, 0.3, 0.0, 0.0], atol=1e-12)
    np.testing.assert_allclose(alloc.state.tx_n, a.tx_n)
    np.testing.assert_allclose(alloc.state.ty_n, a.ty_n)
    np.testing.assert_allclose(alloc.state.angle_rad[:2], 0.0)
    b = alloc.step(np.array([0.0, 0.0, 0.0]), 22.0)     # DP again, no demand: the thrust ramps down from 0.3 N
    assert b.method != a.method and 0.0 < b.tx_n[0] < 0.3


def test_thrust_a_slew_carries_through_a_forbidden_sector_is_charged_the_drives_power():
    """The QP's rate limits let an azimuth keep thrust while it slews through a forbidden sector
    (the thrust ramps down no faster than the drive allows). Its power is then the drive's at that
    angle, P_B (T / T_cap(θ))^1.5 with the sector unmasked, not u = T / 0 = inf. In calm water under
    excite_steps some ticks do that: every power stays finite and within the brake power."""
    import dp_nodes.loop.inprocess as inprocess

    s = load_scenario("excite_steps", overrides=["excitation.reference_prbs=null"], duration_s=250.0)
    seen = []
    real = AllocatorRunner.step

    def spy(self, tau, t_s=None, dropped=None):
        a = real(self, tau, t_s, dropped)
        seen.append((a, self.qp.case(self.failed)))
        return a

    AllocatorRunner.step = spy
    try:
        inprocess.run_inprocess(s, record=False)
    finally:
        AllocatorRunner.step = real
    brake_w = np.array([1000.0 * t.brake_power_kw for t in s.allocation.vessel.thrusters])
    inside = 0
    for a, case in seen:
        assert np.all(np.isfinite(a.power_w)) and np.all(a.power_w <= brake_w * (1.0 + 1e-9))
        for i, r in enumerate(case.regions):
            theta = math.atan2(a.ty_n[i], a.tx_n[i])
            if a.tx_n[i] ** 2 + a.ty_n[i] ** 2 > 0.0 and not r.allowed_at(theta):
                inside += 1
                u = np.column_stack([a.tx_n, a.ty_n]).ravel() * s.allocation.vessel.force_scale
                assert np.isinf(case.qp.power(u, np.ones(len(a.tx_n)))[1][i])   # the static rule: no thrust there
    assert inside > 0   # the path was exercised

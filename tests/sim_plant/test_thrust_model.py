"""The settled thrust model (docs/thrust_model.md): the simulator rates each unit at the static
tool's thrust, within its drive's rpm limit, and the prototype's reading stays available."""

from __future__ import annotations

import math

import pytest

from sim_plant.config import load_plant_model, plant_model_from_vessel
from sim_plant.thrusters import thrust_from_rpm
from static_tool.errors import InputError
from static_tool.thrust import fixed_angle_astern_thrust_n, rated_thrust_n
from static_tool.vessel import vessel_from_mapping
from tests.sim_plant.test_sim_inputs import _raw

FORCE_SCALE = 36.0**3 * 1026.0 / 1000.0  # sea water (1026 kg/m³, static_tool) full scale, fresh in the tank
DRIVE_RPM = 1500.0  # 3000 rpm motors, 2:1


def _hand_nominal_model_n(eta1: float, d_model_m: float, p_full_kw: float) -> float:
    """DNV-ST-0111 §3.9.2, T = η1·(D·P_B·η_M)^(2/3) with η_M 0.93, on the full-scale unit of the
    dissertation's Table A.5, divided by the force scale [N]."""
    return eta1 * (d_model_m * 36.0 * p_full_kw * 0.93) ** (2.0 / 3.0) / FORCE_SCALE


def test_the_simulator_and_the_static_tool_agree_on_each_units_maximum_thrust(cfd_model):
    tp, v = cfd_model.thrusters, cfd_model.vessel
    t_max = thrust_from_rpm(tp.rpm_max, tp)
    for i, name in enumerate(tp.names):
        rated = rated_thrust_n(v, i)
        if tp.rpm_max[i] < DRIVE_RPM:
            assert t_max[i] == pytest.approx(rated, rel=1e-12), name
        else:  # the drive binds first: a·1500², short of the rating
            assert tp.rpm_max[i] == DRIVE_RPM and t_max[i] < rated, name
    # against the dissertation's full-scale units by hand (the file's powers are rounded to 5 digits)
    assert t_max[0] == pytest.approx(_hand_nominal_model_n(800.0, 0.080, 2250.0), rel=1e-4)
    assert t_max[2] == pytest.approx(_hand_nominal_model_n(900.0, 0.07639, 1620.0), rel=1e-4)
    assert [round(x) for x in tp.rpm_max] == [1266, 1266, 1483, 1500]
    assert t_max[3] == pytest.approx(2.121e-6 * DRIVE_RPM**2, rel=1e-12)
    # tunnels reverse with the same rating astern
    assert tp.rpm_min[2:].tolist() == [-tp.rpm_max[2], -tp.rpm_max[3]]


def test_the_azimuths_run_astern_at_table_3_3s_reverse_rating(cfd_model):
    """The stand's servo drives run the azimuths astern (runs_astern): rated at η2 = 0.9 (Table 3-3,
    open FPP) of ahead, a_rev = a, so n_astern = n_ahead·√0.9; DNV still credits them ahead only."""
    tp, v = cfd_model.thrusters, cfd_model.vessel
    for i in (0, 1):
        assert tp.rpm_min[i] == pytest.approx(-tp.rpm_max[i] * math.sqrt(0.9), rel=1e-12)
        astern = -float(thrust_from_rpm([tp.rpm_min[i] if j == i else 0.0 for j in range(4)], tp)[i])
        assert astern == pytest.approx(0.9 * rated_thrust_n(v, i), rel=1e-12)
        assert astern == pytest.approx(fixed_angle_astern_thrust_n(v, i), rel=1e-12)
        assert rated_thrust_n(v, i, reverse=True) == 0.0
    with pytest.raises(ValueError, match="does not steer"):
        fixed_angle_astern_thrust_n(v, 2)


def test_runs_astern_is_checked_against_the_vessel_file(cfd_path):
    raw = _raw(cfd_path)
    for entry in raw["actuators"]["thrusters"][:2]:
        entry.pop("runs_astern")
    m = plant_model_from_vessel(vessel_from_mapping(raw, "v.yaml", cfd_path.parent), cfd_path.parent).thrusters
    assert m.rpm_min[:2].tolist() == [0.0, 0.0]  # the vessel file's reverse: false
    with pytest.raises(InputError) as e:  # a tunnel always works both ways
        _model(cfd_path, actuator_edit={"runs_astern": False})
    assert e.value.field == "actuators.thrusters[2].runs_astern"


def test_the_azimuths_coefficient_is_the_prototypes_per_motor_rpm(cfd_model, cfd_path):
    proto = load_plant_model(cfd_path.with_name("msv_1to36_prototype.yaml")).thrusters
    settled = cfd_model.thrusters
    # motor rpm = 2 x propeller rpm: a per propeller rpm² is 4 x a per motor rpm²
    assert settled.thrust_coefficient_n_per_rpm2[0] == pytest.approx(4.0 * proto.thrust_coefficient_n_per_rpm2[0])
    assert settled.thrust_coefficient_n_per_rpm2[2:].tolist() == proto.thrust_coefficient_n_per_rpm2[2:].tolist()
    # the prototype's reading as it was: 1200 rpm, 1.24 N per azimuth
    assert proto.rpm_max.tolist() == [1200.0] * 4
    assert thrust_from_rpm(proto.rpm_max, proto)[0] == pytest.approx(8.632e-7 * 1200.0**2)


def _model(cfd_path, thruster_edit=None, actuator_edit=None):
    raw = _raw(cfd_path)
    if thruster_edit:
        raw["thrusters"][2].update(thruster_edit)
    if actuator_edit:
        raw["actuators"]["thrusters"][2].update(actuator_edit)
    return plant_model_from_vessel(vessel_from_mapping(raw, "v.yaml", cfd_path.parent), cfd_path.parent)


def test_a_measured_bollard_pull_rates_the_unit_and_astern_has_its_own_limit(cfd_path):
    # Level 2 bollard pulls of Thr3, 3.0 N ahead and 2.0 N astern, with an astern coefficient of its own
    m = _model(cfd_path, {"thrust_n": 3.0, "thrust_reverse_n": 2.0},
               {"reverse_thrust_coefficient_n_per_rpm2": 1.5e-6}).thrusters
    assert m.rpm_max[2] == pytest.approx(math.sqrt(3.0 / 2.204e-6), rel=1e-12)
    assert m.rpm_min[2] == pytest.approx(-math.sqrt(2.0 / 1.5e-6), rel=1e-12)
    assert thrust_from_rpm([0.0, 0.0, m.rpm_min[2], 0.0], m)[2] == pytest.approx(-2.0, rel=1e-12)
    # a pull the drive cannot reach: the drive's limit
    m = _model(cfd_path, {"thrust_n": 9.0}).thrusters
    assert m.rpm_max[2] == DRIVE_RPM


def test_without_power_limited_the_drive_limit_is_the_rpm_limit(cfd_path):
    m = _model(cfd_path, actuator_edit={"power_limited": False}).thrusters
    assert m.rpm_max[2] == DRIVE_RPM and m.rpm_max[0] == pytest.approx(1266.05, abs=0.01)
    with pytest.raises(InputError) as e:
        _model(cfd_path, actuator_edit={"power_limited": "yes"})
    assert e.value.field == "actuators.thrusters[2].power_limited"


def test_a_steerable_unit_that_does_not_run_astern_needs_no_astern_rating(cfd_path):
    """A cycloidal unit (no reverse η2 in Table 3-3) rated power-limited: it runs ahead only, so
    its file is read without an astern rating, and its rpm range starts at 0."""
    raw = _raw(cfd_path)
    raw["thrusters"][0].update(type="cycloidal", propeller="cycloidal")
    raw["thrusters"][0].pop("reverse", None)
    raw["actuators"]["thrusters"][0].pop("runs_astern")
    m = plant_model_from_vessel(vessel_from_mapping(raw, "v.yaml", cfd_path.parent), cfd_path.parent).thrusters
    assert m.rpm_min[0] == 0.0 and m.rpm_max[0] > 0.0

"""Input validation: the environment section and the vessel file's simulator sections."""

from __future__ import annotations

import copy
import math
from pathlib import Path

import pytest
import yaml

from sim_plant.config import environment_from_mapping, load_plant_model, plant_model_from_vessel
from sim_plant.model import EFFECTS
from static_tool.errors import InputError
from static_tool.vessel import load_vessel, vessel_from_mapping


def test_environment_defaults_and_conventions():
    env = environment_from_mapping(None, "s.yaml")
    assert env.waves is None and env.current.speed_m_s == 0.0 and env.ramp_time_s == 0.0
    env = environment_from_mapping({"current": {"speed_m_s": 0.03, "direction_deg": 90},
                                    "waves": {"hs_m": 0.04, "tp_s": 0.92, "direction_deg": 180, "seed": 25},
                                    "wind": {"speed_m_s": 3, "direction_deg": 45}, "probe": {"x_m": 2.0}}, "s.yaml")
    assert env.current.velocity_tank_m_s == pytest.approx((0.0, 0.03))
    assert env.waves.going_to_rad == pytest.approx(2 * math.pi) and env.waves.seed == 25
    assert env.waves.omega_range_rad_s == pytest.approx((math.pi / 0.92, 6 * math.pi / 0.92))
    assert env.wind.from_rad == pytest.approx(math.pi / 4) and env.probe_m == (2.0, 0.0)
    assert environment_from_mapping({"waves": {"hs_m": 0.0, "tp_s": 1.0}}, "s").waves is None


@pytest.mark.parametrize("raw, field, value", [
    ({"waves": {"hs_m": "big", "tp_s": 1.0}}, "environment.waves.hs_m", "big"),
    ({"waves": {"hs_m": 0.04}}, "environment.waves.tp_s", "<missing>"),
    ({"waves": {"hs_m": 0.04, "tp_s": 1.0, "gamma": 0.5}}, "environment.waves.gamma", 0.5),
    ({"waves": {"hs_m": 0.04, "tp_s": 1.0, "seed": 1.5}}, "environment.waves.seed", 1.5),
    ({"waves": {"hs_m": 0.04, "tp_s": 1.0, "components": 0}}, "environment.waves.components", 0),
    ({"waves": {"hs_m": 0.04, "tp_s": 1.0, "spectrum": "pm"}}, "environment.waves.spectrum", "pm"),
    ({"waves": {"hs_m": 0.04, "tp_s": 1.0, "drift": "slow"}}, "environment.waves.drift", "slow"),
    ({"waves": {"hs_m": 0.04, "tp_s": 1.0, "omega_min_rad_s": 9.0, "omega_max_rad_s": 5.0}},
     "environment.waves.omega_max_rad_s", 5.0),
    ({"waves": {"hs": 0.04, "tp_s": 1.0}}, "environment.waves.hs", 0.04),
    ({"current": {"speed_m_s": -0.1}}, "environment.current.speed_m_s", -0.1),
    ({"current": [0.03, 0]}, "environment.current", [0.03, 0]),
    ({"wind": {"speed_m_s": 1, "from_deg": 3}}, "environment.wind.from_deg", 3),
    ({"ramp_time_s": -1}, "environment.ramp_time_s", -1.0),
    ({"probe": {"x_m": "a"}}, "environment.probe.x_m", "a"),
    ({"tide": 1}, "environment.tide", 1),
])
def test_environment_errors_name_file_field_value(raw, field, value):
    with pytest.raises(InputError) as e:
        environment_from_mapping(raw, "scenario.yaml")
    assert (e.value.source, e.value.field, e.value.value) == ("scenario.yaml", field, value)


def _raw(cfd_path: Path) -> dict:
    """msv_1to36_cfd.yaml as one mapping: its base merged section-wise, file paths made absolute."""
    raw = yaml.safe_load(cfd_path.read_text())
    base = yaml.safe_load((cfd_path.parent / raw.pop("base")).read_text())
    base["level2"] = {k: str(cfd_path.parent / v) for k, v in base["level2"].items()}
    merged = copy.deepcopy({**base, **raw})
    waves = merged["hydrodynamics"]["waves"]
    waves["aqwa_listing"] = str(cfd_path.parent / waves["aqwa_listing"])
    return merged


def test_shipped_files_and_the_base_chain(cfd_path, test_path, cfd_model, test_model):
    base = load_vessel(cfd_path.parent / "msv_1to36.yaml")
    for m in (cfd_model, test_model):
        assert m.vessel.thrusters == base.thrusters and m.vessel.hull == base.hull
        assert m.thrusters.names == ("Thr1", "Thr2", "Thr3", "Thr4")
        assert [e.name for e in m.effects] == [n for n in EFFECTS if m.enabled(n)]
    assert test_model.waves.table is not cfd_model.waves.table
    assert (test_model.added_mass.a66_kg_m2, cfd_model.added_mass.a66_kg_m2) == (24.0, 72.0)
    # power-limited units (docs/thrust_model.md): the rpm of the nominal thrust, Thr4 at its drive's 1500
    n_max = cfd_model.thrusters.rpm_max
    assert test_model.thrusters.rpm_max.tolist() == n_max.tolist()
    assert n_max.tolist() == pytest.approx([1266.052, 1266.052, 1483.431, 1500.0], abs=1e-3)
    assert cfd_model.thrusters.azimuthing.tolist() == [True, True, False, False]
    # the azimuths run astern at Table 3-3's 0.9 of ahead thrust (a_rev = a): √0.9 of the ahead rpm
    assert cfd_model.thrusters.rpm_min.tolist() == pytest.approx(
        [-n_max[0] * 0.9**0.5, -n_max[1] * 0.9**0.5, -n_max[2], -1500.0], rel=1e-12)


@pytest.mark.parametrize("edit, field, value", [
    (lambda r: r["dynamics"].pop("mass_kg"), "dynamics.mass_kg", "<missing>"),
    (lambda r: r["dynamics"].update(mass_kg=-1.0), "dynamics.mass_kg", -1.0),
    (lambda r: r["dynamics"].update(masss_kg=1.0), "dynamics.masss_kg", 1.0),
    (lambda r: r["dynamics"]["damping"].update(x_u_kg_s=1.457), "dynamics.damping.x_u_kg_s", 1.457),
    (lambda r: r["dynamics"]["damping"].update(yaw_rate_unit="rpm"), "dynamics.damping.yaw_rate_unit", "rpm"),
    (lambda r: r["dynamics"]["added_mass"].update(a26_kg_m=400.0), "dynamics.added_mass.a26_kg_m", 400.0),
    (lambda r: r["dynamics"].update(coriolis_added_mass="yes"), "dynamics.coriolis_added_mass", "yes"),
    (lambda r: r["actuators"]["thrusters"].pop(), "actuators.thrusters", "Thr4"),
    (lambda r: r["actuators"]["thrusters"][0].update(name="Thr9"), "actuators.thrusters[0].name", "Thr9"),
    (lambda r: r["actuators"]["thrusters"][2].update(azimuth_rate_deg_s=30.0),
     "actuators.thrusters[2].azimuth_rate_deg_s", 30.0),
    (lambda r: r["actuators"]["thrusters"][0].update(runs_astern=False, reverse_thrust_coefficient_n_per_rpm2=1e-7),
     "actuators.thrusters[0].reverse_thrust_coefficient_n_per_rpm2", 1e-7),
    (lambda r: r["actuators"]["thrusters"][0].update(runs_astern="yes"), "actuators.thrusters[0].runs_astern", "yes"),
    (lambda r: r["actuators"]["defaults"].update(max_rpm=0), "actuators.thrusters[0].max_rpm", 0.0),
    (lambda r: r["hydrodynamics"]["waves"].update(model="wamit"), "hydrodynamics.waves.model", "wamit"),
    (lambda r: r["hydrodynamics"]["waves"].update(aqwa_listing="nope.lis"), "hydrodynamics.waves.aqwa_listing",
     "nope.lis"),
    (lambda r: r["hydrodynamics"]["waves"].pop("aqwa_body_origin_m"), "hydrodynamics.waves.aqwa_body_origin_m",
     "<missing>"),
    (lambda r: r.pop("actuators"), "actuators", "<missing>"),
])
def test_simulator_section_errors_name_field_and_value(cfd_path, edit, field, value):
    raw = _raw(cfd_path)
    edit(raw)
    vessel = vessel_from_mapping(raw, "v.yaml", cfd_path.parent)
    with pytest.raises(InputError) as e:
        plant_model_from_vessel(vessel, cfd_path.parent)
    assert (e.value.source, e.value.field, e.value.value) == ("v.yaml", field, value)


def test_vessel_without_hydrodynamics_gets_the_parametric_waves(cfd_path):
    raw = _raw(cfd_path)
    raw.pop("hydrodynamics")
    model = plant_model_from_vessel(vessel_from_mapping(raw, "v.yaml", cfd_path.parent), cfd_path.parent)
    assert model.waves is not None and model.waves.table.source.startswith("parametric")
    assert model.wind is not None and model.wind.table is not None      # the vessel's level2 wind table


def test_missing_dynamics_is_reported(tmp_path):
    with pytest.raises(InputError, match="dynamics") as e:
        load_plant_model(Path(__file__).resolve().parents[2] / "static_tool" / "vessels" / "msv_1to36.yaml")
    assert e.value.field == "dynamics"

"""The vessel file: shipped vessels, Froude scaling of the 1:36 model, and input validation."""

import math

import pytest
import yaml

from static_tool.errors import InputError
from static_tool.vessel import builtin_vessel_path, load_vessel

#: Dissertation Table A.4 (Rescue Vessel): name → (x, y, z, D [m], P_brake [kW]).
RV_TABLE_A4 = {
    "Thr1": (-41.076, 4.690, 1.540, 3.100, 1325.0),
    "Thr2": (-41.076, -4.690, 1.540, 3.100, 1325.0),
    "Thr3": (34.120, 0.000, -1.100, 1.650, 880.0),
    "Thr4": (37.120, 0.000, 2.000, 1.740, 900.0),
    "Thr5": (40.720, 0.000, 2.000, 1.740, 900.0),
}


@pytest.mark.parametrize("name", ["rescue_vessel", "rescue_vessel_power", "msv", "msv_1to36"])
def test_builtin_vessels_load(name):
    """Every shipped vessel file reads and validates, with at least one thruster and a hull."""
    path = builtin_vessel_path(name)
    v = load_vessel(path)
    assert v.source.split(" (base ")[0] == str(path)  # a file with base: names its base too
    assert len(v.thrusters) >= 1
    assert v.hull.lpp_m > 0.0


def test_rescue_vessel_matches_table_a4():
    """The RV file holds the five Table A.4 thrusters: positions, diameters, brake powers, types."""
    v = load_vessel(builtin_vessel_path("rescue_vessel"))
    assert [t.name for t in v.thrusters] == list(RV_TABLE_A4)
    for t in v.thrusters:
        assert (t.x_m, t.y_m, t.z_m, t.diameter_m, t.brake_power_kw) == RV_TABLE_A4[t.name]
    kinds = [(t.type, t.propeller) for t in v.thrusters]
    assert kinds == [("azimuth", "open"), ("azimuth", "open"), ("azimuth", "ducted"),
                     ("tunnel", "tunnel"), ("tunnel", "tunnel")]
    assert all(t.tunnel_inlet == "broken" for t in v.thrusters if t.type == "tunnel")
    assert not any(t.reverse for t in v.thrusters if t.type == "azimuth")  # "only forward mode"
    assert v.scale == 1.0 and v.full_scale() is v


def test_model_full_scale_reproduces_msv():
    """The 1:36 model, Froude-scaled (L·36, A·36², P·36^3.5·ρ_sea/ρ_fresh), is the full-scale MSV."""
    model = load_vessel(builtin_vessel_path("msv_1to36"))
    assert model.scale == 36.0
    full = model.full_scale()
    ship = load_vessel(builtin_vessel_path("msv"))

    def close(a, b):
        return math.isclose(a, b, rel_tol=1e-3, abs_tol=1e-9)

    assert full.scale == 1.0 and full.water_density_kg_m3 == ship.water_density_kg_m3
    assert [t.name for t in full.thrusters] == [t.name for t in ship.thrusters]
    for f, s in zip(full.thrusters, ship.thrusters):
        for attr in ("x_m", "y_m", "z_m", "diameter_m", "brake_power_kw"):
            assert close(getattr(f, attr), getattr(s, attr)), (f.name, attr, getattr(f, attr), getattr(s, attr))
        assert (f.type, f.propeller, f.tunnel_inlet) == (s.type, s.propeller, s.tunnel_inlet)
    for attr in vars(ship.hull):
        assert close(getattr(full.hull, attr), getattr(ship.hull, attr)), attr
    assert len(full.skegs) == len(ship.skegs) == 1
    assert close(full.skegs[0].x_m, ship.skegs[0].x_m) and close(full.skegs[0].y_m, ship.skegs[0].y_m)


def test_model_power_scale_hand_computed():
    """2250 kW full scale is 2250 / (36^3.5 · 1026/1000) kW in fresh model-tank water."""
    model = load_vessel(builtin_vessel_path("msv_1to36"))
    assert model.power_scale == pytest.approx(36**3.5 * 1026.0 / 1000.0, rel=1e-12)
    assert model.force_scale == pytest.approx(36**3 * 1026.0 / 1000.0, rel=1e-12)
    assert model.thrusters[0].brake_power_kw * 36**3.5 * 1.026 == pytest.approx(2250.0, rel=1e-4)


# ---------------------------------------------------------------------------------------------
# Bad input


def _rv_mapping():
    return yaml.safe_load(builtin_vessel_path("rescue_vessel").read_text(encoding="utf-8"))


def _write(tmp_path, mapping):
    path = tmp_path / "vessel.yaml"
    path.write_text(yaml.safe_dump(mapping, sort_keys=False), encoding="utf-8")
    return path


def _error_of(path):
    with pytest.raises(InputError) as info:
        load_vessel(path)
    return info.value, str(info.value)


def test_missing_hull_field(tmp_path):
    """A missing required hull field names the file and hull.lpp_m, value <missing>."""
    raw = _rv_mapping()
    del raw["hull"]["lpp_m"]
    path = _write(tmp_path, raw)
    err, msg = _error_of(path)
    assert str(path) in msg and "hull.lpp_m" in msg and "<missing>" in msg
    assert err.field == "hull.lpp_m"


def test_a_tunnel_without_its_inlet_shape_is_an_error(tmp_path):
    """A tunnel's inlet sets its η2 (Table 3-2: 1.00 / 1.07 / 0.93): left out, it is refused in one
    line naming the file and the field (it used to become "other" in silence)."""
    raw = _rv_mapping()
    k = next(i for i, t in enumerate(raw["thrusters"]) if t["type"] == "tunnel")
    del raw["thrusters"][k]["tunnel_inlet"]
    path = _write(tmp_path, raw)
    err, msg = _error_of(path)
    assert str(path) in msg and f"thrusters[{k}].tunnel_inlet" in msg and "<missing>" in msg and "\n" not in msg
    assert err.field == f"thrusters[{k}].tunnel_inlet" and "broken | rounded | other" in msg


def test_misspelt_key_is_an_error(tmp_path):
    """A misspelt thruster key is not ignored: the error names the file, the key and its value."""
    raw = _rv_mapping()
    raw["thrusters"][1]["brake_powr_kw"] = raw["thrusters"][1].pop("brake_power_kw")
    path = _write(tmp_path, raw)
    err, msg = _error_of(path)
    assert str(path) in msg and "thrusters[1].brake_powr_kw" in msg and "1325" in msg
    assert err.field == "thrusters[1].brake_powr_kw"


def test_negative_diameter(tmp_path):
    """A negative propeller diameter is rejected, naming the field and the value."""
    raw = _rv_mapping()
    raw["thrusters"][2]["diameter_m"] = -1.65
    path = _write(tmp_path, raw)
    err, msg = _error_of(path)
    assert str(path) in msg and "thrusters[2].diameter_m" in msg and "-1.65" in msg
    assert err.value == -1.65


def test_malformed_yaml(tmp_path):
    """Broken YAML is an InputError naming the file, the line of the fault and the parser's complaint."""
    lines = builtin_vessel_path("rescue_vessel").read_text(encoding="utf-8").splitlines()
    k = next(i for i, ln in enumerate(lines) if ln.strip().startswith("breadth_m:"))
    lines[k] = lines[k] + ": oops"  # a second ':' on one line: "mapping values are not allowed here"
    path = tmp_path / "vessel.yaml"
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    err, msg = _error_of(path)
    assert str(path) in msg
    assert f"line {k + 1}," in msg
    assert "mapping values are not allowed" in msg
    assert "malformed YAML" in msg


def test_failure_group_with_unknown_thruster(tmp_path):
    """A failure group naming a thruster that does not exist is rejected, naming the entry."""
    raw = _rv_mapping()
    raw["failure_groups"][1]["thrusters"] = ["Thr2", "Thr9"]
    path = _write(tmp_path, raw)
    err, msg = _error_of(path)
    assert str(path) in msg and "failure_groups[1].thrusters[1]" in msg and "Thr9" in msg


def test_default_motor_from_file_is_type_specific():
    """Without a motor key the file reader picks the Table 3-4 motor kind of the thruster's own type."""
    v = load_vessel(builtin_vessel_path("rescue_vessel"))
    assert [t.motor for t in v.thrusters] == ["azimuth", "azimuth", "azimuth", "tunnel", "tunnel"]


def test_base_file_sections_are_replaced_not_merged(tmp_path):
    """A file with ``base:`` inherits every section it does not give, and replaces those it does."""
    base = tmp_path / "base"
    base.mkdir()
    _write(base, _rv_mapping())
    child = tmp_path / "child.yaml"
    child.write_text("base: base/vessel.yaml\nname: RV copy\nfailure_groups: []\ndynamics: {mass_kg: 1.0}\n",
                     encoding="utf-8")
    parent = load_vessel(base / "vessel.yaml")
    v = load_vessel(child)
    assert v.name == "RV copy"
    assert v.thrusters == parent.thrusters and v.hull == parent.hull
    assert v.failure_groups == () and parent.failure_groups != ()
    assert v.extra_sections == {"dynamics": {"mass_kg": 1.0}}


def test_base_inherits_level2_tables_relative_to_the_base(tmp_path):
    """Level 2 table paths inherited from the base resolve against the base file's folder."""
    child = tmp_path / "child.yaml"
    child.write_text(f"base: {builtin_vessel_path('msv_1to36')}\nname: MSV copy\n", encoding="utf-8")
    v = load_vessel(child)
    assert v.level2 == load_vessel(builtin_vessel_path("msv_1to36")).level2
    assert v.level2.wind is not None


def test_base_cycle_and_missing_base_are_errors(tmp_path):
    a, b = tmp_path / "a.yaml", tmp_path / "b.yaml"
    a.write_text("base: b.yaml\n", encoding="utf-8")
    b.write_text("base: a.yaml\n", encoding="utf-8")
    err, msg = _error_of(a)
    assert err.field == "base" and "refers back" in msg
    c = tmp_path / "c.yaml"
    c.write_text("base: nowhere.yaml\n", encoding="utf-8")
    err, msg = _error_of(c)
    assert err.field == "base" and "nowhere.yaml" in msg


def test_interactions_switches_read_and_refused(tmp_path):
    """``interactions:`` switches the DNV losses off for a what-if study; every key is on unless
    the file says false; a misspelt key or a value that is not true/false is refused in one line
    naming the file, the field and the value."""
    assert load_vessel(builtin_vessel_path("rescue_vessel")).interactions.off == ()
    raw = _rv_mapping()
    raw["interactions"] = {"flushing": False, "skeg_loss": False}
    v = load_vessel(_write(tmp_path, raw))
    assert v.interactions.off == ("flushing", "skeg_loss") and v.full_scale().interactions == v.interactions
    for bad, field, value in (({"flushng": False}, "interactions.flushng", "False"),
                              ({"ventilation": "no"}, "interactions.ventilation", "no")):
        raw["interactions"] = bad
        err, msg = _error_of(_write(tmp_path, raw))
        assert str(tmp_path) in msg and field in msg and value in msg and "\n" not in msg

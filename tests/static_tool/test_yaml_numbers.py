"""Numbers in scientific notation read as numbers in every YAML the project reads (YAML 1.2 style:
the exponent's sign and the fraction are optional), and nothing else reads differently."""

import math

import pytest
import yaml

from static_tool.fields import read_yaml
from static_tool.vessel import builtin_vessel_path, load_vessel, vessel_from_mapping


def _rv_text_with(thr1_power: str, frontal_area: str) -> str:
    text = builtin_vessel_path("rescue_vessel").read_text(encoding="utf-8")
    assert text.count("    brake_power_kw: 1325\n") == 2 and text.count("  frontal_wind_area_m2: 391.7\n") == 1
    text = text.replace("    brake_power_kw: 1325\n", f"    brake_power_kw: {thr1_power}\n", 1)
    return text.replace("  frontal_wind_area_m2: 391.7\n", f"  frontal_wind_area_m2: {frontal_area}\n")


@pytest.mark.parametrize("written, value", [("1.0e6", 1.0e6), ("1e6", 1.0e6), ("1e+6", 1.0e6), ("1.5E3", 1500.0),
                                            ("2.5e-3", 2.5e-3), ("1_325", 1325)])
def test_scientific_notation_reads_as_a_number_in_a_vessel_file(tmp_path, written, value):
    """``1.0e6`` / ``1e6`` (no sign in the exponent) are numbers, as YAML 1.2 reads them; PyYAML's
    YAML 1.1 resolver made them strings, which the vessel reader refused ("expected a number")."""
    path = tmp_path / "vessel.yaml"
    path.write_text(_rv_text_with(written, "3.917e2"), encoding="utf-8")
    v = load_vessel(path)
    assert v.thrusters[0].brake_power_kw == value and v.thrusters[1].brake_power_kw == 1325.0
    assert v.hull.frontal_wind_area_m2 == pytest.approx(391.7, rel=1e-15)
    raw, source = read_yaml(path)  # the same through the reader and vessel_from_mapping
    assert vessel_from_mapping(raw, source, tmp_path).thrusters[0].brake_power_kw == value


def test_a_negative_exponent_and_a_string_like_e6_read_as_before(tmp_path):
    path = tmp_path / "v.yaml"
    path.write_text("a: -2.5E-3\nb: e6\nc: 1e\nd: '1e6'\n", encoding="utf-8")
    raw, _ = read_yaml(path)
    assert raw == {"a": -2.5e-3, "b": "e6", "c": "1e", "d": "1e6"}


def test_ints_bools_specials_and_strings_read_as_pyyaml_reads_them():
    from static_tool.fields import parse_yaml

    text = ("a: 1_000\nb: 0x1F\nc: 017\nd: true\ne: yes\nf: .inf\ng: -.inf\nh: .nan\ni: e6\nj: 1e\nk: 1.2.3\n"
            "l: -2.5E-3\nm: 12\nn: '1e6'\no: 1.5\np: ~\nq: 190:20:30.15\nr: 2001-12-14\ns: 1.0.0e6\n")
    got, want = parse_yaml(text), yaml.safe_load(text)
    assert got.keys() == want.keys()
    for key in got:
        assert type(got[key]) is type(want[key]), key
        assert got[key] == want[key] or (math.isnan(got[key]) and math.isnan(want[key])), key
    assert got["a"] == 1000 and got["i"] == "e6" and got["n"] == "1e6"
    assert parse_yaml("[1.0e6, 1e6, 1e+6, -1E-6, .5e3]") == [1e6, 1e6, 1e6, -1e-6, 500.0]


def test_a_string_that_would_read_as_a_number_is_quoted_when_written():
    from static_tool.fields import dump_yaml, parse_yaml

    data = {"name": "1e6", "power": 1.0e6, "small": 1e-20, "limit": math.inf, "n": 3}
    text = dump_yaml(data)
    assert parse_yaml(text) == data
    assert "'1e6'" in text

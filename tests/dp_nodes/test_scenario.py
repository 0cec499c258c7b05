"""The scenario file: --set values parsed as the files are, and relative vessel paths."""

from __future__ import annotations

import pytest

from dp_nodes.config.scenario import apply_overrides, load_scenario
from static_tool.errors import InputError


@pytest.mark.parametrize("text, value", [("3e-1", 0.3), ("0.3e0", 0.3), ("3.0e-1", 0.3), ("1e0", 1.0), ("2E+0", 2.0)])
def test_set_reads_scientific_notation_as_a_number(text, value):
    sc = load_scenario("test21", overrides=[f"evaluation.radius_limit_m={text}"])
    assert sc.evaluation.radius_limit_m == value
    assert sc.raw["evaluation"]["radius_limit_m"] == value and sc.raw["evaluation"]["start_s"] == 20


def test_set_keeps_ints_bools_and_strings_as_yaml_reads_them():
    out = apply_overrides({"a": {"b": 1}}, ["a.b=1_000", "a.c=e6", "a.d=true", "a.e=.inf", "f=1e6", "g='1e6'"], "s.yaml")
    assert out == {"a": {"b": 1000, "c": "e6", "d": True, "e": float("inf")}, "f": 1e6, "g": "1e6"}
    assert type(out["a"]["b"]) is int and type(out["f"]) is float


def test_a_malformed_set_value_is_an_input_error():
    with pytest.raises(InputError) as exc:
        apply_overrides({}, ["a=[1,"], "s.yaml")
    assert exc.value.field == "--set" and exc.value.value == "a=[1,"

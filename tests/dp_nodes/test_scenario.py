"""The scenario file: --set values parsed as the files are, relative vessel paths, the scenario as run."""

from __future__ import annotations

from pathlib import Path

import pytest
import yaml

from dp_nodes.config.scenario import apply_overrides, load_scenario, resolve_scenario
from static_tool.errors import InputError
from static_tool.vessel import builtin_vessel_path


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


# ---------------------------------------------------------------------------------------------
# Relative vessel paths: on the command line against the working directory, in a file against its
# folder; the scenario as run (Scenario.raw) loads again from anywhere


def _vessel_copy(folder: Path, name: str = "copy of the CFD hull") -> Path:
    """The shipped CFD-hull model under another name in ``folder`` (its file paths made absolute)."""
    shipped = builtin_vessel_path("msv_1to36").parent
    text = (shipped / "msv_1to36_cfd.yaml").read_text(encoding="utf-8")
    for rel in ("msv_1to36.yaml", "../../sim_plant/data/msv_aqwa/ANALYSIS.LIS.gz"):
        assert text.count(f": {rel}\n") == 1
        text = text.replace(f": {rel}\n", f": {(shipped / rel).resolve()}\n")
    assert text.count("\nname: ") == 1
    text = text.replace("\nname: ", f"\nname: {name}\n# was: ", 1)
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / "v.yaml"
    path.write_text(text, encoding="utf-8")
    return path


def _scenario_file(folder: Path, vessel: str) -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    text = resolve_scenario("test21").read_text(encoding="utf-8")
    assert text.count("\nvessel: msv_1to36_cfd") == 1
    path = folder / "s.yaml"
    path.write_text(text.replace("\nvessel: msv_1to36_cfd", f"\nvessel: {vessel}"), encoding="utf-8")
    return path


def test_a_relative_vessel_given_with_set_resolves_against_the_working_directory(tmp_path, monkeypatch):
    vessel = _vessel_copy(tmp_path / "work" / "vessels")
    monkeypatch.chdir(tmp_path / "work")
    sc = load_scenario("test21", overrides=["vessel=vessels/v.yaml"])
    assert sc.vessel_path.resolve() == vessel.resolve() and sc.vessel.name == "copy of the CFD hull"
    assert sc.raw["vessel"] == str(vessel.resolve())


def test_a_relative_vessel_in_a_scenario_file_resolves_against_its_folder(tmp_path, monkeypatch):
    vessel = _vessel_copy(tmp_path / "study" / "vessels")
    path = _scenario_file(tmp_path / "study" / "scenarios", "../vessels/v.yaml")
    (tmp_path / "elsewhere").mkdir()
    monkeypatch.chdir(tmp_path / "elsewhere")
    sc = load_scenario(path)
    assert sc.vessel_path.resolve() == vessel.resolve() and sc.vessel.name == "copy of the CFD hull"


def test_the_scenario_as_run_loads_again_from_another_folder(tmp_path, monkeypatch):
    """Scenario.raw (what OUT/scenario.yaml and the bag's dp_run record hold) has the --set values
    and the duration applied, and its vessel path resolves wherever the file is written."""
    _vessel_copy(tmp_path / "study" / "vessels")
    path = _scenario_file(tmp_path / "study" / "scenarios", "../vessels/v.yaml")
    monkeypatch.chdir(tmp_path)
    sc = load_scenario(path, overrides=["evaluation.radius_limit_m=0.3", "allocation.method=qp"], duration_s=5.0)
    assert sc.raw["evaluation"] == {"start_s": 20, "radius_limit_m": 0.3} and sc.raw["allocation"]["method"] == "qp"
    assert sc.raw["duration_s"] == 5.0
    out = tmp_path / "out"
    out.mkdir()
    (out / "scenario.yaml").write_text(yaml.safe_dump(sc.raw, sort_keys=False), encoding="utf-8")
    again = load_scenario(out / "scenario.yaml")
    assert again.raw == sc.raw
    assert again.vessel_path.resolve() == sc.vessel_path.resolve() and again.vessel == sc.vessel
    assert again.evaluation.radius_limit_m == 0.3 and again.allocation.method == "qp" and again.duration_s == 5.0


def test_scenario_yaml_is_the_scenario_as_run(tmp_path, monkeypatch):
    from dp_nodes.config.scenario import scenario_yaml

    _vessel_copy(tmp_path / "work" / "vessels")
    monkeypatch.chdir(tmp_path / "work")
    sc = load_scenario("test29", overrides=["vessel=vessels/v.yaml", "controller.kp=[1e2, 1e2, 50]", "name=e6"],
                       duration_s=12.5)
    (tmp_path / "scenario.yaml").write_text(scenario_yaml(sc), encoding="utf-8")
    monkeypatch.chdir(tmp_path)
    again = load_scenario(tmp_path / "scenario.yaml")
    assert again.raw == sc.raw and again.name == "e6" and again.duration_s == 12.5
    assert again.controller.Kp.tolist() == [100.0, 100.0, 50.0] and again.vessel.name == "copy of the CFD hull"
    # the shipped scenario's shipped vessel stays a name
    assert load_scenario("test29").raw["vessel"] == "msv_1to36_cfd"

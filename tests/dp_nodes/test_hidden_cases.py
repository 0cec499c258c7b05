"""The hidden-effect cases shipped in bags/hidden/ (cases.yaml): each is what make-hidden writes
from its line (bit for bit), and diagnose, given every run but the held-out last ones and the
baseline model, names the hidden effect (or its confounded class) first with the main parameter
within 20 % of the truth, and the refit (what --apply writes) brings the 5-s NRMSE of the held-out
runs, summed over runs and DOFs, down by at least half; the clean case reports nothing missing.
(bench/hidden_cases.py prints the figures run by run.)"""

from __future__ import annotations

import json
import os
from pathlib import Path

import pytest

from dp_nodes.validation.hidden import NONE, load_cases, write_case
from dp_nodes.validation.runs import load_case
from sim_plant.config import load_plant_model
from sim_plant.effects import REGISTRY, apply_effects
from sim_plant.validation.diagnose import diagnose
from sim_plant.validation.refit import held_out_nrmse, refit, summed_fall
from static_tool.errors import InputError

CASES = load_cases()


def test_there_are_the_cases_the_issue_asks_for():
    effects = {c.effect for c in CASES}
    assert len(effects - {NONE}) >= 5 and NONE in effects
    assert any(len(c.answer) > 1 for c in CASES)  # a confounded pair
    app_b = [c for c in CASES if c.effect == "hull_interaction" and c.thruster == "Thr2"]
    assert app_b and app_b[0].params["centre_deg"] == 225.0  # the starboard azimuth's skeg sector
    for c in CASES:
        info = json.loads((c.directory / "hidden.json").read_text())
        assert info["seed"] == c.seed and len(info["runs"]) == c.runs, c.name
        assert (info["effect"] is None) == (c.effect == NONE), c.name


def test_a_shipped_case_is_what_make_hidden_writes_from_its_line(tmp_path):
    case = next(c for c in CASES if c.effect == NONE)
    write_case(case, tmp_path / case.name)
    shipped = sorted(p.relative_to(case.directory) for p in case.directory.rglob("*") if p.is_file())
    assert shipped == sorted(p.relative_to(tmp_path / case.name) for p in (tmp_path / case.name).rglob("*") if p.is_file())
    for rel in shipped:
        a, b = case.directory / rel, tmp_path / case.name / rel
        if rel.parts[0] == "runs":
            assert a.read_bytes() == b.read_bytes(), rel
        else:  # the model files and hidden.json name the vessel relative to where they are
            assert (a.read_text().replace(_vessel(case.vessel, a), "VESSEL")
                    == b.read_text().replace(_vessel(case.vessel, b), "VESSEL")), rel


def _vessel(vessel: Path, path: Path) -> str:
    """The vessel path as written in ``path``'s directory (relative to it)."""
    return os.path.relpath(vessel.resolve(), path.parent.resolve())


@pytest.mark.parametrize("case", CASES, ids=[c.name for c in CASES])
def test_diagnose_names_the_hidden_effect_of_each_shipped_case_and_the_refit_halves_the_error(case):
    baseline = case.directory / "baseline.yaml"
    bags = sorted((case.directory / "runs").iterdir())
    runs = [(c.run, c.environment, c.env_offset_s) for c in (load_case(b, model=baseline, env=None) for b in bags)]
    fit_runs, held = runs[:-case.held_out], runs[-case.held_out:]
    model = load_plant_model(baseline)
    result = diagnose(model, fit_runs)
    if case.effect == NONE:
        assert result["nothing_missing"] and result["findings"] == [], result["ranking"][:3]
        return
    best = result["findings"][0]
    label = best["effect"] + (f":{best['thruster']}" if best["thruster"] else "")
    assert label in case.answer, result["ranking"][:3]
    main = REGISTRY[case.effect].main
    truth = case.params[main]
    if best["effect"] == case.effect:
        assert best["parameters"][main] == pytest.approx(truth, rel=0.2)
    else:  # the confounded class: a thrust error κ = −λ where every run holds the azimuth at the loss's centre
        assert (best["effect"], case.effect) == ("thrust_coefficient", "hull_interaction")
        assert -best["parameters"]["kappa"] == pytest.approx(truth, rel=0.2)
        assert case.effect + ":" + str(case.thruster) in best["equivalent"] and best["separating_run"]
    fit = refit(model, fit_runs, best["effect"], best["thruster"], best["parameters"])
    fixed = apply_effects(model, [REGISTRY[best["effect"]].setting(best["thruster"], **fit.parameters)])
    fall = summed_fall(held_out_nrmse(model, held), held_out_nrmse(fixed, held))
    assert fall >= 0.5, f"{case.name}: the held-out 5-s NRMSE falls {100 * fall:.1f} %"


def test_a_bad_cases_file_is_refused_naming_file_field_and_value(tmp_path):
    bad = tmp_path / "cases.yaml"
    bad.write_text("cases:\n  x: {effect: current, seed: 1, pairs: [[1, 2, 3]]}\n")
    with pytest.raises(InputError) as err:
        load_cases(bad)
    assert str(bad) in str(err.value) and "cases.x.pairs" in str(err.value) and "[1, 2, 3]" in str(err.value)
    for text, field, value in (("cases:\n  x: {effect: current, seed: 1, rpm_fraction: 1.2}\n", "cases.x.rpm_fraction", "1.2"),
                               ("defaults: {runs: 3, held_out: 3}\ncases:\n  x: {effect: current, seed: 1}\n",
                                "cases.x.held_out", "3")):
        bad.write_text(text)
        with pytest.raises(InputError) as err:
            load_cases(bad)
        assert field in str(err.value) and value in str(err.value), str(err.value)

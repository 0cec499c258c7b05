"""The shipped hidden-effect cases (bags/hidden/cases.yaml, issue 13): write them, or score them.

    ./dp python bench/hidden_cases.py make [CASE ...]    (re)write bags/hidden/CASE/ (deterministic)
    ./dp python bench/hidden_cases.py score [CASE ...]   diagnose, refit, held-out 5-s NRMSE

``score``, per case: ``diagnose`` on every run but the held-out last ones (``held_out`` in
cases.yaml; the baseline model given), whether its first finding is the hidden effect (or one of
the confounded class), its main parameter against the truth, the refit in simulation error
(``--apply``), and the 5-s NRMSE of each held-out run, per DOF, with the baseline and with the
refitted model, and the fall of their sum over runs and DOFs, beside the truth model's (what the
mocap noise leaves). The issue's bar: the fall of the 5-s NRMSE ≥ 50 %; the clean case reports
nothing missing. Several held-out runs, because one alone is a draw: with the truth's own model
the fall varies from run to run by a factor of two and more (the first thrust case, 90-s runs: 9-76 %).
"""

from __future__ import annotations

import shutil
import sys
import time

from machine import machine

from dp_nodes.validation.hidden import NONE, load_cases, write_case
from dp_nodes.validation.runs import load_case
from sim_plant.config import load_plant_model
from sim_plant.effects import REGISTRY, apply_effects
from sim_plant.validation.diagnose import diagnose
from sim_plant.validation.refit import held_out_nrmse, refit, summed_fall

DOFS = ("x", "y", "psi")


def make(names: list[str]) -> None:
    for case in load_cases():
        if names and case.name not in names:
            continue
        if case.directory.exists():
            shutil.rmtree(case.directory)
        info = write_case(case)
        print(f"{case.name}: {len(info['runs'])} runs in {case.directory}")  # type: ignore[arg-type]


def _g(value: float | None) -> str:
    return "-" if value is None else f"{value:.4g}"


def score(names: list[str]) -> None:
    print(machine("one process, one BLAS thread"))
    for case in load_cases():
        if names and case.name not in names:
            continue
        baseline_path = case.directory / "baseline.yaml"
        bags = sorted((case.directory / "runs").iterdir())
        cases = [load_case(b, model=baseline_path, env=None) for b in bags]
        fit_runs, held = cases[:-case.held_out], cases[-case.held_out:]
        model = load_plant_model(baseline_path)
        t0 = time.perf_counter()
        res = diagnose(model, [(c.run, c.environment, c.env_offset_s) for c in fit_runs])
        t_diag = time.perf_counter() - t0
        if case.effect == NONE:
            verdict = "nothing missing (right)" if res["nothing_missing"] else \
                f"FALSE DISCOVERY: {res['findings'][0]['effect']}"
            print(f"{case.name:<28} {verdict}; diagnose {t_diag:.1f} s")
            continue
        if res["nothing_missing"]:
            print(f"{case.name:<28} MISSED: nothing found (top: {res['ranking'][0]})")
            continue
        best = res["findings"][0]
        label = best["effect"] + (f":{best['thruster']}" if best["thruster"] else "")
        right = label in case.answer
        main = REGISTRY[case.effect].main
        truth_value = case.params.get(main, REGISTRY[case.effect].parameter(main).default)
        est = best["parameters"].get(main) if best["effect"] == case.effect else None
        if (best["effect"], case.effect) == ("thrust_coefficient", "hull_interaction"):
            est = -best["parameters"]["kappa"]  # the class's common parameter: κ = −λ where every run sits at the centre
        within = est is not None and abs(est - truth_value) <= 0.2 * abs(truth_value)
        t0 = time.perf_counter()
        fit = refit(model, [(c.run, c.environment, c.env_offset_s) for c in fit_runs], best["effect"],
                    best["thruster"], best["parameters"])
        t_fit = time.perf_counter() - t0
        fixed = apply_effects(model, [REGISTRY[best["effect"]].setting(best["thruster"], **fit.parameters)])
        truth = load_plant_model(case.directory / "truth.yaml")
        # per held-out run and DOF; the fall of their sum (each run's NRMSE by its own spread)
        held_runs = [(h.run, h.environment, h.env_offset_s) for h in held]
        before, after, best_possible = (held_out_nrmse(m, held_runs) for m in (model, fixed, truth))
        refitted = fit.parameters.get(main) if best["effect"] == case.effect else -fit.parameters.get("kappa", 0.0)
        print(f"{case.name:<28} first: {label} ({'right' if right else 'WRONG'}; stability {best['stability']:.2f}, "
              f"p {best['p_value']:.3f}, equivalent {best['equivalent'] or '-'}); "
              f"{main} {_g(est)} vs truth {truth_value:g} "
              f"({'within' if within else 'NOT within'} 20 %), refit {_g(refitted)}; "
              f"diagnose {t_diag:.1f} s, refit {t_fit:.1f} s")
        for h, b, a in zip(held, before, after):
            print(f"{'':<28} held-out {h.run.name} 5-s NRMSE x/y/psi "
                  + " / ".join(f"{b[d]:.4f}->{a[d]:.4f} ({100 * (1.0 - a[d] / b[d]):+.0f} %)" for d in DOFS))
        print(f"{'':<28} summed over the {len(held)} held-out runs and DOFs: {100 * summed_fall(before, after):.0f} % fall "
              f"(with the truth's model {100 * summed_fall(before, best_possible):.0f} %: the noise floor)")


def main() -> None:
    if len(sys.argv) < 2 or sys.argv[1] not in ("make", "score"):
        print(__doc__)
        sys.exit(2)
    (make if sys.argv[1] == "make" else score)(sys.argv[2:])


if __name__ == "__main__":
    main()

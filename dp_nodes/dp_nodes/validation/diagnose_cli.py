"""``./dp diagnose RUN… --model M.yaml [--env ENV.yaml] [--json OUT] [--apply [NAME] --out DIR]``: which
effect of the library (sim_plant.effects) explains the model's residual force on these runs.

Prints the ranking (ΔBIC, held-out share) and the findings that pass; ``--json`` writes
``{nothing_missing, findings: [{effect, thruster, parameters, uncertainty, score, equivalent,
separating_run}, …], …}``; ``--apply`` (the best finding, or the one named) writes
``DIR/model.yaml``: ``base:`` the model given plus that effect with its fitted parameters, for
``./dp compare … --model M.yaml --model DIR/model.yaml``; the parameters are refitted in
simulation error first (sim_plant.validation.refit: the 5-s predictions, from the equation-error
estimate) and ``DIR/refit.json`` holds both estimates and the NRMSE before and after. ``--seed``
seeds the null surrogates and the bootstrap draws. First version: see
sim_plant/validation/diagnose.py for what it does not do yet.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from pathlib import Path
from typing import Any

from sim_plant.config import load_plant_model
from sim_plant.effects import REGISTRY
from sim_plant.validation.diagnose import diagnose
from sim_plant.validation.refit import REFIT_HORIZON_S, refit
from static_tool.errors import InputError
from static_tool.fields import dump_yaml

from ..bags.read import BagError
from ..config.jsonable import finite
from .runs import load_case


def apply_finding(model_path: Path, finding: dict[str, Any], out: Path) -> Path:
    """DIR/model.yaml: ``base:`` the model, and the finding as its ``effects:`` (values clipped into
    the effect's range, in file units)."""
    e = REGISTRY[finding["effect"]]
    entry: dict[str, Any] = {"name": e.name}
    if finding.get("thruster"):
        entry["thruster"] = finding["thruster"]
    for p in e.parameters:
        v = float(finding["parameters"].get(p.key, p.default))
        entry[p.key] = min(max(v, p.low), p.high)
    out.mkdir(parents=True, exist_ok=True)
    target = out / "model.yaml"
    base = os.path.relpath(model_path.resolve(), out.resolve())
    target.write_text(f"# ./dp diagnose --apply: {e.name} found on the runs, refitted in simulation error "
                      f"({REFIT_HORIZON_S:g}-s predictions; refit.json beside this file)\n"
                      + dump_yaml({"base": base, "effects": [entry]}), encoding="utf-8")
    return target


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="./dp diagnose", description=__doc__.split("\n\n")[0])
    p.add_argument("runs", nargs="+", metavar="RUN")
    p.add_argument("--model", type=Path, required=True, metavar="VESSEL.yaml")
    p.add_argument("--env", type=Path, default=None, metavar="ENV.yaml")
    p.add_argument("--json", type=Path, default=None, metavar="OUT")
    p.add_argument("--apply", nargs="?", const="", default=None, metavar="NAME",
                   help="write DIR/model.yaml with the best finding (or the effect NAME) added")
    p.add_argument("--out", type=Path, default=None, metavar="DIR")
    p.add_argument("--seed", type=int, default=0, help="seed of the null surrogates and bootstrap draws (default 0)")
    args = p.parse_args(argv)
    if args.apply is not None and args.out is None:
        print("./dp diagnose: --apply needs --out DIR", file=sys.stderr)
        return 2
    try:
        cases = [load_case(bag, model=args.model, env=args.env) for bag in args.runs]
        model = load_plant_model(args.model)
        result = diagnose(model, [(c.run, c.environment, c.env_offset_s) for c in cases], seed=args.seed)
    except (BagError, InputError, ValueError) as exc:
        print(f"./dp diagnose: {exc}", file=sys.stderr)
        return 2
    result = finite(result)
    null = result["null"]
    print(f"diagnose: {len(cases)} runs ({', '.join(result['runs'])}), N_eff {result['n_eff']:.0f}, "
          f"threshold dBIC > {result['threshold_delta_bic']:.1f} (the larger of {null['floor_delta_bic']:g} and the "
          f"{100 * null['quantile']:.0f} % point {null['threshold_delta_bic']:.1f} of {null['surrogates']} null surrogates)")
    for r in result["ranking"][:8]:
        held = r["held_out_explained"]
        print(f"  {r['effect'] + (':' + r['thruster'] if r['thruster'] else ''):<28} dBIC {r['score']:8.1f}"
              + (f"   held-out explained {100 * held:5.1f} %" if held is not None else ""))
    if result["nothing_missing"]:
        print("diagnose: nothing missing: no effect explains the residual beyond noise")
    for f in result["findings"]:
        params = ", ".join(f"{k} {v:.4g} ± {f['uncertainty'].get(k, 0.0):.2g}" for k, v in f["parameters"].items()
                           if k in f["uncertainty"])
        eq = f" (or: {', '.join(f['equivalent'])}; to tell apart: {f['separating_run']})" if f["equivalent"] else ""
        print(f"finding: {f['effect']}{' on ' + f['thruster'] if f['thruster'] else ''}: {params}"
              f" (p {f['p_value']:.3f}, first in {100 * f['stability']:.0f} % of bootstrap draws){eq}")
    if args.json is not None:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps(result, indent=1, allow_nan=False, default=float), encoding="utf-8")
    if args.apply is not None:
        chosen = [f for f in result["findings"] if not args.apply or f["effect"] == args.apply]
        if not chosen:
            print(f"./dp diagnose: --apply {args.apply or ''}: no such finding", file=sys.stderr)
            return 2
        f = chosen[0]
        fit = refit(model, [(c.run, c.environment, c.env_offset_s) for c in cases], f["effect"], f["thruster"],
                    f["parameters"])
        print(f"refit in simulation error ({fit.evaluations} evaluations of the {REFIT_HORIZON_S:g}-s predictions): "
              + ", ".join(f"{k} {f['parameters'][k]:.4g} -> {v:.4g}" for k, v in fit.parameters.items()
                          if k in f["parameters"]))
        for c, b, a in zip(cases, fit.nrmse_before, fit.nrmse_after):
            print(f"  {c.run.name}: {REFIT_HORIZON_S:g}-s NRMSE x/y/psi "
                  + " / ".join(f"{b[d]:.3g}->{a[d]:.3g}" for d in ("x", "y", "psi")))
        target = apply_finding(args.model, {**f, "parameters": fit.parameters}, args.out)
        (args.out / "refit.json").write_text(json.dumps(finite(fit.summary()), indent=1, allow_nan=False), encoding="utf-8")
        print(f"diagnose: {target} (compare: ./dp compare RUN --model {args.model} --model {target})")
    return 0


if __name__ == "__main__":
    sys.exit(main())

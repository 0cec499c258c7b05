"""Command line: ``python -m static_tool capability …`` and ``python -m static_tool allocate …``.

Exit codes: 0 success; 1 ``allocate`` found the demand infeasible; 2 bad input (one line on
stderr naming the file, field and value).
"""

from __future__ import annotations

import argparse
import json
import math
import re
import sys
from collections.abc import Sequence
from dataclasses import replace
from pathlib import Path
from typing import NoReturn

import numpy as np

from .environment import Site, load_site
from .errors import InputError, StaticToolError
from .plot_jobs import PlotJobs
from .results_io import allocation_dict, write_csv, write_json
from .sweep import CapabilityOptions, CapabilityResult, allocate_demand, capability, default_jobs, failure_cases
from .vessel import BUILTIN_VESSELS, INTERACTION_SWITCHES, Vessel, builtin_vessel_path, load_vessel


def _vessel(arg: str) -> Vessel:
    """A vessel file path, or the name of a shipped vessel (rescue_vessel, msv, msv_1to36)."""
    p = Path(arg)
    if not p.exists():
        if arg in BUILTIN_VESSELS:
            p = builtin_vessel_path(arg)
        elif p.suffix not in (".yaml", ".yml") and "/" not in arg:
            raise InputError("argument", "VESSEL", arg,
                             f"no such file and not a shipped vessel ({', '.join(BUILTIN_VESSELS)})")
    return load_vessel(p)


class _Parser(argparse.ArgumentParser):
    def __init__(self, *args: object, **kwargs: object) -> None:
        super().__init__(*args, **kwargs)  # type: ignore[arg-type]
        # let "--force 1e5 -2e5 -1e6" through: argparse only knows plain negative numbers
        self._negative_number_matcher = re.compile(r"^-(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?$")

    def error(self, message: str) -> NoReturn:  # one line, exit 2, as for every bad input
        self.exit(2, f"{self.prog}: error: {message}\n")


def _parser() -> argparse.ArgumentParser:
    p = _Parser(prog="python -m static_tool", description="DNV-ST-0111 static DP capability (Levels 1, 2, 2-site).")
    sub = p.add_subparsers(dest="command", required=True, parser_class=_Parser)
    c = sub.add_parser("capability", help="capability sweep, polar plots, report, JSON and CSV",
                       description="Capability sweep over 36 directions and DP numbers 0-11 (or a site).")
    c.add_argument("vessel", help="vessel YAML file, or rescue_vessel / msv / msv_1to36")
    c.add_argument("--level", choices=["1", "2", "2-site"], default="1", help="DNV-ST-0111 level (default 1)")
    c.add_argument("--site", help="site YAML file (Level 2-site)")
    c.add_argument("--failure", default="intact",
                   help="intact | worst | all | a thruster, switchboard, prime mover or failure-group name")
    c.add_argument("--out", default="out/capability", help="output folder (default out/capability)")
    c.add_argument("--no-dnv-allowance", action="store_true", help="do not multiply loads by DNV's 1.25")
    c.add_argument("--f-dyn", type=float, default=1.0, help="extra user dynamic factor on the loads (default 1)")
    c.add_argument("--power-dp", type=int, default=6, help="DP number of the power-utilisation polar (default 6)")
    c.add_argument("--no-plots", action="store_true", help="JSON and CSV only")
    c.add_argument("--jobs", type=int, default=None, metavar="N",
                   help="processes for the intact and failure cases (default: this machine's cores; the same "
                        "result with any N)")
    _switch_arguments(c)
    a = sub.add_parser("allocate", help="one thrust allocation", description="Allocate one force demand.")
    a.add_argument("vessel", help="vessel YAML file, or rescue_vessel / msv / msv_1to36")
    a.add_argument("--force", nargs=3, type=float, required=True, metavar=("FX", "FY", "MZ"),
                   help="force the thrusters must deliver: Fx [N], Fy [N], Mz [N*m], body frame (x fwd, y port)")
    a.add_argument("--failure", default="intact",
                   help="intact, or a thruster, switchboard, prime mover or failure-group name that is lost")
    a.add_argument("--json", action="store_true", help="print the allocation as JSON")
    _switch_arguments(a, ("flushing", "dead_flushing", "skeg_loss"))  # one demand: no sea state, no ventilation
    _dynfactor_parser(sub)
    return p


_SWITCH_HELP = {
    "flushing": "no forbidden sectors where a thruster flushes a working one (DNV-ST-0111 3.11.3)",
    "dead_flushing": "no loss where a thruster flushes a dead one (3.11.4)",
    "ventilation": "no ventilation loss beta_vent (3.9.4)",
    "skeg_loss": "no skeg or gondola loss (3.11.5)",
}


def _switch_arguments(p: argparse.ArgumentParser, keys: Sequence[str] = INTERACTION_SWITCHES) -> None:
    """``--no-flushing`` etc.: switch off what the vessel file's ``interactions:`` leaves on."""
    for key in keys:
        p.add_argument(f"--no-{key.replace('_', '-')}", dest=f"no_{key}", action="store_true", help=_SWITCH_HELP[key])


def _switched(vessel: Vessel, args: argparse.Namespace) -> Vessel:
    """The vessel with the losses the command line switches off switched off (a what-if study)."""
    off = {key: False for key in INTERACTION_SWITCHES if getattr(args, f"no_{key}", False)}
    return replace(vessel, interactions=replace(vessel.interactions, **off)) if off else vessel


def _dynfactor_parser(sub: argparse._SubParsersAction) -> None:
    d = sub.add_parser("dynfactor", help="the dynamic-factor database: add, query, correct a static prognosis",
                       description="f_dyn = T_dyn / T_stat per vessel, condition, direction, DP number and method "
                                   "(dissertation Eqs. 1.1, 8.8), in one SQLite file.")
    dsub = d.add_subparsers(dest="action", required=True, parser_class=_Parser)
    add = dsub.add_parser("add", help="add a row (or --rows FILE.json: a list of rows, all or none)")
    add.add_argument("--db", required=True, help="the database file (created on first use)")
    add.add_argument("--rows", help="JSON file: a list of objects with the fields of one row")
    add.add_argument("--vessel", help="the vessel file the row is for (its particulars are stored)")
    add.add_argument("--condition", help="a label, e.g. current, short_wave, long_wave, DP6")
    add.add_argument("--heading", type=float, help="environment direction from, clockwise from the bow [deg]")
    add.add_argument("--dp-number", type=int, help="DP number (leave out for a site condition)")
    add.add_argument("--method", choices=["pid", "mpc", "experiment"])
    add.add_argument("--t-stat", type=float, help="total thrust of the static method [N, vessel scale]")
    add.add_argument("--t-dyn", type=float, help="total mean thrust of the dynamic run [N, vessel scale]")
    add.add_argument("--f-dyn", type=float, help="checked against T_dyn / T_stat (default: computed)")
    kept = add.add_mutually_exclusive_group()
    kept.add_argument("--kept", dest="kept", action="store_true", default=None, help="the position was kept")
    kept.add_argument("--not-kept", dest="kept", action="store_false", help="it was not")
    add.add_argument("--run", help="run reference (a bag, a summary.json, a stand test number)")
    for name in ("wind", "hs", "tp", "current"):
        add.add_argument(f"--{name}", type=float, help=f"{name} of the condition (vessel scale)")
    q = dsub.add_parser("query", help="print the rows matching the filters")
    q.add_argument("--db", required=True)
    q.add_argument("--vessel", help="vessel name or file")
    q.add_argument("--condition")
    q.add_argument("--method")
    q.add_argument("--dp-number", type=int)
    q.add_argument("--json", action="store_true")
    c = dsub.add_parser("correct", help="a static capability corrected with the database's f_dyn")
    c.add_argument("vessel", help="vessel YAML file, or a shipped vessel's name")
    c.add_argument("--db", required=True)
    c.add_argument("--method", default="pid", help="whose f_dyn: pid, mpc or experiment (default pid)")
    c.add_argument("--condition", help="only rows of this condition")
    c.add_argument("--level", choices=["1", "2", "2-site"], default="1")
    c.add_argument("--site", help="site YAML file (Level 2-site)")
    c.add_argument("--out", default="out/dynfactor")
    c.add_argument("--no-plots", action="store_true")


def _summary(r: CapabilityResult) -> str:
    lines = [f"{r.vessel.name}: {r.notation_text}"]
    if r.vessel.interactions.off:
        lines.append(f"what-if: switched off {', '.join(r.vessel.interactions.off)} (not a DNV-ST-0111 capability)")
    site = r.options.level == "2-site"
    if site:
        lines.append("factor on the site's wind, current and Hs that still holds (>= 1: the site is held; "
                     f"'>' marks the search limit {r.options.max_site_factor:g})")
    else:
        lines.append("DP capability number held per environment direction (from, clockwise from the bow)")
    width = max(10, *(len(n) for n in r.cases))
    dirs = r.cases["intact"].directions_deg
    lines.append(f"{'dir [deg]':<{width}} " + " ".join(f"{d:>5.0f}" for d in dirs))
    for name, c in r.cases.items():
        if site:
            cells = [(">" if f >= r.options.max_site_factor else "") + f"{f:.2f}" for f in c.fractions]
        else:
            cells = [str(v) for v in c.dp_numbers]
        lines.append(f"{name:<{width}} " + " ".join(f"{x:>5}" for x in cells))
    if "worst" in r.cases:
        limiting = sorted({d.limiting_case for d in r.cases["worst"].directions})
        lines.append(f"worst failure set by: {', '.join(limiting)}")
    return "\n".join(lines)


def _site(args: argparse.Namespace) -> Site | None:
    """The site of ``--level 2-site --site FILE`` (None at Level 1/2); a site without its level, or
    the level without a site, is refused."""
    if args.level == "2-site":
        if not args.site:
            raise InputError("argument", "--site", None, "--level 2-site needs --site SITE.yaml")
        return load_site(args.site)
    if args.site:
        raise InputError("argument", "--site", args.site, "a site file is used with --level 2-site only")
    return None


def _run_capability(args: argparse.Namespace) -> int:
    if args.jobs is not None and args.jobs < 1:
        raise InputError("argument", "--jobs", args.jobs, "must be 1 or more")
    vessel = _switched(_vessel(args.vessel), args)
    site = _site(args)
    opts = CapabilityOptions(level=args.level, site=site, dnv_allowance=not args.no_dnv_allowance, f_dyn=args.f_dyn,
                             failure=args.failure, power_dp_number=args.power_dp,
                             directions_deg=site.directions_deg if site else CapabilityOptions().directions_deg)
    failure_cases(vessel, opts.failure)  # a bad name refused before any process starts
    if args.level != "1" and not any((vessel.level2.wind, vessel.level2.current, vessel.level2.waves,
                                      *(t.loss_table or t.thrust_n for t in vessel.thrusters))):
        print(f"note: {vessel.source} has no Level 2 data (level2 tables, loss_table, thrust_n); "
              "the Level 1 formulas are used throughout", file=sys.stderr)
    jobs = default_jobs() if args.jobs is None else args.jobs
    # forked before the sweep: the workers' matplotlib import overlaps it
    plotter = None if args.no_plots else PlotJobs(jobs)
    try:
        result = capability(vessel, opts, jobs=jobs)
        out = Path(args.out)
        out.mkdir(parents=True, exist_ok=True)
        files = [write_json(result, out / "capability.json"), *write_csv(result, out)]
        if plotter is not None:
            files += plotter.draw_all(result, out)
    finally:
        if plotter is not None:
            plotter.close()
    print(_summary(result))
    print(f"wrote {len(files)} files to {out}/ ({', '.join(f.name for f in files)}) in {result.elapsed_s:.2f} s")
    return 0


def _run_allocate(args: argparse.Namespace) -> int:
    vessel = _switched(_vessel(args.vessel), args)
    dead: frozenset[int] = frozenset()
    lost: frozenset[str] = frozenset()
    if args.failure != "intact":
        (_, dead, lost), = failure_cases(vessel, args.failure)
    if not all(math.isfinite(v) for v in args.force):
        raise InputError("argument", "--force", args.force, "must be finite numbers")
    res = allocate_demand(vessel, np.array(args.force), dead=dead, lost=lost)
    if args.json:
        print(json.dumps(allocation_dict(res), indent=1))
    else:
        print(f"{'feasible' if res.feasible else 'INFEASIBLE'}: demand Fx {args.force[0]:g} N, "
              f"Fy {args.force[1]:g} N, Mz {args.force[2]:g} N*m")
        if res.feasible:
            print(f"{'thruster':<10}{'Tx [N]':>12}{'Ty [N]':>12}{'|T| [N]':>12}{'beta [deg]':>11}{'util':>7}{'P [kW]':>11}")
            for t in res.thrusters:
                print(f"{t.name:<10}{t.tx_n:>12.4g}{t.ty_n:>12.4g}{t.thrust_n:>12.4g}{t.angle_deg:>11.1f}"
                      f"{t.utilisation:>7.3f}{t.power_kw:>11.4g}")
            for name, used, usable in res.power_groups:
                print(f"power group {name}: {used:.4g} of {usable:.4g} kW usable")
            print(f"total power {res.total_power_kw:.4g} kW, balance error {res.balance_error:.1e}, "
                  f"{res.subproblems_solved} QP solves in {1e3 * res.solve_time_s:.2f} ms")
            print(f"binding: {', '.join(res.limits) or 'nothing (inside every limit)'}")
    return 0 if res.feasible else 1


def _options(args: argparse.Namespace) -> CapabilityOptions:
    site = _site(args)
    return CapabilityOptions(level=args.level, site=site,
                             directions_deg=site.directions_deg if site else CapabilityOptions().directions_deg)


def _run_dynfactor(args: argparse.Namespace) -> int:
    from . import dynfactor as df

    db = df.FactorDb(args.db)
    if args.action == "add":
        if args.rows:
            try:
                raw = json.loads(Path(args.rows).read_text(encoding="utf-8"))
            except (OSError, ValueError) as exc:
                raise InputError(args.rows, "<file>", args.rows, f"not a readable JSON file ({exc})") from None
            if not isinstance(raw, list):
                raise InputError(args.rows, "<top>", type(raw).__name__, "expected a list of rows")
            rows = []
            for k, item in enumerate(raw):
                if not isinstance(item, dict):
                    raise InputError(args.rows, f"[{k}]", item, "expected an object with the fields of one row")
                try:
                    rows.append(df.FactorRow(**{key: v for key, v in item.items() if key not in ("id", "added_utc")}))
                except TypeError as exc:
                    raise InputError(args.rows, f"[{k}]", item, str(exc)) from None
            ids = db.add(rows, args.rows)
        else:
            missing = [f"--{n}" for n, v in (("vessel", args.vessel), ("condition", args.condition),
                                             ("heading", args.heading), ("method", args.method),
                                             ("t-stat", args.t_stat), ("t-dyn", args.t_dyn), ("run", args.run),
                                             ("kept or --not-kept", args.kept)) if v is None]
            if missing:
                raise InputError("argument", missing[0], None, "needed for a row (or give --rows FILE.json)")
            row = df.FactorRow.of(_vessel(args.vessel), condition=args.condition, heading_deg=args.heading,
                                  dp_number=args.dp_number, method=args.method, t_stat_n=args.t_stat,
                                  t_dyn_n=args.t_dyn, kept=args.kept, run_ref=args.run, wind_m_s=args.wind,
                                  hs_m=args.hs, tp_s=args.tp, current_m_s=args.current)
            if args.f_dyn is not None:
                row = df.replace(row, f_dyn=args.f_dyn)
            ids = db.add([row], "argument")
        print(f"added {len(ids)} row(s) to {args.db}: id {', '.join(map(str, ids))}")
        return 0
    if args.action == "query":
        name = args.vessel
        if name is not None and (Path(name).suffix in (".yaml", ".yml") or name in BUILTIN_VESSELS):
            name = _vessel(name).name
        rows = db.query(vessel=name, condition=args.condition, method=args.method, dp_number=args.dp_number)
        if args.json:
            print(json.dumps([df.row_dict(r) for r in rows], indent=1))
            return 0
        print(f"{'id':>4} {'vessel':<34} {'condition':<14}{'dir':>6}{'DP':>4} {'method':<10}{'T_stat':>9}{'T_dyn':>9}"
              f"{'f_dyn':>7} kept  run")
        for r in rows:
            print(f"{r.id:>4} {r.vessel[:34]:<34} {r.condition[:14]:<14}{r.heading_deg:>6g}"
                  f"{'-' if r.dp_number is None else r.dp_number:>4} {r.method:<10}{r.t_stat_n:>9.4g}{r.t_dyn_n:>9.4g}"
                  f"{r.f_dyn:>7.3f} {'yes ' if r.kept else 'no  '}  {r.run_ref}")
        print(f"{len(rows)} row(s)")
        return 0
    vessel = _vessel(args.vessel)
    rows = db.query(vessel=vessel.name, method=args.method, condition=args.condition)
    if not rows:
        raise InputError(args.db, "rows", 0, f"no dynamic factor for {vessel.name!r} with method {args.method}"
                         + (f", condition {args.condition}" if args.condition else ""))
    result = df.correct(vessel, _options(args), rows)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    files = [write_json(result.corrected, out / "capability.json")]
    site = result.static.options.level == "2-site"
    lines: dict[str, list[dict[str, object]]] = {"directions": []}
    print(f"{vessel.name}: {result.static.notation_text} static, {result.corrected.notation_text} corrected "
          f"({len(rows)} rows, method {args.method})")
    print(f"{'dir [deg]':>9} {'static':>7} {'f_dyn':>6} {'corrected':>9}  rows used")
    for s_dir, c_dir, f in zip(result.static.cases["intact"].directions, result.corrected.cases["intact"].directions,
                               result.factors):
        s_val = f"{s_dir.fraction:.2f}" if site else str(s_dir.dp_number)
        c_val = f"{c_dir.fraction:.2f}" if site else str(c_dir.dp_number)
        print(f"{s_dir.direction_deg:>9.0f} {s_val:>7} {f.f_dyn:>6.3f} {c_val:>9}  {list(f.rows)} ({f.how})")
        lines["directions"].append({"direction_deg": s_dir.direction_deg, "static": s_dir.fraction if site else
                                    s_dir.dp_number, "f_dyn": f.f_dyn, "corrected": c_dir.fraction if site else
                                    c_dir.dp_number, "rows": list(f.rows), "interpolation": f.how})
    path = out / "correction.json"
    path.write_text(json.dumps(lines, indent=1), encoding="utf-8")
    files.append(path)
    if not args.no_plots:
        from .plots import save_correction

        files.append(save_correction(result.static, result.corrected, out / "corrected_capability"))
    print(f"wrote {', '.join(str(f) for f in files)}")
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    args = _parser().parse_args(argv)
    try:
        if args.command == "dynfactor":
            return _run_dynfactor(args)
        return _run_capability(args) if args.command == "capability" else _run_allocate(args)
    except StaticToolError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())

"""``./dp capability-l3 VESSEL.yaml [--site SITE.yaml] [--directions …] [--dp-numbers …]
[--controller pid|mpc] [--failure …] [--jobs N | --executor tcp://HOST:PORT] [--search …]
[--full-exposure] [--out DIR]``:
DNV-ST-0111 Level 3 (or 3-site) capability by closed-loop simulation (dp_nodes.level3), drawn over
the static tool's Level 1/2 (or 2-site), with ``capability.json`` in the static tool's layout.

Exit codes: 0 done; 2 bad input (one line naming the file or argument, the field and the value).
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

from static_tool.environment import load_site
from static_tool.errors import InputError, StaticToolError
from static_tool.sweep import CapabilityOptions, CapabilityResult, capability
from static_tool.vessel import Vessel, load_vessel

from ..config.jsonable import finite
from .cells import EXPOSURE_FULL_S, HEADING_LIMIT_DEG, RADIUS_LIMIT_FULL_M, CellSpec
from .sweep import SEARCHES, Executor, SweepCase, default_jobs, sweep


def _numbers(text: str, what: str, integer: bool = False) -> list[float]:
    """"0,10,20" or "0-350:10" (start-stop:step, stop included) [or "0-11" for DP numbers]."""
    try:
        if "-" in text.lstrip("-") and "," not in text:
            rng, _, step = text.partition(":")
            a, b = (float(x) for x in rng.split("-", 1))
            st = float(step) if step else 1.0
            out = list(np.arange(a, b + st / 2, st))
        else:
            out = [float(x) for x in text.split(",") if x.strip()]
    except ValueError:
        raise InputError("argument", what, text, "expected N,N,… or START-STOP[:STEP]") from None
    if not out or (integer and any(v != int(v) for v in out)):
        raise InputError("argument", what, text, "expected " + ("whole numbers" if integer else "numbers"))
    return [int(v) for v in out] if integer else [float(v) for v in out]


def _failures(vessel: Vessel, text: str) -> list[str | None]:
    names = [t.name for t in vessel.thrusters]
    if text == "intact":
        return [None]
    if text == "all":
        return [None, *names]
    out: list[str | None] = [None]
    for n in text.split(","):
        if n not in names:
            raise InputError("argument", "--failure", n, f"not a thruster of {vessel.name} ({', '.join(names)})")
        out.append(n)
    return out


def _static(vessel: Vessel, site: Any, directions: list[float], failures: list[str | None]
            ) -> dict[str, CapabilityResult]:
    """The static capabilities to draw under Level 3: Level 1 (with every failure case when some
    are swept: their first guesses) and, with Level 2 data, 2; or 2-site."""
    if site is not None:
        return {"L2-site": capability(vessel, CapabilityOptions(level="2-site", site=site,
                                                                directions_deg=tuple(directions)))}
    failure = "all" if any(f is not None for f in failures) else "intact"
    out = {"L1": capability(vessel, CapabilityOptions(level="1", directions_deg=tuple(directions), notation=False,
                                                      failure=failure), jobs=default_jobs())}
    if vessel.level2.wind or vessel.level2.current or vessel.level2.waves:
        out["L2"] = capability(vessel, CapabilityOptions(level="2", directions_deg=tuple(directions)))
    return out


def _guesses(failures: list[str | None], l1: CapabilityResult) -> dict[str | None, dict[float, int]]:
    """Each case's first guess per direction: its static Level 1 DP number (a lost thruster's
    from the static tool's case of that thruster)."""
    return {f: {d.direction_deg: d.dp_number for d in l1.cases["intact" if f is None else f].directions
                if d.dp_number is not None} for f in failures}


def result_dict(vessel: Vessel, args: argparse.Namespace, cases: list[SweepCase], directions: list[float],
                static: dict[str, CapabilityResult], spec: CellSpec, elapsed: float) -> dict[str, Any]:
    site = args.site is not None
    out: dict[str, Any] = {
        "vessel": {"name": vessel.name, "file": vessel.source, "scale": vessel.scale},
        "level": "3-site" if site else "3",
        "site": None if not site else {"file": args.site},
        "controller": spec.controller, "allocation": "qp", "search": args.search, "full_exposure": spec.full_exposure,
        "exposure_s": spec.exposure_s, "limits": {"radius_m": spec.radius_limit_m, "heading_deg": spec.heading_limit_deg},
        "units": {"force": "N", "angle": "deg", "length": "m", "scale_note": "at the vessel file's scale"},
        "elapsed_s": elapsed,
        "static": {name: {"level": r.options.level,
                          "dp_number": [d.dp_number for d in r.cases["intact"].directions],
                          "fraction": [d.fraction for d in r.cases["intact"].directions]} for name, r in static.items()},
        "cases": {},
    }
    for c in cases:
        out["cases"][c.name] = {
            "dead_thrusters": [] if c.failed is None else [c.failed],
            "directions_deg": directions,
            "dp_number": None if site else [c.capability(d) for d in directions],
            "holds": [c.site_kept(d) if site else c.capability(d) is not None for d in directions],
            "cells": [{**r.__dict__} for d in directions for r in c.cells[d].values()],
        }
    return out


def plot(result: dict[str, Any], directions: list[float], path: Path) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    th = np.deg2rad(np.array([*directions, directions[0]]))
    fig = plt.figure(figsize=(6.2, 6.8))
    ax: Any = fig.add_axes((0.1, 0.15, 0.8, 0.7), projection="polar")
    ax.set_theta_zero_location("N")
    ax.set_theta_direction(-1)
    site = result["level"] == "3-site"
    for name, s in result["static"].items():
        v = np.array([np.nan if x is None else x for x in (s["fraction"] if site else s["dp_number"])], dtype=float)
        ax.plot(th, [*v, v[0]], lw=1.2, ls="--", label=f"static {name}")
    for k, (name, c) in enumerate(result["cases"].items()):
        if site:
            kept = np.array([1.0 if h else 0.0 for h in c["holds"]])
            ax.scatter(th[:-1], kept + 0.02 * k, s=18, label=f"Level 3-site {name} (1 = kept)")
        else:
            v = np.array([np.nan if x is None else x for x in c["dp_number"]], dtype=float)
            ax.plot(th, [*v, v[0]], lw=2.0 if name == "intact" else 1.2, label=f"Level 3 {name}")
    if not site:
        ax.set_rlim(0, 11.5)
        ax.set_rticks(list(range(0, 12, 2)))
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.04), ncol=2, fontsize=7, frameon=False)
    fig.text(0.5, 0.97, f"{result['vessel']['name']}: DNV-ST-0111 Level {result['level']} "
             f"({result['controller'].upper()} + QP, exposure {result['exposure_s']:.0f} s) over the static levels",
             ha="center", va="top", fontsize=8)
    fig.savefig(path, dpi=130)
    plt.close(fig)
    return path


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="./dp capability-l3", description="DNV-ST-0111 Level 3 (or 3-site with --site) "
                                "capability by closed-loop simulation, drawn over the static levels (docs/level3.md).")
    p.add_argument("vessel", type=Path, help="a vessel file with the simulator's sections (e.g. msv_1to36_cfd.yaml)")
    p.add_argument("--site", help="site YAML file: Level 3-site (one cell per direction)")
    p.add_argument("--directions", default=None, help="e.g. 0-350:10 (default) or 0,90,180; the site's with --site")
    p.add_argument("--dp-numbers", default="0-11", help="e.g. 0-11 (default) or 4,6,8")
    p.add_argument("--controller", choices=["pid", "mpc"], default="pid")
    p.add_argument("--failure", default="intact", help="intact | all | THRUSTER[,THRUSTER]: lost at the build-up's end")
    p.add_argument("--jobs", type=int, default=None, help="local processes (default: every core)")
    p.add_argument("--executor", help="tcp://HOST:PORT of a running Dask scheduler (instead of --jobs)")
    p.add_argument("--search", choices=SEARCHES, default="guided",
                   help="guided (default): static guess, then the neighbours'; bisect; grid (every cell)")
    p.add_argument("--full-exposure", action="store_true", help="run a lost cell to the exposure's end (its statistics)")
    p.add_argument("--exposure-s", type=float, help="exposure at the vessel's scale [s] (default DNV: 3 h full scale)")
    p.add_argument("--radius-m", type=float, help="radius limit at the vessel's scale (default 5 m full scale)")
    p.add_argument("--heading-deg", type=float, default=HEADING_LIMIT_DEG)
    p.add_argument("--seed", type=int, default=1, help="the waves' seed (the same in every cell)")
    p.add_argument("--out", type=Path, default=Path("out/capability_l3"))
    p.add_argument("--no-plots", action="store_true")
    args = p.parse_args(argv)
    try:
        t0 = time.perf_counter()
        vessel = load_vessel(args.vessel)
        site = load_site(args.site) if args.site else None
        if args.directions is not None:
            directions = _numbers(args.directions, "--directions")
        elif site is not None:
            directions = [float(d) for d in site.directions_deg]
        else:
            directions = [float(d) for d in range(0, 360, 10)]
        dp_numbers = None if site is not None else [int(v) for v in _numbers(args.dp_numbers, "--dp-numbers", True)]
        if dp_numbers is not None and not all(0 <= k <= 11 for k in dp_numbers):
            raise InputError("argument", "--dp-numbers", args.dp_numbers, "DP numbers are 0..11")
        root = math.sqrt(vessel.scale)
        exposure = args.exposure_s if args.exposure_s is not None else EXPOSURE_FULL_S / root
        radius = args.radius_m if args.radius_m is not None else RADIUS_LIMIT_FULL_M / vessel.scale
        for name, v in (("--exposure-s", exposure), ("--radius-m", radius), ("--heading-deg", args.heading_deg)):
            if not (math.isfinite(v) and v > 0):
                raise InputError("argument", name, v, "must be a finite number > 0")
        spec = CellSpec(str(args.vessel.resolve()), 0.0, None, str(Path(args.site).resolve()) if args.site else None,
                        args.controller, None, exposure, radius, args.heading_deg, args.seed, args.full_exposure)
        failures = _failures(vessel, args.failure)
        static = _static(vessel, site, directions, failures)
        guesses = None if site is not None else _guesses(failures, static["L1"])
        jobs = args.jobs if args.jobs is not None else default_jobs()
        where = args.executor or f"{jobs} local process{'es' if jobs > 1 else ''}"
        grid = "the site" if dp_numbers is None else f"DP {','.join(map(str, dp_numbers))}"
        print(f"capability-l3: {vessel.name}, {len(directions)} directions x {grid}"
              + f", {args.controller.upper()}, exposure {exposure:.0f} s, on {where}; cells cached in {args.out}/cells")
        with Executor(jobs, args.executor) as ex:
            cases = sweep(spec, directions, dp_numbers, failures, args.out, ex, search=args.search,
                          case_guesses=guesses)
        result = result_dict(vessel, args, cases, directions, static, spec, time.perf_counter() - t0)
        args.out.mkdir(parents=True, exist_ok=True)
        (args.out / "capability.json").write_text(json.dumps(finite(result), indent=1), encoding="utf-8")
        files = ["capability.json"]
        if not args.no_plots:
            files.append(plot(result, directions, args.out / "capability_l3.png").name)
        for name, c in result["cases"].items():
            vals = c["holds"] if site is not None else c["dp_number"]
            print(f"{name:<12} " + " ".join(f"{'-' if v is None else ('y' if v is True else 'n' if v is False else v):>3}"
                                             for v in vals))
        print(f"wrote {', '.join(files)} to {args.out} in {result['elapsed_s']:.1f} s")
        return 0
    except StaticToolError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())

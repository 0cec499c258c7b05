"""``./dp make-hidden --effect NAME [--thruster T] [--param KEY=VALUE …] --seed S --out DIR``:
stand-like bags from a truth model that has an effect the baseline model lacks.

Writes ``DIR/baseline.yaml`` (``base:`` the vessel file, nothing added), ``DIR/truth.yaml`` (the
same plus the hidden effect in its ``effects:`` section) and ``DIR/runs/run_NN/``, each a stand bag
(rosbag2 directory, wall-clock stamps with jitter, invalid frames, no simulator topics:
:mod:`dp_nodes.bags.stand`) of an excitation run: every thruster's rpm switched between random
levels (sim_plant.validation.synthetic.prbs_setpoints) with the azimuths fixed at a different pair
of angles in each run, as the stand fixes them before a run (``--rpm-fraction``: how hard). Beside the hidden effect the truth
has an unmodelled slowly varying disturbance (sim_plant.validation.synthetic.STAND_DISTURBANCE,
``--disturbance 0`` switches it off): no model of the library explains it, as on the real stand.
``--effect none`` hides nothing (the clean case). Deterministic in ``--seed``.
``DIR/hidden.json`` says what is hidden (for scoring; a user diagnosing the bags does not read it).
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from dataclasses import dataclass
from pathlib import Path

from sim_plant.config import load_plant_model
from sim_plant.effects import REGISTRY, apply_effects
from sim_plant.validation.synthetic import AZIMUTH_PAIRS, STAND_DISTURBANCE, SlowDisturbance, excitation_runs
from static_tool.errors import InputError
from static_tool.fields import FieldReader, dump_yaml, read_yaml

from ..bags.stand import write_stand_bag

#: ``--effect none``: the clean case, nothing hidden
NONE = "none"
#: make-hidden's default rpm levels, as a share of each drive's maximum (the shipped cases set their own)
DEFAULT_RPM_FRACTION = 0.6
DEFAULT_VESSEL = Path(__file__).resolve().parents[3] / "static_tool" / "vessels" / "msv_1to36_cfd.yaml"


def _params(items: list[str]) -> dict[str, float]:
    out = {}
    for item in items:
        key, sep, value = item.partition("=")
        try:
            out[key] = float(value)
        except ValueError:
            raise InputError("argument", "--param", item, "expected KEY=NUMBER") from None
        if not sep:
            raise InputError("argument", "--param", item, "expected KEY=NUMBER")
    return out


#: The shipped cases (bags/hidden/cases.yaml) and where they are written.
CASES_FILE = Path(__file__).resolve().parents[3] / "bags" / "hidden" / "cases.yaml"


@dataclass(frozen=True)
class HiddenCase:
    """One shipped case: make-hidden's arguments, and what diagnose should name first (the effect,
    ``effect:thruster``, or for a confounded case any of its class)."""

    name: str
    effect: str
    thruster: str | None
    params: dict[str, float]
    seed: int
    runs: int
    duration_s: float
    pairs: tuple[tuple[float, float], ...]
    answer: tuple[str, ...]
    rpm_fraction: float = DEFAULT_RPM_FRACTION
    #: the last ``held_out`` runs are not diagnosed: the refit's prediction error is judged on them
    held_out: int = 1
    #: the baseline model the case's truth adds its effect to
    vessel: Path = DEFAULT_VESSEL

    @property
    def directory(self) -> Path:
        return CASES_FILE.parent / self.name


def load_cases(path: Path = CASES_FILE) -> tuple[HiddenCase, ...]:
    """The cases of ``path`` (bags/hidden/cases.yaml); errors name the file, field and value."""
    raw, source = read_yaml(path)
    r = FieldReader(source)
    top = r.mapping(raw, "")
    r.check_keys(top, "", {"cases", "defaults"})
    defaults = r.section(top.get("defaults"), "defaults", {"runs", "duration_s", "rpm_fraction", "held_out", "vessel"})
    vessel = DEFAULT_VESSEL
    if "vessel" in defaults:
        vessel = (path.parent / r.text(defaults, "vessel", "defaults")).resolve()
        if not vessel.is_file():
            raise r.fail("defaults.vessel", defaults["vessel"], f"file not found ({vessel})")
    held = int(r.number(defaults, "held_out", "defaults", default=1.0, positive=True))
    runs = int(r.number(defaults, "runs", "defaults", default=4.0, positive=True))
    duration = r.number(defaults, "duration_s", "defaults", default=90.0, positive=True)
    fraction = _fraction(r, defaults, "defaults", DEFAULT_RPM_FRACTION)
    out = []
    for name, entry in r.mapping(top.get("cases"), "cases").items():
        where = f"cases.{name}"
        c = r.section(entry, where, {"effect", "thruster", "params", "pairs", "seed", "answer", "runs", "duration_s",
                                     "rpm_fraction", "held_out"})
        effect = r.text(c, "effect", where)
        thruster = r.text(c, "thruster", where) if "thruster" in c else None
        # the parameters' names and ranges are the effect's to check (make_hidden does)
        params = {k: r.check_number(v, f"{where}.params.{k}")
                  for k, v in r.mapping(c.get("params", {}), f"{where}.params").items()}
        pairs = tuple(_read_pair(r, f"{where}.pairs", p) for p in r.items(c, "pairs", where, required=False))
        pairs = pairs or AZIMUTH_PAIRS
        label = effect if thruster is None else f"{effect}:{thruster}"
        answer = tuple(str(a) for a in r.items(c, "answer", where, required=False)) or ((label,) if effect != NONE else ())
        n = int(r.number(c, "runs", where, default=float(runs), positive=True))
        h = int(r.number(c, "held_out", where, default=float(held), positive=True))
        if h >= n:
            raise r.fail(f"{where}.held_out", h, f"must leave runs to diagnose (runs: {n})")
        out.append(HiddenCase(str(name), effect, thruster, params, int(r.number(c, "seed", where)), n,
                              r.number(c, "duration_s", where, default=duration, positive=True), pairs, answer,
                              _fraction(r, c, where, fraction), h, vessel))
    return tuple(out)


def _fraction(r: FieldReader, m: dict[str, object], where: str, default: float) -> float:
    f = r.number(m, "rpm_fraction", where, default=default, positive=True)
    if f > 1.0:
        raise r.fail(f"{where}.rpm_fraction", f, "must be at most 1 (of the maximum rpm)")
    return f


def _read_pair(r: FieldReader, where: str, value: object) -> tuple[float, float]:
    if not isinstance(value, list) or len(value) != 2:
        raise r.fail(where, value, "expected [DEG, DEG]")
    return r.check_number(value[0], where), r.check_number(value[1], where)


def write_case(case: HiddenCase, out: Path | None = None) -> dict[str, object]:
    """make-hidden of one case, into ``out`` (default: its directory beside cases.yaml)."""
    return make_hidden(case.effect, case.thruster, case.params, case.seed, out or case.directory, vessel=case.vessel,
                       runs=case.runs, duration_s=case.duration_s, pairs=case.pairs, rpm_fraction=case.rpm_fraction)


def _pair(text: str) -> tuple[float, float]:
    parts = text.split(",")
    try:
        a, b = (float(x) for x in parts)
    except ValueError:
        raise InputError("argument", "--pairs", text, "expected two angles in degrees, DEG,DEG") from None
    return a, b


def make_hidden(effect: str, thruster: str | None, params: dict[str, float], seed: int, out: Path, *,
                vessel: Path = DEFAULT_VESSEL, runs: int = 4, duration_s: float = 180.0,
                disturbance: SlowDisturbance = STAND_DISTURBANCE,
                pairs: tuple[tuple[float, float], ...] = AZIMUTH_PAIRS,
                rpm_fraction: float = DEFAULT_RPM_FRACTION) -> dict[str, object]:
    """Write the dataset (see the module docstring); returns what ``hidden.json`` holds."""
    if not 0.0 < rpm_fraction <= 1.0:
        raise InputError("argument", "--rpm-fraction", f"{rpm_fraction:g}", "must be in (0, 1]")
    if effect != NONE and effect not in REGISTRY:
        raise InputError("argument", "--effect", effect, f"must be one of {', '.join(REGISTRY)} or {NONE}")
    if effect == NONE and (thruster or params):
        raise InputError("argument", "--effect", effect, "hides nothing: it takes no --thruster or --param")
    baseline = load_plant_model(vessel)
    entries: list[dict[str, object]] = []
    truth = baseline
    if effect != NONE:
        try:
            setting = REGISTRY[effect].setting(thruster, **params)
        except ValueError as exc:
            raise InputError("argument", "--param", " ".join(f"{k}={v:g}" for k, v in params.items()), str(exc)) from None
        truth = apply_effects(baseline, [setting])  # checks the thruster too
        entries.append({"name": effect, **({"thruster": thruster} if thruster else {}),
                        **{p.key: params.get(p.key, p.default) for p in REGISTRY[effect].parameters}})
    out.mkdir(parents=True, exist_ok=False)
    base = os.path.relpath(vessel.resolve(), out.resolve())  # the dataset moves with the repository
    (out / "baseline.yaml").write_text(dump_yaml({"base": base}), encoding="utf-8")
    (out / "truth.yaml").write_text(dump_yaml({"base": base, **({"effects": entries} if entries else {})}),
                                    encoding="utf-8")
    written = []
    for k, run in enumerate(excitation_runs(truth, runs, duration_s, seed, disturbance=disturbance, pairs=pairs,
                                            rpm_fraction=rpm_fraction)):
        bag = write_stand_bag(run, out / "runs" / run.name, epoch_s=1.765e9 + 3600.0 * k, split_s=60.0)
        written.append(str(bag.relative_to(out)))
    info: dict[str, object] = {"effect": entries[0] if entries else None, "seed": seed, "vessel": base,
                               "runs": written, "duration_s": duration_s, "rpm_fraction": rpm_fraction,
                               "disturbance": {"force_n": disturbance.force_n, "moment_nm": disturbance.moment_nm,
                                               "time_constant_s": disturbance.time_constant_s},
                               "azimuth_pairs_deg": [list(pairs[k % len(pairs)]) for k in range(runs)]}
    (out / "hidden.json").write_text(json.dumps(info, indent=1), encoding="utf-8")
    return info


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="./dp make-hidden", description=__doc__.split("\n\n")[0])
    p.add_argument("--effect", required=True, help=f"one of {', '.join(REGISTRY)}, or {NONE}")
    p.add_argument("--thruster", default=None, help="for a per-thruster effect")
    p.add_argument("--param", action="append", default=[], metavar="KEY=VALUE", help="the effect's parameters")
    p.add_argument("--seed", type=int, required=True)
    p.add_argument("--out", type=Path, required=True)
    p.add_argument("--vessel", type=Path, default=DEFAULT_VESSEL, help="the baseline model (default: the MSV 1:36, CFD)")
    p.add_argument("--runs", type=int, default=4)
    p.add_argument("--duration", type=float, default=180.0, help="seconds per run")
    p.add_argument("--rpm-fraction", type=float, default=DEFAULT_RPM_FRACTION, metavar="F",
                   help="the PRBS's rpm levels within ±F of each drive's maximum (default %(default)g)")
    p.add_argument("--disturbance", type=float, default=1.0, metavar="SCALE",
                   help=f"the unmodelled slow disturbance, times {STAND_DISTURBANCE.force_n:g} N / "
                        f"{STAND_DISTURBANCE.moment_nm:g} N·m over {STAND_DISTURBANCE.time_constant_s:g} s (0: none)")
    p.add_argument("--pairs", action="append", default=[], metavar="DEG,DEG",
                   help="the first two azimuths' fixed angles, one pair per run (repeat; cycled); default: "
                        + " ".join(f"{a:g},{b:g}" for a, b in AZIMUTH_PAIRS))
    args = p.parse_args(argv)
    try:
        pairs = tuple(_pair(text) for text in args.pairs) or AZIMUTH_PAIRS
        if not args.disturbance >= 0.0:
            raise InputError("argument", "--disturbance", f"{args.disturbance:g}", "must be 0 or more")
        dist = SlowDisturbance(STAND_DISTURBANCE.force_n * args.disturbance, STAND_DISTURBANCE.moment_nm * args.disturbance,
                               STAND_DISTURBANCE.time_constant_s)
        info = make_hidden(args.effect, args.thruster, _params(args.param), args.seed, args.out, vessel=args.vessel,
                           runs=args.runs, duration_s=args.duration, disturbance=dist, pairs=pairs,
                           rpm_fraction=args.rpm_fraction)
    except (InputError, FileExistsError) as exc:
        print(f"./dp make-hidden: {exc}", file=sys.stderr)
        return 2
    print(f"./dp make-hidden: {len(info['runs'])} runs in {args.out}/runs, baseline {args.out}/baseline.yaml "  # type: ignore[arg-type]
          f"(what the truth hides: {args.out}/hidden.json)")
    return 0


if __name__ == "__main__":
    sys.exit(main())

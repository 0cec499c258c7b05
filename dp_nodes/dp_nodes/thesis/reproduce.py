"""The dissertation's results reproduced: Table 7.4 (the stand's tests) and Tables 8.2–8.4 (static
Level 2-site, Level 3-site with PID and with MPC, the experiment) beside the thesis' numbers.

- **Table 7.4**: every shipped stand scenario (test21 … test30) in-process as on the stand (PID, the
  fixed-angle allocation of Eqs. 7.1–7.3, its observer setting), the true footprint over the realisation.
- **Tables 8.2–8.4**: the three conditions (current, short wave, long wave: the scenarios of
  tests 21, 29 and 30) as the thesis' simulator ran them: QP allocation (Eqs. 5.22–5.24) with the
  PID and with the MPC (``controller.method``), an ideal position reference (:data:`LEVEL3`), the
  wave drift held at its mean (:data:`THESIS_DRIFT`); the same with the slowly varying drift; the
  Level 2-site static total thrust from static_tool with the stand's site file
  (``static_tool/sites``) at the scenario's environment direction (90°); f_dyn = T_dyn / T_stat
  (Eq. 8.8) with T_dyn the summed mean thrust magnitudes over the realisation (Eqs. 8.5–8.6).
  The "stand profile" row runs the same scenario as the stand ran it (PID, fixed angles).

The thesis' numbers are read from ``dissertation.yaml`` beside this module. Its Tables 8.2–8.4 are
full scale; they are converted with the vessel's Froude scales (force ÷ λ³ρ_s/ρ_f, length ÷ λ).
Exposure: the scenarios' realisations (165 s, 200 s, 200 s at model scale) against the thesis'
2:45, 3:18 and 2:48.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from static_tool.environment import load_site
from static_tool.fields import read_yaml
from static_tool.sweep import CapabilityOptions, capability
from static_tool.vessel import Vessel

from ..config.scenario import Scenario, load_scenario
from ..loop.inprocess import record_indicators, run_inprocess

REFERENCE = Path(__file__).resolve().with_name("dissertation.yaml")
SITES = Path(__file__).resolve().parents[3] / "static_tool" / "sites"
#: A Level 3 simulation as the thesis' simulator ran it: an ideal position reference (no motion-capture
#: noise or dropouts; the PID's derivative on a noisy estimate triples its mean thrust, docs/level3.md)
LEVEL3 = ["allocation.method=qp", "qualisys.position_noise_m=0", "qualisys.heading_noise_deg=0",
          "qualisys.dropout_probability=0"]
#: ... and its wave load: the second order held at its mean drift (Eq. 3.13, "assumed constant in
#: time"); added where the scenario has waves
THESIS_DRIFT = "environment.waves.drift=mean"
#: overrides of the dynamic methods of Tables 8.2–8.4 (the thesis' simulator), the same with the
#: slowly varying drift that DNV-ST-0111 asks of a Level 3 simulation (wave conditions only), and
#: the stand's own profile (as the scenario is)
METHODS = {"pid": LEVEL3, "mpc": [*LEVEL3, "controller.method=mpc"],
           "pid_slow_drift": LEVEL3, "mpc_slow_drift": [*LEVEL3, "controller.method=mpc"], "stand_profile": []}
LABELS = {"pid": "L3 PID", "mpc": "L3 MPC", "pid_slow_drift": "L3 PID +slow", "mpc_slow_drift": "L3 MPC +slow",
          "stand_profile": "stand profile"}


def method_overrides(method: str, scenario: Scenario) -> list[str] | None:
    """The overrides of ``method`` (:data:`METHODS`) for ``scenario``; None where the method does
    not apply (slowly varying drift without waves)."""
    waves = scenario.environment.waves is not None
    if method.endswith("_slow_drift"):
        return METHODS[method] if waves else None
    if method in ("pid", "mpc") and waves:
        return [*METHODS[method], THESIS_DRIFT]
    return METHODS[method]


@dataclass(frozen=True)
class RunResult:
    """One closed-loop run: true footprint over the realisation [m, deg], RMS [m, deg], kept, the
    total mean thrust [N] and per thruster mean thrust [N] and power [W]."""

    r_max_m: float
    dpsi_max_deg: float
    rms_r_m: float
    rms_dpsi_deg: float
    kept: bool
    t_total_n: float
    mean_thrust_n: list[float]
    mean_power_w: list[float]
    realisation_s: float


def run_case(scenario: Scenario) -> RunResult:
    """The scenario in-process (the nodes' runners, lockstep), evaluated as the summary does."""
    truth, forces = record_indicators(run_inprocess(scenario).arrays(), scenario.evaluation)
    return RunResult(truth.radius_max_m, math.degrees(truth.heading_error_max_rad), truth.rms_radius_m,
                     math.degrees(truth.rms_heading_error_rad), truth.within_limits, forces.total_thrust_n,
                     forces.mean_thrust_n.tolist(), forces.mean_power_w.tolist(), truth.duration_s)


@dataclass(frozen=True)
class StaticResult:
    """Level 2-site at the scenario's direction: total thrust [N], per thruster thrust [N] and
    power [W] at the site, the site factor held, at the vessel file's scale."""

    t_total_n: float
    thrust_n: list[float]
    power_w: list[float]
    factor_held: float


def static_case(vessel: Vessel, site_file: Path, direction_deg: float) -> StaticResult:
    site = load_site(site_file)
    res = capability(vessel, CapabilityOptions(level="2-site", site=site, directions_deg=(direction_deg,)))
    d = res.cases["intact"].directions[0]
    thrust = [t.thrust_n for t in d.allocation.thrusters]
    return StaticResult(float(sum(thrust)), thrust, [1e3 * t.power_kw for t in d.allocation.thrusters], d.fraction)


def environment_direction_deg(scenario: Scenario) -> float:
    """Where the scenario's waves or current come from, clockwise from the bow at the reference
    heading [deg] (the static tool's convention): 90 for the stand's beam tests."""
    env = scenario.environment
    if env.waves is not None:
        going = env.waves.going_to_rad
    else:
        vx, vy = env.water_velocity_tank_m_s  # the current relative to the carriage (towing makes it)
        going = math.atan2(vy, vx)
    # "from" = going + 180°, relative to the heading, counted clockwise
    rel = math.degrees(going + math.pi - scenario.reference_eta[2])
    return float((-rel) % 360.0)


def reproduce(stand_tests: bool = True, conditions: tuple[str, ...] | None = None) -> dict[str, Any]:
    """Every run and the thesis' numbers, at model scale (see the module doc); ``conditions``: a
    subset of current, short_wave, long_wave (None: all)."""
    raw, source = read_yaml(REFERENCE)
    assert isinstance(raw, dict)
    out: dict[str, Any] = {"stand_tests": {}, "conditions": {}}
    if stand_tests:
        for name, ref in raw["stand_tests"].items():
            r = run_case(load_scenario(name))
            out["stand_tests"][name] = {"thesis": ref, "simulated": r.__dict__}
    for cond, ref in raw["conditions"].items():
        if conditions is not None and cond not in conditions:
            continue
        base = load_scenario(ref["scenario"])
        vessel = base.vessel
        f_scale, l_scale = vessel.force_scale, vessel.scale
        direction = environment_direction_deg(base)
        st = static_case(vessel, SITES / ref["site"], direction)
        entry: dict[str, Any] = {"scenario": ref["scenario"], "direction_deg": direction,
                                 "static": {**st.__dict__, "thesis_t_total_n": 1e3 * ref["static_t_total_kn"] / f_scale},
                                 "methods": {}}
        for method in METHODS:
            overrides = method_overrides(method, base)
            if overrides is None:
                continue
            r = run_case(load_scenario(ref["scenario"], overrides=overrides))
            thesis = ref.get("experiment" if method == "stand_profile" else method.removesuffix("_slow_drift"))
            model_thesis = None if thesis is None else {
                "t_total_n": 1e3 * thesis["t_total_kn"] / f_scale, "f_dyn": thesis["f_dyn"],
                "r_m": thesis["r_m"] / l_scale, "dpsi_deg": thesis["dpsi_deg"], "kept": thesis["kept"],
                "rms_r_m": thesis["rms_r_m"] / l_scale, "rms_dpsi_deg": thesis["rms_dpsi_deg"]}
            entry["methods"][method] = {"simulated": {**r.__dict__, "f_dyn": r.t_total_n / st.t_total_n},
                                        "thesis": model_thesis}
        out["conditions"][cond] = entry
    out["reference"] = source
    return out


def tables(result: dict[str, Any]) -> str:
    """Tables 7.4 and 8.2–8.4 as text: ours beside the thesis' (model scale), with the differences."""
    lines = []
    if result["stand_tests"]:
        lines += ["Table 7.4 (the stand's tests; ours: in-process, PID + fixed angles as on the stand), model scale",
                  f"{'test':<8}{'r_max sim':>10}{'stand':>8}{'dpsi sim':>10}{'stand':>8}  {'kept sim/stand':<15}"]
        for name, e in result["stand_tests"].items():
            s, t = e["simulated"], e["thesis"]
            lines.append(f"{name:<8}{s['r_max_m']:>10.3f}{t['r_m']:>8.2f}{s['dpsi_max_deg']:>10.1f}{t['dpsi_deg']:>8.1f}  "
                         f"{_yn(s['kept'])}/{_yn(t['kept'])}")
        lines.append("")
    lines += ["Tables 8.2-8.4 (model scale; thesis full-scale values converted), T in N, r in m, dpsi in deg",
              f"{'condition':<11}{'method':<14}{'T_total':>8}{'thesis':>8}{'f_dyn':>7}{'thesis':>7}{'diff':>7}"
              f"{'r_max':>8}{'thesis':>8}{'dpsi':>7}{'thesis':>7}{'RMS_r':>8}{'thesis':>8}  kept"]
    for cond, e in result["conditions"].items():
        st = e["static"]
        lines.append(f"{cond:<11}{'L2-site':<14}{st['t_total_n']:>8.3f}{st['thesis_t_total_n']:>8.3f}"
                     f"{'':>7}{'':>7}{'':>7}  (site factor held {st['factor_held']:.2f})")
        for method, m in e["methods"].items():
            s, t = m["simulated"], m["thesis"]
            label = LABELS[method]
            tt = t or {}
            diff = "" if not t else f"{s['f_dyn'] - t['f_dyn']:+7.2f}"
            lines.append(f"{'':<11}{label:<14}{s['t_total_n']:>8.3f}{_f(tt.get('t_total_n'), 8, 3)}"
                         f"{s['f_dyn']:>7.2f}{_f(tt.get('f_dyn'), 7, 2)}{diff:>7}"
                         f"{s['r_max_m']:>8.3f}{_f(tt.get('r_m'), 8, 3)}{s['dpsi_max_deg']:>7.1f}"
                         f"{_f(tt.get('dpsi_deg'), 7, 1)}{s['rms_r_m']:>8.3f}{_f(tt.get('rms_r_m'), 8, 3)}  "
                         f"{_yn(s['kept'])}" + (f"/{_yn(t['kept'])}" if t else ""))
    lines.append("L3 PID/MPC: the thesis' simulator (QP, ideal position, mean wave drift, Eq. 3.13); "
                 "+slow: with the slowly varying drift DNV-ST-0111 asks for;")
    lines.append("stand profile: the scenario as the stand ran it, beside the experiment's numbers (Tables 8.2-8.4)")
    return "\n".join(lines)


def _yn(v: bool) -> str:
    return "yes" if v else "no"


def _f(v: float | None, width: int, digits: int) -> str:
    return f"{'-':>{width}}" if v is None else f"{v:>{width}.{digits}f}"

"""One cell of a DNV-ST-0111 Level 3 / 3-site capability sweep: a closed-loop run of the vessel
in one environment (a DP number of Table 2-1, or the site) from one direction, with one controller
and one failure case, judged by its footprint. Pure: the nodes' runners in-process (dp_nodes.loop).

Environment (at the vessel's scale, Froude: speeds ÷ √λ, Hs ÷ λ, Tp ÷ √λ): wind, waves (JONSWAP,
γ 3.3) and current all come from the cell's direction α (from, clockwise from the bow, as the
static tool's), built up over the dissertation's build-up time 3·(1 + |sin α| + (U/U₁₁)²) min at
full scale (U the wind speed; ÷ √λ at model scale), then held for the exposure (DNV: 3 h full
scale, 30 min at 1:36). The vessel starts at rest at the reference, heading 0 (so the environment
comes from −α in the tank). The position reference is ideal (no motion-capture noise: a Level 3
simulation judges the vessel and its control, not the stand's sensor). The allocation is the
simulator's QP (Eqs. 5.22–5.24).

Kept: the true footprint over the exposure (after the build-up) within the radius and heading
limits (DNV Table 7.3 at model scale: 0.14 m, 3°). A failure case loses its thruster at the end
of the build-up (a drive fault: the transient is in the exposure).

A lost cell ends where it is lost: at the first true pose of the exposure outside a limit (or not
finite) the verdict is settled, since the footprint is a maximum, so the rest of the exposure is
not run (``lost_at_s``; its r_max, Δψ_max, RMS and T_dyn are over the exposure up to that pose).
``full_exposure`` runs a lost cell to its end, for its statistics.
"""

from __future__ import annotations

import hashlib
import json
import math
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np

from static_tool import dnv_tables as T
from static_tool.environment import dp_environment, load_site
from static_tool.fields import read_yaml

from ..config.scenario import Scenario, scenario_from_mapping
from ..loop.inprocess import record_indicators, run_inprocess

#: DNV-ST-0111 Level 3 exposure at full scale [s] (dissertation Table 7.3: 180 min, 30 min at 1:36)
EXPOSURE_FULL_S = 3.0 * 3600.0
RADIUS_LIMIT_FULL_M = 5.0
HEADING_LIMIT_DEG = 3.0
GAMMA = 3.3


@dataclass(frozen=True)
class CellSpec:
    """What one cell runs: the vessel file, the direction α [deg], the DP number (None with a
    site file), the controller, the lost thruster (None: intact), the exposure and limits at the
    vessel's scale, the seed of its waves, and whether a lost cell runs to the exposure's end."""

    vessel: str
    direction_deg: float
    dp_number: int | None
    site: str | None
    controller: str
    failed: str | None
    exposure_s: float
    radius_limit_m: float
    heading_limit_deg: float
    seed: int
    full_exposure: bool = False

    def key(self) -> str:
        """Hash of everything the result depends on: the spec and the bytes of the vessel file,
        its ``base:`` chain and the site file (a changed file is a new cell)."""
        h = hashlib.sha256(json.dumps(asdict(self), sort_keys=True).encode())
        for _, data in _input_files(Path(self.vessel)):
            h.update(data)
        if self.site:
            h.update(Path(self.site).read_bytes())
        return h.hexdigest()[:24]


def _input_files(vessel: Path) -> list[tuple[Path, bytes]]:
    """The vessel file and its ``base:`` chain, each with its bytes."""
    out: list[tuple[Path, bytes]] = []
    p = vessel.resolve()
    while p not in [q for q, _ in out]:
        data = p.read_bytes()
        out.append((p, data))
        base = _base_of(p, data)
        if not base:
            break
        p = (p.parent / base).resolve()
    return out


_BASES: dict[tuple[Path, str], str | None] = {}


def _base_of(path: Path, data: bytes) -> str | None:
    """The ``base:`` a vessel file names, parsed once per content (a sweep asks for the keys of
    hundreds of cells)."""
    version = (path, hashlib.sha256(data).hexdigest())
    if version not in _BASES:
        raw, _ = read_yaml(path)
        base = raw.get("base") if isinstance(raw, dict) else None
        _BASES[version] = str(base) if base else None
    return _BASES[version]


@dataclass(frozen=True)
class CellResult:
    """A cell's outcome: kept, true footprint over the exposure [m, deg], RMS, the summed mean
    thrust T_dyn [N], the build-up [s], the environment at the vessel's scale, and the time [s]
    at which a lost cell was ended (None: it ran to its end; see the module doc)."""

    key: str
    direction_deg: float
    dp_number: int | None
    failed: str | None
    kept: bool
    r_max_m: float
    dpsi_max_deg: float
    rms_r_m: float
    rms_dpsi_deg: float
    t_dyn_n: float
    buildup_s: float
    environment: dict[str, float]
    lost_at_s: float | None = None


def environment(spec: CellSpec, scale: float) -> dict[str, float]:
    """Wind speed, Hs, Tp, current of the cell at the vessel's scale (Froude from full scale)."""
    if spec.site is not None:
        env = load_site(spec.site).environment(scale)
    else:
        assert spec.dp_number is not None
        env = dp_environment(float(spec.dp_number))
    root = math.sqrt(scale)
    return {"wind_m_s": env.wind_speed_m_s / root, "hs_m": env.hs_m / scale, "tp_s": env.tp_s / root,
            "current_m_s": env.current_m_s / root, "wind_full_m_s": env.wind_speed_m_s}


def buildup_s(direction_deg: float, wind_full_m_s: float, scale: float) -> float:
    """3·(1 + |sin α| + (U/U₁₁)²) min at full scale, ÷ √λ [s] (the dissertation's prototype)."""
    u11 = float(T.WIND_SPEED_M_S[-1])
    return 180.0 * (1.0 + abs(math.sin(math.radians(direction_deg))) + (wind_full_m_s / u11) ** 2) / math.sqrt(scale)


def scenario(spec: CellSpec) -> tuple[Scenario, float, dict[str, float]]:
    """The cell as a scenario (validated like a scenario file), its build-up [s] and environment."""
    from static_tool.vessel import load_vessel

    scale = load_vessel(spec.vessel).scale
    env = environment(spec, scale)
    ramp = buildup_s(spec.direction_deg, env["wind_full_m_s"], scale)
    frm = (-spec.direction_deg) % 360.0  # heading 0: from = ψ − α, counter-clockwise from tank +x
    e: dict[str, Any] = {"ramp_time_s": ramp,
                         "current": {"speed_m_s": env["current_m_s"], "direction_deg": (frm + 180.0) % 360.0},
                         "wind": {"speed_m_s": env["wind_m_s"], "direction_deg": frm}}
    if env["hs_m"] > 0.0:
        e["waves"] = {"hs_m": env["hs_m"], "tp_s": env["tp_s"], "gamma": GAMMA, "direction_deg": frm,
                      "seed": spec.seed}
    raw: dict[str, Any] = {
        "name": f"Level 3 cell: {spec.direction_deg:g} deg, "
                + (f"DP {spec.dp_number}" if spec.site is None else f"site {Path(spec.site).name}")
                + ("" if spec.failed is None else f", {spec.failed} lost"),
        "vessel": str(Path(spec.vessel).resolve()),
        "duration_s": ramp + spec.exposure_s,
        "seed": spec.seed,
        "initial": {"x_m": 0.0, "y_m": 0.0, "heading_deg": 0.0},
        "environment": e,
        "qualisys": {"position_noise_m": 0.0, "heading_noise_deg": 0.0, "dropout_probability": 0.0},
        "controller": {"method": spec.controller},
        "allocation": {"method": "qp"},
        "evaluation": {"start_s": ramp, "radius_limit_m": spec.radius_limit_m,
                       "heading_limit_deg": spec.heading_limit_deg},
    }
    if spec.failed is not None:
        raw["drive_faults"] = [{"thruster": spec.failed, "at_s": ramp}]
    return scenario_from_mapping(raw, f"level 3 cell {spec.key()}", Path(spec.vessel).parent), ramp, env


def run_cell(spec: CellSpec) -> CellResult:
    """Run one cell (any process: a local worker or a Dask worker)."""
    sc, ramp, env = scenario(spec)
    run = run_inprocess(sc, until_lost=None if spec.full_exposure else sc.evaluation)
    rec = run.arrays()
    truth, forces = record_indicators(rec, sc.evaluation)
    kept = truth.within_limits and bool(np.all(np.isfinite(rec["eta_truth"])))
    if kept and run.lost_at_s is not None:  # the stop and the indicators disagree on one pose
        raise RuntimeError(f"cell {spec.key()}: ended as lost at {run.lost_at_s} s but its footprint is kept")
    return CellResult(spec.key(), spec.direction_deg, spec.dp_number, spec.failed, kept,
                      truth.radius_max_m, math.degrees(truth.heading_error_max_rad), truth.rms_radius_m,
                      math.degrees(truth.rms_heading_error_rad), forces.total_thrust_n, ramp,
                      {k: v for k, v in env.items() if k != "wind_full_m_s"}, run.lost_at_s)

"""The scenario file: one run of the stand (vessel, sea state, pose, controller, allocation, limits).

Read and validated completely by :func:`load_scenario` before any process starts: every error names
the file, the field and the value. Pure Python (no rclpy). Angles are degrees in the file and
radians inside; positions and headings are in the tank frame (x along the tank, y to port of it
seen from the carriage, z up, ψ counter-clockwise from +x).
"""

from __future__ import annotations

import copy
import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import yaml
from numpy.typing import NDArray

from sim_plant.environment import EnvironmentSpec
from static_tool.errors import InputError
from static_tool.fields import FieldReader, dump_yaml, parse_yaml, read_yaml
from static_tool.vessel import Vessel, builtin_vessel_path, load_vessel

from ..core.excitation import Excitation
from ..core.failsafe import FailSafeParams
from ..core.indicators import IndicatorParams
from ..core.mpc import MpcParams
from ..core.observer import ObserverParams
from ..core.pid import PidParams
from . import sections
from .excitation import read_excitation

Array = NDArray[np.float64]
SCENARIO_DIR = Path(__file__).with_name("scenarios")
_TOP = {"name", "description", "vessel", "duration_s", "seed", "initial", "reference", "environment", "qualisys",
        "observer", "controller", "allocation", "failed_thrusters", "drive_faults", "evaluation", "excitation", "failsafe",
        "emulated_stand"}


@dataclass(frozen=True)
class QualisysParams:
    """The motion-capture model: 10 Hz frames of the truth with seeded white noise, a latency
    (the frame shows the vessel ``latency_s`` before it is published), random dropouts (a frame
    without the rigid body: published with ``valid = false`` and NaN pose, as QTM reports it), and
    outages: windows in which every frame is lost (markers covered, QTM stalled) -- the fail-safe
    tests' marker losses, the same in the simulator and on the emulated stand."""

    position_noise_m: float = 0.0005
    heading_noise_rad: float = math.radians(0.05)
    latency_s: float = 0.0
    dropout_probability: float = 0.0
    outages_s: tuple[tuple[float, float], ...] = ()  # [start, end) windows of lost markers [s of run time]


@dataclass(frozen=True)
class DriveFault:
    """A drive that faults during the run (``drive_faults: [{thruster: Thr1, at_s: 30}]``): from
    ``at_s`` [s of run time] it reports ``FAULT_DRIVE`` and its rpm runs down to zero (the
    simulator's drive, the emulated ACS's), whatever it is told -- the fail-safe test of the
    allocator dropping the unit."""

    thruster: str
    at_s: float


@dataclass(frozen=True)
class EmulatedStandFaults:
    """Link faults that only the emulated stand can stage (``emulated_stand:`` section; the
    simulator has no links to lose), timed like the marker losses from the first frame [s]:
    ``qtm_disconnects_s`` -- QTM drops every client at these times; ``acs_silences_s`` --
    [start, seconds]: the ACS answers nothing for that long (a Modbus timeout)."""

    qtm_disconnects_s: tuple[float, ...] = ()
    acs_silences_s: tuple[tuple[float, float], ...] = ()


@dataclass(frozen=True)
class Scenario:
    name: str
    source: str
    vessel_path: Path
    vessel: Vessel
    duration_s: float
    seed: int
    initial_eta: Array
    reference_eta: Array
    environment: EnvironmentSpec
    qualisys: QualisysParams
    observer: ObserverParams
    controller: PidParams
    allocation: sections.AllocationSettings
    failed_thrusters: tuple[str, ...]
    evaluation: IndicatorParams  # reference, limits, window
    raw: dict[str, Any]   # the scenario as run (scenario_from_mapping): overrides applied, vessel path absolute
    excitation: Excitation = Excitation()  # reference steps, azimuth schedule, manual thrust (config.excitation)
    failsafe: FailSafeParams = FailSafeParams()  # the controller's reaction to a lost position (core.failsafe)
    drive_faults: tuple[DriveFault, ...] = ()  # drives that fault mid-run (the allocator drops them)
    emulated_stand: EmulatedStandFaults = EmulatedStandFaults()  # link faults on the emulated stand
    mpc: MpcParams | None = None  # controller.method mpc: the MPC's model and tuning (None: the PID)

    @property
    def thruster_names(self) -> tuple[str, ...]:
        return tuple(t.name for t in self.vessel.thrusters)


def resolve_scenario(name_or_path: str | Path) -> Path:
    """A path, or the name of a shipped scenario (``test21`` … ``test30``, ``excite_*``)."""
    p = Path(name_or_path)
    if p.suffix in (".yaml", ".yml") or p.exists():
        return p
    builtin = SCENARIO_DIR / f"{name_or_path}.yaml"
    if builtin.is_file():
        return builtin
    have = ", ".join(sorted(f.stem for f in SCENARIO_DIR.glob("*.yaml")))
    raise InputError("argument", "SCENARIO", str(name_or_path), f"no such file or shipped scenario (have {have})")


def _shipped_vessel(value: str) -> Path | None:
    """The file of a shipped vessel's name (a vessel of static_tool/vessels), else None."""
    shipped = builtin_vessel_path("msv_1to36").parent / f"{value}.yaml"
    return shipped if "/" not in value and shipped.is_file() else None


def apply_overrides(raw: dict[str, Any], overrides: Sequence[str], source: str, *,
                    cwd: Path | None = None) -> dict[str, Any]:
    """``key.sub=value`` assignments (value parsed as YAML, as the files are) on a copy of the scenario mapping.

    A relative vessel path given here (``vessel=REL/PATH.yaml``, typed on the command line) is made
    absolute against ``cwd`` (default: the working directory), where the user typed it; one
    written in the scenario file stays relative to the file's folder (:func:`scenario_from_mapping`).
    """
    out = copy.deepcopy(raw)
    for item in overrides:
        if "=" not in item:
            raise InputError("argument", "--set", item, "expected KEY=VALUE, e.g. allocation.method=qp")
        key, text = item.split("=", 1)
        parts = key.strip().split(".")
        node = out
        for part in parts[:-1]:
            if not isinstance(node.get(part), dict):
                node[part] = {}
            node = node[part]
        try:
            value = parse_yaml(text)
        except yaml.YAMLError as exc:
            raise InputError("argument", "--set", item, f"malformed YAML value ({getattr(exc, 'problem', exc)})") from exc
        if parts == ["vessel"] and isinstance(value, str) and value and _shipped_vessel(value) is None \
                and not Path(value).is_absolute():
            value = str((cwd or Path.cwd()) / value)
        node[parts[-1]] = value
    return out


def _vessel_path(r: FieldReader, value: object, base: Path) -> Path:
    if not isinstance(value, str) or not value:
        raise r.fail("vessel", value, "expected a vessel file path or a shipped vessel name")
    shipped = _shipped_vessel(value)
    if shipped is not None:
        return shipped
    p = Path(value)
    p = p if p.is_absolute() else base / p
    if not p.is_file():
        raise r.fail("vessel", value, f"file not found ({p})")
    return p


def _pose(r: FieldReader, raw: object, path: str, default: Array | None = None) -> Array:
    if raw is None and default is not None:
        return default.copy()
    m = r.mapping(raw, path)
    r.check_keys(m, path, {"x_m", "y_m", "heading_deg"})
    return np.array([r.number(m, "x_m", path, default=0.0), r.number(m, "y_m", path, default=0.0),
                     math.radians(r.number(m, "heading_deg", path))])


def _qualisys(r: FieldReader, raw: object) -> QualisysParams:
    m = r.section(raw, "qualisys", {"position_noise_m", "heading_noise_deg", "latency_s", "dropout_probability",
                                    "outages_s"})
    d = QualisysParams()
    p = r.number(m, "dropout_probability", "qualisys", default=d.dropout_probability, minimum=0.0)
    if p >= 1.0:
        raise r.fail("qualisys.dropout_probability", p, "must be < 1")
    return QualisysParams(
        r.number(m, "position_noise_m", "qualisys", default=d.position_noise_m, minimum=0.0),
        math.radians(r.number(m, "heading_noise_deg", "qualisys", default=math.degrees(d.heading_noise_rad), minimum=0.0)),
        r.number(m, "latency_s", "qualisys", default=d.latency_s, minimum=0.0), p, _outages(r, m))


def _outages(r: FieldReader, m: dict[str, Any]) -> tuple[tuple[float, float], ...]:
    out = []
    for k, w in enumerate(r.items(m, "outages_s", "qualisys", required=False)):
        where = f"qualisys.outages_s[{k}]"
        if not isinstance(w, list) or len(w) != 2:
            raise r.fail(where, w, "expected [start, end] in seconds")
        a, b = (r.check_number(v, where, minimum=0.0) for v in w)
        if b <= a:
            raise r.fail(where, w, "the end must come after the start")
        out.append((a, b))
    return tuple(out)


def _emulated_stand(r: FieldReader, raw: object) -> EmulatedStandFaults:
    m = r.section(raw, "emulated_stand", {"qtm_disconnects_s", "acs_silences_s"})
    disconnects = tuple(r.check_number(v, f"emulated_stand.qtm_disconnects_s[{k}]", minimum=0.0)
                        for k, v in enumerate(r.items(m, "qtm_disconnects_s", "emulated_stand", required=False)))
    silences = []
    for k, w in enumerate(r.items(m, "acs_silences_s", "emulated_stand", required=False)):
        where = f"emulated_stand.acs_silences_s[{k}]"
        if not isinstance(w, list) or len(w) != 2:
            raise r.fail(where, w, "expected [start, seconds]")
        silences.append((r.check_number(w[0], where, minimum=0.0), r.check_number(w[1], where, positive=True)))
    return EmulatedStandFaults(disconnects, tuple(silences))


def _failsafe(r: FieldReader, raw: object) -> FailSafeParams:
    m = r.section(raw, "failsafe", {"position_timeout_s", "hold_s", "ramp_s"})
    d = FailSafeParams()
    return FailSafeParams(r.number(m, "position_timeout_s", "failsafe", default=d.position_timeout_s, positive=True),
                          r.number(m, "hold_s", "failsafe", default=d.hold_s, minimum=0.0),
                          r.number(m, "ramp_s", "failsafe", default=d.ramp_s, positive=True))


def load_scenario(path: str | Path, *, overrides: Sequence[str] = (), duration_s: float | None = None) -> Scenario:
    """Read and validate a scenario; raises :class:`InputError` naming file, field and value."""
    p = resolve_scenario(path)
    raw0, source = read_yaml(p)
    return scenario_from_mapping(raw0, source, p.parent, overrides=overrides, duration_s=duration_s)


def scenario_from_mapping(raw0: object, source: str, base_dir: Path, *, overrides: Sequence[str] = (),
                          duration_s: float | None = None) -> Scenario:
    """Validate a parsed scenario mapping (from ``source``); a relative vessel path in it is relative
    to ``base_dir`` (the file's folder), one given in ``overrides`` to the working directory.

    :attr:`Scenario.raw` is the scenario as run: ``overrides`` and ``duration_s`` applied and the
    vessel path absolute (a shipped vessel's name as given), so that :func:`scenario_yaml` loads
    again, from any folder, to the same scenario.
    """
    r = FieldReader(source)
    top = apply_overrides(r.mapping(raw0, "<top>"), overrides, source)
    written = top.get("duration_s")  # the schedule is checked against the run as written, not a --duration cut
    if duration_s is not None:
        top["duration_s"] = duration_s
    r.check_keys(top, "", _TOP)
    vessel_path = _vessel_path(r, top.get("vessel"), base_dir)
    if _shipped_vessel(top["vessel"]) is None:
        vessel_path = vessel_path.resolve()
        top["vessel"] = str(vessel_path)
    vessel = load_vessel(vessel_path)
    names = [t.name for t in vessel.thrusters]
    failed = r.items(top, "failed_thrusters", "", required=False)
    for i, n in enumerate(failed):
        if n not in names:
            raise r.fail(f"failed_thrusters[{i}]", n, f"no thruster of that name in {vessel_path.name} (have {', '.join(names)})")
    faults = []
    for i, raw_f in enumerate(r.items(top, "drive_faults", "", required=False)):
        where = f"drive_faults[{i}]"
        f = r.mapping(raw_f, where)
        r.check_keys(f, where, {"thruster", "at_s"})
        name = r.text(f, "thruster", where)
        if name not in names:
            raise r.fail(f"{where}.thruster", name, f"no thruster of that name in {vessel_path.name} (have {', '.join(names)})")
        faults.append(DriveFault(name, r.number(f, "at_s", where, minimum=0.0)))
    seed = r.number(top, "seed", "", default=0.0, minimum=0.0)
    if seed != int(seed):
        raise r.fail("seed", seed, "must be a whole number")
    initial = _pose(r, top.get("initial"), "initial")
    reference = _pose(r, top.get("reference"), "reference", default=initial)
    duration = r.number(top, "duration_s", "", positive=True)
    planned = r.number({"duration_s": written}, "duration_s", "", positive=True) if written is not None else duration
    alloc = sections.allocation(top.get("allocation", {}), source, vessel_path)
    excitation = read_excitation(top.get("excitation"), source, vessel=alloc.vessel, reference=reference,
                                 duration_s=planned, seed=int(seed), method=alloc.method,
                                 fixed_azimuth_rad=sections.plant_model(vessel_path).thrusters.fixed_azimuth_rad)
    return Scenario(
        name=r.text(top, "name", ""),
        source=source,
        vessel_path=vessel_path,
        vessel=vessel,
        duration_s=duration,
        seed=int(seed),
        initial_eta=initial,
        reference_eta=reference,
        environment=sections.environment(top.get("environment", {}), source),
        qualisys=_qualisys(r, top.get("qualisys")),
        observer=sections.observer(top.get("observer", {}), source, vessel_path),
        controller=sections.controller(top.get("controller", {}), source),
        mpc=sections.controller_mpc(top.get("controller", {}), source, vessel_path),
        allocation=alloc,
        failed_thrusters=tuple(failed),
        evaluation=sections.evaluation(top.get("evaluation"), source, vessel, reference),
        raw=top,
        excitation=excitation,
        failsafe=_failsafe(r, top.get("failsafe")),
        drive_faults=tuple(faults),
        emulated_stand=_emulated_stand(r, top.get("emulated_stand")),
    )


def scenario_yaml(scenario: Scenario) -> str:
    """The scenario as run (:attr:`Scenario.raw`) as a scenario file: it loads, from any folder, to the same scenario."""
    return (f"# the scenario as run: {scenario.source} with the command line's --set and --duration applied\n"
            + dump_yaml(scenario.raw))

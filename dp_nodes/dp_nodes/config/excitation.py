"""The scenario's ``excitation:`` section, read into :class:`dp_nodes.core.excitation.Excitation`.

::

    excitation:
      reference_steps:                     # DP on; the reference becomes this pose at t_s
        - {t_s: 40, x_m: 0.10}             # x_m, y_m, heading_deg: default the scenario's reference
        - {t_s: 80, x_m: 0.0, heading_deg: 100}
      reference_prbs:                      # ± amplitude about the reference, one bit every bit_s
        {start_s: 20, end_s: 140, bit_s: 10, x_m: 0.05, y_m: 0.05, heading_deg: 3}   # seed: the scenario's
      azimuth_schedule:                    # allocation.method fixed_angle: the angles from t_s on
        - {t_s: 60, angles_deg: {Thr1: 270, Thr2: 270}}
      manual_thrust:                       # DP off for duration_s: set thrust [N] and direction
        - {t_s: 100, duration_s: 15, thrust_n: {Thr1: 0.8, Thr2: 0.8}, azimuth_deg: {Thr1: 0, Thr2: 0}}

Times are the run's [s] from 0, within the scenario's ``duration_s`` (a run cut shorter with
``--duration`` just ends before the later entries); each list in time order; manual segments do
not overlap. An azimuth's manual thrust is ≥ 0 (turn it instead), a tunnel's is signed; every
thrust within the drive's capacity (the allocation's drive-limited vessel). Every error names the
file, the field and the value.
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from typing import Any

import numpy as np

from static_tool.fields import FieldReader
from static_tool.vessel import Vessel

from ..core.excitation import AngleStep, Excitation, ManualSegment, ReferenceStep, prbs_steps
from .fields import per_thruster

Array = np.ndarray


def _time(r: FieldReader, m: dict[str, Any], key: str, where: str, duration_s: float) -> float:
    t = r.number(m, key, where, minimum=0.0)
    if t > duration_s:
        raise r.fail(f"{where}.{key}", t, f"is past the run's end (duration_s {duration_s:g})")
    return t


def _in_order(r: FieldReader, times: list[float], path: str) -> None:
    for i in range(1, len(times)):
        if times[i] <= times[i - 1]:
            raise r.fail(f"{path}[{i}].t_s", times[i], f"must be after the previous entry's {times[i - 1]:g} s")


def _entries(r: FieldReader, m: dict[str, Any], key: str, path: str, keys: set[str]) -> Iterator[tuple[str, dict[str, Any]]]:
    """(where, mapping) of each entry of the list ``m[key]``, its keys checked."""
    for i, item in enumerate(r.items(m, key, path, required=False)):
        where = f"{path}.{key}[{i}]"
        e = r.mapping(item, where)
        r.check_keys(e, where, keys)
        yield where, e


def _pose(r: FieldReader, m: dict[str, Any], where: str, base: Array) -> tuple[float, float, float]:
    return (r.number(m, "x_m", where, default=float(base[0])), r.number(m, "y_m", where, default=float(base[1])),
            math.radians(r.number(m, "heading_deg", where, default=math.degrees(float(base[2])))))


def read_excitation(raw: object, source: str, *, vessel: Vessel, reference: Array, duration_s: float, seed: int,
                    method: str, fixed_azimuth_rad: Array, path: str = "excitation") -> Excitation:
    """Read and check the section (None or absent: no excitation). ``vessel`` is the allocation's
    drive-limited vessel (its thrust limits), ``fixed_azimuth_rad`` the plant's thrust axis of
    each unit (a fixed unit's manual direction)."""
    r = FieldReader(source)
    if raw is None:
        return Excitation()
    m = r.section(raw, path, {"reference_steps", "reference_prbs", "azimuth_schedule", "manual_thrust"})
    names = [t.name for t in vessel.thrusters]
    rot = [t.name for t in vessel.thrusters if t.rotates]

    steps: list[ReferenceStep] = []
    p = f"{path}.reference_steps"
    for where, e in _entries(r, m, "reference_steps", path, {"t_s", "x_m", "y_m", "heading_deg"}):
        steps.append(ReferenceStep(_time(r, e, "t_s", where, duration_s), _pose(r, e, where, reference)))
    _in_order(r, [s.t_s for s in steps], p)
    if m.get("reference_prbs") is not None:
        p = f"{path}.reference_prbs"
        e = r.section(m["reference_prbs"], p, {"start_s", "end_s", "bit_s", "x_m", "y_m", "heading_deg", "seed"})
        start, end = _time(r, e, "start_s", p, duration_s), _time(r, e, "end_s", p, duration_s)
        bit = r.number(e, "bit_s", p, positive=True)
        if end < start + bit:
            raise r.fail(f"{p}.end_s", end, f"must leave at least one bit after start_s {start:g} (bit_s {bit:g})")
        amp = (r.number(e, "x_m", p, default=0.0, minimum=0.0), r.number(e, "y_m", p, default=0.0, minimum=0.0),
               math.radians(r.number(e, "heading_deg", p, default=0.0, minimum=0.0)))
        prbs_seed = r.number(e, "seed", p, default=float(seed), minimum=0.0)
        if prbs_seed != int(prbs_seed):
            raise r.fail(f"{p}.seed", prbs_seed, "must be a whole number")
        made = prbs_steps(tuple(float(v) for v in reference), amp, start, end, bit, int(prbs_seed))  # type: ignore[arg-type]
        for s in steps:
            if start - 1e-9 <= s.t_s <= end + 1e-9:
                raise r.fail(f"{path}.reference_steps", s.t_s, f"falls inside reference_prbs ({start:g}-{end:g} s)")
        steps = sorted(steps + made, key=lambda s: s.t_s)

    angles: list[AngleStep] = []
    p = f"{path}.azimuth_schedule"
    schedule = r.items(m, "azimuth_schedule", path, required=False)
    if schedule and method != "fixed_angle":
        raise r.fail(p, f"{len(schedule)} entries", f"needs allocation.method fixed_angle (got {method}: "
                     "the QP chooses its own angles)")
    for where, e in _entries(r, m, "azimuth_schedule", path, {"t_s", "angles_deg"}):
        if not isinstance(e.get("angles_deg"), dict):
            raise r.fail(f"{where}.angles_deg", e.get("angles_deg", "<missing>"), f"expected {{name: deg}} for {', '.join(rot)}")
        deg = per_thruster(r, e, "angles_deg", where, rot)
        angles.append(AngleStep(_time(r, e, "t_s", where, duration_s), tuple(math.radians(float(a)) for a in deg)))
    _in_order(r, [s.t_s for s in angles], p)

    manual: list[ManualSegment] = []
    p = f"{path}.manual_thrust"
    for where, e in _entries(r, m, "manual_thrust", path, {"t_s", "duration_s", "thrust_n", "azimuth_deg"}):
        t0 = _time(r, e, "t_s", where, duration_s)
        length = r.number(e, "duration_s", where, positive=True)
        if t0 + length > duration_s + 1e-9:
            raise r.fail(f"{where}.duration_s", length, f"ends past the run's end (t_s {t0:g} + {length:g} > {duration_s:g})")
        thrust = per_thruster(r, e, "thrust_n", where, names, default=0.0)
        for name in (e.get("azimuth_deg") or {}):
            if name in names and name not in rot:
                raise r.fail(f"{where}.azimuth_deg.{name}", e["azimuth_deg"][name], "a fixed unit thrusts along its axis")
        az = per_thruster(r, e, "azimuth_deg", where, rot, default=0.0) if rot else np.zeros(0)
        direction = np.asarray(fixed_azimuth_rad, dtype=float).copy()
        for k, t in enumerate(vessel.thrusters):
            T = float(thrust[k])
            lo = 0.0 if t.rotates else -(t.thrust_reverse_n or 0.0)
            hi = t.thrust_n if t.thrust_n is not None else math.inf
            if not lo - 1e-12 <= T <= hi + 1e-12:
                raise r.fail(f"{where}.thrust_n.{t.name}", T, f"must be within [{lo:g}, {hi:g}] N "
                             + ("(an azimuth turns instead of reversing)" if t.rotates and T < 0 else "(the drive's limits)"))
            if t.rotates:
                direction[k] = math.radians(float(az[rot.index(t.name)]))
        manual.append(ManualSegment(t0, t0 + length, tuple(float(v) for v in thrust), tuple(float(v) for v in direction)))
    _in_order(r, [s.t_s for s in manual], p)
    for i in range(1, len(manual)):
        if manual[i].t_s < manual[i - 1].end_s - 1e-9:
            raise r.fail(f"{p}[{i}].t_s", manual[i].t_s, f"starts before the previous segment ends ({manual[i - 1].end_s:g} s)")
    return Excitation(tuple(steps), tuple(angles), tuple(manual))

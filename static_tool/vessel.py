"""The vessel description file: the project's one schema for hull, thrusters and failure groups.

This module is the only place that reads a vessel file. Every other module receives a
:class:`Vessel`. Frames and units follow DNV-ST-0111 §2.8.2 and ``msv_1to36.md``: body frame with
the origin at Lpp/2, on the centreline, at the base line; x forward, y to port, z up; lengths in
m, areas in m², power in kW (the DNV unit), angles in degrees in the file and radians inside.

A file may describe a model (``scale`` > 1, e.g. 36 for the 1:36 MSV): its numbers are model
scale and :meth:`Vessel.full_scale` Froude-scales them for the DNV formulas, which are only valid
at full scale.

A file may start from another with ``base: other.yaml`` (relative to the file's folder): each
top-level section the file gives replaces the base's section of the same name wholesale (no deep
merge), so a simulator file can add ``dynamics`` to the static description without repeating the
thrusters.

Sections other tools of the project add (for instance ``dynamics`` for the simulator) are kept
verbatim in :attr:`Vessel.extra_sections` once registered in :data:`EXTRA_SECTIONS`; anything
else unknown is an error, because a misspelt key must never be silently ignored.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

from .dnv_tables import ETA1, ETA2_TUNNEL, ETA_M, RHO_SEA_KG_M3, RUDDER_K1
from .fields import FieldReader, read_yaml
from .power_plant import PowerPlant, read_power_plant

THRUSTER_TYPES = ("azimuth", "pod", "tunnel", "shaft", "cycloidal")
PROPELLERS = ("open", "ducted", "contra_rotating")
PITCHES = ("fpp", "cpp")
TUNNEL_INLETS = tuple(ETA2_TUNNEL)
RUDDERS = ("none", *RUDDER_K1)
MOTORS = tuple(ETA_M)
#: Top-level sections owned by other packages of the project (kept, not interpreted here).
EXTRA_SECTIONS: set[str] = {"dynamics", "hydrodynamics", "actuators", "effects"}


@dataclass(frozen=True)
class Hull:
    """Hull particulars of Table A.1 (DNV-ST-0111 Table A-2). Lengths [m], areas [m²]."""

    lpp_m: float
    breadth_m: float
    draft_m: float
    los_m: float
    x_los_m: float
    bow_angle_deg: float
    c_wl_aft: float
    frontal_wind_area_m2: float
    lateral_wind_area_m2: float
    x_lateral_wind_m: float
    lateral_current_area_m2: float
    x_lateral_current_m: float


@dataclass(frozen=True)
class Skeg:
    """Aft-most point of a skeg or gondola [m], body frame."""

    x_m: float
    y_m: float


@dataclass(frozen=True)
class Thruster:
    """One actuator (Table A.2).

    ``forbidden_zones_deg`` are user-defined forbidden thrust-angle sectors (DNV Table A-6),
    each ``(start, end)`` counter-clockwise in the §3.8.2 thrust-angle convention.
    ``loss_table`` is an optional Level 2 CSV of thrust efficiency vs thrust angle that
    replaces the DNV interaction losses (skeg, dead-thruster flushing) of this thruster;
    ``thrust_n`` / ``thrust_reverse_n`` are optional Level 2 measured bollard pulls [N] that
    replace the §3.9.2 nominal thrust (the losses still apply).
    """

    name: str
    type: str
    x_m: float
    y_m: float
    z_m: float
    diameter_m: float
    brake_power_kw: float
    propeller: str = "open"
    pitch: str = "fpp"
    reverse: bool = False
    tunnel_inlet: str = "other"
    motor: str = ""
    rudder: str = "none"
    rudder_area_m2: float = 0.0
    rudder_max_deg: float = 30.0
    behind_nozzle: bool = False
    forbidden_zones_deg: tuple[tuple[float, float], ...] = ()
    loss_table: str | None = None
    thrust_n: float | None = None
    thrust_reverse_n: float | None = None
    description: str = ""

    def __post_init__(self) -> None:
        if not self.motor:  # Table 3-4 by actuator type unless the file says otherwise
            object.__setattr__(self, "motor", self.type if self.type in ETA_M else "azimuth")

    @property
    def rotates(self) -> bool:
        """True for actuators that can point their thrust in any direction."""
        return self.type in ("azimuth", "pod", "cycloidal")


@dataclass(frozen=True)
class FailureGroup:
    """A redundancy group whose loss removes all of its thrusters at once (§2.4.7), and with a
    power plant its switchboards and prime movers (their loss derates what they feed)."""

    name: str
    thrusters: tuple[str, ...]
    switchboards: tuple[str, ...] = ()
    prime_movers: tuple[str, ...] = ()

    @property
    def lost_power(self) -> frozenset[str]:
        """The switchboards and prime movers this failure takes out."""
        return frozenset(self.switchboards) | frozenset(self.prime_movers)


@dataclass(frozen=True)
class Interactions:
    """Which DNV-ST-0111 losses a capability counts, each on unless switched off for a what-if
    study (vessel file ``interactions:``, or the CLI's ``--no-…`` switches).

    ``flushing``: the forbidden sectors of §3.11.3 (a working thruster may not flush a working
    one); ``dead_flushing``: the loss of §3.11.4 when it flushes a dead one; ``ventilation``:
    β_vent of §3.9.4; ``skeg_loss``: Tables 3-7/3-8 of §3.11.5. User zones (Table A-6) always apply.
    """

    flushing: bool = True
    dead_flushing: bool = True
    ventilation: bool = True
    skeg_loss: bool = True

    @property
    def off(self) -> tuple[str, ...]:
        """The names of the switches that are off."""
        return tuple(k for k in INTERACTION_SWITCHES if not getattr(self, k))


INTERACTION_SWITCHES = ("flushing", "dead_flushing", "ventilation", "skeg_loss")


@dataclass(frozen=True)
class Level2Tables:
    """Paths (absolute) of Level 2 coefficient tables; ``None`` keeps the Level 1 formula."""

    wind: str | None = None
    current: str | None = None
    waves: str | None = None


@dataclass(frozen=True)
class Vessel:
    """A vessel as described by one vessel file."""

    name: str
    hull: Hull
    thrusters: tuple[Thruster, ...]
    skegs: tuple[Skeg, ...] = ()
    failure_groups: tuple[FailureGroup, ...] = ()
    level2: Level2Tables = Level2Tables()
    interactions: Interactions = Interactions()
    power_plant: PowerPlant | None = None
    scale: float = 1.0
    water_density_kg_m3: float = RHO_SEA_KG_M3
    source: str = "<memory>"
    extra_sections: dict[str, Any] = field(default_factory=dict, compare=False)
    #: The folder each extra section came from (a ``base:`` file's for an inherited one): relative
    #: file names inside a section are relative to it. Missing: the vessel file's own folder.
    section_dirs: dict[str, Path] = field(default_factory=dict, compare=False)

    def thruster_index(self, name: str) -> int:
        """Index of the thruster called ``name``; :class:`KeyError` if there is none."""
        for i, t in enumerate(self.thrusters):
            if t.name == name:
                return i
        raise KeyError(name)

    @property
    def force_scale(self) -> float:
        """Full-scale force / this vessel's force (Froude, with the density ratio)."""
        return self.scale**3 * RHO_SEA_KG_M3 / self.water_density_kg_m3

    @property
    def load_scale(self) -> tuple[float, float, float]:
        """Full-scale / this vessel's (Fx, Fy, Mz): the force scale, and ·λ more for the moment."""
        return (self.force_scale, self.force_scale, self.force_scale * self.scale)

    @property
    def speed_scale(self) -> float:
        """Full-scale speed / this vessel's speed (Froude)."""
        return math.sqrt(self.scale)

    @property
    def power_scale(self) -> float:
        """Full-scale power / this vessel's power (Froude, with the density ratio)."""
        return self.scale**3.5 * RHO_SEA_KG_M3 / self.water_density_kg_m3

    def full_scale(self) -> Vessel:
        """The Froude-scaled full-scale equivalent (identity for ``scale == 1``)."""
        if self.scale == 1.0:
            return self
        lam = self.scale
        h = self.hull
        hull = replace(
            h,
            lpp_m=h.lpp_m * lam,
            breadth_m=h.breadth_m * lam,
            draft_m=h.draft_m * lam,
            los_m=h.los_m * lam,
            x_los_m=h.x_los_m * lam,
            frontal_wind_area_m2=h.frontal_wind_area_m2 * lam**2,
            lateral_wind_area_m2=h.lateral_wind_area_m2 * lam**2,
            x_lateral_wind_m=h.x_lateral_wind_m * lam,
            lateral_current_area_m2=h.lateral_current_area_m2 * lam**2,
            x_lateral_current_m=h.x_lateral_current_m * lam,
        )
        thrusters = tuple(
            replace(
                t,
                x_m=t.x_m * lam,
                y_m=t.y_m * lam,
                z_m=t.z_m * lam,
                diameter_m=t.diameter_m * lam,
                brake_power_kw=t.brake_power_kw * self.power_scale,
                rudder_area_m2=t.rudder_area_m2 * lam**2,
                thrust_n=None if t.thrust_n is None else t.thrust_n * self.force_scale,
                thrust_reverse_n=None if t.thrust_reverse_n is None else t.thrust_reverse_n * self.force_scale,
            )
            for t in self.thrusters
        )
        skegs = tuple(Skeg(s.x_m * lam, s.y_m * lam) for s in self.skegs)
        return replace(
            self,
            hull=hull,
            thrusters=thrusters,
            skegs=skegs,
            power_plant=None if self.power_plant is None else self.power_plant.scaled(self.power_scale),
            scale=1.0,
            water_density_kg_m3=RHO_SEA_KG_M3,
        )


# --------------------------------------------------------------------------------------------
# Reading and validation

_HULL_FIELDS = {
    "lpp_m": True,
    "breadth_m": True,
    "draft_m": True,
    "los_m": True,
    "x_los_m": False,
    "bow_angle_deg": True,
    "c_wl_aft": True,
    "frontal_wind_area_m2": True,
    "lateral_wind_area_m2": True,
    "x_lateral_wind_m": False,
    "lateral_current_area_m2": True,
    "x_lateral_current_m": False,
}
_THRUSTER_KEYS = {
    "name", "type", "x_m", "y_m", "z_m", "diameter_m", "brake_power_kw", "propeller", "pitch",
    "reverse", "tunnel_inlet", "motor", "rudder", "rudder_area_m2", "rudder_max_deg",
    "behind_nozzle", "forbidden_zones_deg", "loss_table", "thrust_n", "thrust_reverse_n", "description",
}
_TOP_KEYS = {"name", "scale", "water_density_kg_m3", "hull", "skegs", "thrusters", "failure_groups", "level2",
             "interactions", "power_plant", "notes"}


def _read_hull(r: FieldReader, raw: object) -> Hull:
    obj = r.mapping(raw, "hull")
    r.check_keys(obj, "hull", set(_HULL_FIELDS))
    values = {k: r.number(obj, k, "hull", positive=positive) for k, positive in _HULL_FIELDS.items()}
    if not 0.0 < values["bow_angle_deg"] < 90.0:
        raise r.fail("hull.bow_angle_deg", values["bow_angle_deg"], "must be between 0 and 90 degrees")
    return Hull(**values)


def _read_thruster(r: FieldReader, raw: object, i: int, base_dir: Path) -> Thruster:
    path = f"thrusters[{i}]"
    obj = r.mapping(raw, path)
    r.check_keys(obj, path, _THRUSTER_KEYS)
    kind = r.choice(obj, "type", path, THRUSTER_TYPES)
    if kind == "tunnel":
        propeller = "tunnel"
        if "propeller" in obj:
            raise r.fail(f"{path}.propeller", obj["propeller"], "tunnels take tunnel_inlet, not propeller")
        if "tunnel_inlet" not in obj:  # its η2 (Table 3-2) differs by 15 % between the shapes
            raise r.fail(f"{path}.tunnel_inlet", "<missing>",
                         f"a tunnel needs its inlet shape: {' | '.join(TUNNEL_INLETS)} (DNV-ST-0111 Table 3-2)")
    elif kind == "cycloidal":
        propeller = "cycloidal"
    else:
        propeller = r.choice(obj, "propeller", path, PROPELLERS)
    assert (kind, propeller) in ETA1
    motor = r.choice(obj, "motor", path, MOTORS, default=kind if kind in ETA_M else "azimuth")
    rudder = r.choice(obj, "rudder", path, RUDDERS, default="none")
    if rudder != "none" and kind != "shaft":
        raise r.fail(f"{path}.rudder", rudder, "only shaft propellers (type: shaft) carry a rudder")
    zones = []
    for j, zone in enumerate(r.items(obj, "forbidden_zones_deg", path, required=False)):
        where = f"{path}.forbidden_zones_deg[{j}]"
        if (
            not isinstance(zone, list)
            or len(zone) != 2
            or not all(isinstance(a, (int, float)) and not isinstance(a, bool) for a in zone)
        ):
            raise r.fail(where, zone, "expected [start_deg, end_deg]")
        if not 0.0 < (zone[1] - zone[0]) % 360.0 < 360.0:
            raise r.fail(where, zone, "zone must span more than 0 and less than 360 degrees")
        zones.append((float(zone[0]), float(zone[1])))
    loss_table = None
    if "loss_table" in obj:
        loss_table = str(_resolve_file(r, obj["loss_table"], f"{path}.loss_table", base_dir))
    reverse = r.flag(obj, "reverse", path, default=kind in ("tunnel", "shaft"))
    if kind == "tunnel" and not reverse:
        raise r.fail(f"{path}.reverse", obj.get("reverse"), "a tunnel thruster always works both ways")
    return Thruster(
        name=r.text(obj, "name", path),
        type=kind,
        x_m=r.number(obj, "x_m", path),
        y_m=r.number(obj, "y_m", path),
        z_m=r.number(obj, "z_m", path),
        diameter_m=r.number(obj, "diameter_m", path, positive=True),
        brake_power_kw=r.number(obj, "brake_power_kw", path, positive=True),
        propeller=propeller,
        pitch=r.choice(obj, "pitch", path, PITCHES, default="fpp"),
        reverse=reverse,
        tunnel_inlet=r.choice(obj, "tunnel_inlet", path, TUNNEL_INLETS, default="other"),  # (not a tunnel: unused)
        motor=motor,
        rudder=rudder,
        rudder_area_m2=r.number(obj, "rudder_area_m2", path, default=0.0, minimum=0.0),
        rudder_max_deg=r.number(obj, "rudder_max_deg", path, default=30.0, positive=True),
        behind_nozzle=r.flag(obj, "behind_nozzle", path, default=False),
        forbidden_zones_deg=tuple(zones),
        loss_table=loss_table,
        thrust_n=r.number(obj, "thrust_n", path, positive=True) if "thrust_n" in obj else None,
        thrust_reverse_n=r.number(obj, "thrust_reverse_n", path, minimum=0.0) if "thrust_reverse_n" in obj else None,
        description=str(obj.get("description", "")),
    )


def _resolve_file(r: FieldReader, value: object, where: str, base_dir: Path) -> Path:
    if not isinstance(value, str) or not value:
        raise r.fail(where, value, "expected a file path")
    p = Path(value)
    if not p.is_absolute():
        p = base_dir / p
    if not p.is_file():
        raise r.fail(where, value, f"file not found ({p})")
    return p


def vessel_from_mapping(raw: object, source: str = "<memory>", base_dir: Path | None = None, *,
                        section_dirs: dict[str, Path] | None = None) -> Vessel:
    """Validate a parsed vessel mapping and build a :class:`Vessel`.

    Raises
    ------
    InputError
        On a missing, unknown, mistyped or out-of-range field, naming ``source`` and the field.
    """
    r = FieldReader(source)
    base = base_dir or Path.cwd()
    top = r.mapping(raw, "<top>")
    r.check_keys(top, "", _TOP_KEYS | EXTRA_SECTIONS)
    if "hull" not in top:
        raise r.fail("hull", "<missing>", "required field is missing")
    hull = _read_hull(r, top["hull"])
    thrusters = tuple(
        _read_thruster(r, raw_t, i, base) for i, raw_t in enumerate(r.items(top, "thrusters", "", required=True))
    )
    if not thrusters:
        raise r.fail("thrusters", [], "at least one thruster is required")
    names = [t.name for t in thrusters]
    for i, n in enumerate(names):
        if n in names[:i]:
            raise r.fail(f"thrusters[{i}].name", n, "duplicate thruster name")
    skegs = []
    for i, raw_s in enumerate(r.items(top, "skegs", "", required=False)):
        s = r.mapping(raw_s, f"skegs[{i}]")
        r.check_keys(s, f"skegs[{i}]", {"x_m", "y_m"})
        skegs.append(Skeg(r.number(s, "x_m", f"skegs[{i}]"), r.number(s, "y_m", f"skegs[{i}]")))
    plant = read_power_plant(r, top["power_plant"], names) if "power_plant" in top else None
    groups = []
    for i, raw_g in enumerate(r.items(top, "failure_groups", "", required=False)):
        path = f"failure_groups[{i}]"
        g = r.mapping(raw_g, path)
        r.check_keys(g, path, {"name", "thrusters", "switchboards", "prime_movers"})
        members = r.items(g, "thrusters", path, required=plant is None)
        for j, m in enumerate(members):
            if m not in names:
                raise r.fail(f"{path}.thrusters[{j}]", m, f"no thruster of that name (have: {', '.join(names)})")
        lost: dict[str, list[Any]] = {}
        for key, known in (("switchboards", plant.switchboards if plant else ()),
                           ("prime_movers", plant.prime_movers if plant else ())):
            lost[key] = r.items(g, key, path, required=False)
            for j, m in enumerate(lost[key]):
                if plant is None:
                    raise r.fail(f"{path}.{key}[{j}]", m, "the vessel file has no power_plant section")
                if m not in known:
                    raise r.fail(f"{path}.{key}[{j}]", m, f"no {key[:-1].replace('_', ' ')} of that name "
                                                         f"(have: {', '.join(known) or 'none'})")
        if not members and not lost["switchboards"] and not lost["prime_movers"]:
            raise r.fail(f"{path}.thrusters", members,
                         "a failure group needs at least one thruster, switchboard or prime mover")
        groups.append(FailureGroup(r.text(g, "name", path), tuple(members), tuple(lost["switchboards"]),
                                   tuple(lost["prime_movers"])))
    level2 = Level2Tables()
    if "level2" in top:
        l2 = r.mapping(top["level2"], "level2")
        r.check_keys(l2, "level2", {"wind", "current", "waves"})
        level2 = Level2Tables(
            **{k: str(_resolve_file(r, v, f"level2.{k}", base)) for k, v in l2.items()}
        )
    interactions = Interactions()
    if "interactions" in top:
        sw = r.mapping(top["interactions"], "interactions")
        r.check_keys(sw, "interactions", set(INTERACTION_SWITCHES))
        interactions = Interactions(**{k: r.flag(sw, k, "interactions", default=True) for k in INTERACTION_SWITCHES})
    return Vessel(
        name=r.text(top, "name", ""),
        hull=hull,
        thrusters=thrusters,
        skegs=tuple(skegs),
        failure_groups=tuple(groups),
        level2=level2,
        interactions=interactions,
        power_plant=plant,
        scale=r.number(top, "scale", "", default=1.0, minimum=1.0),
        water_density_kg_m3=r.number(top, "water_density_kg_m3", "", default=RHO_SEA_KG_M3, positive=True),
        source=source,
        extra_sections={k: top[k] for k in EXTRA_SECTIONS if k in top},
        section_dirs={k: v for k, v in (section_dirs or {}).items() if k in EXTRA_SECTIONS and k in top},
    )


def _read_with_base(path: Path, chain: tuple[Path, ...] = ()) -> tuple[object, str, dict[str, Path]]:
    """The file's mapping with its ``base:`` chain resolved (sections replace the base's), and the
    folder each top-level section came from."""
    raw, source = read_yaml(path)
    if not isinstance(raw, dict) or "base" not in raw:
        return raw, source, ({k: path.parent for k in raw} if isinstance(raw, dict) else {})
    r = FieldReader(source)
    base_path = _resolve_file(r, raw["base"], "base", path.parent).resolve()
    if base_path in chain or base_path == path.resolve():
        raise r.fail("base", raw["base"], "the base chain refers back to this file")
    base_raw, base_source, dirs = _read_with_base(base_path, (*chain, path.resolve()))
    if not isinstance(base_raw, dict):
        raise r.fail("base", raw["base"], f"{base_source} is not a vessel mapping")
    base_raw = dict(base_raw)
    # Table paths in a section inherited from the base are relative to the base's folder.
    if "level2" in base_raw and "level2" not in raw and isinstance(base_raw["level2"], dict):
        base_raw["level2"] = {k: str(base_path.parent / v) if isinstance(v, str) else v
                              for k, v in base_raw["level2"].items()}
    merged = {**base_raw, **{k: v for k, v in raw.items() if k != "base"}}
    dirs = {**dirs, **{k: path.parent for k in raw if k != "base"}}
    return merged, f"{source} (base {base_source})", dirs


def load_vessel(path: str | Path) -> Vessel:
    """Read and validate a vessel YAML file (resolving its ``base:`` chain, if any).

    Raises
    ------
    InputError
        When the file is missing, is not YAML, or a field is missing/unknown/invalid.
    """
    raw, source, dirs = _read_with_base(Path(path))
    return vessel_from_mapping(raw, source, Path(path).parent, section_dirs=dirs)


BUILTIN_VESSELS = ("rescue_vessel", "rescue_vessel_power", "msv", "msv_1to36")


def builtin_vessel_path(name: str) -> Path:
    """Path of a vessel file shipped with static_tool (``rescue_vessel``, ``rescue_vessel_power``
    (the same with its power plant), ``msv``, ``msv_1to36``)."""
    if name not in BUILTIN_VESSELS:
        raise KeyError(f"unknown built-in vessel {name!r}; have {', '.join(BUILTIN_VESSELS)}")
    return Path(__file__).parent / "vessels" / f"{name}.yaml"

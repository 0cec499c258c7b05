"""The simulator's configuration, read once into frozen dataclasses: the vessel file's
``dynamics``, ``hydrodynamics`` and ``actuators`` sections (:class:`~sim_plant.model.PlantModel`)
and a scenario's ``environment:`` section (:class:`~sim_plant.environment.EnvironmentSpec`).

The one module of sim_plant that reads mappings: static_tool.vessel reads the vessel file (the
project's one reader of that format) and keeps these sections verbatim; this module validates
them field by field (errors name the file, the field and the value).

Vessel file sections, with defaults::


    dynamics:
      mass_kg: 239.1                  # required
      yaw_inertia_kg_m2: 132.0        # required, about the CoG
      cog_x_m: 0.0                    # CoG x in the body frame
      added_mass: {a11_kg, a22_kg, a26_kg_m: 0, a66_kg_m2}
      damping:                        # Eq. (3.6)/(3.8), coefficients negative as printed
        yaw_rate_unit: rad_s          # rad_s | deg_s: the unit r had where the numbers came from
        x_u_kg_s, x_abs_u_u_kg_m, y_v_kg_s, y_abs_v_v_kg_m     # required
        y_r_kg_m_s, y_abs_r_r_kg_m, n_v_kg_m_s, n_abs_v_v_kg   # 0
        n_r_kg_m2_s, n_abs_r_r_kg_m2                           # required
        y_abs_r_v_kg, y_abs_v_r_kg, n_abs_r_v_kg_m, n_abs_v_r_kg_m   # 0 (Eq. 3.6 coupled terms)
      coriolis_rigid_body: false      # C_RB of Eq. (3.1)
      coriolis_added_mass: false      # C_A of Eq. (3.1)
      current_acceleration: true      # M_A ν̇_c of Eq. (3.1)
    hydrodynamics:
      waves:
        model: aqwa                   # aqwa | parametric | none
        aqwa_listing: FILE            # relative to the vessel file's folder; .gz allowed
        aqwa_body_origin_m: [X, Y]    # body origin in the listing's axes [m, listing scale]
        first_order: true
        mean_drift: true
        slow_drift: true
      wind:
        model: table                  # table (the vessel's level2.wind) | dnv_level1 | none
    actuators:
      interaction_losses: false       # DNV-ST-0111 skeg / dead-thruster losses or loss_table
      defaults: {...}                 # any per-thruster field below
      thrusters:                      # every thruster of the vessel, by name
        - name: Thr1
          thrust_coefficient_n_per_rpm2: 8.632e-7      # required
          reverse_thrust_coefficient_n_per_rpm2: ...   # default: the forward one
          runs_astern: false                           # default: the vessel file's reverse
          max_rpm: 1500                                # the drive's limit [rpm]
          power_limited: false                         # true: rated at the static tool's thrust
          rpm_rate_rpm_s: 360
          rpm_time_constant_s: 0.3
          azimuth_rate_deg_s: 90                       # azimuthing units
          azimuth_time_constant_s: 0.3

    effects:                          # sim_plant.effects: terms the sections above lack, in order
      - {name: thrust_coefficient, thruster: Thr1, kappa: -0.15}
      - {name: hull_interaction, thruster: Thr2, loss: 0.3, centre_deg: 225, width_deg: 30}
      - {name: mocap_latency, delay_s: 0.1}

A vessel without ``dynamics`` cannot be simulated (error); without ``hydrodynamics`` it gets
the parametric wave model and the wind table or formula; ``actuators`` is required.

The ``environment:`` section of a scenario (conventions in :mod:`sim_plant.environment`)::

    environment:
      current: {speed_m_s: 0.03, direction_deg: 0}
      waves: {hs_m: 0.04, tp_s: 0.92, gamma: 3.3, direction_deg: 0, seed: 25}
                                      # drift: model (default) | mean (second order held at its mean)
      wind: {speed_m_s: 0.0, direction_deg: 0}
      ramp_time_s: 30
      probe: {x_m: 2.0, y_m: 0.0}
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np

from static_tool.fields import FieldReader
from static_tool.loads import CoefficientTable
from static_tool.thrust import fixed_angle_astern_thrust_n, rated_thrust_n
from static_tool.vessel import Vessel, load_vessel

from .environment import DRIFT_MODES, SPECTRA, CurrentSpec, EnvironmentSpec, WaveSpec, WindSpec
from .hull import DEG_PER_RAD, AddedMass, Damping, RigidBody
from .model import PlantModel, WaveModel
from .thrusters import LOSS_GRID, ThrusterParams
from .waves import parametric_wave_table
from .wind import WindModel


def load_plant_model(vessel_path: str | Path) -> PlantModel:
    """Read a vessel file (through static_tool.vessel.load_vessel) and build its plant model.

    Relative file names in a section are resolved against the folder of the file that holds the
    section (the vessel file's, or a ``base:`` file's for a section it inherits).

    Raises
    ------
    InputError
        On any missing, unknown or invalid field of the three sections, naming file, field, value.
    """
    path = Path(vessel_path)
    return plant_model_from_vessel(load_vessel(path), path.parent)


def plant_model_from_vessel(vessel: Vessel, base_dir: Path | None = None) -> PlantModel:
    """:func:`load_plant_model` for a :class:`Vessel` already read (``base_dir``: its folder)."""
    r = FieldReader(vessel.source)
    base = base_dir if base_dir is not None else Path.cwd()
    sections = vessel.extra_sections
    if "dynamics" not in sections:
        raise r.fail("dynamics", "<missing>", "the simulator needs a dynamics section (mass, added mass, damping)")
    if "actuators" not in sections:
        raise r.fail("actuators", "<missing>", "the simulator needs an actuators section (thrust coefficients, rates)")
    dyn = r.mapping(sections["dynamics"], "dynamics")
    r.check_keys(dyn, "dynamics", {"mass_kg", "yaw_inertia_kg_m2", "cog_x_m", "added_mass", "damping",
                                   "coriolis_rigid_body", "coriolis_added_mass", "current_acceleration"})
    rigid = RigidBody(
        mass_kg=r.number(dyn, "mass_kg", "dynamics", positive=True),
        yaw_inertia_kg_m2=r.number(dyn, "yaw_inertia_kg_m2", "dynamics", positive=True),
        cog_x_m=r.number(dyn, "cog_x_m", "dynamics", default=0.0),
    )
    added = _added_mass(r, dyn.get("added_mass"))
    damping = _damping(r, dyn.get("damping"))
    hydro = r.mapping(sections.get("hydrodynamics", {}), "hydrodynamics")
    r.check_keys(hydro, "hydrodynamics", {"waves", "wind"})
    model = PlantModel(
        vessel=vessel,
        rigid_body=rigid,
        added_mass=added,
        damping=damping,
        thrusters=_thrusters(r, vessel, sections["actuators"]),
        waves=_waves(r, vessel, hydro.get("waves", {}), vessel.section_dirs.get("hydrodynamics", base)),
        wind=_wind(r, vessel, hydro.get("wind", {})),
        coriolis_rigid_body=r.flag(dyn, "coriolis_rigid_body", "dynamics", default=False),
        coriolis_added_mass=r.flag(dyn, "coriolis_added_mass", "dynamics", default=False),
        current_acceleration=r.flag(dyn, "current_acceleration", "dynamics", default=True),
        interaction_losses=r.flag(r.mapping(sections["actuators"], "actuators"), "interaction_losses", "actuators",
                                  default=False),
        source=vessel.source,
    )
    m = model.mass_matrix
    if np.linalg.eigvalsh(m).min() <= 0.0:
        raise r.fail("dynamics.added_mass.a26_kg_m", added.a26_kg_m, "M_RB + M_A must be positive definite")
    return _effects(r, sections.get("effects"), model)


def _effects(r: FieldReader, raw: object, model: PlantModel) -> PlantModel:
    """The ``effects:`` section: a list of ``{name, [thruster], parameter: value …}`` applied in order
    (sim_plant.effects; each value in its parameter's file unit and range)."""
    from .effects import REGISTRY, apply_effects

    if raw is None:
        return model
    out = model
    for i, item in enumerate(r.items({"effects": raw}, "effects", "", required=True)):
        where = f"effects[{i}]"
        entry = r.mapping(item, where)
        name = r.choice(entry, "name", where, tuple(REGISTRY))
        effect = REGISTRY[name]
        keys = {p.key for p in effect.parameters} | {"name"} | ({"thruster"} if effect.per_thruster else set())
        r.check_keys(entry, where, keys)
        thruster = r.text(entry, "thruster", where) if effect.per_thruster else None
        values = {}
        for p in effect.parameters:
            v = r.number(entry, p.key, where, default=p.default)
            if not p.low <= v <= p.high:
                raise r.fail(f"{where}.{p.key}", v, f"outside the physical range [{p.low:g}, {p.high:g}] {p.unit}")
            values[p.key] = v
        try:
            out = apply_effects(out, [effect.setting(thruster, **values)])
        except ValueError as exc:
            raise r.fail(f"{where}.thruster" if thruster is not None else where, thruster or name, str(exc)) from exc
    return out


def _added_mass(r: FieldReader, raw: object) -> AddedMass:
    p = "dynamics.added_mass"
    if raw is None:
        raise r.fail(p, "<missing>", "required field is missing")
    m = r.mapping(raw, p)
    r.check_keys(m, p, {"a11_kg", "a22_kg", "a26_kg_m", "a66_kg_m2"})
    return AddedMass(
        a11_kg=r.number(m, "a11_kg", p, minimum=0.0),
        a22_kg=r.number(m, "a22_kg", p, minimum=0.0),
        a26_kg_m=r.number(m, "a26_kg_m", p, default=0.0),
        a66_kg_m2=r.number(m, "a66_kg_m2", p, minimum=0.0),
    )


_DAMPING = {  # file key: (Damping field, required, power of r in the term, must be <= 0)
    "x_u_kg_s": ("x_u", True, 0, True),
    "x_abs_u_u_kg_m": ("x_uu", True, 0, True),
    "y_v_kg_s": ("y_v", True, 0, True),
    "y_abs_v_v_kg_m": ("y_vv", True, 0, True),
    "y_r_kg_m_s": ("y_r", False, 1, False),
    "y_abs_r_r_kg_m": ("y_rr", False, 2, False),
    "n_v_kg_m_s": ("n_v", False, 0, False),
    "n_abs_v_v_kg": ("n_vv", False, 0, False),
    "n_r_kg_m2_s": ("n_r", True, 1, True),
    "n_abs_r_r_kg_m2": ("n_rr", True, 2, True),
    "y_abs_r_v_kg": ("y_rv", False, 1, False),
    "y_abs_v_r_kg": ("y_vr", False, 1, False),
    "n_abs_r_v_kg_m": ("n_rv", False, 1, False),
    "n_abs_v_r_kg_m": ("n_vr", False, 1, False),
}


def _damping(r: FieldReader, raw: object) -> Damping:
    p = "dynamics.damping"
    if raw is None:
        raise r.fail(p, "<missing>", "required field is missing")
    m = r.mapping(raw, p)
    r.check_keys(m, p, set(_DAMPING) | {"yaw_rate_unit"})
    unit = r.choice(m, "yaw_rate_unit", p, ("rad_s", "deg_s"), default="rad_s")
    per_r = DEG_PER_RAD if unit == "deg_s" else 1.0
    values: dict[str, float] = {}
    for key, (name, required, power, negative) in _DAMPING.items():
        v = r.number(m, key, p) if required else r.number(m, key, p, default=0.0)
        if negative and v > 0.0:
            raise r.fail(f"{p}.{key}", v, "must be <= 0 (Eq. 3.8 takes the dissipative coefficients negative)")
        values[name] = v * per_r**power
    return Damping(**values)


def _waves(r: FieldReader, vessel: Vessel, raw: object, base: Path) -> WaveModel | None:
    p = "hydrodynamics.waves"
    m = r.mapping(raw, p)
    r.check_keys(m, p, {"model", "aqwa_listing", "aqwa_body_origin_m", "first_order", "mean_drift", "slow_drift"})
    kind = r.choice(m, "model", p, ("aqwa", "parametric", "none"), default="parametric")
    if kind == "none":
        return None
    if kind == "aqwa":
        from .aqwa import read_aqwa_listing, wave_load_table

        listing_path = _file(r, m, "aqwa_listing", p, base)
        origin = m.get("aqwa_body_origin_m")
        if (not isinstance(origin, list) or len(origin) != 2
                or not all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in origin)):
            raise r.fail(f"{p}.aqwa_body_origin_m", origin if origin is not None else "<missing>",
                         "expected [X, Y]: the body origin in the listing's axes [m]")
        table = wave_load_table(read_aqwa_listing(listing_path), body_origin_m=(float(origin[0]), float(origin[1])),
                                scale=vessel.scale, water_density_kg_m3=vessel.water_density_kg_m3)
    else:
        for key in ("aqwa_listing", "aqwa_body_origin_m"):
            if key in m:
                raise r.fail(f"{p}.{key}", m[key], "only for model: aqwa")
        table = parametric_wave_table(vessel)
    return WaveModel(
        table=table,
        first_order=r.flag(m, "first_order", p, default=True),
        mean_drift=r.flag(m, "mean_drift", p, default=True),
        slow_drift=r.flag(m, "slow_drift", p, default=True),
    )


def _wind(r: FieldReader, vessel: Vessel, raw: object) -> WindModel | None:
    p = "hydrodynamics.wind"
    m = r.mapping(raw, p)
    r.check_keys(m, p, {"model"})
    kind = r.choice(m, "model", p, ("table", "dnv_level1", "none"),
                    default="table" if vessel.level2.wind else "dnv_level1")
    if kind == "none":
        return None
    if kind == "table":
        if not vessel.level2.wind:
            raise r.fail(f"{p}.model", kind, "the vessel has no level2.wind table")
        return WindModel(vessel.hull, CoefficientTable.from_csv(vessel.level2.wind))
    return WindModel(vessel.hull, None)


def _file(r: FieldReader, m: dict[str, Any], key: str, path: str, base: Path) -> Path:
    value = r.text(m, key, path)
    f = Path(value)
    f = f if f.is_absolute() else base / f
    if not f.is_file():
        raise r.fail(f"{path}.{key}", value, f"file not found ({f})")
    return f


_THRUSTER_KEYS = {"name", "thrust_coefficient_n_per_rpm2", "reverse_thrust_coefficient_n_per_rpm2", "runs_astern", "max_rpm",
                  "power_limited", "rpm_rate_rpm_s", "rpm_time_constant_s", "azimuth_rate_deg_s", "azimuth_time_constant_s"}
#: Thrust direction of units that do not steer: tunnels push to port at positive rpm.
_FIXED_AZIMUTH = {"tunnel": math.pi / 2.0, "shaft": 0.0}


def _power_limited_rpm(vessel: Vessel, i: int, a: float, a_rev: float, drive_max_rpm: float,
                       astern: bool) -> tuple[float, float]:
    """Ahead and astern rpm limits [rpm] of a unit whose brake power, not its drive's speed, sets
    its maximum thrust: n = √(T_rated / a) with T_rated the static tool's thrust for the unit
    (static_tool.thrust.rated_thrust_n: the Froude-scaled §3.9.2 nominal thrust, or the measured
    bollard pull), but never above the drive's ``max_rpm``. Where the drive binds, the unit
    delivers a·max_rpm² < T_rated (docs/thrust_model.md). A steerable unit that runs astern is
    rated astern by static_tool.thrust.fixed_angle_astern_thrust_n (Table 3-3's reverse η2); a
    unit that does not run astern has no astern limit (0)."""
    ahead = math.sqrt(rated_thrust_n(vessel, i) / a)
    if not astern:
        return min(ahead, drive_max_rpm), 0.0
    if vessel.thrusters[i].rotates:
        astern_thrust = fixed_angle_astern_thrust_n(vessel, i)
    else:
        astern_thrust = rated_thrust_n(vessel, i, reverse=True)
    n_astern = math.sqrt(astern_thrust / a_rev) if astern_thrust > 0.0 else drive_max_rpm
    return min(ahead, drive_max_rpm), min(n_astern, drive_max_rpm)


def _thrusters(r: FieldReader, vessel: Vessel, raw: object) -> ThrusterParams:
    p = "actuators"
    m = r.mapping(raw, p)
    r.check_keys(m, p, {"interaction_losses", "defaults", "thrusters"})
    defaults = r.mapping(m.get("defaults", {}), f"{p}.defaults")
    r.check_keys(defaults, f"{p}.defaults", _THRUSTER_KEYS - {"name"})
    names = [t.name for t in vessel.thrusters]
    given: dict[str, tuple[int, dict[str, Any]]] = {}
    for i, item in enumerate(r.items(m, "thrusters", p, required=True)):
        where = f"{p}.thrusters[{i}]"
        entry = r.mapping(item, where)
        r.check_keys(entry, where, _THRUSTER_KEYS)
        name = r.text(entry, "name", where)
        if name not in names:
            raise r.fail(f"{where}.name", name, f"no thruster of that name in the vessel (have {', '.join(names)})")
        if name in given:
            raise r.fail(f"{where}.name", name, "listed twice")
        given[name] = (i, entry)
    for name in names:
        if name not in given:
            raise r.fail(f"{p}.thrusters", name, "thruster of the vessel missing here (every thruster needs its data)")
    rows: dict[str, list[float]] = {k: [] for k in ("a", "a_rev", "n_min", "n_max", "rate", "tc", "az_rate", "az_tc",
                                                    "fixed")}
    steer = []
    for t in vessel.thrusters:
        i, own = given[t.name]
        v = {**defaults, **own}
        where = f"{p}.thrusters[{i}]"
        a = r.number(v, "thrust_coefficient_n_per_rpm2", where, positive=True)
        a_rev = r.number(v, "reverse_thrust_coefficient_n_per_rpm2", where, default=a, positive=True)
        astern = r.flag(v, "runs_astern", where, t.reverse)
        if t.reverse and not astern:
            raise r.fail(f"{where}.runs_astern", v["runs_astern"], f"{t.name} reverses (reverse: true in the vessel file)")
        if "reverse_thrust_coefficient_n_per_rpm2" in v and not astern:
            raise r.fail(f"{where}.reverse_thrust_coefficient_n_per_rpm2", a_rev,
                         f"{t.name} does not run astern (reverse: false in the vessel file, no runs_astern: true here)")
        n_max = r.number(v, "max_rpm", where, positive=True)
        n_rev = n_max
        if r.flag(v, "power_limited", where, False):
            try:
                n_max, n_rev = _power_limited_rpm(vessel, vessel.thruster_index(t.name), a, a_rev, n_max, astern)
            except ValueError as exc:
                raise r.fail(f"{where}.power_limited", True, str(exc)) from None
        rows["a"].append(a)
        rows["a_rev"].append(a_rev)
        rows["n_max"].append(n_max)
        rows["n_min"].append(-n_rev if astern else 0.0)
        rows["rate"].append(r.number(v, "rpm_rate_rpm_s", where, positive=True))
        rows["tc"].append(r.number(v, "rpm_time_constant_s", where, minimum=0.0))
        if t.rotates:
            rows["az_rate"].append(math.radians(r.number(v, "azimuth_rate_deg_s", where, positive=True)))
            rows["az_tc"].append(r.number(v, "azimuth_time_constant_s", where, minimum=0.0))
            rows["fixed"].append(0.0)
        else:
            for key in ("azimuth_rate_deg_s", "azimuth_time_constant_s"):
                if key in own:
                    raise r.fail(f"{where}.{key}", v[key], f"{t.name} is a {t.type} thruster: its direction is fixed")
            rows["az_rate"].append(0.0)
            rows["az_tc"].append(0.0)
            rows["fixed"].append(_FIXED_AZIMUTH.get(t.type, 0.0))
        steer.append(t.rotates)
    arr = {k: np.array(v, dtype=float) for k, v in rows.items()}
    return ThrusterParams(
        names=tuple(names),
        x_m=np.array([t.x_m for t in vessel.thrusters]),
        y_m=np.array([t.y_m for t in vessel.thrusters]),
        thrust_coefficient_n_per_rpm2=arr["a"],
        reverse_thrust_coefficient_n_per_rpm2=arr["a_rev"],
        rpm_min=arr["n_min"],
        rpm_max=arr["n_max"],
        rpm_rate_rpm_s=arr["rate"],
        rpm_time_constant_s=arr["tc"],
        azimuthing=np.array(steer, dtype=bool),
        fixed_azimuth_rad=arr["fixed"],
        azimuth_rate_rad_s=arr["az_rate"],
        azimuth_time_constant_s=arr["az_tc"],
        loss_factor=np.ones((len(names), LOSS_GRID)),
    )


def _integer(r: FieldReader, obj: dict[str, Any], key: str, path: str, default: int, minimum: int) -> int:
    where = f"{path}.{key}"
    value = obj.get(key, default)
    if isinstance(value, bool) or not isinstance(value, int) and not (isinstance(value, float) and value.is_integer()):
        raise r.fail(where, value, "expected a whole number")
    if int(value) < minimum:
        raise r.fail(where, value, f"must be >= {minimum}")
    return int(value)


def _direction(r: FieldReader, obj: dict[str, Any], path: str) -> float:
    return math.radians(r.number(obj, "direction_deg", path, default=0.0))


def _speed_direction(r: FieldReader, raw: object, path: str) -> tuple[float, float]:
    """(speed [m/s], direction [rad]) of a ``{speed_m_s, direction_deg}`` mapping (current, wind)."""
    m = r.mapping(raw, path)
    r.check_keys(m, path, {"speed_m_s", "direction_deg"})
    return r.number(m, "speed_m_s", path, minimum=0.0), _direction(r, m, path)


def _wave_spec(r: FieldReader, raw: object, path: str) -> WaveSpec | None:
    m = r.mapping(raw, path)
    r.check_keys(m, path, {"hs_m", "tp_s", "gamma", "direction_deg", "seed", "components", "omega_min_rad_s",
                           "omega_max_rad_s", "spectrum", "drift"})
    hs = r.number(m, "hs_m", path, minimum=0.0)
    tp = r.number(m, "tp_s", path, positive=True)
    spectrum = r.choice(m, "spectrum", path, SPECTRA, default="jonswap")
    gamma = r.number(m, "gamma", path, default=3.3)
    if not 1.0 <= gamma <= 10.0:
        raise r.fail(f"{path}.gamma", gamma, "JONSWAP peak enhancement must be within 1..10 (DNV-RP-C205: 1..7)")
    lo = r.number(m, "omega_min_rad_s", path, positive=True) if "omega_min_rad_s" in m else None
    hi = r.number(m, "omega_max_rad_s", path, positive=True) if "omega_max_rad_s" in m else None
    spec = WaveSpec(
        hs_m=hs,
        tp_s=tp,
        gamma=gamma,
        from_rad=_direction(r, m, path),
        seed=_integer(r, m, "seed", path, 0, 0),
        n_components=_integer(r, m, "components", path, 200, 1),
        omega_min_rad_s=lo,
        omega_max_rad_s=hi,
        spectrum=spectrum,
        drift=r.choice(m, "drift", path, DRIFT_MODES, default="model"),
    )
    w_lo, w_hi = spec.omega_range_rad_s
    if not w_lo < w_hi:
        raise r.fail(f"{path}.omega_max_rad_s", w_hi, f"must be above omega_min_rad_s = {w_lo:g} rad/s")
    return None if hs == 0.0 else spec


def environment_from_mapping(raw: object, source: str, path: str = "environment") -> EnvironmentSpec:
    """Validate an ``environment:`` mapping (``None`` or ``{}``: calm water, no current).

    Raises
    ------
    static_tool.errors.InputError
        On a missing, unknown, mistyped or out-of-range field, naming ``source``, the dotted
        field (under ``path``) and the value.
    """
    r = FieldReader(source)
    m = r.section(raw, path, {"current", "waves", "wind", "ramp_time_s", "probe", "carriage_speed_m_s"})
    current = CurrentSpec(*_speed_direction(r, m["current"], f"{path}.current")) if m.get("current") is not None \
        else CurrentSpec()
    waves = _wave_spec(r, m["waves"], f"{path}.waves") if m.get("waves") is not None else None
    wind = WindSpec(*_speed_direction(r, m["wind"], f"{path}.wind")) if m.get("wind") is not None else WindSpec()
    probe = (0.0, 0.0)
    if m.get("probe") is not None:
        p = f"{path}.probe"
        pr = r.mapping(m["probe"], p)
        r.check_keys(pr, p, {"x_m", "y_m"})
        probe = (r.number(pr, "x_m", p, default=0.0), r.number(pr, "y_m", p, default=0.0))
    return EnvironmentSpec(
        current=current,
        waves=waves,
        wind=wind,
        ramp_time_s=r.number(m, "ramp_time_s", path, default=0.0, minimum=0.0),
        probe_m=probe,
        carriage_speed_m_s=r.number(m, "carriage_speed_m_s", path, default=0.0),
    )

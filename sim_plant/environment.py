"""The ``environment:`` section of a scenario: current, waves, wind, load ramp, wave probe.

Conventions (tank frame: x along the tank, y to port of it, z up; all angles in degrees in the
file and radians inside, **counter-clockwise from tank +x seen from above**, like the heading ψ):

* current ``direction_deg``: where the water goes **to** (oceanographic);
* waves and wind ``direction_deg``: where they come **from** (as DNV-ST-0111 and meteorology).

The angle relative to the vessel that DNV uses (coming from, clockwise from the bow) is then
α = ψ − direction. Example: heading 90° (bow along +y) and waves from 0° (from +x, travelling
to −x) give α = 90°: beam seas from starboard, the stand's tests 25–30.

A towing-carriage speed U_c may be given instead of (or with) a current: the pose is then the
model's pose relative to the carriage, which moves at U_c along tank +x, and the water moves
past at −U_c along x in that frame (a constant speed adds no inertial load).

Example::

    environment:
      current: {speed_m_s: 0.03, direction_deg: 0}
      waves: {hs_m: 0.04, tp_s: 0.92, gamma: 3.3, direction_deg: 0, seed: 25}
      wind: {speed_m_s: 0.0, direction_deg: 0}
      ramp_time_s: 30
      probe: {x_m: 2.0, y_m: 0.0}
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

from static_tool.fields import FieldReader

SPECTRA = ("jonswap", "regular")


@dataclass(frozen=True)
class CurrentSpec:
    """Uniform, constant current: speed [m/s] and direction it goes to, CCW from tank +x [rad]."""

    speed_m_s: float = 0.0
    going_to_rad: float = 0.0

    @property
    def velocity_tank_m_s(self) -> tuple[float, float]:
        """(v_x, v_y) in the tank frame [m/s]."""
        return self.speed_m_s * math.cos(self.going_to_rad), self.speed_m_s * math.sin(self.going_to_rad)


@dataclass(frozen=True)
class WaveSpec:
    """A long-crested sea state (JONSWAP) or a regular wave.

    ``hs_m`` is the significant wave height (JONSWAP) or the wave height H = 2a (regular);
    ``tp_s`` the peak (or the regular) period; ``from_rad`` where the waves come from, CCW from
    tank +x. ``omega_min_rad_s``/``omega_max_rad_s`` default to 0.5 and 3 times ω_p = 2π/Tp
    (≈ 98.5 % of the JONSWAP variance for γ = 3.3).
    """

    hs_m: float
    tp_s: float
    gamma: float = 3.3
    from_rad: float = 0.0
    seed: int = 0
    n_components: int = 200
    omega_min_rad_s: float | None = None
    omega_max_rad_s: float | None = None
    spectrum: str = "jonswap"

    @property
    def going_to_rad(self) -> float:
        """Direction of travel, CCW from tank +x [rad]."""
        return self.from_rad + math.pi

    @property
    def omega_range_rad_s(self) -> tuple[float, float]:
        wp = 2.0 * math.pi / self.tp_s
        lo = 0.5 * wp if self.omega_min_rad_s is None else self.omega_min_rad_s
        hi = 3.0 * wp if self.omega_max_rad_s is None else self.omega_max_rad_s
        return lo, hi


@dataclass(frozen=True)
class WindSpec:
    """Uniform, constant wind: speed [m/s] and where it comes from, CCW from tank +x [rad]."""

    speed_m_s: float = 0.0
    from_rad: float = 0.0


@dataclass(frozen=True)
class EnvironmentSpec:
    """Everything the tank does to the model (see the module docstring for the conventions).

    ``ramp_time_s``: the environmental loads (waves, wind) and the current's velocity rise from
    0 to 1 over this time after the start (half-cosine, continuous rate), as a wave maker and a
    carriage build up. ``probe_m``: tank position of the wave probe [m].
    """

    current: CurrentSpec = field(default_factory=CurrentSpec)
    waves: WaveSpec | None = None
    wind: WindSpec = field(default_factory=WindSpec)
    ramp_time_s: float = 0.0
    probe_m: tuple[float, float] = (0.0, 0.0)
    carriage_speed_m_s: float = 0.0

    @property
    def water_velocity_tank_m_s(self) -> tuple[float, float]:
        """Velocity of the water in the frame of η: current minus the carriage's own speed [m/s]."""
        vx, vy = self.current.velocity_tank_m_s
        return vx - self.carriage_speed_m_s, vy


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


def _waves(r: FieldReader, raw: object, path: str) -> WaveSpec | None:
    m = r.mapping(raw, path)
    r.check_keys(m, path, {"hs_m", "tp_s", "gamma", "direction_deg", "seed", "components", "omega_min_rad_s",
                           "omega_max_rad_s", "spectrum"})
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
    waves = _waves(r, m["waves"], f"{path}.waves") if m.get("waves") is not None else None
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

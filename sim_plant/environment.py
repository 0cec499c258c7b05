"""The environment of a run: current, waves, wind, load ramp, wave probe (a scenario's
``environment:`` section).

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

The section's schema and an example are in :mod:`sim_plant.config`, which reads it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

SPECTRA = ("jonswap", "regular")
#: How the plant takes a sea's second-order load: "model" as the vessel file's hydrodynamics.waves
#: say (mean and slowly varying drift, Newman), "mean" held at its mean (the dissertation's
#: simulator, Eq. 3.13: "assumed constant in time").
DRIFT_MODES = ("model", "mean")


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
    (≈ 98.5 % of the JONSWAP variance for γ = 3.3). ``drift``: one of :data:`DRIFT_MODES`.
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
    drift: str = "model"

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

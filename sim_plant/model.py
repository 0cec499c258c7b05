"""The plant model: what the simulator knows of a vessel, from its file's ``dynamics``,
``hydrodynamics`` and ``actuators`` sections (read by :mod:`sim_plant.config`, the schema is
there): rigid body, added mass, damping, thruster drives, wave and wind models, and which physical
effects are on."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from static_tool.interactions import dead_flushing_loss, skeg_loss, table_loss
from static_tool.tables import read_angle_table
from static_tool.vessel import Vessel

from .hull import AddedMass, Damping, RigidBody
from .measurement import MeasurementModel
from .thrusters import LOSS_GRID, ThrusterParams
from .waves import WaveLoadTable
from .wind import WindModel

#: Names of the loads the model can produce (keys of PlantOutput.loads), in output order.
EFFECTS = ("damping", "coriolis_rigid_body", "coriolis_added_mass", "current_acceleration",
           "wave_first_order", "wave_drift_mean", "wave_drift_slow", "wind")


@dataclass(frozen=True)
class WaveModel:
    """Wave-load table and which wave effects are on."""

    table: WaveLoadTable
    first_order: bool = True
    mean_drift: bool = True
    slow_drift: bool = True
    #: Multiplier of the tabulated drift coefficients in the mean and slowly varying drift [-]
    #: (1: the table as given; the ``wave_drift`` effect changes it).
    drift_gain: float = 1.0


@dataclass(frozen=True)
class Effect:
    """One enabled effect: the name of its load and its parameters."""

    name: str
    params: object


@dataclass(frozen=True)
class EffectSetting:
    """One entry of a vessel file's ``effects:`` section: the effect's name, its thruster (for a
    per-thruster effect) and its parameter values in SI, by the parameter's SI name
    (``Parameter.si_key`` of sim_plant.effects.base: ``centre_deg`` in the file is ``centre_rad`` here)."""

    name: str
    thruster: str | None
    values: tuple[tuple[str, float], ...]

    def value(self, key: str) -> float:
        return dict(self.values)[key]


@dataclass(frozen=True)
class PlantModel:
    """Everything the simulator needs about the vessel, at the vessel's scale (SI)."""

    vessel: Vessel
    rigid_body: RigidBody
    added_mass: AddedMass
    damping: Damping
    thrusters: ThrusterParams
    waves: WaveModel | None
    wind: WindModel | None
    coriolis_rigid_body: bool = False
    coriolis_added_mass: bool = False
    current_acceleration: bool = True
    interaction_losses: bool = False
    source: str = "<memory>"
    #: An earth-fixed current the model itself holds (the ``current`` effect), on top of the
    #: environment's: (v_x, v_y) in the tank frame [m/s].
    current_tank_m_s: tuple[float, float] = (0.0, 0.0)
    measurement: MeasurementModel = field(default_factory=MeasurementModel)
    #: A wind the model itself holds (the ``wind`` effect: fans), on top of the environment's:
    #: (dynamic pressure q [Pa], direction it comes from, CCW from tank +x [rad]).
    fan_wind: tuple[float, float] = (0.0, 0.0)
    #: The vessel file's ``effects:`` entries that made this model from its sections (sim_plant.effects).
    effect_settings: tuple[EffectSetting, ...] = ()

    @property
    def mass_matrix(self) -> np.ndarray:
        """M = M_RB + M_A [kg, kg·m, kg·m²]."""
        return self.rigid_body.mass_matrix() + self.added_mass.matrix()

    @property
    def effects(self) -> tuple[Effect, ...]:
        """The enabled effects, in :data:`EFFECTS` order, each with its parameters."""
        out = [Effect("damping", self.damping)]
        if self.coriolis_rigid_body:
            out.append(Effect("coriolis_rigid_body", self.rigid_body))
        if self.coriolis_added_mass:
            out.append(Effect("coriolis_added_mass", self.added_mass))
        if self.current_acceleration:
            out.append(Effect("current_acceleration", self.added_mass))
        if self.waves is not None:
            for name, on in (("wave_first_order", self.waves.first_order), ("wave_drift_mean", self.waves.mean_drift),
                             ("wave_drift_slow", self.waves.slow_drift)):
                if on:
                    out.append(Effect(name, self.waves.table))
        if self.wind is not None:
            out.append(Effect("wind", self.wind))
        return tuple(out)

    def enabled(self, name: str) -> bool:
        return any(e.name == name for e in self.effects)


def interaction_loss_factors(vessel: Vessel, failed: tuple[bool, ...]) -> np.ndarray:
    """(n, LOSS_GRID) thrust factors vs β from DNV-ST-0111 §3.11 (static_tool.interactions).

    Per unit: its Level 2 ``loss_table`` where it has one, else the product of the skeg losses
    and of the flushing losses on the ``failed`` (dead) units. Fixed units (tunnels) get none.
    The DNV functions compare ratios of distance to diameter, so they hold at model scale.
    """
    grid = np.linspace(0.0, 2.0 * math.pi, LOSS_GRID, endpoint=False)
    out = np.ones((len(vessel.thrusters), LOSS_GRID))
    dead = [j for j, f in enumerate(failed) if f]
    for i, t in enumerate(vessel.thrusters):
        if not t.rotates:
            continue
        if t.loss_table is not None:
            data = read_angle_table(t.loss_table, ("angle", "factor"))
            losses = [table_loss(t.loss_table, data[:, 0].tolist(), data[:, 1].tolist())]
        else:
            losses = [x for s in vessel.skegs if (x := skeg_loss(vessel, i, s)) is not None]
            losses += [x for j in dead if j != i and (x := dead_flushing_loss(vessel, i, j)) is not None]
        for loss in losses:
            out[i] *= loss.evaluate(grid)
    return out

"""``wind`` (E3): a steady wind the model does not know of (fans, an open door; generally absent
in this tank, thesis Asm. 10), on the superstructure through the vessel's wind coefficients
(sim_plant.wind, dissertation §3.4.2):

    τ_w = q·[A_F c_x(α), A_L c_y(α), A_L L_pp c_n(α)],   α = ψ − γ_from,

given by its dynamic pressure q = ½ρ_a V² [Pa] (the load is linear in q) and the direction it
comes from γ_from (tank frame, CCW from +x), beside any wind of the environment. Fingerprint
(design note): a ψ-dependent force with the sin 2α yaw moment and no change of damping. diagnose
screens q on a grid of directions (validation.diagnose.PROFILES)."""

from __future__ import annotations

import dataclasses

from ..model import EffectSetting, PlantModel
from .base import DEG, Effect, Parameter


def apply(model: PlantModel, s: EffectSetting) -> PlantModel:
    if model.wind is None:
        raise ValueError("wind: the model has no wind coefficients (hydrodynamics.wind.model: none)")
    if model.fan_wind[0] > 0.0:
        raise ValueError("wind: the model holds a wind effect already (one fan wind per model)")
    return dataclasses.replace(model, fan_wind=(s.value("pressure_pa"), s.value("from_rad")))


EFFECT = Effect(
    name="wind", catalogue=("E3",), acts_on="hull force", per_thruster=False,
    parameters=(Parameter("pressure_pa", "Pa", 0.0, 0.0, 30.0, "dynamic pressure q = ½ρ_a V² (5.5 Pa: 3 m/s)"),
                Parameter("from_deg", "deg", 0.0, 0.0, 360.0, "direction it comes from, CCW from tank +x",
                          scale=DEG)),
    doc=__doc__ or "", apply=apply)

"""``azimuth_offset`` (A9): the thrust points δβ away from the angle the drive reports (a zero error
of the azimuth sensor): τ_i = T_i·b(β_i + δβ). Shows as Σ T̂_i ∂b/∂β δβ in the residual."""

from __future__ import annotations

import dataclasses

from ..model import EffectSetting, PlantModel
from .base import DEG, Effect, Parameter, thruster_index


def apply(model: PlantModel, s: EffectSetting) -> PlantModel:
    i = thruster_index(model, s)
    tp = model.thrusters
    if not tp.azimuthing[i]:
        raise ValueError(f"azimuth_offset: {s.thruster} does not turn")
    offset = tp.offset_rad.copy()
    offset[i] += s.value("offset_rad")
    return dataclasses.replace(model, thrusters=dataclasses.replace(tp, azimuth_offset_rad=offset))


EFFECT = Effect(
    name="azimuth_offset", catalogue=("A9",), acts_on="thruster force", per_thruster=True,
    parameters=(Parameter("offset_deg", "deg", 0.0, -20.0, 20.0, "true minus reported thrust direction",
                          scale=DEG),),
    doc=__doc__ or "", apply=apply)

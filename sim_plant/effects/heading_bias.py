"""``heading_bias`` (C3): the marker set's axes are turned by δ from the body's, ψ_m = ψ + δ: the
positions are right, the body velocities derived from them turned (surge shows as sway)."""

from __future__ import annotations

import dataclasses

from ..model import EffectSetting, PlantModel
from .base import DEG, Effect, Parameter


def apply(model: PlantModel, s: EffectSetting) -> PlantModel:
    m = model.measurement
    return dataclasses.replace(model, measurement=dataclasses.replace(
        m, heading_bias_rad=m.heading_bias_rad + s.value("bias_rad")))


EFFECT = Effect(
    name="heading_bias", catalogue=("C3",), acts_on="measurement", per_thruster=False,
    parameters=(Parameter("bias_deg", "deg", 0.0, -10.0, 10.0, "measured minus true heading", scale=DEG),),
    doc=__doc__ or "", apply=apply)

"""``lever_arm`` (C2): the tracked rigid body's origin sits at (l_x, l_y) in the body frame from the
model's reference point, p_m = p + R(ψ) l: the measured point draws a circle of radius |l| when the
model turns on the spot."""

from __future__ import annotations

import dataclasses

from ..model import EffectSetting, PlantModel
from .base import Effect, Parameter


def apply(model: PlantModel, s: EffectSetting) -> PlantModel:
    m = model.measurement
    lx, ly = m.lever_arm_m
    return dataclasses.replace(model, measurement=dataclasses.replace(
        m, lever_arm_m=(lx + s.value("x_m"), ly + s.value("y_m"))))


EFFECT = Effect(
    name="lever_arm", catalogue=("C2",), acts_on="measurement", per_thruster=False,
    parameters=(Parameter("x_m", "m", 0.0, -0.5, 0.5, "tracked point forward of the reference point"),
                Parameter("y_m", "m", 0.0, -0.5, 0.5, "tracked point to port of the reference point")),
    doc=__doc__ or "", apply=apply)

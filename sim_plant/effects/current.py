"""``current`` (E1, and the steady part of E2): an earth-fixed current the model does not know of,
(c_x, c_y) in the tank frame. It enters through the relative velocity, ν_r = ν − R(ψ)ᵀ[c_x, c_y, 0]ᵀ
in D(ν_r)ν_r and C_A(ν_r)ν_r (dissertation Eq. 3.1), like the environment's current."""

from __future__ import annotations

import dataclasses

from ..model import EffectSetting, PlantModel
from .base import Effect, Parameter


def apply(model: PlantModel, s: EffectSetting) -> PlantModel:
    cx, cy = model.current_tank_m_s
    return dataclasses.replace(model, current_tank_m_s=(cx + s.value("x_m_s"), cy + s.value("y_m_s")))


EFFECT = Effect(
    name="current", catalogue=("E1", "E2"), acts_on="hull force", per_thruster=False,
    parameters=(Parameter("x_m_s", "m/s", 0.0, -0.3, 0.3, "water velocity along tank x"),
                Parameter("y_m_s", "m/s", 0.0, -0.3, 0.3, "water velocity along tank y")),
    doc=__doc__ or "", apply=apply)

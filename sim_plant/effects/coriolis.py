"""``coriolis`` (H1, H2): the Coriolis–centripetal terms the utility model (dissertation Eq. 3.7)
drops, C_RB(ν)ν and C_A(ν_r)ν_r of Eq. (3.1) with the Munk moment (sim_plant.hull). Each part is
switched on by a parameter of 1 (0 leaves it as the model has it)."""

from __future__ import annotations

import dataclasses

from ..model import EffectSetting, PlantModel
from .base import Effect, Parameter


def apply(model: PlantModel, s: EffectSetting) -> PlantModel:
    for key in ("rigid_body", "added_mass"):
        if s.value(key) not in (0.0, 1.0):
            raise ValueError(f"coriolis.{key} must be 0 or 1, not {s.value(key):g}")
    return dataclasses.replace(model, coriolis_rigid_body=model.coriolis_rigid_body or s.value("rigid_body") == 1.0,
                               coriolis_added_mass=model.coriolis_added_mass or s.value("added_mass") == 1.0)


EFFECT = Effect(
    name="coriolis", catalogue=("H1", "H2"), acts_on="hull force", per_thruster=False,
    parameters=(Parameter("rigid_body", "0/1", 1.0, 0.0, 1.0, "C_RB(ν)ν on"),
                Parameter("added_mass", "0/1", 1.0, 0.0, 1.0, "C_A(ν_r)ν_r with the Munk moment on")),
    doc=__doc__ or "", apply=apply)

"""``thrust_coefficient`` (A1, with a constant thrust deduction A2 folded in): one thruster's thrust
is (1 + κ) times the model's, T = (1 + κ)·a·n|n| both ways (dissertation Eq. 3.9)."""

from __future__ import annotations

import dataclasses

from ..model import EffectSetting, PlantModel
from .base import Effect, Parameter, thruster_index


def apply(model: PlantModel, s: EffectSetting) -> PlantModel:
    i = thruster_index(model, s)
    tp = model.thrusters
    f = 1.0 + s.value("kappa")
    a, a_rev = tp.thrust_coefficient_n_per_rpm2.copy(), tp.reverse_thrust_coefficient_n_per_rpm2.copy()
    a[i] *= f
    a_rev[i] *= f
    return dataclasses.replace(model, thrusters=dataclasses.replace(
        tp, thrust_coefficient_n_per_rpm2=a, reverse_thrust_coefficient_n_per_rpm2=a_rev))


EFFECT = Effect(
    name="thrust_coefficient", catalogue=("A1", "A2"), acts_on="thruster force", per_thruster=True,
    parameters=(Parameter("kappa", "-", 0.0, -0.6, 0.6, "relative thrust error κ: T = (1 + κ) a n|n|"),),
    doc=__doc__ or "", apply=apply)

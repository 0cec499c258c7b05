"""``reverse_thrust`` (A3): a reversing unit's astern thrust is (1 + κ⁻) times the model's
(T = (1 + κ⁻)·a⁻·n|n| for n < 0); ahead unchanged. Broken-inlet tunnels make this plausible."""

from __future__ import annotations

import dataclasses

from ..model import EffectSetting, PlantModel
from .base import Effect, Parameter, thruster_index


def apply(model: PlantModel, s: EffectSetting) -> PlantModel:
    i = thruster_index(model, s)
    tp = model.thrusters
    if tp.rpm_min[i] >= 0.0:
        raise ValueError(f"reverse_thrust: {s.thruster} does not reverse (its rpm range starts at 0)")
    a_rev = tp.reverse_thrust_coefficient_n_per_rpm2.copy()
    a_rev[i] *= 1.0 + s.value("kappa")
    return dataclasses.replace(model, thrusters=dataclasses.replace(tp, reverse_thrust_coefficient_n_per_rpm2=a_rev))


EFFECT = Effect(
    name="reverse_thrust", catalogue=("A3",), acts_on="thruster force", per_thruster=True,
    parameters=(Parameter("kappa", "-", 0.0, -0.6, 0.6, "relative error κ⁻ of the astern thrust"),),
    doc=__doc__ or "", apply=apply)

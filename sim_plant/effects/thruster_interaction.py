"""``thruster_interaction`` (A5): a thruster loses thrust when another one's slipstream points at
it (model_validation_design.md §2.3; dissertation App. B found the MSV's azimuth pairs mostly
unaffected but for one splayed case). For the downstream unit j (the thruster named):

    T_eff,j = T_j·(1 − λ Σ_{i≠j} g_i·exp((cos(γ_i − ϑ_ij) − 1) / w²)),   g_i = |T_i| / T_max,i,

γ_i the direction unit i's jet goes (opposite its thrust), ϑ_ij the bearing of j from i, w the
width of the jet's reach in angle (sim_plant.thrusters.interaction_factor). diagnose screens λ at
the default width."""

from __future__ import annotations

import dataclasses

from ..model import EffectSetting, PlantModel
from .base import DEG, Effect, Parameter, thruster_index


def apply(model: PlantModel, s: EffectSetting) -> PlantModel:
    j = thruster_index(model, s)
    tp = model.thrusters
    if any(k == j for k, _, _ in tp.interaction):
        raise ValueError(f"thruster_interaction: {s.thruster} has one already")
    entry = (j, s.value("loss"), s.value("width_rad"))
    return dataclasses.replace(model, thrusters=dataclasses.replace(tp, interaction=tp.interaction + (entry,)))


EFFECT = Effect(
    name="thruster_interaction", catalogue=("A5",), acts_on="thruster force", per_thruster=True,
    parameters=(Parameter("loss", "-", 0.2, 0.0, 0.8, "thrust lost λ with another unit's jet on it at full load"),
                Parameter("width_deg", "deg", 20.0, 5.0, 60.0, "angular reach w of a jet", scale=DEG)),
    doc=__doc__ or "", apply=apply)

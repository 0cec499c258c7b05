"""``coupled_damping`` (H3): sway–yaw coupled damping added to the model's, the terms of Eq. (3.6)
that the utility model (3.8) drops or misjudges: Y_r r, N_v v and Y_|v|r |v|r, Y_|r|v |r|v,
N_|v|r |v|r, N_|r|v |r|v (signs as printed; r in rad/s)."""

from __future__ import annotations

import dataclasses

from ..model import EffectSetting, PlantModel
from .base import Effect, Parameter

_FIELDS = {"y_r_kg_m_s": "y_r", "n_v_kg_m_s": "n_v", "y_abs_v_r_kg": "y_vr", "y_abs_r_v_kg": "y_rv",
           "n_abs_v_r_kg_m": "n_vr", "n_abs_r_v_kg_m": "n_rv"}


def apply(model: PlantModel, s: EffectSetting) -> PlantModel:
    d = model.damping
    return dataclasses.replace(model, damping=dataclasses.replace(
        d, **{f: getattr(d, f) + s.value(k) for k, f in _FIELDS.items()}))


EFFECT = Effect(
    name="coupled_damping", catalogue=("H3",), acts_on="hull force", per_thruster=False,
    parameters=(Parameter("y_r_kg_m_s", "kg·m/s", 0.0, -200.0, 200.0, "ΔY_r"),
                Parameter("n_v_kg_m_s", "kg·m/s", 0.0, -200.0, 200.0, "ΔN_v"),
                Parameter("y_abs_v_r_kg", "kg", 0.0, -500.0, 500.0, "ΔY_|v|r"),
                Parameter("y_abs_r_v_kg", "kg", 0.0, -500.0, 500.0, "ΔY_|r|v"),
                Parameter("n_abs_v_r_kg_m", "kg·m", 0.0, -500.0, 500.0, "ΔN_|v|r"),
                Parameter("n_abs_r_v_kg_m", "kg·m", 0.0, -500.0, 500.0, "ΔN_|r|v")),
    doc=__doc__ or "", apply=apply, main="n_v_kg_m_s")

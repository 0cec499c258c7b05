"""``damping`` (H5, a re-tune): the model's surge, sway and yaw damping coefficients of Eq. (3.8)
times factors, linear and quadratic apart (the MSV's CFD and test-identified sets differ by 1.6×
in Y_|v|v and 4.6× in Y_v: msv_1to36.md)."""

from __future__ import annotations

import dataclasses

from ..model import EffectSetting, PlantModel
from .base import Effect, Parameter

_FIELDS = {"x_u_factor": "x_u", "x_uu_factor": "x_uu", "y_v_factor": "y_v", "y_vv_factor": "y_vv",
           "n_r_factor": "n_r", "n_rr_factor": "n_rr"}


def apply(model: PlantModel, s: EffectSetting) -> PlantModel:
    d = model.damping
    return dataclasses.replace(model, damping=dataclasses.replace(
        d, **{f: getattr(d, f) * s.value(k) for k, f in _FIELDS.items()}))


EFFECT = Effect(
    name="damping", catalogue=("H5",), acts_on="hull force", per_thruster=False,
    parameters=tuple(Parameter(k, "-", 1.0, 0.2, 5.0, f"factor on {f}") for k, f in _FIELDS.items()),
    doc=__doc__ or "", apply=apply, main="y_vv_factor")

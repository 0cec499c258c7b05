"""``added_mass`` (H4, a re-tune): the model's added masses of Eq. (3.4) times factors (the MSV's
potential-flow and model-test sets differ by 3× in A66: msv_1to36.md). M = M_RB + M_A must stay
positive definite."""

from __future__ import annotations

import dataclasses

import numpy as np

from ..model import EffectSetting, PlantModel
from .base import Effect, Parameter

_FIELDS = {"a11_factor": "a11_kg", "a22_factor": "a22_kg", "a26_factor": "a26_kg_m", "a66_factor": "a66_kg_m2"}


def apply(model: PlantModel, s: EffectSetting) -> PlantModel:
    a = model.added_mass
    out = dataclasses.replace(model, added_mass=dataclasses.replace(
        a, **{f: getattr(a, f) * s.value(k) for k, f in _FIELDS.items()}))
    if np.linalg.eigvalsh(out.mass_matrix).min() <= 0.0:
        raise ValueError("added_mass: M_RB + M_A is no longer positive definite with these factors")
    return out


EFFECT = Effect(
    name="added_mass", catalogue=("H4",), acts_on="hull force", per_thruster=False,
    parameters=tuple(Parameter(k, "-", 1.0, 0.2, 5.0, f"factor on {f}") for k, f in _FIELDS.items()),
    doc=__doc__ or "", apply=apply, main="a66_factor")

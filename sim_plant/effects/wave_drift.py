"""``wave_drift`` (E4 mean, E5 slowly varying): second-order wave drift the model lacks or gets
wrong, as ``scale`` times the vessel's tabulated drift coefficients (the QTF diagonal of its
wave-load table, dissertation Eq. 3.13) added to what the model already has:

    F_mean(α) = scale · Σ_k a_k² D(ω_k, α),   F_slow = scale · (Re(w conj ζ) − F_mean)  (Newman),

α = ψ − (direction the waves come from). ``scale`` 1 adds the table's drift to a model without
it; −0.3 says the model's own drift is 30 % too large. Both parts are switched on (a model whose
file turned off only one gets both, at the new gain). Needs the vessel's wave-load table
(``hydrodynamics.waves``) and a sea state in the environment: without waves it does nothing.

Fingerprint (design note §2): a force fixed in the wave frame, ∝ H_s², independent of the speed
through the water, with the yaw moment of the drift table — a current's look-alike at DP speeds,
told apart by a heading change at constant current (the drift follows α, the current's damping
load its relative velocity). compare predicts the mean part from the sea state given; the
slowly varying part needs the realisation and stays in the residual.
"""

from __future__ import annotations

import dataclasses

from ..model import EffectSetting, PlantModel
from .base import Effect, Parameter


def apply(model: PlantModel, s: EffectSetting) -> PlantModel:
    w = model.waves
    if w is None:
        raise ValueError("wave_drift: the model has no wave-load table (hydrodynamics.waves.model: none)")
    had = w.drift_gain if (w.mean_drift or w.slow_drift) else 0.0
    return dataclasses.replace(model, waves=dataclasses.replace(
        w, mean_drift=True, slow_drift=True, drift_gain=had + s.value("scale")))


EFFECT = Effect(
    name="wave_drift", catalogue=("E4", "E5"), acts_on="hull force", per_thruster=False,
    parameters=(Parameter("scale", "-", 1.0, -1.0, 3.0,
                          "drift added, as a multiple of the tabulated drift coefficients"),),
    doc=__doc__ or "", apply=apply)

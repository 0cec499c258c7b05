"""``ventilation`` (A8): above an rpm the propeller draws air (high loading, small submergence,
wave crests) and loses a share of its thrust (model_validation_design.md §2.3):

    T_eff = T·(1 − λ·𝟙[|n| > f·n_max]),

λ the loss and f the onset as a share of the drive's rpm_max. At the stand's submergence (about
three propeller radii) and H_s = 4 cm it is unlikely: kept for wave runs and heavily loaded
units. diagnose screens λ on a grid of onsets (validation.diagnose.PROFILES)."""

from __future__ import annotations

import dataclasses

import numpy as np

from ..model import EffectSetting, PlantModel
from .base import Effect, Parameter, thruster_index


def apply(model: PlantModel, s: EffectSetting) -> PlantModel:
    i = thruster_index(model, s)
    tp = model.thrusters
    onset = np.full(tp.count, np.inf) if tp.ventilation_rpm is None else tp.ventilation_rpm.copy()
    loss = np.zeros(tp.count) if tp.ventilation_loss is None else tp.ventilation_loss.copy()
    onset[i] = s.value("onset_fraction") * float(tp.rpm_max[i])
    loss[i] = s.value("loss")
    return dataclasses.replace(model, thrusters=dataclasses.replace(tp, ventilation_rpm=onset, ventilation_loss=loss))


EFFECT = Effect(
    name="ventilation", catalogue=("A8",), acts_on="thruster force", per_thruster=True,
    parameters=(Parameter("loss", "-", 0.3, 0.0, 0.9, "thrust lost while ventilating λ"),
                Parameter("onset_fraction", "-", 0.8, 0.1, 1.0, "rpm above which it ventilates, share f of rpm_max")),
    doc=__doc__ or "", apply=apply)

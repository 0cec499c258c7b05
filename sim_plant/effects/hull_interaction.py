"""``hull_interaction`` (A4): thrust lost when a thruster's jet runs along the hull or onto the skeg,
in a sector of thrust directions (dissertation App. B: the MSV's starboard azimuth loses most at
β ≈ 225°, jet on the skeg). The loss is a von Mises bump in β (design note §2.3):

    T_eff = T·(1 − L(β)),   L(β) = λ·exp(k (cos(β − β_c) − 1)),   k = 1 / w²,

with w the bump's width [rad] (L falls to λ·e^{-1/2} at β_c ± w for small w). The thrust
direction's deflection at the same sector is not modelled here."""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from ..model import EffectSetting, PlantModel
from ..thrusters import LOSS_GRID
from .base import DEG, Effect, Parameter, thruster_index


def loss(beta_rad: np.ndarray, loss_fraction: float, centre_rad: float, width_rad: float) -> np.ndarray:
    """L(β) above [-]."""
    return loss_fraction * np.exp((np.cos(beta_rad - centre_rad) - 1.0) / width_rad**2)


def apply(model: PlantModel, s: EffectSetting) -> PlantModel:
    i = thruster_index(model, s)
    tp = model.thrusters
    if not tp.azimuthing[i]:
        raise ValueError(f"hull_interaction: {s.thruster} does not turn (a fixed unit's loss is thrust_coefficient)")
    grid = np.arange(LOSS_GRID) * (2.0 * math.pi / LOSS_GRID)
    factor = tp.loss_factor.copy()
    factor[i] *= 1.0 - loss(grid, s.value("loss"), s.value("centre_rad"), s.value("width_rad"))
    return dataclasses.replace(model, thrusters=dataclasses.replace(tp, loss_factor=factor))


EFFECT = Effect(
    name="hull_interaction", catalogue=("A4",), acts_on="thruster force", per_thruster=True,
    parameters=(Parameter("loss", "-", 0.3, 0.0, 0.8, "largest thrust loss λ, at the sector's centre"),
                Parameter("centre_deg", "deg", 225.0, 0.0, 360.0, "thrust direction β_c of the largest loss",
                          scale=DEG),
                Parameter("width_deg", "deg", 30.0, 5.0, 90.0, "width w of the lossy sector", scale=DEG)),
    doc=__doc__ or "", apply=apply)

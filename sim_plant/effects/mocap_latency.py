"""``mocap_latency`` (C1): the motion-capture frame stamped t shows the vessel at t − d (camera
exposure, processing, network) relative to the actuators' stamps. From input–output data alone it
is the same as a dead time in the thrust (design note §2.4): a timing calibration tells them apart."""

from __future__ import annotations

import dataclasses

from ..model import EffectSetting, PlantModel
from .base import Effect, Parameter


def apply(model: PlantModel, s: EffectSetting) -> PlantModel:
    m = model.measurement
    return dataclasses.replace(model, measurement=dataclasses.replace(m, latency_s=m.latency_s + s.value("delay_s")))


EFFECT = Effect(
    name="mocap_latency", catalogue=("C1",), acts_on="measurement", per_thruster=False,
    parameters=(Parameter("delay_s", "s", 0.0, 0.0, 1.0, "pose delay d"),),
    doc=__doc__ or "", apply=apply)

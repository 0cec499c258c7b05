"""``thruster_lag`` (A7, the drive's response): one thruster's rpm and azimuth follow their set-points
slower or faster than the model says — the time constants of Eqs. (3.10)–(3.11) and the rpm rate
limit times factors. A lag between rpm and thrust itself (inflow build-up) is not modelled here."""

from __future__ import annotations

import dataclasses

from ..model import EffectSetting, PlantModel
from .base import Effect, Parameter, thruster_index


def apply(model: PlantModel, s: EffectSetting) -> PlantModel:
    i = thruster_index(model, s)
    tp = model.thrusters
    tc, az_tc, rate = tp.rpm_time_constant_s.copy(), tp.azimuth_time_constant_s.copy(), tp.rpm_rate_rpm_s.copy()
    tc[i] *= s.value("rpm_time_factor")
    az_tc[i] *= s.value("azimuth_time_factor")
    rate[i] *= s.value("rpm_rate_factor")
    return dataclasses.replace(model, thrusters=dataclasses.replace(
        tp, rpm_time_constant_s=tc, azimuth_time_constant_s=az_tc, rpm_rate_rpm_s=rate))


EFFECT = Effect(
    name="thruster_lag", catalogue=("A7",), acts_on="actuator dynamics", per_thruster=True,
    parameters=(Parameter("rpm_time_factor", "-", 1.0, 0.1, 20.0, "factor on the rpm time constant"),
                Parameter("azimuth_time_factor", "-", 1.0, 0.1, 20.0, "factor on the azimuth time constant"),
                Parameter("rpm_rate_factor", "-", 1.0, 0.1, 10.0, "factor on the rpm rate limit")),
    doc=__doc__ or "", apply=apply)

"""A measured run as arrays: what model validation needs of a stand run, and nothing of how it was
recorded (reading a bag into this is dp_nodes.bags' job).

The stand's three streams (dissertation App. C): the motion-capture pose of the model in the
tank/carriage frame at ~10 Hz, the actuators' measured rpm and thrust direction at ~10 Hz, and the
set-points sent to them. Times are seconds from the run's first sample, whatever clock the
recording used (``t0_epoch_s`` keeps that clock's value of t = 0); samples are where they were
taken (jitter, gaps and dropped frames stay visible: nothing is resampled here).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

Array = NDArray[np.float64]


def _frozen(a: object, dtype: type = float) -> NDArray[Any]:
    out: NDArray[Any] = np.array(a, dtype=dtype)
    out.flags.writeable = False
    return out


@dataclass(frozen=True)
class PoseSeries:
    """Motion-capture frames.

    Attributes
    ----------
    t_s
        (N,) sample times [s], strictly increasing.
    eta_tank
        (N, 3) x [m], y [m], ψ [rad] of the body origin in the tank frame, ψ as measured (wrapped);
        rows of invalid frames are NaN.
    valid
        (N,) False where the body was not tracked.
    frame_number
        (N,) the camera system's frame counter (gaps: frames the network dropped).
    residual_m
        (N,) mean marker residual [m] (NaN when unknown).
    """

    t_s: Array
    eta_tank: Array
    valid: NDArray[np.bool_]
    frame_number: NDArray[np.int64]
    residual_m: Array

    def __post_init__(self) -> None:
        t = _frozen(self.t_s)
        n = t.shape[0]
        eta = _frozen(self.eta_tank).reshape(n, 3)
        valid = _frozen(self.valid, bool).reshape(n)
        if n and not np.all(np.diff(t) > 0.0):
            raise ValueError("pose times must be strictly increasing")
        if not np.all(np.isfinite(eta[valid])):
            raise ValueError("a valid pose frame holds a non-finite value")
        eta = np.where(valid[:, None], eta, np.nan)
        eta.flags.writeable = False
        object.__setattr__(self, "t_s", t)
        object.__setattr__(self, "eta_tank", eta)
        object.__setattr__(self, "valid", valid)
        object.__setattr__(self, "frame_number", _frozen(self.frame_number, np.int64).reshape(n))
        object.__setattr__(self, "residual_m", _frozen(self.residual_m).reshape(n))

    @property
    def count(self) -> int:
        return int(self.t_s.shape[0])


@dataclass(frozen=True)
class ActuatorSeries:
    """Per-thruster rpm and thrust direction over time (measured feedback, or set-points).

    Attributes
    ----------
    t_s
        (M,) sample times [s], strictly increasing.
    rpm
        (M, n) propeller speed [rpm], thrusters in ``MeasuredRun.thruster_names`` order.
    azimuth_rad
        (M, n) thrust direction β [rad] from body +x towards +y (port).
    status
        (M, n) the drives' status bits (dp_msgs/ThrusterFeedback; 0 for set-points).
    """

    t_s: Array
    rpm: Array
    azimuth_rad: Array
    status: NDArray[np.int64]

    def __post_init__(self) -> None:
        t = _frozen(self.t_s)
        m = t.shape[0]
        rpm = _frozen(self.rpm)
        if rpm.ndim != 2 or rpm.shape[0] != m:
            raise ValueError(f"rpm must be (samples, thrusters), got {rpm.shape} for {m} samples")
        az = _frozen(self.azimuth_rad)
        if az.shape != rpm.shape:
            raise ValueError(f"azimuth_rad {az.shape} and rpm {rpm.shape} differ in shape")
        if m and not np.all(np.diff(t) > 0.0):
            raise ValueError("actuator times must be strictly increasing")
        if not (np.all(np.isfinite(rpm)) and np.all(np.isfinite(az))):
            raise ValueError("actuator samples must be finite")
        object.__setattr__(self, "t_s", t)
        object.__setattr__(self, "rpm", rpm)
        object.__setattr__(self, "azimuth_rad", az)
        object.__setattr__(self, "status", _frozen(self.status, np.int64).reshape(rpm.shape))

    @property
    def count(self) -> int:
        return int(self.t_s.shape[0])


@dataclass(frozen=True)
class MeasuredRun:
    """One run of the stand: pose, actuator feedback and (when recorded) set-points.

    ``notes`` are what reading found and repaired or kept (duplicates dropped, out-of-order
    stamps sorted, invalid frames, dropped camera frames, gaps), one sentence each, for the report.
    """

    name: str
    source: str
    thruster_names: tuple[str, ...]
    pose: PoseSeries
    feedback: ActuatorSeries
    setpoints: ActuatorSeries | None = None
    t0_epoch_s: float = 0.0
    notes: tuple[str, ...] = field(default=())

    def __post_init__(self) -> None:
        n = len(self.thruster_names)
        for label, series in (("feedback", self.feedback), ("setpoints", self.setpoints)):
            if series is not None and series.rpm.shape[1] != n:
                raise ValueError(f"{label} has {series.rpm.shape[1]} thrusters, the run names {n}")
        if self.pose.count < 2 or not np.any(self.pose.valid):
            raise ValueError(f"{self.source}: fewer than two pose frames, or none valid")
        if self.feedback.count < 2:
            raise ValueError(f"{self.source}: fewer than two actuator feedback samples")

    @property
    def duration_s(self) -> float:
        """From the first to the last sample of pose and feedback alike [s]."""
        return float(min(self.pose.t_s[-1], self.feedback.t_s[-1]) - max(self.pose.t_s[0], self.feedback.t_s[0]))

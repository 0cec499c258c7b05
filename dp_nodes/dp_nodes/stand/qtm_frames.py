"""What a QTM frame of the model's rigid body means in the DP's frames (pure).

QTM reports, per frame, the rigid body's position [mm] in its own global frame (set by the
L-frame calibration: right-handed, z up) and its orientation as Euler angles [deg] with QTM's
standard definition (a1 about x = roll, a2 about y = pitch, a3 about z = yaw, each in (−180, 180]),
and the mean residual of the marker fit [mm]. A body that is not tracked comes as NaN.

The DP works in the tank/carriage frame (msv_1to36.md: x along the tank, y to port, z up) with
the pose of the *ship's* reference point (Lpp/2 on the centreline) and its heading ψ. Two planar
transforms in the stand file (:class:`FrameTransform`) connect them:

    ψ      = a3 + θ_q − θ_b                       (θ_q: QTM x axis from tank x, CCW;
    p_rb   = o_q + R(θ_q) · p_qtm / 1000           θ_b: rigid-body x axis from ship x)
    p_ship = p_rb − R(ψ) · r_b                     (r_b: rigid-body origin in the ship frame [m])

z, roll and pitch are carried as QTM gives them (z from the QTM origin; roll and pitch small).
A frame is valid only when every number is finite and the residual is at most the configured
maximum: an invalid frame carries NaN in its pose, never numbers (MocapPose.msg).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

from static_tool.kinematics import wrap_pi_scalar

MM = 1e-3
NAN = math.nan


@dataclass(frozen=True)
class FrameTransform:
    """QTM global frame → tank/carriage frame, and rigid body → ship body frame (planar)."""

    qtm_origin_m: tuple[float, float] = (0.0, 0.0)   # QTM origin in the tank frame [m]
    qtm_yaw_rad: float = 0.0                         # θ_q: QTM x axis from tank x, CCW [rad]
    body_offset_m: tuple[float, float] = (0.0, 0.0)  # r_b: rigid-body origin in the ship frame [m]
    body_yaw_rad: float = 0.0                        # θ_b: rigid-body x axis from ship x, CCW [rad]


@dataclass(frozen=True)
class StandFrame:
    """One motion-capture frame in the DP's frames, as the qualisys node publishes it."""

    frame_number: int        # QTM's frame counter (gaps: frames QTM did not send)
    camera_time_s: float     # QTM's timestamp [s] (its own clock: µs since the capture started)
    x_m: float
    y_m: float
    yaw_rad: float           # ψ, wrapped to (−π, π]
    z_m: float
    roll_rad: float
    pitch_rad: float
    residual_m: float        # mean marker residual [m] (NaN when QTM gave none)
    valid: bool
    why: str = ""            # why not valid: "untracked", "residual", "no body", "stale"


def invalid_frame(frame_number: int, camera_time_s: float, why: str, residual_m: float = NAN) -> StandFrame:
    """A frame that says "no pose": NaN in every pose field."""
    return StandFrame(frame_number, camera_time_s, NAN, NAN, NAN, NAN, NAN, NAN, residual_m, False, why)


def frame_of_qtm(frame_number: int, timestamp_us: int, position_mm: Sequence[float], euler_deg: Sequence[float],
                 residual_mm: float, transform: FrameTransform, max_residual_m: float) -> StandFrame:
    """The ship's pose in the tank frame from one rigid body of a QTM frame (module docstring)."""
    camera_time_s = timestamp_us * 1e-6
    residual_m = residual_mm * MM
    values = (*position_mm, *euler_deg)
    if not all(math.isfinite(v) for v in values):
        return invalid_frame(frame_number, camera_time_s, "untracked", residual_m)
    if not math.isfinite(residual_m) or residual_m > max_residual_m:
        return invalid_frame(frame_number, camera_time_s, "residual", residual_m)
    xq, yq, zq = (v * MM for v in position_mm)
    roll, pitch, yaw = (math.radians(v) for v in euler_deg)
    tf = transform
    cq, sq = math.cos(tf.qtm_yaw_rad), math.sin(tf.qtm_yaw_rad)
    x_rb = tf.qtm_origin_m[0] + cq * xq - sq * yq
    y_rb = tf.qtm_origin_m[1] + sq * xq + cq * yq
    psi = wrap_pi_scalar(yaw + tf.qtm_yaw_rad - tf.body_yaw_rad)
    c, s = math.cos(psi), math.sin(psi)
    bx, by = tf.body_offset_m
    return StandFrame(frame_number, camera_time_s, x_rb - (c * bx - s * by), y_rb - (s * bx + c * by), psi, zq,
                      roll, pitch, residual_m, True)


def qtm_of_pose(x_m: float, y_m: float, psi_rad: float, transform: FrameTransform) -> tuple[tuple[float, float], float]:
    """The inverse of :func:`frame_of_qtm` in the plane: the rigid body's QTM position [mm] and
    yaw a3 [deg] for the ship at (x, y, ψ) in the tank frame (what an emulated QTM reports)."""
    tf = transform
    c, s = math.cos(psi_rad), math.sin(psi_rad)
    bx, by = tf.body_offset_m
    dx, dy = x_m + c * bx - s * by - tf.qtm_origin_m[0], y_m + s * bx + c * by - tf.qtm_origin_m[1]
    cq, sq = math.cos(tf.qtm_yaw_rad), math.sin(tf.qtm_yaw_rad)
    yaw = wrap_pi_scalar(psi_rad + tf.body_yaw_rad - tf.qtm_yaw_rad)
    return ((cq * dx + sq * dy) / MM, (-sq * dx + cq * dy) / MM), math.degrees(yaw)


class StaleWatch:
    """Whether frames have stopped coming: none for more than ``stale_s`` [s] on a monotonic clock
    (before the first frame: counted from ``start_s``). The clock is the caller's, so the
    decision is a pure function of the times it is given."""

    def __init__(self, stale_s: float, start_s: float) -> None:
        self.stale_s = stale_s
        self.last_s = start_s

    def frame(self, now_s: float) -> None:
        self.last_s = now_s

    def stale(self, now_s: float) -> bool:
        return now_s - self.last_s > self.stale_s

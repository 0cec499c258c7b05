"""The simulated Qualisys: what the stand's motion capture reports for a given true motion.

Pure numpy. A frame at publication time t shows the vessel at t − latency (linear interpolation of
the plant's truth, heading unwrapped), plus seeded white noise; with probability
``dropout_probability`` the rigid body is lost for that frame (QTM then reports NaN and the frame
is flagged invalid), and in the scenario's outage windows every frame is.
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from static_tool.kinematics import wrap_pi_scalar

from ..config.scenario import QualisysParams

Array = NDArray[np.float64]


@dataclass(frozen=True)
class MocapFrame:
    eta: Array          # x [m], y [m], ψ [rad] in the tank frame (NaN when not valid)
    camera_time_s: float
    valid: bool
    residual_m: float


#: Truth kept for the latency model [s]
HISTORY_S = 2.0


class TruthHistory:
    """The plant's truth of the last :data:`HISTORY_S` (time [s], pose x [m], y [m], ψ [rad]),
    in which a frame's pose is interpolated. Plain floats: a frame reads two samples."""

    def __init__(self, plant_dt_s: float, latency_s: float) -> None:
        if latency_s > HISTORY_S:
            raise ValueError(f"qualisys.latency_s = {latency_s} exceeds the {HISTORY_S} s truth history")
        keep = int(HISTORY_S / plant_dt_s) + 2
        self.times: deque[float] = deque(maxlen=keep)
        self.etas: deque[tuple[float, float, float]] = deque(maxlen=keep)

    def add(self, t_s: float, eta: Sequence[float] | Array) -> None:
        x, y, psi = np.asarray(eta, dtype=float).reshape(3).tolist() if isinstance(eta, np.ndarray) else eta
        self.times.append(float(t_s))
        self.etas.append((float(x), float(y), float(psi)))

    def at(self, t_s: float) -> Array:
        """Truth at ``t_s``, linear between the samples around it (clamped to the first and last);
        ψ interpolated on the unwrapped angle and wrapped to (−π, π]."""
        return np.array(self.at_floats(t_s))

    def at_floats(self, t_s: float) -> tuple[float, float, float]:
        """:meth:`at` as three floats."""
        times, etas = self.times, self.etas
        if t_s <= times[0]:
            x, y, psi = etas[0]
        elif t_s >= times[-1]:
            x, y, psi = etas[-1]
        else:
            j = len(times) - 2
            while times[j] >= t_s:  # the latency is short: look back from the newest sample
                j -= 1
            w = (t_s - times[j]) / (times[j + 1] - times[j])
            a, b = etas[j], etas[j + 1]
            b_psi = a[2] + wrap_pi_scalar(b[2] - a[2])
            x, y, psi = a[0] + w * (b[0] - a[0]), a[1] + w * (b[1] - a[1]), a[2] + w * (b_psi - a[2])
        return x, y, wrap_pi_scalar(psi)


def sample_frame(history: TruthHistory, t_s: float, params: QualisysParams, rng: np.random.Generator) -> MocapFrame:
    """One frame published at ``t_s``. Draws a fixed number of random numbers per frame (4), so
    a dropout does not shift the noise of later frames."""
    seen_at = t_s - params.latency_s
    noise = rng.standard_normal(3)
    lost = rng.random() < params.dropout_probability
    if lost or any(a <= t_s < b for a, b in params.outages_s):
        return MocapFrame(np.full(3, np.nan), seen_at, False, math.nan)
    x, y, psi = history.at_floats(seen_at)
    n0, n1, n2 = noise.tolist()
    sigma = params.position_noise_m
    eta = np.array([x + n0 * sigma, y + n1 * sigma, wrap_pi_scalar(psi + n2 * params.heading_noise_rad)])
    return MocapFrame(eta, seen_at, True, math.hypot(n0, n1) * sigma)


def usable_frame(x_m: float, y_m: float, yaw_rad: float, valid: bool) -> tuple[Array, bool]:
    """(eta, usable?) of a frame, eta = (x [m], y [m], ψ [rad]) in the tank frame: a frame flagged
    invalid (no rigid body) or holding a NaN is not usable."""
    x, y, yaw = float(x_m), float(y_m), float(yaw_rad)
    return np.array([x, y, yaw]), bool(valid) and math.isfinite(x) and math.isfinite(y) and math.isfinite(yaw)

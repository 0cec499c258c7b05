"""The simulated Qualisys: what the stand's motion capture reports for a given true motion.

Pure numpy. A frame at publication time t shows the vessel at t − latency (linear interpolation of
the plant's truth, heading unwrapped), plus seeded white noise; with probability
``dropout_probability`` the rigid body is lost for that frame (QTM then reports NaN and the frame
is flagged invalid).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from .scenario import QualisysParams

Array = NDArray[np.float64]


@dataclass(frozen=True)
class MocapFrame:
    eta: Array          # x [m], y [m], ψ [rad] in the tank frame (NaN when not valid)
    camera_time_s: float
    valid: bool
    residual_m: float


def interpolate_eta(times_s: Array, etas: Array, t_s: float) -> Array:
    """Truth at ``t_s`` from samples (times ascending); ψ interpolated on the unwrapped angle and
    wrapped to (−π, π]."""
    if t_s <= times_s[0]:
        eta = etas[0].copy()
    elif t_s >= times_s[-1]:
        eta = etas[-1].copy()
    else:
        j = int(np.searchsorted(times_s, t_s)) - 1
        w = (t_s - times_s[j]) / (times_s[j + 1] - times_s[j])
        a, b = etas[j], etas[j + 1].copy()
        b[2] = a[2] + math.remainder(b[2] - a[2], 2.0 * math.pi)
        eta = a + w * (b - a)
    eta[2] = math.remainder(eta[2], 2.0 * math.pi)
    return eta


def sample_frame(times_s: Array, etas: Array, t_s: float, params: QualisysParams, rng: np.random.Generator) -> MocapFrame:
    """One frame published at ``t_s``. Draws a fixed number of random numbers per frame (4), so
    a dropout does not shift the noise of later frames."""
    seen_at = t_s - params.latency_s
    noise = rng.standard_normal(3)
    lost = rng.random() < params.dropout_probability
    if lost:
        return MocapFrame(np.full(3, np.nan), seen_at, False, math.nan)
    eta = interpolate_eta(times_s, etas, seen_at)
    eta = eta + noise * np.array([params.position_noise_m, params.position_noise_m, params.heading_noise_rad])
    eta[2] = math.remainder(eta[2], 2.0 * math.pi)
    return MocapFrame(eta, seen_at, True, float(np.hypot(noise[0], noise[1]) * params.position_noise_m))

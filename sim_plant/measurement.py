"""How the motion capture sees the vessel: the measured pose against the state of the body origin.

Three imperfections of a real stand (model_validation_design.md §2.4), all zero by default:

* latency d [s] (C1): the frame stamped t shows the body at t − d;
* lever arm l = (l_x, l_y) [m] (C2): the tracked point sits at l in the body frame from the body
  origin, so p_m = p + R(ψ) l and the measured point moves at ν + r (−l_y, l_x, 0);
* heading bias δ [rad] (C3): the marker set's axes are turned by δ, ψ_m = ψ + δ.

:meth:`MeasurementModel.measured` maps a state to what the camera reports, :meth:`state_of` the
reverse (exact for the lever arm and the bias; latency is a shift in time, applied by the caller).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

Array = NDArray[np.float64]


@dataclass(frozen=True)
class MeasurementModel:
    latency_s: float = 0.0
    lever_arm_m: tuple[float, float] = (0.0, 0.0)
    heading_bias_rad: float = 0.0

    @property
    def ideal(self) -> bool:
        return self.latency_s == 0.0 and self.lever_arm_m == (0.0, 0.0) and self.heading_bias_rad == 0.0

    def measured(self, eta: Array) -> Array:
        """(…, 3) body-origin pose → measured pose (x_m, y_m, ψ_m) [m, m, rad], tank frame."""
        e = np.asarray(eta, dtype=float)
        lx, ly = self.lever_arm_m
        c, s = np.cos(e[..., 2]), np.sin(e[..., 2])
        return np.stack([e[..., 0] + c * lx - s * ly, e[..., 1] + s * lx + c * ly, e[..., 2] + self.heading_bias_rad],
                        axis=-1)

    def state_of(self, eta_m: Array, nu_m: Array) -> tuple[Array, Array]:
        """Measured pose and the measured point's body velocity → the body origin's (η, ν)."""
        em = np.asarray(eta_m, dtype=float)
        vm = np.asarray(nu_m, dtype=float)
        lx, ly = self.lever_arm_m
        psi = em[..., 2] - self.heading_bias_rad
        c, s = np.cos(psi), np.sin(psi)
        eta = np.stack([em[..., 0] - (c * lx - s * ly), em[..., 1] - (s * lx + c * ly), psi], axis=-1)
        # the measured velocity is the point's, in axes turned by δ: turn back, then remove r × l
        cb, sb = np.cos(self.heading_bias_rad), np.sin(self.heading_bias_rad)
        u_p = cb * vm[..., 0] - sb * vm[..., 1]
        v_p = sb * vm[..., 0] + cb * vm[..., 1]
        r = vm[..., 2]
        return eta, np.stack([u_p + r * ly, v_p - r * lx, r], axis=-1)

"""Hull of the 3-DOF model: rigid body, added mass, damping, Coriolis–centripetal terms.

Dissertation Eq. (3.1) (Fossen 2021, Ch. 6–7 and §10.3 for the current):

    η̇ = R(ψ) ν,
    M_RB ν̇ + M_A ν̇_r + C_RB(ν) ν + C_A(ν_r) ν_r + D(ν_r) ν_r = τ_thr + τ_env,   ν_r = ν − ν_c,

with the utility model, Eqs. (3.7)–(3.8), as the default (C_RB and C_A off). With an
earth-fixed current, ν_c = R(ψ)ᵀ v_c and ν̇_c = −S(r) ν_c (+ the ramp's own rate), so
M_A ν̇_r = M_A ν̇ − M_A ν̇_c: the last part is the load "current_acceleration" below.

Each load function returns the generalised force the term puts on the **right-hand side**
(X [N], Y [N], N [N·m], body frame at the body origin, x forward, y port). The functions take
the velocity components as floats or as numpy arrays of any common shape (plain arithmetic
and ``abs``), so the same formula serves the simulator's scalar loop and vectorised checks.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TypeVar

import numpy as np
from numpy.typing import ArrayLike, NDArray

Array = NDArray[np.float64]
F = TypeVar("F", float, Array)
DEG_PER_RAD = 180.0 / math.pi


@dataclass(frozen=True)
class RigidBody:
    """Mass [kg], yaw inertia about the CoG [kg·m²] and the CoG's x in the body frame [m]."""

    mass_kg: float
    yaw_inertia_kg_m2: float
    cog_x_m: float = 0.0

    def mass_matrix(self) -> Array:
        """M_RB at the body origin: [[m, 0, 0], [0, m, m x_g], [0, m x_g, I_z + m x_g²]]
        (Eq. 3.3 for x_g = 0; Fossen 2021 Ch. 6, the 3-DOF form with the CoG on the centreline)."""
        m, xg = self.mass_kg, self.cog_x_m
        return np.array([[m, 0.0, 0.0], [0.0, m, m * xg], [0.0, m * xg, self.yaw_inertia_kg_m2 + m * xg * xg]])


@dataclass(frozen=True)
class AddedMass:
    """Zero-frequency added mass of Eq. (3.4), positive numbers [kg, kg·m, kg·m²]."""

    a11_kg: float
    a22_kg: float
    a26_kg_m: float
    a66_kg_m2: float

    def matrix(self) -> Array:
        """M_A = [[A11, 0, 0], [0, A22, A26], [0, A26, A66]], Eq. (3.4)."""
        return np.array([[self.a11_kg, 0.0, 0.0], [0.0, self.a22_kg, self.a26_kg_m],
                         [0.0, self.a26_kg_m, self.a66_kg_m2]])


@dataclass(frozen=True)
class Damping:
    """Hydrodynamic derivatives of Eq. (3.6) in SI (r in rad/s), signs as printed (negative).

    ``x_u`` = X_u [kg/s], ``x_uu`` = X_|u|u [kg/m], ``y_v`` = Y_v [kg/s], ``y_vv`` = Y_|v|v [kg/m],
    ``y_r`` = Y_r [kg·m/s], ``y_rr`` = Y_|r|r [kg·m], ``n_v`` = N_v [kg·m/s], ``n_vv`` = N_|v|v [kg],
    ``n_r`` = N_r [kg·m²/s], ``n_rr`` = N_|r|r [kg·m²]; the doubly coupled terms of Eq. (3.6) that the
    utility model (3.8) drops: ``y_rv`` = Y_|r|v [kg], ``y_vr`` = Y_|v|r [kg], ``n_rv`` = N_|r|v
    [kg·m], ``n_vr`` = N_|v|r [kg·m].
    """

    x_u: float
    x_uu: float
    y_v: float
    y_vv: float
    y_r: float = 0.0
    y_rr: float = 0.0
    n_v: float = 0.0
    n_vv: float = 0.0
    n_r: float = 0.0
    n_rr: float = 0.0
    y_rv: float = 0.0
    y_vr: float = 0.0
    n_rv: float = 0.0
    n_vr: float = 0.0

    def linear_matrix(self) -> Array:
        """D_L, the linear part of D(ν) (positive diagonal for dissipative coefficients)."""
        return -np.array([[self.x_u, 0.0, 0.0], [0.0, self.y_v, self.y_r], [0.0, self.n_v, self.n_r]])


def damping_xyz(u: F, v: F, r: F, d: Damping) -> tuple[F, F, F]:
    """−D(ν_r) ν_r of Eq. (3.6) (Eq. (3.8) when the coupled terms are zero) at ν_r = (u, v, r).

    X = (X_u + X_|u|u |u|) u,
    Y = (Y_v + Y_|v|v |v| + Y_|r|v |r|) v + (Y_r + Y_|v|r |v| + Y_|r|r |r|) r,
    N = (N_v + N_|v|v |v| + N_|r|v |r|) v + (N_r + N_|v|r |v| + N_|r|r |r|) r.
    """
    au, av, ar = abs(u), abs(v), abs(r)
    x = (d.x_u + d.x_uu * au) * u
    y = (d.y_v + d.y_vv * av + d.y_rv * ar) * v + (d.y_r + d.y_vr * av + d.y_rr * ar) * r
    n = (d.n_v + d.n_vv * av + d.n_rv * ar) * v + (d.n_r + d.n_vr * av + d.n_rr * ar) * r
    return x, y, n


def coriolis_rigid_body_xyz(u: F, v: F, r: F, rb: RigidBody) -> tuple[F, F, F]:
    """−C_RB(ν) ν with C_RB = [[0, 0, −m(x_g r + v)], [0, 0, m u], [m(x_g r + v), −m u, 0]]
    (Eq. 3.5 for x_g = 0; Fossen 2021 Ch. 6, 3-DOF): (m v r + m x_g r², −m u r, −m x_g u r)."""
    m, xg = rb.mass_kg, rb.cog_x_m
    return m * (v * r + xg * r * r), -m * u * r, -m * xg * u * r


def coriolis_added_mass_xyz(u: F, v: F, r: F, am: AddedMass) -> tuple[F, F, F]:
    """−C_A(ν_r) ν_r with C_A = [[0, 0, −(A22 v + A26 r)], [0, 0, A11 u], [A22 v + A26 r, −A11 u, 0]]
    (Eq. 3.5 in the form of Fossen 2021 Ch. 6, 3-DOF): ((A22 v + A26 r) r, −A11 u r, −(A22 − A11) u v − A26 u r).
    The yaw part −(A22 − A11) u v is the Munk moment."""
    a11, a22, a26 = am.a11_kg, am.a22_kg, am.a26_kg_m
    return (a22 * v + a26 * r) * r, -a11 * u * r, -(a22 - a11) * u * v - a26 * u * r


def current_acceleration_xyz(du_c: F, dv_c: F, am: AddedMass) -> tuple[F, F, F]:
    """M_A ν̇_c: the part of M_A ν̇_r (Eq. 3.1) due to the current's rate in the body frame
    (ν̇_c = −S(r) ν_c for a constant earth-fixed current, Fossen 2021 §10.3), moved to the
    right-hand side: (A11 u̇_c, A22 v̇_c, A26 v̇_c)."""
    return am.a11_kg * du_c, am.a22_kg * dv_c, am.a26_kg_m * dv_c


def _stack(xyz: tuple[Array, Array, Array]) -> Array:
    return np.stack(np.broadcast_arrays(*xyz), axis=-1)


def damping_load(nu_r: ArrayLike, d: Damping) -> Array:
    """−D(ν_r) ν_r [N, N, N·m] for ν_r of shape (..., 3), Eq. (3.6)/(3.8)."""
    n = np.asarray(nu_r, dtype=float)
    return _stack(damping_xyz(n[..., 0], n[..., 1], n[..., 2], d))


def coriolis_rigid_body_load(nu: ArrayLike, rb: RigidBody) -> Array:
    """−C_RB(ν) ν [N, N, N·m] for ν of shape (..., 3), Eq. (3.5)."""
    n = np.asarray(nu, dtype=float)
    return _stack(coriolis_rigid_body_xyz(n[..., 0], n[..., 1], n[..., 2], rb))


def coriolis_added_mass_load(nu_r: ArrayLike, am: AddedMass) -> Array:
    """−C_A(ν_r) ν_r [N, N, N·m] for ν_r of shape (..., 3), Eq. (3.5)."""
    n = np.asarray(nu_r, dtype=float)
    return _stack(coriolis_added_mass_xyz(n[..., 0], n[..., 1], n[..., 2], am))



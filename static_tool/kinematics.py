"""Planar kinematics shared by every package: the 3-DOF rotation R(ψ) and the angle wraps.

Frames as in ``msv_1to36.md`` and REP-103: body x forward, y to port, z up; the tank (or earth)
frame x along the tank, y to its port side, ψ counter-clockwise from tank +x. Every other module
rotates and wraps through these functions, so the conventions live in one place.

Three wraps, each for a reason:

* :func:`wrap_pi` onto (−π, π] — heading errors and estimates (the observer, PID, indicators);
* :func:`wrap_neg_pi` onto [−π, π) — the shortest turn of an azimuth drive, and offsets of a
  thrust angle from a sector's centre (a turn of exactly π goes clockwise);
* :func:`wrap_2pi` onto [0, 2π) — thrust and environment angles used as table abscissae.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

Array = NDArray[np.float64]
TWO_PI = 2.0 * math.pi


def R_tank_from_body(psi_rad: float) -> Array:
    """R(ψ) of Fossen (2021) Eq. 2.x / dissertation Eq. (3.2): maps body (u, v, r) into tank
    (ẋ, ẏ, ψ̇); its transpose maps tank-frame forces into the body frame. ψ [rad]."""
    c, s = math.cos(psi_rad), math.sin(psi_rad)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def wrap_pi(angle: ArrayLike) -> Array:
    """Angle wrapped onto (−π, π] [rad]."""
    a = np.asarray(angle, dtype=float)
    return np.asarray(math.pi - np.mod(math.pi - a, TWO_PI))


def wrap_pi_scalar(angle: float) -> float:
    """:func:`wrap_pi` of one Python float: the same operations, bit for bit, without numpy's
    per-call cost [rad]."""
    return math.pi - (math.pi - angle) % TWO_PI


def wrap_neg_pi(angle: ArrayLike) -> Array:
    """Angle wrapped onto [−π, π) [rad]."""
    return np.asarray(np.mod(np.asarray(angle, dtype=float) + math.pi, TWO_PI) - math.pi, dtype=float)


def wrap_2pi(angle: ArrayLike) -> Array:
    """Angle wrapped onto [0, 2π) [rad]."""
    return np.asarray(np.mod(np.asarray(angle, dtype=float), TWO_PI), dtype=float)


def wrap_2pi_scalar(angle: float) -> float:
    """:func:`wrap_2pi` of one Python float, bit for bit [rad]."""
    return angle % TWO_PI


def angle_offset(theta: ArrayLike, centre: ArrayLike) -> Array:
    """Signed offset of ``theta`` from ``centre``, wrapped onto [−π, π) [rad]."""
    return wrap_neg_pi(np.asarray(theta, dtype=float) - centre)


def wrap_neg_pi_scalar(angle: float) -> float:
    """:func:`wrap_neg_pi` of one Python float, bit for bit [rad]."""
    return (angle + math.pi) % TWO_PI - math.pi

"""Interaction losses and forbidden sectors, DNV-ST-0111 §3.11 (reference §6).

Full scale. Angles are thrust angles in the §3.8.2 convention (0 = thrust forward, counter-
clockwise, radians). The race leaves opposite to the thrust, so a thrust angle that points
*away* from an obstacle flushes it.

Each angle-dependent loss is an :class:`AngularLoss`: an exact factor function of the thrust
angle plus the angles where it has a kink, which the polygon approximation must keep as
vertices.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .kinematics import TWO_PI, angle_offset, wrap_2pi
from .vessel import Skeg, Thruster, Vessel

Array = NDArray[np.float64]


@dataclass(frozen=True)
class AngularLoss:
    """A thrust-efficiency factor as a function of the thrust angle.

    ``cartesian`` marks a loss whose boundary is a straight chord between its breakpoints
    (dead-thruster flushing, Fig. 3-6); otherwise the factor is linear in the angle.
    """

    name: str
    breakpoints_rad: tuple[float, ...]
    evaluate: Callable[[Array], Array]
    cartesian: bool = False


@dataclass(frozen=True)
class Sector:
    """An open sector of thrust angles (centre ± half-width) a thruster may not use [rad]."""

    name: str
    centre_rad: float
    half_width_rad: float

    def contains(self, theta: ArrayLike) -> NDArray[np.bool_]:
        # the edges themselves are allowed (closed complement), with a little slack for round-off
        return np.abs(angle_offset(theta, self.centre_rad)) < self.half_width_rad - 1e-9


def _distance(a: Thruster, b: Thruster) -> float:
    return math.hypot(a.x_m - b.x_m, a.y_m - b.y_m)


def _towards(i: Thruster, j: Thruster) -> float:
    """Thrust angle of ``i`` whose race hits ``j``: direction of the vector from j to i."""
    return math.atan2(i.y_m - j.y_m, i.x_m - j.x_m)


def forbidden_sectors(vessel: Vessel, i: int, dead: frozenset[int]) -> list[Sector]:
    """Forbidden thrust sectors of thruster ``i``: §3.11.3 and the user zones (Table A-6).

    A working thruster may not flush a *working* non-tunnel thruster closer than 15·D_i;
    flushing a dead one is a loss instead (:func:`dead_flushing_loss`).
    """
    me = vessel.thrusters[i]
    sectors = []
    for j, other in enumerate(vessel.thrusters):
        if j == i or j in dead or other.type == "tunnel":
            continue
        s = _distance(me, other)
        if s == 0.0 or s >= 15.0 * me.diameter_m:
            continue
        half = math.atan(0.1 + me.diameter_m / s)
        sectors.append(Sector(f"flushes {other.name}", _towards(me, other), half))
    for a, b in me.forbidden_zones_deg:
        start, end = math.radians(a), math.radians(b)
        width = (end - start) % TWO_PI
        sectors.append(Sector(f"user zone {a:g}-{b:g} deg", start + width / 2.0, width / 2.0))
    return sectors


def dead_flushing_loss(vessel: Vessel, i: int, j: int) -> AngularLoss | None:
    """Loss of working thruster ``i`` when its race hits dead thruster ``j``, §3.11.4.

    Interpolated linearly in Cartesian coordinates between the sector edges and its centre,
    as the standard's Fig. 3-6 says. ``None`` when it does not apply.
    """
    me, other = vessel.thrusters[i], vessel.thrusters[j]
    if other.type == "tunnel":
        return None
    s = _distance(me, other)
    d = me.diameter_m
    ducted = me.propeller == "ducted"
    if s == 0.0 or s >= (4.0 if ducted else 8.0) * d:
        return None
    phi = math.atan((0.35 if ducted else 0.6) * d / s)
    beta_c = 1.0 - 1.0 / (0.02 * (s / d) ** 2 + 0.25 * (s / d) + 1.2)
    centre = _towards(me, other)
    sin_phi = math.sin(phi)

    def evaluate(theta: Array) -> Array:
        delta = np.abs(angle_offset(theta, centre))
        inside = delta < phi
        dd = np.minimum(delta, phi)
        val = beta_c * sin_phi / (np.sin(phi - dd) + beta_c * np.sin(dd))
        return np.where(inside, val, 1.0)

    return AngularLoss(
        f"flushes dead {other.name}",
        tuple(float(a) for a in wrap_2pi([centre - phi, centre, centre + phi])),
        evaluate,
        cartesian=True,
    )


def skeg_loss(vessel: Vessel, i: int, skeg: Skeg) -> AngularLoss | None:
    """Loss of thruster ``i`` whose race hits a skeg or gondola, §3.11.5 (Tables 3-7, 3-8).

    Linear in the thrust angle between the table's breakpoints. ``None`` when it does not
    apply (tunnels, units below the base line, too far, or directly behind the skeg).
    """
    t = vessel.thrusters[i]
    if t.type == "tunnel" or t.z_m <= 0.0 or t.y_m == skeg.y_m:
        return None
    dx = skeg.x_m - t.x_m
    dy = skeg.y_m - t.y_m
    s = math.hypot(dx, dy) if skeg.x_m > t.x_m else abs(dy)
    limit = (8.0 if t.propeller == "ducted" else 15.0) * t.diameter_m
    if s >= limit:
        return None
    a_jet = math.atan(0.6 * t.diameter_m / s)
    if t.y_m > skeg.y_m:  # port of the skeg, Table 3-7
        a_flush = math.pi / 2 - math.atan(dx / dy)
        a_max = min(max(a_flush + a_jet, math.pi / 2), math.pi)
        pts = [(0.0, 1.0), (max(a_flush - a_jet, 0.0), 1.0), (a_max, 2 * a_max / math.pi - 1.0),
               (min(a_max + 4 * a_jet, math.pi), 1.0), (TWO_PI, 1.0)]
    else:  # starboard of the skeg, Table 3-8
        a_flush = 3 * math.pi / 2 - math.atan(dx / dy)
        a_max = max(min(a_flush - a_jet, 3 * math.pi / 2), math.pi)
        pts = [(0.0, 1.0), (max(a_max - 4 * a_jet, math.pi), 1.0), (a_max, 3.0 - 2 * a_max / math.pi),
               (min(a_flush + a_jet, TWO_PI), 1.0), (TWO_PI, 1.0)]
    xs = np.array([p[0] for p in pts])
    ys = np.array([p[1] for p in pts])

    def evaluate(theta: Array) -> Array:
        return np.interp(wrap_2pi(theta), xs, ys)

    return AngularLoss(f"skeg at x={skeg.x_m:g}", tuple(float(x) for x in xs[1:-1]), evaluate)


def table_loss(name: str, angle_deg: Sequence[float], factor: Sequence[float]) -> AngularLoss:
    """A Level 2 efficiency-vs-thrust-angle table, linear in angle and periodic."""
    a = np.asarray(angle_deg, dtype=float)
    f = np.asarray(factor, dtype=float)
    rad = np.deg2rad(a)

    def evaluate(theta: Array) -> Array:
        return np.interp(np.rad2deg(wrap_2pi(theta)), a, f, period=360.0)

    return AngularLoss(name, tuple(float(x) for x in wrap_2pi(rad)), evaluate)

"""Interaction losses and forbidden sectors, DNV-ST-0111 §3.11 (reference §6).

Full scale. Angles are thrust angles in the §3.8.2 convention (0 = thrust forward, counter-
clockwise, radians). The race leaves opposite to the thrust, so a thrust angle that points
*away* from an obstacle flushes it.

Each angle-dependent loss is an :class:`AngularLoss`: an exact factor function of the thrust
angle plus the angles where it has a kink, which the polygon approximation must keep as
vertices. Each also has a scalar twin (:meth:`AngularLoss.factor_at`, :meth:`Sector.contains_at`)
for the nonlinear reference, which asks for one angle at a time: the same operations in plain
``math``, equal to the array path to round-off.
"""

from __future__ import annotations

import bisect
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .kinematics import TWO_PI, angle_offset, wrap_2pi, wrap_2pi_scalar, wrap_neg_pi_scalar
from .vessel import Skeg, Thruster, Vessel

Array = NDArray[np.float64]


@dataclass(frozen=True)
class AngularLoss:
    """A thrust-efficiency factor as a function of the thrust angle.

    ``cartesian`` marks a loss whose boundary is a straight chord between its breakpoints
    (dead-thruster flushing, Fig. 3-6); otherwise the factor is linear in the angle.
    ``evaluate_scalar`` is ``evaluate`` for one Python float, without numpy's per-call cost;
    without one, :meth:`factor_at` falls back to ``evaluate``.
    """

    name: str
    breakpoints_rad: tuple[float, ...]
    evaluate: Callable[[Array], Array]
    cartesian: bool = False
    evaluate_scalar: Callable[[float], float] | None = None

    def factor_at(self, theta: float) -> float:
        """The factor at one thrust angle ``theta`` [rad], as a Python float."""
        if self.evaluate_scalar is None:
            return float(self.evaluate(np.asarray(theta, dtype=float)))
        return self.evaluate_scalar(theta)


@dataclass(frozen=True)
class Sector:
    """An open sector of thrust angles (centre ± half-width) a thruster may not use [rad]."""

    name: str
    centre_rad: float
    half_width_rad: float

    def contains(self, theta: ArrayLike) -> NDArray[np.bool_]:
        # the edges themselves are allowed (closed complement), with a little slack for round-off
        return np.abs(angle_offset(theta, self.centre_rad)) < self.half_width_rad - 1e-9

    def contains_at(self, theta: float) -> bool:
        """:meth:`contains` for one Python float [rad]."""
        return abs(wrap_neg_pi_scalar(theta - self.centre_rad)) < self.half_width_rad - 1e-9


def _interp_at(x: float, xp: Sequence[float], fp: Sequence[float]) -> float:
    """``np.interp(x, xp, fp)`` for one float and increasing ``xp``: the same interval (the one
    with xp[j] ≤ x < xp[j+1]), the same end values and the same formula as numpy's C loop."""
    if x != x:
        return x
    if x < xp[0]:
        return fp[0]
    if x >= xp[-1]:
        return fp[-1]
    j = bisect.bisect_right(xp, x) - 1
    if xp[j] == x:
        return fp[j]
    slope = (fp[j + 1] - fp[j]) / (xp[j + 1] - xp[j])
    return slope * (x - xp[j]) + fp[j]


def _distance(a: Thruster, b: Thruster) -> float:
    return math.hypot(a.x_m - b.x_m, a.y_m - b.y_m)


def _towards(i: Thruster, j: Thruster) -> float:
    """Thrust angle of ``i`` whose race hits ``j``: direction of the vector from j to i."""
    return math.atan2(i.y_m - j.y_m, i.x_m - j.x_m)


def forbidden_sectors(vessel: Vessel, i: int, dead: frozenset[int]) -> list[Sector]:
    """Forbidden thrust sectors of thruster ``i``: §3.11.3 and the user zones (Table A-6).

    A working thruster may not flush a *working* non-tunnel thruster closer than 15·D_i;
    flushing a dead one is a loss instead (:func:`dead_flushing_loss`). With the vessel's
    ``interactions.flushing`` off only the user zones are left.
    """
    me = vessel.thrusters[i]
    sectors = []
    for j, other in enumerate(vessel.thrusters):
        if not vessel.interactions.flushing or j == i or j in dead or other.type == "tunnel":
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

    def evaluate_scalar(theta: float) -> float:
        delta = abs(wrap_neg_pi_scalar(theta - centre))
        if not delta < phi:
            return 1.0
        return beta_c * sin_phi / (math.sin(phi - delta) + beta_c * math.sin(delta))

    return AngularLoss(
        f"flushes dead {other.name}",
        tuple(float(a) for a in wrap_2pi([centre - phi, centre, centre + phi])),
        evaluate,
        cartesian=True,
        evaluate_scalar=evaluate_scalar,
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

    xs_list, ys_list = xs.tolist(), ys.tolist()

    def evaluate_scalar(theta: float) -> float:
        return _interp_at(wrap_2pi_scalar(theta), xs_list, ys_list)

    return AngularLoss(f"skeg at x={skeg.x_m:g}", tuple(float(x) for x in xs[1:-1]), evaluate,
                       evaluate_scalar=evaluate_scalar)


def table_loss(name: str, angle_deg: Sequence[float], factor: Sequence[float]) -> AngularLoss:
    """A Level 2 efficiency-vs-thrust-angle table, linear in angle and periodic."""
    a = np.asarray(angle_deg, dtype=float)
    f = np.asarray(factor, dtype=float)
    rad = np.deg2rad(a)

    def evaluate(theta: Array) -> Array:
        return np.interp(np.rad2deg(wrap_2pi(theta)), a, f, period=360.0)

    # np.interp's own preparation of a periodic table (numpy/lib/_function_base_impl.py), once
    xp = a % 360.0
    order = np.argsort(xp)
    xp_list = np.concatenate((xp[order][-1:] - 360.0, xp[order], xp[order][0:1] + 360.0)).tolist()
    fp_list = np.concatenate((f[order][-1:], f[order], f[order][0:1])).tolist()

    def evaluate_scalar(theta: float) -> float:
        return _interp_at(math.degrees(wrap_2pi_scalar(theta)) % 360.0, xp_list, fp_list)

    return AngularLoss(name, tuple(float(x) for x in wrap_2pi(rad)), evaluate, evaluate_scalar=evaluate_scalar)

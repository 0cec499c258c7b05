"""Thrust regions: what force each actuator can deliver, and its split into convex zones.

Dissertation Ch. 4.2.2 (Figs. 4.1-4.4, Eqs. 4.2-4.7). Full scale, thrust in N, angles in the
§3.8.2 thrust-angle convention (0 = forward, counter-clockwise, rad).

A :class:`ThrustRegion` holds the *exact* capacity ρ(θ) of one actuator (nominal thrust × β_misc
× angle-dependent interaction losses, zero in forbidden sectors; ventilation, which depends on
the sea state, is a separate uniform factor applied by the caller) and its decomposition into
convex :class:`Zone` s. Each zone is a polygon (or a segment for tunnels and shaft lines) whose
vertices lie on the exact boundary; the largest radial deviation between polygon and exact
boundary is reported as :attr:`ThrustRegion.approximation_error` and kept below the requested
tolerance (1 % by default, as de Wit (2009) recommends).

A zone is written as linear rows ``G t ≤ h`` (``rays`` are the exact sector edges with h = 0,
``edges`` the polygon chords) and equality rows ``E t = 0``.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .interactions import AngularLoss, Sector, dead_flushing_loss, forbidden_sectors, skeg_loss, table_loss
from .kinematics import TWO_PI, angle_offset, wrap_2pi, wrap_2pi_scalar, wrap_neg_pi_scalar
from .tables import read_angle_table
from .thrust import MISC_LOSS, nominal_thrust_n, rudder_coefficients, rudder_fan
from .vessel import Thruster, Vessel

Array = NDArray[np.float64]
DEFAULT_TOLERANCE = 0.005
_EMPTY = np.zeros((0, 2))


@dataclass(frozen=True)
class Zone:
    """One convex piece of a thrust region (unit ventilation factor).

    ``kind``: ``polygon`` (fan from the origin between two rays), ``closed`` (a convex polygon
    around the origin, no rays), ``segment`` (a line through the origin), ``fan`` (propeller with
    rudder, ahead) or ``zero`` (a dead thruster, or one that can push nowhere). ``power_loss`` is
    the smallest efficiency factor in the zone, which sets the QP power weight (dissertation
    §4.2.4); where that is 0 (a direction of no thrust at the zone's edge, e.g. a skeg loss of
    DNV-ST-0111 Tables 3-7/3-8 with its worst angle clamped at 90°/270°) it is the zone's mean
    factor over its directions instead: the smallest would make the whole zone infinitely dear,
    although it delivers thrust everywhere but at that edge. Always > 0.
    """

    kind: str
    rays_G: Array
    edges_G: Array
    edges_h: Array
    E: Array
    vertices: Array
    theta_range: tuple[float, float]
    power_loss: float
    #: A tunnel's or shaft line's axis (+y or +x): thrust along −axis is astern, and its rows and
    #: vertices take the astern ventilation factor. ``None``: every direction is ahead.
    astern_axis: tuple[float, float] | None = None
    G: Array = field(init=False, repr=False)
    h_unit: Array = field(init=False, repr=False)
    row_astern: NDArray[np.bool_] = field(init=False, repr=False)
    vertex_astern: NDArray[np.bool_] = field(init=False, repr=False)

    def __post_init__(self) -> None:
        if not self.power_loss > 0.0:
            raise ValueError(f"zone {self.kind} {self.theta_range}: power loss {self.power_loss} must be > 0")
        object.__setattr__(self, "G", np.vstack([self.rays_G, self.edges_G]))
        object.__setattr__(self, "h_unit", np.concatenate([np.zeros(len(self.rays_G)), self.edges_h]))
        axis = np.zeros(2) if self.astern_axis is None else np.asarray(self.astern_axis, dtype=float)
        object.__setattr__(self, "row_astern", self.G @ axis < 0.0)
        object.__setattr__(self, "vertex_astern", self.vertices @ axis < 0.0)

    def h(self, scale: float = 1.0, astern_scale: float | None = None) -> Array:
        """Right-hand side of ``G t ≤ h`` with the region scaled by ``scale`` (ventilation), its
        astern rows by ``astern_scale`` (default ``scale``): §3.9.4's PLF is per direction."""
        if astern_scale is None or astern_scale == scale or not self.row_astern.any():
            return scale * self.h_unit
        return np.where(self.row_astern, astern_scale, scale) * self.h_unit


@dataclass(frozen=True)
class ThrustRegion:
    """Thrust region of one actuator in one failure case."""

    thruster: Thruster
    index: int
    dead: bool
    forward_n: float
    reverse_n: float
    losses: tuple[AngularLoss, ...]
    sectors: tuple[Sector, ...]
    zones: tuple[Zone, ...]
    approximation_error: float
    rudder: tuple[float, float] = (0.0, 0.0)  # (C_Y per deg, C_x per deg²) for shaft + rudder
    notes: tuple[str, ...] = field(default=())

    @property
    def segment_axis(self) -> Array:
        """Unit thrust direction of a tunnel (+y) or a shaft line (+x)."""
        return np.array([0.0, 1.0]) if self.thruster.type == "tunnel" else np.array([1.0, 0.0])

    def loss_factor(self, theta: ArrayLike) -> Array:
        """Product of the angle-dependent interaction losses at thrust angle ``theta``."""
        th = np.asarray(theta, dtype=float)
        f = np.ones_like(th)
        for loss in self.losses:
            f = f * loss.evaluate(th)
        return f

    def allowed(self, theta: ArrayLike) -> Array:
        th = np.asarray(theta, dtype=float)
        ok = np.ones(th.shape, dtype=bool)
        for s in self.sectors:
            ok &= np.logical_not(s.contains(th))
        return ok

    def capacity_n(self, theta: ArrayLike) -> Array:
        """Exact largest effective thrust at thrust angle ``theta`` (unit ventilation) [N].

        Tunnels and shaft lines have capacity only along their axis (any other angle gives 0);
        a shaft line with a rudder has the §3.10 fan ahead.
        """
        th = wrap_2pi(theta)
        if self.dead:
            return np.zeros_like(th)
        t = self.thruster
        if t.rotates:
            return np.where(self.allowed(th), self.forward_n * self.loss_factor(th), 0.0)
        axis_angle = math.atan2(self.segment_axis[1], self.segment_axis[0])
        fwd = np.abs(angle_offset(th, axis_angle)) < 1e-9
        rev = np.abs(angle_offset(th, axis_angle + math.pi)) < 1e-9
        cap = np.where(fwd, self.forward_n, 0.0) + np.where(rev, self.reverse_n, 0.0)
        if t.type == "shaft" and t.rudder != "none":
            cap = np.where(fwd, self.forward_n, cap)
            cap = np.maximum(cap, self._fan_capacity(th))
        return np.where(self.allowed(th), cap * self.loss_factor(th), 0.0)

    def _fan_capacity(self, theta: Array) -> Array:
        """Radius of the rudder fan boundary at thrust angle ``theta`` (0 outside the fan) [N]."""
        c_y, c_x = self.rudder
        a_max = min(self.thruster.rudder_max_deg, 30.0)
        tan = np.tan(np.where(np.cos(theta) > 0, theta, 0.0))
        # tan θ = C_Y α / (1 − C_x α²)  ⇒  C_x tan α² + C_Y α − tan = 0, the root near 0
        with np.errstate(divide="ignore", invalid="ignore"):
            disc = np.sqrt(c_y**2 + 4.0 * c_x * tan**2)
            alpha = np.where(np.abs(tan) > 1e-15, 2.0 * tan / (c_y + disc), 0.0)
        fx = 1.0 - c_x * alpha**2
        fy = c_y * alpha
        inside = (np.cos(theta) > 0) & (np.abs(alpha) <= a_max + 1e-9)
        return np.where(inside, self.forward_n * np.hypot(fx, fy), 0.0)

    # ---- one angle at a time -------------------------------------------------------------
    # The nonlinear reference asks for thousands of single angles per demand, where numpy's
    # per-call cost is most of the time: these are the methods above for one Python float, the
    # same operations in the same order in ``math``. tests/static_tool/test_regions.py holds them
    # to the array path within 1e-12 (on the development machine they agree bit for bit).

    def loss_factor_at(self, theta: float) -> float:
        """:meth:`loss_factor` at one thrust angle ``theta`` [rad]."""
        f = 1.0
        for loss in self.losses:
            f = f * loss.factor_at(theta)
        return f

    def allowed_at(self, theta: float) -> bool:
        """:meth:`allowed` at one thrust angle ``theta`` [rad]."""
        return not any(s.contains_at(theta) for s in self.sectors)

    def capacity_at(self, theta: float) -> float:
        """:meth:`capacity_n` at one thrust angle ``theta`` [rad], in N."""
        if self.dead:
            return 0.0
        th = wrap_2pi_scalar(theta)
        t = self.thruster
        if t.rotates:
            for s in self.sectors:
                if s.contains_at(th):
                    return 0.0
            return self.forward_n * self.loss_factor_at(th)
        axis = self.segment_axis
        axis_angle = math.atan2(float(axis[1]), float(axis[0]))
        fwd = abs(wrap_neg_pi_scalar(th - axis_angle)) < 1e-9
        rev = abs(wrap_neg_pi_scalar(th - (axis_angle + math.pi))) < 1e-9
        cap = (self.forward_n if fwd else 0.0) + (self.reverse_n if rev else 0.0)
        if t.type == "shaft" and t.rudder != "none":
            cap = self.forward_n if fwd else cap
            cap = max(cap, self._fan_capacity_at(th))
        return cap * self.loss_factor_at(th) if self.allowed_at(th) else 0.0

    def rudder_angle_at(self, theta: float) -> float:
        """The rudder angle α [deg] whose force points at thrust angle ``theta`` [rad] (ahead):
        tan θ = C_Y α / (1 − C_x α²), the root of C_x tan θ α² + C_Y α − tan θ = 0 near 0 (§3.10)."""
        c_y, c_x = self.rudder
        tan = math.tan(theta)
        # x * x where the array path squares an array (numpy's ** 2 is x * x, Python's is pow)
        disc = math.sqrt(c_y**2 + 4.0 * c_x * (tan * tan))
        return 2.0 * tan / (c_y + disc) if abs(tan) > 1e-15 else 0.0

    def _fan_capacity_at(self, theta: float) -> float:
        """:meth:`_fan_capacity` at one thrust angle ``theta`` [rad], in N."""
        c_y, c_x = self.rudder
        a_max = min(self.thruster.rudder_max_deg, 30.0)
        if not math.cos(theta) > 0:
            return 0.0
        alpha = self.rudder_angle_at(theta)
        if not abs(alpha) <= a_max + 1e-9:
            return 0.0
        # np.hypot, not math.hypot: they differ in the last bit; one call per angle is cheap
        return self.forward_n * float(np.hypot(1.0 - c_x * (alpha * alpha), c_y * alpha))


# --------------------------------------------------------------------------------------------
# Construction


def allowed_arcs(sectors: Sequence[Sector]) -> list[tuple[float, float]] | None:
    """Allowed thrust-angle arcs as (start, length) counter-clockwise; ``None`` = full circle."""
    if not sectors:
        return None
    spans = sorted((wrap_2pi(s.centre_rad - s.half_width_rad).item(), 2 * s.half_width_rad) for s in sectors)
    # merge overlapping forbidden spans on the circle, starting from the first one
    merged: list[list[float]] = []
    for start, length in spans:
        if merged and start <= merged[-1][0] + merged[-1][1]:
            merged[-1][1] = max(merged[-1][1], start + length - merged[-1][0])
        else:
            merged.append([start, length])
    if len(merged) > 1 and merged[-1][0] + merged[-1][1] >= merged[0][0] + TWO_PI:
        last = merged.pop()
        merged[0] = [last[0], max(last[1], merged[0][0] + TWO_PI + merged[0][1] - last[0])]
    if any(length >= TWO_PI for _, length in merged):
        return []
    arcs = []
    for k, (start, length) in enumerate(merged):
        nxt = merged[(k + 1) % len(merged)][0] + (TWO_PI if k + 1 == len(merged) else 0.0)
        free = nxt - (start + length)
        if free > 1e-9:
            arcs.append((start + length, free))
    return arcs


def fan_allowed_pieces(first_rad: float, last_rad: float, sectors: Sequence[Sector]) -> list[tuple[float, float]]:
    """The parts of a rudder fan's force angles [first, last] (rad, first < last, within ±π/2)
    outside the forbidden ``sectors``, as (lo, hi) in the same coordinates: a user zone on the
    shaft direction splits the fan in two, one at its edge trims it (§3.10 with Table A-6)."""
    arcs = allowed_arcs(sectors)
    if arcs is None:
        return [(first_rad, last_rad)]
    pieces = []
    for start, length in arcs:
        start = start % TWO_PI  # an arc may start past 2π (allowed_arcs keeps merged spans unwrapped)
        for turn in (-TWO_PI, 0.0):
            lo, hi = max(first_rad, start + turn), min(last_rad, start + turn + length)
            if hi - lo > 1e-9:
                pieces.append((lo, hi))
    return sorted(pieces)


def _chord_error(theta0: float, theta1: float, radius: Callable[[ArrayLike], Array], n: int = 16) -> float:
    """Largest relative radial gap between the exact boundary and the chord over [θ0, θ1]."""
    r0, r1 = float(radius(theta0)), float(radius(theta1))
    p0 = r0 * np.array([math.cos(theta0), math.sin(theta0)])
    d = r1 * np.array([math.cos(theta1), math.sin(theta1)]) - p0
    th = np.linspace(theta0, theta1, n + 2)[1:-1]
    u = np.stack([np.cos(th), np.sin(th)], axis=-1)
    cross_ud = u[:, 0] * d[1] - u[:, 1] * d[0]
    cross_up = u[:, 0] * p0[1] - u[:, 1] * p0[0]
    s = -cross_up / np.where(np.abs(cross_ud) > 1e-300, cross_ud, 1e-300)
    chord = (p0[None, :] + s[:, None] * d[None, :])
    r_chord = np.einsum("ij,ij->i", chord, u)
    r_true = np.asarray(radius(th), dtype=float)
    with np.errstate(divide="ignore", invalid="ignore"):
        err = np.abs(r_true - r_chord) / np.where(r_true > 0, r_true, np.inf)
    return float(np.max(err, initial=0.0))


def _vertex_angles(start: float, length: float, kinks: Sequence[float], radius: Callable[[ArrayLike], Array], tol: float,
                   closed: bool) -> tuple[Array, float]:
    """Polygon vertex angles over an arc: its ends, every kink inside, and bisection until the
    chord error is ≤ ``tol`` (intervals are also kept ≤ 45° so no chord skips a feature)."""
    rel = sorted({0.0, length} | {float((k - start) % TWO_PI) for k in kinks if 1e-9 < (k - start) % TWO_PI < length - 1e-9})
    angles: list[float] = []
    worst = 0.0
    for a, b in zip(rel[:-1], rel[1:]):
        stack = [(a, b)]
        pieces = []
        while stack:
            lo, hi = stack.pop()
            err = _chord_error(start + lo, start + hi, radius)
            if (err > tol or hi - lo > math.pi / 4) and hi - lo > 1e-4:
                mid = 0.5 * (lo + hi)
                stack.extend([(mid, hi), (lo, mid)])
            else:
                worst = max(worst, err)
                pieces.append(lo)
        angles.extend(sorted(pieces))
    if not closed:
        angles.append(length)
    return start + np.array(angles), worst


def _turns(points: Array, closed: bool) -> Array:
    """Cross product of consecutive edges at each vertex (>0 = convex turn, CCW polygon)."""
    prev = np.roll(points, 1, axis=0)
    nxt = np.roll(points, -1, axis=0)
    cross = (points[:, 0] - prev[:, 0]) * (nxt[:, 1] - points[:, 1]) - (points[:, 1] - prev[:, 1]) * (nxt[:, 0] - points[:, 0])
    if not closed:
        cross[0] = cross[-1] = 1.0
    return cross


def _edge_rows(points: Array, closed: bool) -> tuple[Array, Array]:
    """Outward half-planes n·t ≤ n·p_k of the chords p_k → p_k+1 of a CCW polygon."""
    a = points if closed else points[:-1]
    b = np.roll(points, -1, axis=0) if closed else points[1:]
    d = b - a
    n = np.stack([d[:, 1], -d[:, 0]], axis=-1)
    norm = np.hypot(n[:, 0], n[:, 1])
    keep = norm > 1e-12 * max(1.0, float(np.max(np.abs(points))))
    n = n[keep] / norm[keep, None]
    return n, np.einsum("ij,ij->i", n, a[keep])


def _ray_rows(theta_start: float, theta_end: float) -> Array:
    """Eq. (4.2): the zone lies counter-clockwise of θ_start and clockwise of θ_end."""
    return np.array([
        [math.sin(theta_start), -math.cos(theta_start)],
        [-math.sin(theta_end), math.cos(theta_end)],
    ])


def _fan_pieces(angles: Array, points: Array, closed: bool, scale_n: float,
                kinks: Sequence[float] = ()) -> list[Zone]:
    """Split a star-shaped polygon boundary into convex fans at reflex vertices and at π.

    It is also cut at the ``kinks`` of the loss functions, so that a spoiled stretch is a zone
    of its own and its (pessimistic) power weight does not spread over clean directions.
    """
    turns = _turns(points, closed)
    eps = 1e-12 * scale_n**2
    reflex = [k for k in range(len(points)) if turns[k] < -eps]
    if kinks:
        kink_arr = np.asarray(kinks)
        reflex = sorted(set(reflex) | {
            k for k in range(len(points))
            if np.min(np.abs(np.mod(angles[k] - kink_arr + math.pi, TWO_PI) - math.pi)) < 1e-9
            and (closed or 0 < k < len(points) - 1)
        })
    if closed and not reflex:
        g, h = _edge_rows(points, closed=True)
        ang_closed = np.concatenate([angles, angles[:1] + TWO_PI])
        return [Zone("closed", _EMPTY, g, h, _EMPTY, points, (0.0, TWO_PI),
                     _weight_loss(ang_closed, np.vstack([points, points[:1]]), scale_n))]
    n = len(points)
    if closed:
        # open the loop at the first reflex vertex; it ends the loop again
        k0 = reflex[0]
        order = list(range(k0, n)) + list(range(0, k0 + 1))
        ang = np.concatenate([angles[k0:], angles[: k0 + 1] + TWO_PI])
        pts = points[order]
        cuts = {0, len(order) - 1} | {k - k0 if k >= k0 else k + n - k0 for k in reflex}
    else:
        ang, pts = angles, points
        cuts = {0, len(points) - 1} | set(reflex)
    cut_list = sorted(cuts)
    zones = []
    for a, b in zip(cut_list[:-1], cut_list[1:]):
        # keep each fan within π so the origin corner stays convex
        span = ang[b] - ang[a]
        pieces = max(1, math.ceil(span / (math.pi - 1e-9)))
        idx = [a]
        for j in range(1, pieces):
            target = ang[a] + span * j / pieces
            idx.append(int(np.argmin(np.abs(ang[a:b + 1] - target))) + a)
        idx.append(b)
        for lo, hi in zip(idx[:-1], idx[1:]):
            if hi <= lo:
                continue
            piece = pts[lo:hi + 1]
            if not np.any(np.hypot(piece[:, 0], piece[:, 1]) > 0.0):
                continue  # no thrust in any of these directions: the zone would be the bare cone of its rays
            g, h = _edge_rows(piece, closed=False)
            zones.append(Zone("polygon", _ray_rows(ang[lo], ang[hi]), g, h, _EMPTY,
                              np.vstack([[0.0, 0.0], piece]), (float(ang[lo]), float(ang[hi])),
                              _weight_loss(ang[lo:hi + 1], piece, scale_n)))
    return zones


def _weight_loss(angles: Array, boundary: Array, scale_n: float) -> float:
    """:attr:`Zone.power_loss` of a zone with these boundary points (at ``angles``, increasing):
    the smallest efficiency factor on its boundary, or its mean over the angles where that is 0."""
    factor = np.hypot(boundary[:, 0], boundary[:, 1]) / scale_n
    smallest = float(np.min(factor))
    if smallest > 0.0:
        return smallest
    span = float(angles[-1] - angles[0])
    mean = float(np.sum(0.5 * (factor[1:] + factor[:-1]) * np.diff(angles))) / span if span > 0.0 else 0.0
    return mean if mean > 0.0 else 1.0  # 1.0: a zone of no thrust at all (only the origin), weight unused


def _zero_zone() -> Zone:
    """The region of an actuator that gives no thrust: t = 0 (E = I)."""
    return Zone("zero", _EMPTY, _EMPTY, np.zeros(0), np.eye(2), np.zeros((1, 2)), (0.0, 0.0), 1.0)


def _segment_zone(axis: Array, forward: float, reverse: float, scale_n: float) -> Zone:
    """Eq. (4.7)/(4.10): thrust along ``axis`` only, from −reverse to +forward [N]."""
    perp = np.array([[-axis[1], axis[0]]])
    g = np.vstack([axis, -axis])
    h = np.array([forward, reverse])
    verts = np.array([-reverse * axis, forward * axis])
    loss = min(x for x in (forward, reverse) if x > 0) / scale_n if max(forward, reverse) > 0 else 1.0
    ang = math.atan2(axis[1], axis[0])
    return Zone("segment", _EMPTY, g, h, perp, verts, (ang - math.pi, ang), loss, (float(axis[0]), float(axis[1])))


def _thruster_losses(vessel: Vessel, i: int, dead: frozenset[int], level: int) -> list[AngularLoss]:
    t = vessel.thrusters[i]
    if level >= 2 and t.loss_table is not None:
        data = read_angle_table(t.loss_table, ("angle", "factor"))
        return [table_loss(f"table {t.loss_table}", data[:, 0].tolist(), data[:, 1].tolist())]
    switches = vessel.interactions
    losses = [loss for s in vessel.skegs if switches.skeg_loss and (loss := skeg_loss(vessel, i, s)) is not None]
    losses += [loss for j in sorted(dead)
               if switches.dead_flushing and j != i and (loss := dead_flushing_loss(vessel, i, j)) is not None]
    return losses


def build_region(vessel: Vessel, i: int, dead: frozenset[int] = frozenset(), *, level: int = 1,
                 tolerance: float = DEFAULT_TOLERANCE) -> ThrustRegion:
    """Thrust region of thruster ``i`` of a full-scale ``vessel`` with the thrusters ``dead`` off.

    Parameters
    ----------
    tolerance
        Largest relative radial error of the polygon approximation (0.005 = 0.5 %).
    level
        1: DNV formulas only. 2: the thruster's ``loss_table`` and measured ``thrust_n`` where
        given replace the DNV interaction losses and nominal thrust.
    """
    t = vessel.thrusters[i]
    forward, reverse = (nominal_thrust_n(t), nominal_thrust_n(t, reverse=True))
    if level >= 2 and t.thrust_n is not None:  # measured bollard pull replaces §3.9.2
        forward = t.thrust_n
        reverse = t.thrust_reverse_n if t.thrust_reverse_n is not None else (reverse if t.reverse else 0.0)
    forward, reverse = forward * MISC_LOSS, reverse * MISC_LOSS
    if i in dead:
        return ThrustRegion(t, i, True, forward, reverse, (), (), (_zero_zone(),), 0.0)
    losses = tuple(_thruster_losses(vessel, i, dead, level))
    sectors = tuple(forbidden_sectors(vessel, i, dead))
    region = ThrustRegion(t, i, False, forward, reverse, losses, sectors, (), 0.0,
                          rudder_coefficients(t) if t.rudder != "none" else (0.0, 0.0))
    worst = 0.0
    if t.rotates:
        kinks = [k for loss in losses for k in loss.breakpoints_rad]
        arcs = allowed_arcs(sectors)
        zones: list[Zone] = []
        if arcs is None:
            angles, worst = _vertex_angles(0.0, TWO_PI, kinks, region.capacity_n, tolerance, closed=True)
            pts = region.capacity_n(angles)[:, None] * np.stack([np.cos(angles), np.sin(angles)], -1)
            zones = _fan_pieces(angles, pts, True, forward, kinks)
        else:
            def unmasked(theta: ArrayLike) -> Array:
                # within an allowed arc, edges included, the capacity is the continuous loss
                return np.asarray(region.forward_n * region.loss_factor(theta), dtype=float)

            for start, length in arcs:
                angles, err = _vertex_angles(start, length, kinks, unmasked, tolerance, closed=False)
                worst = max(worst, err)
                pts = unmasked(angles)[:, None] * np.stack([np.cos(angles), np.sin(angles)], -1)
                zones += _fan_pieces(angles, pts, False, forward, kinks)
        if not zones:  # forbidden or without thrust in every direction: it can only give nothing
            zones = [_zero_zone()]
    else:
        axis = region.segment_axis
        axis_angle = math.atan2(axis[1], axis[0])
        fwd = forward * float(region.loss_factor(axis_angle)) * float(region.allowed(axis_angle))
        rev = reverse * float(region.loss_factor(axis_angle + math.pi)) * float(region.allowed(axis_angle + math.pi))
        if t.type == "shaft" and t.rudder != "none":
            def fan_radius(theta: ArrayLike) -> Array:
                # the fan's boundary with its losses, forbidden sectors not masked (they cut it below)
                th = np.asarray(theta, dtype=float)
                return np.asarray(region._fan_capacity(th) * region.loss_factor(th), dtype=float)

            n = 5
            while True:
                _, unit = rudder_fan(t, n)
                pts = forward * unit * region.loss_factor(np.arctan2(unit[:, 1], unit[:, 0]))[:, None]
                angles = np.arctan2(pts[:, 1], pts[:, 0])
                err = max(_chord_error(a, b, fan_radius) for a, b in zip(angles[:-1], angles[1:]))
                if err <= tolerance or n > 400:
                    break
                n = 2 * n - 1
            worst = err
            zones = []
            for lo, hi in fan_allowed_pieces(float(angles[0]), float(angles[-1]), sectors):
                inner = (angles > lo + 1e-12) & (angles < hi - 1e-12)
                ends = np.array([lo, hi])
                ends_pts = fan_radius(ends)[:, None] * np.stack([np.cos(ends), np.sin(ends)], -1)
                if lo == angles[0]:  # the fan's own end: its vertex as computed
                    ends_pts[0] = pts[0]
                if hi == angles[-1]:
                    ends_pts[1] = pts[-1]
                piece_angles = np.concatenate([ends[:1], angles[inner], ends[1:]])
                piece_pts = np.vstack([ends_pts[:1], pts[inner], ends_pts[1:]])
                zones += [Zone("fan", z.rays_G, z.edges_G, z.edges_h, z.E, z.vertices, z.theta_range, z.power_loss)
                          for z in _fan_pieces(piece_angles, piece_pts, False, forward)]
            if rev > 0:
                zones.append(_segment_zone(axis, 0.0, rev, forward))
            if not zones:  # the whole fan forbidden and no astern: it can only give nothing
                zones = [_zero_zone()]
        else:
            zones = [_segment_zone(axis, fwd, rev, forward)]
    return ThrustRegion(t, i, False, forward, reverse, losses, sectors, tuple(zones), worst, region.rudder)


def build_regions(vessel: Vessel, dead: frozenset[int] = frozenset(), *, level: int = 1,
                  tolerance: float = DEFAULT_TOLERANCE) -> tuple[ThrustRegion, ...]:
    """:func:`build_region` for every thruster of ``vessel`` (full scale)."""
    return tuple(build_region(vessel, i, dead, level=level, tolerance=tolerance) for i in range(len(vessel.thrusters)))

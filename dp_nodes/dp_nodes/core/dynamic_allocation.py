"""The simulator's thrust allocation: a rate-limited QP per control tick (dissertation §5.4, Eqs. 5.22–5.24).

Eq. (5.22) minimises uᵀ W u over the thrust components u = [Tx1, Ty1, …] plus a weighted change
u_ΔT from the previous tick; Eq. (5.23) is the force balance and Eq. (5.24) the thrust regions
(static_tool's convex zones, dissertation §4.2) plus the largest thrust change per tick. Here:

* **Regions and weights** are static_tool's: :func:`static_tool.regions.build_regions` (full scale,
  per failure case), the zone rows ``G t ≤ h`` / ``E t = 0``, :func:`static_tool.allocation.power_weight`
  (the stage-1 power weights) and :func:`static_tool.allocation.balance_matrix`. Power and
  utilisation come from :meth:`static_tool.allocation.QpAllocator.power` (DNV P = P_B·u^1.5).
* **Rate limits**: from the previous tick's thrust (r0, θ0) a rotating unit reaches, within dt,
  the annular sector |θ − θ0| ≤ slew·dt, |r − r0| ≤ rate·dt. Intersected with one convex zone (a fan
  of at most 180°) this is made convex and conservative: the two window rays, K = 4 chords inside
  the outer arc (a vertex at θ0, so the previous thrust is always inside), and for the inner arc
  the tangent at θ0 (r ≥ n·t). A tunnel's signed thrust stays within ±rate·dt of the previous one.
  The result is exactly clamped to the true limits afterwards (round-off only), so the rate limits
  hold exactly. A window wider than 180° (slew·dt > 90° on a zone without rays) is cut to 180°.
* **Only reachable zone combinations** are solved: a rotating unit's zones whose angle range meets
  its slew window this tick (at 90°/s and 0.1 s one, at a zone edge two). Adjacent zones are
  merged for the tick when the unit's reach (r0 + rate·dt) is below all their chords (the
  capacity cannot bind, only the slew arc and rate rows do; weighted as its cleanest zone). An
  azimuth pointing into a forbidden sector gets zero thrust that tick. Each combination is one
  persistent OSQP problem (set up once per failure case, ``update()`` + warm start each tick),
  solved unpolished and finished by an exact active-set (KKT) step, OSQP's polish as fallback.
  Combinations that meet the balance are ranked by DNV power, as static_tool does.
* **Idle azimuths**: the per-tick QP can only turn a thrust vector within its slew window, so an
  azimuth with zero thrust would keep its angle for ever. While the demand is not met, an idle
  azimuth slews (no thrust, at its slew rate) towards the allowed direction in which it would
  reduce the balance error; one parked in a forbidden sector leaves it.
* **Unreachable demand**: when no reachable combination meets the balance, the same problems with
  a free balance slack s minimise ‖s‖² (scaled like static_tool: forces by the total capacity,
  the moment also by the largest lever) + 1e-6 × the power objective, i.e. the least-squares
  allocation within the regions and rate limits (OSQP, polished; SLSQP if that does not verify);
  ``feasible = False`` and the residual are reported.
  If even that fails (previous thrust outside its region), the thrusters move from the previous
  thrust towards the rate-free least-squares allocation as fast as the rate limits allow.
  Nothing raises on an infeasible or non-finite demand.

Units: the allocator works at the vessel file's own scale (model scale for the 1:36 MSV): forces
[N], moments [N·m], rates [N/s] and [rad/s], power [W]. static_tool's regions are full scale; the
conversion is the vessel's Froude scale at this one boundary.

The problems are built with static_tool's shared QP pieces (:mod:`static_tool.qp`: the builder and
the OSQP adapter; :func:`static_tool.allocation.balance_rows` and :func:`~static_tool.allocation.zone_rows`,
the same terms the static allocator uses), with this module's own terms beside them: the rate
rows, the change penalty and the balance slack. ``QpAllocator`` itself is used only for ``power()``.
Stage 2 of static_tool (refinement on the true DNV power) is not run per tick: this is the
dissertation's stage-1 QP.
"""

from __future__ import annotations

import itertools
import math
import time
from collections.abc import Sequence
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.optimize import minimize

from static_tool.allocation import QpAllocator, balance_matrix, balance_rows, power_weight, zone_rows
from static_tool.qp import Osqp, QpBuilder
from static_tool.regions import ThrustRegion, Zone, build_regions
from static_tool.vessel import Vessel

from .arrays import frozen

Array = NDArray[np.float64]
#: static_tool's region level: 2 takes a thruster's measured ``thrust_n`` (e.g. the drive model's
#: a·n_max² that the simulator's vessel gives it) where the file has one, else the DNV formula.
REGION_LEVEL = 2
TWO_PI = 2.0 * math.pi

#: Prototype simulator (msv_1to36.md): azimuth slew 90°/s; rpm rate 6 rev/s² up to 1200 rpm, i.e.
#: 0 → full rpm in 1200 / 360 = 3.33 s. ASSUMPTION: thrust rate = capacity / 3.33 s (T = a n² makes
#: the real thrust rate grow with n; a constant rate is the simple, documented stand-in).
DEFAULT_SLEW_DEG_S = 90.0
DEFAULT_FULL_THRUST_RAMP_S = 1200.0 / 360.0
CHORDS = 4                 # outer-arc chords per rotating unit and tick
LS_POWER_WEIGHT = 1e-6     # power objective's weight beside ‖s‖² in the least-squares fallback
LS_EPS = 1e-4              # OSQP tolerance of the least-squares problems (then polished)
ROW_TOL = 1e-5             # accepted zone-row violation of a solution, relative to capacity (the polygons
                           # themselves are within 0.5 % of the DNV capacity; rate rows are clamped exactly)
MAX_WINDOW = math.pi - 1e-6
#: The "zone" of an azimuth that cannot reach any of its zones this tick (its angle is in a
#: forbidden sector, where it may slew with zero thrust): thrust exactly zero, like a dead unit.
FREE_ZONE = -2
#: The merged zones of a unit whose reach this tick is inside its capacity (see ``_reachable``):
#: no rows of its own, the slew arc and rate rows bound it.
FREE = Zone("polygon", np.zeros((0, 2)), np.zeros((0, 2)), np.zeros(0), np.zeros((0, 2)), np.zeros((1, 2)),
            (0.0, 0.0), 1.0)
PARKED = Zone("zero", np.zeros((0, 2)), np.zeros((0, 2)), np.zeros(0), np.eye(2), np.zeros((1, 2)), (0.0, 0.0), 1.0)
EXACT_LS_TOL = 1e-7        # a least-squares answer this close (in capacity units) is tried as exact


@dataclass(frozen=True, eq=False)
class DynamicAllocationParams:
    """Rate limits per thruster (vessel order, vessel scale): thrust rate [N/s] and azimuth slew
    [rad/s] (inf = none; slew ignored for units that do not rotate), and ``change_weight``, the
    weight of ‖Δx‖² (x = thrust / capacity) beside the normalised power weights (Eq. 5.22's u_ΔT
    term; the dissertation gives no value, 0 = pure stage-1 power QP)."""

    thrust_rate_n_s: Array
    slew_rad_s: Array
    change_weight: float = 0.0
    eps: float = 1e-6
    max_iter: int = 4000

    def __post_init__(self) -> None:
        for name in ("thrust_rate_n_s", "slew_rad_s"):
            a = np.asarray(getattr(self, name), dtype=float)
            if np.any(np.isnan(a)) or np.any(a < 0.0):
                raise ValueError(f"{name} = {a.tolist()} must be >= 0")
            object.__setattr__(self, name, frozen(a))
        if not (self.change_weight >= 0.0 and math.isfinite(self.change_weight)):
            raise ValueError(f"change_weight = {self.change_weight!r} must be finite and >= 0")

    @classmethod
    def for_vessel(cls, vessel: Vessel, *, slew_deg_s: float = DEFAULT_SLEW_DEG_S,
                   full_thrust_ramp_s: float = DEFAULT_FULL_THRUST_RAMP_S, change_weight: float = 0.0,
                   thrust_rate_n_s: ArrayLike | None = None) -> DynamicAllocationParams:
        """The prototype's limits for ``vessel``: thrust rate = capacity / ``full_thrust_ramp_s``
        (capacity = static_tool's nominal thrust at the vessel's scale) unless given."""
        if thrust_rate_n_s is None:
            rate = capacities_n(vessel) / full_thrust_ramp_s
        else:
            rate = np.broadcast_to(np.asarray(thrust_rate_n_s, dtype=float), (len(vessel.thrusters),)).copy()
        return cls(rate, np.full(len(vessel.thrusters), math.radians(slew_deg_s)), change_weight)

    @classmethod
    def unlimited(cls, n: int, change_weight: float = 0.0) -> DynamicAllocationParams:
        """No rate limits (every zone combination is solved: static_tool's stage-1 QP)."""
        return cls(np.full(n, math.inf), np.full(n, math.inf), change_weight)


def capacities_n(vessel: Vessel) -> Array:
    """Largest thrust of each unit at the vessel's own scale [N]: static_tool's nominal thrust
    (DNV §3.9.2 × β_misc, full scale) divided by the force scale."""
    regions = build_regions(vessel.full_scale(), level=REGION_LEVEL)
    return np.array([max(r.forward_n, r.reverse_n) for r in regions]) / vessel.force_scale


@dataclass(frozen=True, eq=False)
class AllocatorState:
    """Thrust actually delivered (or last allocated) per thruster, vessel scale: body-frame
    components tx, ty [N] and the azimuth angle [rad] (the thrust direction; it is kept when the
    thrust is zero, so a stopped azimuth still has to slew)."""

    tx_n: Array
    ty_n: Array
    angle_rad: Array

    def __post_init__(self) -> None:
        for name in ("tx_n", "ty_n", "angle_rad"):
            object.__setattr__(self, name, frozen(getattr(self, name)))

    @classmethod
    def zero(cls, n: int, angle_rad: ArrayLike | None = None) -> AllocatorState:
        """No thrust, azimuths at ``angle_rad`` (default 0 = ahead)."""
        a = np.zeros(n) if angle_rad is None else np.broadcast_to(np.asarray(angle_rad, dtype=float), (n,))
        return cls(np.zeros(n), np.zeros(n), a)


@dataclass(frozen=True, eq=False)
class DynamicAllocation:
    """One tick's allocation at the vessel's scale. Per thruster: tx, ty [N] (body frame), |T| [N],
    β [rad] (thrust direction), power [W] (DNV P_B·u^1.5), utilisation [-]. ``tau_allocated`` =
    B u and ``residual`` = allocated − demand [N, N, N·m]; ``balance_error`` = ‖residual‖ in units
    of the total capacity (moment also over the largest lever); ``zones`` the zone per thruster;
    ``combos_solved`` the zone combinations tried this tick."""

    tx_n: Array
    ty_n: Array
    thrust_n: Array
    beta_rad: Array
    power_w: Array
    utilisation: Array
    tau_demand: Array
    tau_allocated: Array
    residual: Array
    feasible: bool
    balance_error: float
    solve_time_s: float
    method: str
    zones: tuple[int, ...]
    combos_solved: int

    @property
    def state(self) -> AllocatorState:
        """The allocation as the next tick's previous thrust (when the thrusters follow exactly)."""
        return AllocatorState(self.tx_n, self.ty_n, self.beta_rad)

    @property
    def total_power_w(self) -> float:
        return float(np.sum(self.power_w))


# --------------------------------------------------------------------------------------------
# Geometry of one tick


def _arc_overlap(w0: float, wlen: float, z0: float, zlen: float) -> tuple[float, float] | None:
    """Longest common piece (start, length) of the arcs [w0, w0 + wlen] and [z0, z0 + zlen] [rad]."""
    if wlen >= TWO_PI - 1e-12:
        return z0, zlen
    if zlen >= TWO_PI - 1e-12:
        return w0, wlen
    d = (z0 - w0) % TWO_PI
    best = None
    for a in (d, d - TWO_PI):
        lo, hi = max(0.0, a), min(wlen, a + zlen)
        if hi - lo > 1e-9 and (best is None or hi - lo > best[1]):
            best = (w0 + lo, hi - lo)
    return best


def _clip_into(theta: float, start: float, length: float) -> float:
    """Offset in [0, length] of the point of the arc [start, start + length] nearest to ``theta``."""
    rel = (theta - start) % TWO_PI
    if rel <= length:
        return rel
    return length if rel - length < TWO_PI - rel else 0.0


def _zone_arc(zone: Zone) -> tuple[float, float]:
    """(start, length) of a zone's thrust angles [rad]; the full circle for a closed zone."""
    if zone.kind in ("polygon", "fan"):
        a, b = zone.theta_range
        return a, b - a
    return 0.0, TWO_PI


class _Window(NamedTuple):
    """What one thruster can reach this tick (full scale): previous thrust and its limits."""

    r0: float       # previous |T| (rotating) or signed thrust along the axis (not rotating) [N]
    theta0: float   # previous azimuth angle [rad]
    dr: float       # largest thrust change [N] (inf = none)
    dtheta: float   # largest angle change [rad] (≥ π: none)


def _slew_arc(win: _Window, zone_arc: tuple[float, float]) -> tuple[float, float, bool, bool] | None:
    """The part of a zone's angle range the unit can point into this tick, at most 180° wide:
    (start, length, start is a slew limit, end is a slew limit) — an end that is the zone's own
    edge needs no extra ray (the zone's row has it; a duplicate row only upsets the solver)."""
    if win.dtheta >= math.pi:
        w0, wlen = win.theta0 - math.pi, TWO_PI
    else:
        w0, wlen = win.theta0 - win.dtheta, 2.0 * win.dtheta
    arc = _arc_overlap(w0, wlen, *zone_arc)
    if arc is None:
        return None
    start, length = arc
    zone_full = zone_arc[1] >= TWO_PI - 1e-12
    if length > MAX_WINDOW:
        half = 0.5 * MAX_WINDOW
        c = min(max(_clip_into(win.theta0, start, length), half), length - half)
        return start + c - half, MAX_WINDOW, True, True

    def on_zone_edge(angle: float) -> bool:
        if zone_full:
            return False
        d0 = abs((angle - zone_arc[0] + math.pi) % TWO_PI - math.pi)
        d1 = abs((angle - zone_arc[0] - zone_arc[1] + math.pi) % TWO_PI - math.pi)
        return min(d0, d1) < 1e-12

    return start, length, not on_zone_edge(start), not on_zone_edge(start + length)


def _rotating_rows(win: _Window, arc: tuple[float, float, bool, bool]) -> tuple[Array, Array]:
    """Rows n·t ≤ c ((3 + CHORDS, 2), (3 + CHORDS,)) of the reachable set within the slew ``arc``:
    its two rays (where they are slew limits), the tangent r ≥ n·t ≥ r0 − dr at θ0 (clipped into
    the arc), and CHORDS chords inside the circle r = r0 + dr with a vertex at θ0. Inactive rows
    have c = inf."""
    start, length, ray0, ray1 = arc
    end = start + length
    rel = _clip_into(win.theta0, start, length)
    c = start + rel
    inner = win.r0 - win.dr
    outer = win.r0 + win.dr
    if 1e-9 < rel < length - 1e-9:
        half = CHORDS // 2
        cuts = [rel * j / half for j in range(half + 1)] + \
            [rel + (length - rel) * j / (CHORDS - half) for j in range(1, CHORDS - half + 1)]
    else:
        cuts = [length * j / CHORDS for j in range(CHORDS + 1)]
    rows = [(math.sin(start), -math.cos(start)), (-math.sin(end), math.cos(end)), (-math.cos(c), -math.sin(c))]
    rhs = [0.0 if ray0 else math.inf, 0.0 if ray1 else math.inf, -inner if inner > 0.0 else math.inf]
    for a, b in zip(cuts[:-1], cuts[1:]):
        m = start + 0.5 * (a + b)
        rows.append((math.cos(m), math.sin(m)))
        rhs.append(outer * math.cos(0.5 * (b - a)) if math.isfinite(outer) else math.inf)
    return np.array(rows), np.array(rhs)


# --------------------------------------------------------------------------------------------
# The solver adapter and the per-combination problems


class _Problem:
    """One zone combination as a persistent OSQP problem in x = u / capacity (full scale).

    Rows: balance (3), each thruster's zone rows (G, then E), then the rate rows (3 + CHORDS per
    rotating working unit, 2 per other working unit). With ``least_squares`` the balance has a free
    slack s (variables [x, s]) and the objective is ‖s‖² + LS_POWER_WEIGHT × the power objective.
    """

    def __init__(self, case: _Case, combo: tuple[int, ...], least_squares: bool) -> None:
        self.combo = combo
        self.ls = least_squares
        n2 = 2 * case.n
        qp = QpBuilder()
        qp.variables("x", n2)
        if least_squares:
            qp.variables("s", 3)
        balance_rows(qp, "x", case.bal_scaled * case.scale[None, :], "s" if least_squares else None)
        g_rows, g_h, g_owner, g_full, e_full = [], [], [], [], []
        row = 3
        for i, k in enumerate(combo):
            z = case.zone(i, k)
            blk = zone_rows(qp, "x", n2, i, z, f"zone {i}")
            g_rows.append(np.arange(row, row + len(z.G)))
            g_h.append(z.h_unit)
            g_owner += [i] * len(z.G)
            g_full.append(blk[: len(z.G)])
            e_full.append(blk[len(z.G):])
            row += len(blk)
        self.g_rows = np.concatenate(g_rows).astype(int)
        self.g_h = np.concatenate(g_h)                      # h at unit ventilation [N]
        self.g_owner = np.array(g_owner, dtype=int)
        self.g_h_scaled = self.g_h / case.capacity[self.g_owner]
        self.g_full = np.vstack(g_full)                      # G rows over u (2N,) for the check
        self.e_full = np.vstack(e_full)                      # E rows over u (2N,)
        rate_rows, rate_owner = [], []
        for i in case.working:
            count = 3 + CHORDS if case.rotating[i] else 2
            blk = np.zeros((count, n2))
            blk[:, 2 * i: 2 * i + 2] = 1.0  # placeholder, so the entries are in the sparsity pattern
            qp.rows(f"rate {i}", {"x": blk}, np.full(count, -np.inf), np.full(count, np.inf))
            rate_rows += list(range(row, row + count))
            rate_owner += [i] * count
            row += count
        self.rate_rows = np.array(rate_rows, dtype=int)
        self.rate_owner = np.array(rate_owner, dtype=int)
        self.rate_cap = case.capacity[self.rate_owner]
        weights = np.array([case.weight(i, k) for i, k in enumerate(combo)])
        w = np.repeat(weights, 2) * case.scale**2
        self.change = case.change_weight
        p_x = w / np.max(w) + self.change
        self.w_u = p_x / case.scale**2                       # the objective's weights over u
        scale_x = LS_POWER_WEIGHT if least_squares else 1.0
        self.q_scale = scale_x
        qp.diagonal_cost("x", scale_x * p_x)
        if least_squares:
            qp.diagonal_cost("s", np.ones(3))
        data = qp.build()
        self.ax = data.A.data.copy()
        self.rate_ax = np.stack([data.a_positions(self.rate_rows, 2 * self.rate_owner),
                                 data.a_positions(self.rate_rows, 2 * self.rate_owner + 1)], axis=1).reshape(-1, 2)
        self.lower = data.lower
        self.upper = data.upper
        eps = LS_EPS if least_squares else case.eps
        # Met-balance problems run unpolished: the answer is projected onto the balance exactly,
        # its zone rows are checked to ROW_TOL and the rate limits clamped, and polishing (which
        # often fails on these small, degenerate vertices) more than doubled the mean iterations.
        # The least-squares problems are polished: there is no projection to fall back on.
        self.solver = Osqp(data, verbose=False, polishing=least_squares, eps_abs=eps, eps_rel=eps,
                           max_iter=case.max_iter, warm_starting=True, adaptive_rho=True, eps_prim_inf=1e-4,
                           check_termination=25 if least_squares else 10)
        self.nv = data.n_variables
        self.n2 = n2
        self.last_rows: Array | None = None
        #: the last solve ended with OSQP's certificate of primal infeasibility
        self.infeasible = False
        # the zone rows over u (2N,), each divided by its unit's capacity, for the check
        self.g_check = self.g_full / case.capacity[self.g_owner][:, None]
        self.h_check = self.g_h / case.capacity[self.g_owner]

    def solve(self, b_scaled: Array, vent: Array, rate_rows: Array, rate_rhs: Array, x_prev: Array) -> Array | None:
        """x (2N,) if OSQP solved it, else None. ``rate_rows``/``rate_rhs`` stack the working
        units' rate rows (full scale, n·t ≤ c) in thruster order."""
        lo, up = self.lower, self.upper
        lo[:3] = up[:3] = b_scaled
        up[self.g_rows] = self.g_h_scaled * vent[self.g_owner]
        up[self.rate_rows] = rate_rhs / self.rate_cap
        new_matrix = None
        if self.last_rows is None or self.last_rows.shape != rate_rows.shape or not np.array_equal(self.last_rows,
                                                                                                rate_rows):
            self.ax[self.rate_ax] = rate_rows
            self.last_rows = rate_rows
            new_matrix = self.ax
        q = None
        if self.change > 0.0:
            q = np.zeros(self.nv)
            q[: self.n2] = -self.q_scale * self.change * x_prev
        self.solver.update(q=q, lower=lo, upper=up, Ax=new_matrix)
        sol = self.solver.solve()
        self.infeasible = sol.infeasible
        if not sol.solved:  # solved, solved inaccurate (the check below decides)
            return None
        return sol.x[: self.n2]


class _Case:
    """Everything that depends on the set of failed thrusters (built once per set)."""

    def __init__(self, vessel_full: Vessel, dead: frozenset[int], params: DynamicAllocationParams) -> None:
        self.regions: tuple[ThrustRegion, ...] = build_regions(vessel_full, dead, level=REGION_LEVEL)
        self.n = n = len(self.regions)
        self.dead = dead
        self.rotating = [r.thruster.rotates and not r.dead for r in self.regions]
        self.working = [i for i in range(n) if i not in dead]
        self.zone_arcs = [[_zone_arc(z) for z in r.zones] for r in self.regions]
        # distance of each zone's nearest chord from the origin [N]: any thrust below it is inside
        self.min_chord = [[float(np.min(z.edges_h)) if len(z.edges_h) else 0.0 for z in r.zones] for r in self.regions]
        self.qp = QpAllocator(self.regions, refine_candidates=0)
        self.bal = balance_matrix(self.regions)
        cap = np.array([max(r.forward_n, r.reverse_n) for r in self.regions])
        self.capacity = cap
        self.scale = np.repeat(cap, 2)
        lever = max(1.0, max(math.hypot(r.thruster.x_m, r.thruster.y_m) for r in self.regions))
        self.row_scale = np.array([cap.sum(), cap.sum(), cap.sum() * lever])
        self.bal_scaled = self.bal / self.row_scale[:, None]
        self.axis = np.array([r.segment_axis for r in self.regions])
        self.axis_rows = [np.array([a, -a]) for a in self.axis]
        self.axis_list = [(float(a[0]), float(a[1])) for a in self.axis]
        self.capacity_list = cap.tolist()
        self.change_weight = params.change_weight
        self.eps = params.eps
        self.max_iter = params.max_iter
        self.problems: dict[tuple[tuple[int, ...], bool], _Problem] = {}
        # least-change (capacity-weighted) projection onto the balance over the free coordinates:
        # both components of a rotating unit, the axis of a tunnel or shaft line, none of a dead one
        cols = []
        eye = np.eye(2 * n)
        for i in self.working:
            if self.rotating[i]:
                cols += [eye[:, 2 * i], eye[:, 2 * i + 1]]
            else:
                e = np.zeros(2 * n)
                e[2 * i: 2 * i + 2] = self.axis[i]
                cols.append(e)
        basis = np.stack(cols, axis=1) if cols else np.zeros((2 * n, 0))
        self.clean = basis @ basis.T
        m = self.bal @ basis
        wts = (basis.T @ self.scale) ** 2
        self.project = basis @ (wts[:, None] * m.T) @ np.linalg.pinv((m * wts[None, :]) @ m.T)

    def zone(self, i: int, k: int) -> Zone:
        """Zone ``k`` of thruster ``i``; ``k = -1`` is :data:`PARKED`, ``-2`` :data:`FREE`."""
        if k == FREE_ZONE:
            return FREE
        return PARKED if k < 0 else self.regions[i].zones[k]

    def weight(self, i: int, k: int) -> float:
        """Stage-1 power weight of zone ``k`` of thruster ``i`` (FREE: its cleanest zone's)."""
        r = self.regions[i]
        if r.dead or k == -1:
            return 1.0
        if k == FREE_ZONE:
            return min(power_weight(r, z) for z in r.zones)
        return power_weight(r, r.zones[k])

    def allowed_angle(self, i: int, angle: float) -> float:
        """``angle`` if thruster ``i`` may thrust that way, else the nearest edge of its zones [rad]."""
        best, best_d = angle, math.inf
        for start, length in self.zone_arcs[i]:
            rel = (angle - start) % TWO_PI
            if rel <= length:
                return angle
            for edge, d in ((start, TWO_PI - rel), (start + length, rel - length)):
                if d < best_d:
                    best, best_d = edge, d
        return best

    def problem(self, combo: tuple[int, ...], least_squares: bool) -> _Problem:
        key = (combo, least_squares)
        if key not in self.problems:
            self.problems[key] = _Problem(self, combo, least_squares)
        return self.problems[key]


@dataclass
class _Candidate:
    u: Array            # full-scale thrust components (2N,)
    combo: tuple[int, ...]
    key: float          # ranking: DNV power [kW] (met) or scaled residual norm (least squares)


# --------------------------------------------------------------------------------------------


class DynamicAllocator:
    """Rate-limited QP allocation per control tick for a vessel at its own scale.

    ``step(state, demand, dt)`` allocates the body-frame ``demand`` (Fx [N], Fy [N], Mz [N·m])
    from the previous thrust ``state`` over one tick ``dt`` [s] and returns the allocation and the
    next state (the allocation itself). The solver objects are a cache set up once per failure
    case (osqp-python style: set up once, ``update()`` and warm-start per tick); the algorithm's
    state is only ``state``.
    """

    def __init__(self, vessel: Vessel, params: DynamicAllocationParams) -> None:
        self.vessel = vessel
        self.full = vessel.full_scale()
        self.n = len(vessel.thrusters)
        if params.thrust_rate_n_s.shape != (self.n,) or params.slew_rad_s.shape != (self.n,):
            raise ValueError(f"rate limits must have one value per thruster ({self.n})")
        self.params = params
        self.force_scale = vessel.force_scale
        self.moment_scale = np.array(vessel.load_scale)
        self.power_w_per_kw = 1000.0 / vessel.power_scale
        self._rate_full = (params.thrust_rate_n_s * self.force_scale).tolist()  # [N/s] full scale
        self._slew = params.slew_rad_s.tolist()
        self._cases: dict[frozenset[int], _Case] = {}

    def case(self, failed: Sequence[bool] | None = None) -> _Case:
        """The (cached) failure case of the mask ``failed`` (True = failed)."""
        dead = frozenset() if failed is None else \
            frozenset(int(i) for i in np.flatnonzero(np.asarray(failed, dtype=bool).reshape(self.n)))
        if dead not in self._cases:
            self._cases[dead] = _Case(self.full, dead, self.params)
        return self._cases[dead]

    def warm_up(self, failed: Sequence[bool] | None = None) -> int:
        """Set up every balance-met problem of a failure case now rather than on first use."""
        c = self.case(failed)
        for combo in itertools.product(*(range(len(r.zones)) for r in c.regions)):
            c.problem(tuple(combo), False)
        return len(c.problems)

    def step(self, state: AllocatorState, demand: ArrayLike, dt: float, *, failed: Sequence[bool] | None = None,
             ventilation: ArrayLike | None = None) -> tuple[DynamicAllocation, AllocatorState]:
        """Allocate ``demand`` for one tick of ``dt`` [s] from ``state``; ``failed`` masks out
        thrusters (they get zero thrust), ``ventilation`` scales each unit's region (default 1).

        Never raises on an unreachable or non-finite demand (see the module docstring).
        """
        t0 = time.perf_counter()
        if not (math.isfinite(dt) and dt > 0.0):
            raise ValueError(f"allocation tick dt = {dt!r} s must be finite and > 0")
        c = self.case(failed)
        tau_m = np.asarray(demand, dtype=float).reshape(3)
        vent = np.ones(self.n) if ventilation is None else np.asarray(ventilation, dtype=float).reshape(self.n)
        if not np.all(np.isfinite(vent)):
            vent = np.ones(self.n)
        u_prev = np.empty(2 * self.n)
        u_prev[0::2] = state.tx_n
        u_prev[1::2] = state.ty_n
        u_prev *= self.force_scale
        for i in c.dead:
            u_prev[2 * i: 2 * i + 2] = 0.0
        theta_prev = np.asarray(state.angle_rad, dtype=float).reshape(self.n)
        wins = self._windows(c, u_prev, theta_prev, dt)
        if not np.all(np.isfinite(tau_m)):
            return self._finish(c, tau_m, self._clamp(c, u_prev, wins), theta_prev, vent, False,
                                "hold (non-finite demand)", (), 0, None, t0, wins)
        tau = tau_m * self.moment_scale
        b_scaled = tau / c.row_scale
        x_prev = u_prev / c.scale
        combos = self._reachable(c, wins, vent)
        solved = 0
        met: list[_Candidate] = []
        for combo, rows, rhs in combos:
            prob = c.problem(combo, False)
            x = prob.solve(b_scaled, vent, rows, rhs, x_prev)
            solved += 1
            u = None if x is None else self._refine(c, prob, x, tau, vent, rows, rhs, x_prev)
            if u is None and x is not None:
                sol = prob.solver.solve_polished()
                x = sol.x[: 2 * self.n] if sol.solved else None
                u = None if x is None else self._verify(c, combo, x, tau, vent, rows, rhs, project=True)
            if u is not None:
                met.append(_Candidate(self._clamp(c, u, wins), combo, math.nan))
        if not met:
            nearest: list[_Candidate] = []
            for combo, rows, rhs in combos:
                ls = c.problem(combo, True)
                x = ls.solve(b_scaled, vent, rows, rhs, x_prev)
                solved += 1
                u = None if x is None else self._verify(c, combo, x, tau, vent, rows, rhs, project=False)
                if u is None and not ls.infeasible:
                    # With the balance slack free, OSQP's infeasibility certificate says that this
                    # combination's zone and rate rows have no point in common: SLSQP has nothing to
                    # find there (it never did on a Level 3 exposure, where these were three in four of its calls).
                    u = self._least_squares_slsqp(c, combo, b_scaled, tau, vent, rows, rhs, x_prev)
                if u is None:
                    continue
                err = float(np.linalg.norm((c.bal @ u - tau) / c.row_scale))
                if err <= EXACT_LS_TOL:
                    # OSQP's infeasibility test has a tolerance: a demand on the edge of what is
                    # reachable can be declared infeasible and still be met exactly
                    exact = self._verify(c, combo, u / c.scale, tau, vent, rows, rhs, project=True)
                    if exact is not None:
                        met.append(_Candidate(self._clamp(c, exact, wins), combo, math.nan))
                nearest.append(_Candidate(self._clamp(c, u, wins), combo, err))
            if not met and nearest:
                best = min(nearest, key=lambda cand: cand.key)
                return self._finish(c, tau_m, best.u, theta_prev, vent, False, "qp least squares (demand not reachable)",
                                    best.combo, solved, None, t0, wins)
        if met:
            power = None
            if len(met) > 1:
                ranked = [(float(np.sum(p[1])), p, cand) for cand in met for p in [c.qp.power(cand.u, vent)]]
                _, power, best = min(ranked, key=lambda item: item[0])
            else:
                best = met[0]
            return self._finish(c, tau_m, best.u, theta_prev, vent, True, "qp (rate-limited, Eqs. 5.22-5.24)",
                                best.combo, solved, power, t0, wins)
        target, used = self._rate_free_least_squares(c, b_scaled, tau, vent, x_prev)
        return self._finish(c, tau_m, self._towards(c, target, wins), theta_prev, vent, False,
                            "rate-limited move to least squares", (), solved + used, None, t0, wins)

    # ---- pieces of a tick

    def _windows(self, c: _Case, u_prev: Array, theta_prev: Array, dt: float) -> list[_Window]:
        u = u_prev.tolist()
        theta = theta_prev.tolist()
        wins = []
        for i, (rate, slew, (ax, ay)) in enumerate(zip(self._rate_full, self._slew, c.axis_list)):
            tx, ty = u[2 * i], u[2 * i + 1]
            if c.rotating[i]:
                wins.append(_Window(math.hypot(tx, ty), theta[i], rate * dt, slew * dt))
            else:
                wins.append(_Window(tx * ax + ty * ay, theta[i], rate * dt, math.inf))
        return wins

    def _reachable(self, c: _Case, wins: list[_Window],
                   vent: Array | None = None) -> list[tuple[tuple[int, ...], Array, Array]]:
        """Zone combinations reachable this tick, each with its stacked rate rows and bounds.

        A rotating unit whose reach this tick (r0 + dr) is inside every overlapping zone's polygon
        (below its nearest chord) has its adjacent zones merged into one option, ``FREE``: its
        capacity rows cannot bind, so only the slew arc and the rate rows describe it.
        """
        options: list[list[tuple[int, tuple[Array, Array] | None]]] = []
        for i, r in enumerate(c.regions):
            w = wins[i]
            if i in c.dead:
                options.append([(0, None)])
            elif c.rotating[i]:
                hits: list[tuple[int, tuple[float, float, bool, bool]]] = []
                for k, (z0, zlen) in enumerate(c.zone_arcs[i]):
                    rel = (w.theta0 - z0) % TWO_PI
                    if rel > zlen and min(rel - zlen, TWO_PI - rel) >= w.dtheta:
                        continue  # the zone is out of slew reach this tick
                    arc = _slew_arc(w, (z0, zlen))
                    if arc is not None:
                        hits.append((k, arc))
                merged = self._merged_arc(c, i, w, hits, 1.0 if vent is None else float(vent[i]))
                if merged is not None:
                    options.append([(FREE_ZONE, _rotating_rows(w, merged))])
                elif hits:
                    options.append([(k, _rotating_rows(w, arc)) for k, arc in hits])
                else:  # pointing into a forbidden sector: no thrust this tick
                    options.append([(-1, (np.zeros((3 + CHORDS, 2)), np.full(3 + CHORDS, math.inf)))])
            else:
                bounds = np.array([w.r0 + w.dr, w.dr - w.r0])
                options.append([(k, (c.axis_rows[i], bounds)) for k in range(len(r.zones))])
        out = []
        for pick in itertools.product(*options):
            blocks = [o[1] for o in pick if o[1] is not None]
            rows = np.concatenate([b[0] for b in blocks]) if blocks else np.zeros((0, 2))
            rhs = np.concatenate([b[1] for b in blocks]) if blocks else np.zeros(0)
            out.append((tuple(o[0] for o in pick), rows, rhs))
        return out

    @staticmethod
    def _merged_arc(c: _Case, i: int, w: _Window, hits: list[tuple[int, tuple[float, float, bool, bool]]],
                    vent: float) -> tuple[float, float, bool, bool] | None:
        """The slew arc over several adjacent zones when the unit's reach stays below all their chords."""
        if len(hits) < 2 or not math.isfinite(w.dr) or w.r0 + w.dr > vent * min(c.min_chord[i][k] for k, _ in hits):
            return None
        pieces = sorted((((a[0] - (w.theta0 - math.pi)) % TWO_PI), a[1]) for _, a in hits)
        for (s0, l0), (s1, _) in zip(pieces[:-1], pieces[1:]):
            if abs(s0 + l0 - s1) > 1e-9:
                return None  # separated by a forbidden sector: not one convex piece
        start = w.theta0 - math.pi + pieces[0][0]
        length = pieces[-1][0] + pieces[-1][1] - pieces[0][0]
        if length > MAX_WINDOW:
            return None
        return start, length, True, True

    def _verify(self, c: _Case, combo: tuple[int, ...], x: Array, tau: Array, vent: Array, rows: Array, rhs: Array,
                project: bool) -> Array | None:
        """Clean (dead = 0, tunnels on their axis), optionally project onto the balance exactly,
        and check every zone and rate row to ROW_TOL of capacity; None if one is violated."""
        p = c.problem(combo, False)
        u = c.clean @ (x * c.scale)
        if project:
            u = u + c.project @ (tau - c.bal @ u)
        if p.g_check.size and np.max(p.g_check @ u - p.h_check * vent[p.g_owner]) > ROW_TOL:
            return None
        if rows.size:
            t = u.reshape(self.n, 2)[p.rate_owner]
            if np.max((rows[:, 0] * t[:, 0] + rows[:, 1] * t[:, 1] - rhs) / p.rate_cap) > ROW_TOL:
                return None
        return u

    def _refine(self, c: _Case, p: _Problem, x: Array, tau: Array, vent: Array, rows: Array, rhs: Array,
                x_prev: Array) -> Array | None:
        """Finish an (unpolished) ADMM answer exactly: take the rows it has active (slack within
        1e-5 of capacity) as equalities with the balance and the E rows, solve that KKT system, and
        keep the result if it satisfies every row to 1e-9 of capacity. None if it does not."""
        n2 = 2 * self.n
        u = c.clean @ (x * c.scale)
        g = np.vstack([p.g_full, _rows_over_x(rows, p.rate_owner, n2)]) if rows.size else p.g_full
        h = np.concatenate([p.g_h * vent[p.g_owner], rhs]) if rows.size else p.g_h * vent[p.g_owner]
        cap = np.concatenate([c.capacity[p.g_owner], p.rate_cap]) if rows.size else c.capacity[p.g_owner]
        finite = h < 1e29
        slack = np.where(finite, (g @ u - np.where(finite, h, 0.0)) / cap, -np.inf)
        active = slack > -1e-5
        C = np.vstack([c.bal, p.e_full, g[active]])
        d = np.concatenate([tau, np.zeros(len(p.e_full)), h[active]])
        k = len(C)
        kkt = np.zeros((n2 + k, n2 + k))
        kkt[:n2, :n2] = np.diag(p.w_u)
        kkt[:n2, n2:] = C.T
        kkt[n2:, :n2] = C
        q = np.zeros(n2) if p.change == 0.0 else -p.change * x_prev / c.scale
        sol = np.linalg.lstsq(kkt, np.concatenate([-q, d]), rcond=None)[0]
        u = c.clean @ sol[:n2]
        if np.max(np.abs(c.bal @ u - tau) / c.row_scale) > 1e-12 or (len(p.e_full) and np.max(np.abs(p.e_full @ u)) >
                                                                     1e-12 * float(np.max(c.capacity))):
            return None
        if np.max(np.where(finite, (g @ u - np.where(finite, h, 0.0)) / cap, -np.inf)) > 1e-9:
            return None
        return u

    def _least_squares_slsqp(self, c: _Case, combo: tuple[int, ...], b_scaled: Array, tau: Array, vent: Array,
                             rows: Array, rhs: Array, x_prev: Array) -> Array | None:
        """Least squares of one combination by SLSQP (exact on linear constraints), when OSQP's
        polished answer does not verify; slow (ms): on a Level 3 exposure about once in seven ticks."""
        p = c.problem(combo, False)
        n2 = 2 * self.n
        B = c.bal_scaled * c.scale[None, :]
        G = np.vstack([p.g_full * c.scale[None, :], _rows_over_x(rows, p.rate_owner, n2) * c.scale[None, :]])
        h = np.concatenate([p.g_h * vent[p.g_owner], np.where(np.isfinite(rhs), rhs, 1e30)])
        finite = h < 1e29
        G, h = G[finite], h[finite]
        E = np.vstack([np.pad(z.E, ((0, 0), (2 * i, n2 - 2 * i - 2))) for i, (rg, k) in enumerate(zip(c.regions, combo))
                       for z in [c.zone(i, k)] if len(z.E)] or [np.zeros((0, n2))]) * c.scale[None, :]
        w = LS_POWER_WEIGHT

        def f(x: Array) -> tuple[float, Array]:
            s = B @ x - b_scaled
            return 0.5 * float(s @ s) + 0.5 * w * float(x @ x), B.T @ s + w * x

        cons = [{"type": "ineq", "fun": lambda x: h - G @ x, "jac": lambda x: -G}]
        if len(E):
            cons.append({"type": "eq", "fun": lambda x: E @ x, "jac": lambda x: E})
        res = minimize(f, np.clip(x_prev, -1.0, 1.0), jac=True, method="SLSQP", constraints=cons,
                       options={"ftol": 1e-14, "maxiter": 200})
        if not np.all(np.isfinite(res.x)):
            return None
        return self._verify(c, combo, np.asarray(res.x), tau, vent, rows, rhs, project=False)

    def _clamp(self, c: _Case, u: Array, wins: list[_Window]) -> Array:
        """Enforce the true rate limits exactly (removes solver round-off); dead units stay zero."""
        out = u.tolist()
        for i in c.working:
            w = wins[i]
            tx, ty = out[2 * i], out[2 * i + 1]
            if c.rotating[i]:
                r = math.hypot(tx, ty)
                if r <= 1e-9 * c.capacity_list[i]:
                    # round-off, not thrust: its direction is meaningless (and may be forbidden)
                    out[2 * i] = out[2 * i + 1] = 0.0
                    continue
                th = math.atan2(ty, tx)
                if w.dtheta < math.pi:
                    off = (th - w.theta0 + math.pi) % TWO_PI - math.pi
                    th = w.theta0 + min(max(off, -w.dtheta), w.dtheta)
                r = min(max(r, w.r0 - w.dr, 0.0), w.r0 + w.dr)
                out[2 * i], out[2 * i + 1] = r * math.cos(th), r * math.sin(th)
            else:
                ax, ay = c.axis_list[i]
                along = min(max(tx * ax + ty * ay, w.r0 - w.dr), w.r0 + w.dr)
                out[2 * i], out[2 * i + 1] = along * ax, along * ay
        return np.array(out)

    def _rate_free_least_squares(self, c: _Case, b_scaled: Array, tau: Array, vent: Array,
                                 x_prev: Array) -> tuple[Array, int]:
        """Least-squares allocation over every zone combination without rate limits (last resort)."""
        free = [_Window(0.0, 0.0, math.inf, math.inf) for _ in range(self.n)]
        best: tuple[float, Array] | None = None
        combos = self._reachable(c, free)
        for combo, rows, rhs in combos:
            x = c.problem(combo, True).solve(b_scaled, vent, rows, rhs, x_prev)
            u = None if x is None else self._verify(c, combo, x, tau, vent, rows, rhs, project=False)
            if u is not None:
                err = float(np.linalg.norm((c.bal @ u - tau) / c.row_scale))
                if best is None or err < best[0]:
                    best = (err, u)
        return (np.zeros(2 * self.n) if best is None else best[1]), len(combos)

    def _towards(self, c: _Case, target: Array, wins: list[_Window]) -> Array:
        """Each unit's thrust moved from the previous one towards ``target`` as far as its rates allow."""
        out = np.zeros(2 * self.n)
        for i in c.working:
            w = wins[i]
            tx, ty = float(target[2 * i]), float(target[2 * i + 1])
            if c.rotating[i]:
                r_t = math.hypot(tx, ty)
                off = (math.atan2(ty, tx) - w.theta0 + math.pi) % TWO_PI - math.pi if r_t > 0 else 0.0
                th = w.theta0 + (off if w.dtheta >= math.pi else min(max(off, -w.dtheta), w.dtheta))
                r = min(max(r_t, w.r0 - w.dr, 0.0), w.r0 + w.dr)
                if c.allowed_angle(i, th) != th:
                    r = 0.0  # slewing through a forbidden sector, thrust off
                out[2 * i], out[2 * i + 1] = r * math.cos(th), r * math.sin(th)
            else:
                ax, ay = float(c.axis[i, 0]), float(c.axis[i, 1])
                along = min(max(tx * ax + ty * ay, w.r0 - w.dr), w.r0 + w.dr)
                out[2 * i], out[2 * i + 1] = along * ax, along * ay
        return self._clamp(c, out, wins)

    def _steer_idle(self, c: _Case, beta: Array, moving: NDArray[np.bool_], residual_full: Array,
                    wins: list[_Window]) -> None:
        """Point the azimuths that deliver no thrust where they would help (in place on ``beta``).

        The per-tick QP only moves a thrust vector within its slew window, so an idle azimuth
        would keep its angle for ever. While the demand is not met, each idle azimuth slews (at
        its slew rate, through forbidden sectors if need be, with no thrust) towards the allowed
        direction of steepest descent of the scaled balance error, −B_iᵀ W² r; when the demand is
        met it only leaves a forbidden sector it is parked in.
        """
        r_s = residual_full / c.row_scale**2
        unmet = math.sqrt(float(np.sum((residual_full / c.row_scale) ** 2))) > 1e-9
        for i in c.working:
            if not c.rotating[i] or moving[i]:
                continue
            w = wins[i]
            target = c.allowed_angle(i, w.theta0)
            if unmet:
                d = -(c.bal[:, 2 * i: 2 * i + 2].T @ r_s)
                if float(d @ d) > 0.0:
                    target = c.allowed_angle(i, math.atan2(float(d[1]), float(d[0])))
            off = (target - w.theta0 + math.pi) % TWO_PI - math.pi
            beta[i] = w.theta0 + (off if w.dtheta >= math.pi else min(max(off, -w.dtheta), w.dtheta))

    def _finish(self, c: _Case, tau_m: Array, u_full: Array, theta_prev: Array, vent: Array, feasible: bool,
                method: str, zones: tuple[int, ...], solved: int, power: tuple[Array, Array] | None, t0: float,
                wins: list[_Window]) -> tuple[DynamicAllocation, AllocatorState]:
        # a slew limited in rate can carry thrust through a forbidden sector (the thrust ramps down
        # no faster than the drive allows): its power is the drive's there, not u = T / 0
        util, p_kw = c.qp.power(u_full, vent, forbidden=False) if power is None else power
        t = u_full.reshape(self.n, 2) / self.force_scale
        mag = np.hypot(t[:, 0], t[:, 1])
        beta = theta_prev.copy()
        moving = mag > 0.0
        beta[moving] = np.arctan2(t[moving, 1], t[moving, 0])
        allocated = c.bal @ u_full
        if np.all(np.isfinite(tau_m)):
            self._steer_idle(c, beta, moving, allocated - tau_m * self.moment_scale, wins)
        tau_alloc = allocated / self.moment_scale
        if np.all(np.isfinite(tau_m)):
            residual = tau_alloc - tau_m
            e = (allocated - tau_m * self.moment_scale) / c.row_scale
            err = math.sqrt(float(e @ e))
        else:
            residual, err = np.full(3, math.nan), math.inf
        out = DynamicAllocation(t[:, 0].copy(), t[:, 1].copy(), mag, beta, p_kw * self.power_w_per_kw, util,
                                tau_m.copy(), tau_alloc, residual, feasible, err, time.perf_counter() - t0, method,
                                zones, solved)
        return out, out.state


def _rows_over_x(rows: Array, owner: Array, n2: int) -> Array:
    """Per-thruster 2-column rows placed into the columns of their thruster in a (k, 2N) matrix."""
    out = np.zeros((len(rows), n2))
    idx = np.arange(len(rows))
    out[idx, 2 * owner] = rows[:, 0]
    out[idx, 2 * owner + 1] = rows[:, 1]
    return out

"""QP thrust allocation over convex zone combinations (dissertation Ch. 4.2, Eqs. 4.1-4.13).

Decision variables are the thrust components u = [Tx1, Ty1, …, TxN, TyN] (Eq. 4.1) in the
body frame (x forward, y port) [N]. Each actuator's region is split into convex zones
(:mod:`static_tool.regions`); every combination of one zone per actuator is a convex QP
(Eq. 4.12), L = ∏ Z_i of them, each set up **once** as its own OSQP problem so that a new demand
or sea state only ``update()`` s bounds and warm-starts from the last solution.

Stage 1 is the dissertation's method: the power-weighted quadratic u^T W u (Eq. 4.11) with w_i
chosen so that its optimum shares load like the DNV power law P = P_B (T/T_max)^1.5
(:func:`power_weight`; in spoiled zones T_max carries the zone's largest loss, §4.2.4).
Stage 2 (``refine_candidates`` > 0) takes the best combination by stage-1 power and minimises the
true DNV power inside its polygons by Newton's method, every step an exact active-set QP
(:meth:`QpAllocator._refine`, :mod:`static_tool.active_set`), to convergence; any other
combination whose dual power bound is below the least power found is refined too, so the
combination of least DNV power wins (Eq. 4.13 with the true power).

Branch and bound (``prune``, default on): before any solve, a dual lower bound on each
combination's least DNV power (:mod:`static_tool.power_bound`) orders the combinations, and
one whose bound exceeds the least power already found is not solved, since neither stage can
end in it. Stage 1 then returns the same allocation as solving every combination.

Every answer is checked, not trusted: a feasible allocation is projected onto the balance to
machine precision and its zone rows verified; an infeasible one is proven by a separating
direction (see :class:`QpAllocator`). An infeasible demand is never reported as feasible.
"""

from __future__ import annotations

import itertools
import math
import time
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .active_set import solve_qp
from .errors import AllocationError
from .kinematics import angle_offset, wrap_2pi
from .power_bound import PowerBound
from .power_limit import CHORD_TOLERANCE, PowerRows
from .power_plant import PowerLimits
from .qp import Osqp, QpBuilder
from .regions import ThrustRegion, Zone
from .thrust import power_kw

Array = NDArray[np.float64]

#: Largest zone-constraint violation accepted in a verified solution, relative to capacity.
FEASIBILITY_TOL = 1e-6
#: Largest balance error accepted, relative to the thrusters' total capacity (after the
#: projection it is ~1e-16).
BALANCE_TOL = 1e-9
#: A thrust or power limit is reported as binding from this share of it on.
LIMIT_SHARE = 0.999


def ventilation_pairs(ventilation: ArrayLike | None, n: int) -> Array:
    """β_vent per thruster as (n, 2), ahead and astern: from None (all 1), (n,) (the same both
    ways) or (n, 2). §3.9.4's PLF is per direction, so a shaft line's astern factor differs."""
    if ventilation is None:
        return np.ones((n, 2))
    v = np.asarray(ventilation, dtype=float)
    if v.shape == (n,):
        return np.repeat(v[:, None], 2, axis=1)
    if v.shape != (n, 2):
        raise AllocationError(f"ventilation has shape {v.shape}, expected ({n},) or ({n}, 2)")
    return v


def balance_matrix(regions: Sequence[ThrustRegion]) -> Array:
    """B with τ = B u: rows Fx, Fy, Mz = Σ(x_i·Ty_i − y_i·Tx_i), Eq. (4.8)."""
    n = len(regions)
    b = np.zeros((3, 2 * n))
    for i, r in enumerate(regions):
        b[0, 2 * i] = 1.0
        b[1, 2 * i + 1] = 1.0
        b[2, 2 * i] = -r.thruster.y_m
        b[2, 2 * i + 1] = r.thruster.x_m
    return b


def power_weight(region: ThrustRegion, zone: Zone) -> float:
    """QP weight w_i of one zone [kW²/N³].

    With P_i = k_i T_i^1.5 and k_i = P_B / T_max^1.5, two thrusters sharing a load optimally
    satisfy k_1 √T_1 = k_2 √T_2; a quadratic w_i T_i² reproduces that split when w_i ∝ k_i².
    T_max uses the zone's largest loss (dissertation §4.2.4), not the loss per polygon.
    """
    t_max = max(region.forward_n, region.reverse_n) * zone.power_loss
    k = region.thruster.brake_power_kw / t_max**1.5
    return k * k


@dataclass(frozen=True)
class ThrusterAllocation:
    """Allocated force of one actuator. Forces [N], angle [rad] (§3.8.2), power [kW]."""

    name: str
    tx_n: float
    ty_n: float
    thrust_n: float
    angle_rad: float
    utilisation: float
    power_kw: float

    @property
    def angle_deg(self) -> float:
        return math.degrees(self.angle_rad) % 360.0


@dataclass(frozen=True)
class AllocationResult:
    """Outcome of one allocation.

    ``demand`` is the force the thrusters must deliver, ``residual`` = delivered − demand
    [N, N, N·m], ``balance_error`` its size relative to the demand. ``zones`` gives the zone index
    chosen per thruster. ``solve_time_s`` is the wall time over all sub-problems tried;
    ``unsettled`` counts zone combinations neither proven feasible nor infeasible (see
    :class:`QpAllocator`), normally 0. With a power plant, ``power_groups`` gives per power group
    (name, power drawn [kW], usable [kW]). ``limits`` names what binds: ``thrust NAME`` for a
    thruster at its thrust limit (utilisation ≥ :data:`LIMIT_SHARE`), ``power GROUP`` for a group
    at its usable power (to the same share less the power rows' chord tolerance).
    """

    feasible: bool
    demand: Array
    thrusters: tuple[ThrusterAllocation, ...]
    total_power_kw: float
    residual: Array
    balance_error: float
    zones: tuple[int, ...]
    subproblems_solved: int
    solve_time_s: float
    unsettled: int = 0
    power_groups: tuple[tuple[str, float, float], ...] = ()
    limits: tuple[str, ...] = ()

    @property
    def u(self) -> Array:
        return np.array([[t.tx_n, t.ty_n] for t in self.thrusters]).ravel()


class _SubProblem:
    """One zone combination as a persistent OSQP problem in scaled variables x = u / s, built by
    the shared :class:`~static_tool.qp.QpBuilder`.

    Rows: balance (3), then per actuator its zone's rays and chords (G t ≤ h) and equalities
    (E t = 0); with a power plant (``power``) a powered actuator's zone is G t ≤ σ β h instead,
    followed by the power rows of :class:`~static_tool.power_limit.PowerRows`.
    """

    def __init__(self, regions: Sequence[ThrustRegion], combo: tuple[int, ...], bal_scaled: Array, scale: Array,
                 settings: Mapping[str, object], power: PowerRows | None = None) -> None:
        self.combo = combo
        self.power = power
        n = len(regions)
        qp = QpBuilder()
        qp.variables("x", 2 * n)
        if power is not None:
            power.declare(qp)
        balance_rows(qp, "x", bal_scaled * scale[None, :])
        self.zone_rows: list[tuple[int, int, Zone]] = []  # (thruster, first row, zone)
        self.sigma_rows: list[tuple[int, int, Zone]] = []  # the same, of the powered thrusters
        g_rows, h_rows, owners, e_rows = [], [], [], []
        row = 3
        for i, z in enumerate(rg.zones[k] for rg, k in zip(regions, combo)):
            if power is not None and i in power.slot:
                blk = zone_rows(qp, "x", 2 * n, i, z, f"zone {i}",
                                {"sigma": power.zone_sigma(i, z, float(scale[2 * i]), len(z.G) + len(z.E))})
                self.sigma_rows.append((i, row, z))
            else:
                blk = zone_rows(qp, "x", 2 * n, i, z, f"zone {i}")  # G t ≤ h with t = s x  ⇔  G x ≤ h / s
            self.zone_rows.append((i, row, z))
            row += len(blk)
            g_rows.append(blk[: len(z.G)])
            h_rows.append(z.h_unit)
            owners += [i] * len(z.G)
            e_rows.append(blk[len(z.G):])
        self.g_all = np.vstack(g_rows)
        self.h_all = np.concatenate(h_rows)
        #: the zone rows through the origin (a polygon's edges towards a forbidden sector)
        self.is_ray: NDArray[np.bool_] = self.h_all == 0.0
        self.row_owner = np.array(owners, dtype=int)
        self.row_astern = np.concatenate([z.row_astern for _, _, z in self.zone_rows]).astype(int)
        self.e_all = np.vstack(e_rows)
        weights = np.array([power_weight(r, r.zones[k]) for r, k in zip(regions, combo)])
        w = np.repeat(weights, 2) * scale**2
        self.n_thrust = 2 * n
        self.n_extra = 0 if power is None else power.n_variables
        self.p_nominal = self.padded(w / np.max(w))
        qp.diagonal_cost("x", self.p_nominal[: 2 * n])
        if power is not None:
            power.add_rows(qp)
        data = qp.build()
        self.lower, self.upper = data.lower, data.upper
        self.a_matrix = data.A.copy()  # its values as OSQP has them now (the LP fallback reads them)
        self.sigma_at = np.zeros(0, dtype=int)
        self.sigma_unit = np.zeros(0)
        self.sigma_row_owner = np.zeros(0, dtype=int)
        self.sigma_row_astern = np.zeros(0, dtype=int)
        if power is not None:
            rows_, cols, unit, owner, astern = [], [], [], [], []
            for i, first, z in self.sigma_rows:
                for k in np.flatnonzero(z.h_unit > 0.0):
                    rows_.append(first + int(k))
                    cols.append(2 * n + power.slot[i])
                    unit.append(-z.h_unit[k] / scale[2 * i])
                    owner.append(i)
                    astern.append(int(z.row_astern[k]))
            self.sigma_at = data.a_positions(np.array(rows_, dtype=int), np.array(cols, dtype=int))
            self.sigma_unit = np.array(unit)
            self.sigma_row_owner = np.array(owner, dtype=int)
            self.sigma_row_astern = np.array(astern, dtype=int)
        self._sigma_vent: Array | None = None
        self.x_extra = np.zeros(self.n_extra)
        self.last_cert: Array | None = None
        #: the refinement's working set (zone rows held as equalities), kept for its next step
        self.working: tuple[int, ...] = ()
        #: (zone rows over x, each row's capacity, balance and E rows over x), built on first use
        self.refine_rows: tuple[Array, Array, Array] | None = None
        self.solver = Osqp(data, **settings)

    def certificate_proves_infeasible(self) -> bool:
        """Does OSQP's last primal-infeasibility certificate y prove, by itself, that no x meets
        l ≤ A x ≤ u? Farkas with bounded variables: every feasible x has |x_thrust| ≤ 2 (the
        regions lie within their capacity, s = the larger of it) and σ, d in [0, 1], so
        yᵀA x ≥ −‖Aᵀy‖₁·bound while yᵀA x ≤ uᵀy₊ + lᵀy₋; if the latter is below the former, no
        x exists. Components of y on an infinite bound are dropped first (their rows then count
        in Aᵀy). Used with the power rows, where the thrust-only support cannot separate."""
        y = self.last_cert
        if y is None or not np.any(y):
            return False
        y = y / np.max(np.abs(y))
        y = np.where(((y > 0.0) & (self.upper >= 1e29)) | ((y < 0.0) & (self.lower <= -1e29)), 0.0, y)
        reach = float(np.maximum(y, 0.0) @ np.where(self.upper < 1e29, self.upper, 0.0)
                      + np.minimum(y, 0.0) @ np.where(self.lower > -1e29, self.lower, 0.0))
        r = np.abs(self.a_matrix.T @ y)
        bound = 2.0 * float(np.sum(r[: self.n_thrust])) + float(np.sum(r[self.n_thrust:]))
        return reach + bound < -1e-9 * float(np.sum(np.abs(y)))

    def padded(self, v: Array) -> Array:
        """``v`` over the thrust components, zeros over the power variables."""
        return v if not self.n_extra else np.concatenate([v, np.zeros(self.n_extra)])

    def set_bounds(self, b_scaled: Array, ventilation: Array, scale: Array) -> None:
        """Demand and zone limits; ``ventilation`` (N, 2): β_vent ahead, astern. A powered
        thruster's zone rows keep 0 on the right and take β_vent in their σ coefficients."""
        lo, up = self.lower, self.upper
        lo[:3] = up[:3] = b_scaled
        for i, first, z in self.zone_rows:
            if self.power is not None and i in self.power.slot:
                continue
            up[first: first + len(z.G)] = z.h(float(ventilation[i, 0]), float(ventilation[i, 1])) / scale[2 * i]
        self.solver.update(lower=lo, upper=up)
        if len(self.sigma_at) and (self._sigma_vent is None or not np.array_equal(self._sigma_vent, ventilation)):
            self.a_matrix.data[self.sigma_at] = self.sigma_unit * ventilation[self.sigma_row_owner,
                                                                              self.sigma_row_astern]
            self.solver.update(Ax=self.a_matrix.data)
            self._sigma_vent = ventilation.copy()

    def row_ventilation(self, ventilation: Array) -> Array:
        """β_vent of every zone row (ahead or astern, by the row), from ``ventilation`` (N, 2)."""
        return ventilation[self.row_owner, self.row_astern]

    def slack(self, u: Array, ventilation: Array) -> Array:
        """G u − β h of every zone row at allocation ``u`` [N] (> 0: outside the polygon)."""
        return self.g_all @ u - self.h_all * self.row_ventilation(ventilation)

    def solve(self) -> tuple[int, Array | None, Array | None]:
        """(OSQP status value, x if solved (the thrust components; the power variables go to
        :attr:`x_extra`), separating direction in scaled τ-space if infeasible)."""
        sol = self.solver.solve()
        self.last_cert = sol.prim_inf_cert
        if sol.solved:
            self.x_extra = sol.x[self.n_thrust:]
            return sol.status, sol.x[: self.n_thrust], None
        if sol.prim_inf_cert is not None:  # primal infeasible (inaccurate): y certifies it, −y_balance separates
            return sol.status, None, -sol.prim_inf_cert[:3]
        return sol.status, None, None


def balance_rows(qp: QpBuilder, block: str, b: Array, slack: str | None = None) -> None:
    """The force balance B x (+ s) = τ as QP rows named "balance" (τ set per solve through the
    bounds, zero at set-up), over the variable block ``block`` and, if given, a free slack block
    ``slack`` (least squares: its cost then says how much the miss costs). Eq. (4.8)."""
    coeffs = {block: b} if slack is None else {block: b, slack: np.eye(len(b))}
    qp.rows("balance", coeffs, np.zeros(len(b)), np.zeros(len(b)))


def zone_rows(qp: QpBuilder, block: str, width: int, i: int, zone: Zone, name: str,
              more: Mapping[str, Array] | None = None) -> Array:
    """Thruster ``i``'s convex zone as QP rows over ``block`` (``width`` variables, two per
    thruster): G t ≤ 0 and E t = 0 at set-up (the caller puts h in the upper bounds per solve).
    ``more``: coefficient blocks of other variables in the same rows. Returns the rows over
    ``block`` as a dense block (for the callers' checks)."""
    g = np.vstack([zone.G, zone.E])
    blk = np.zeros((len(g), width))
    blk[:, 2 * i: 2 * i + 2] = g
    qp.rows(name, {block: blk, **(more or {})},
            np.concatenate([np.full(len(zone.G), -np.inf), np.zeros(len(zone.E))]), np.zeros(len(g)))
    return blk


class _Bounds:
    """Branch-and-bound order of the zone combinations ``order`` for one demand.

    All bounds get ``steps`` Newton steps; the combination of lowest bound is tried first. If
    more than two bounds do not beat the allocation found, they get ``more_steps`` more (that
    costs about two solves). From there on combinations come in bound order, each only while
    its bound does not exceed :attr:`incumbent`, the least power found so far, which the caller
    keeps up to date.
    """

    def __init__(self, bound: PowerBound, tau: Array, vent: Array, order: Sequence[int], steps: int,
                 more_steps: int) -> None:
        self.bound, self.tau, self.more_steps = bound, tau, more_steps
        self.rows = np.array(order)
        self.coef = bound.coefficients(vent, self.rows)
        self.incumbent = math.inf
        self.lb, self.lam = bound.raise_bounds(np.tile(bound.start(tau), (len(self.rows), 1)), tau, self.coef, steps)

    def lower_bound(self, k: int) -> float:
        """The least DNV power [kW] combination ``k`` can hold (its dual bound as last raised)."""
        return float(self.lb[int(np.flatnonzero(self.rows == k)[0])])

    def order(self) -> Iterator[int]:
        first = int(np.argmin(self.lb))
        yield int(self.rows[first])
        left = np.flatnonzero((self.lb <= self.incumbent) & (np.arange(len(self.rows)) != first))
        if len(left) > 2 and self.more_steps:
            coef = {key: value[left] for key, value in self.coef.items()}
            self.lb[left], self.lam[left] = self.bound.raise_bounds(self.lam[left], self.tau, coef, self.more_steps)
        for j in left[np.argsort(self.lb[left], kind="stable")]:
            if self.lb[j] <= self.incumbent:  # otherwise no allocation in it can use less power
                yield int(self.rows[j])


class QpAllocator:
    """Power-minimising thrust allocation over the convex zone combinations of ``regions``.

    Both answers are checked, not trusted. *Feasible*: the OSQP solution is projected exactly
    onto the balance and every zone row is verified. *Infeasible*: a direction c in force space
    with c·τ > max over the attainable set of c·τ' is exhibited, the maximum taken exactly over
    the zone polygons' vertices (the support function). Directions come from OSQP's primal
    infeasibility certificates and are kept, so a sweep of similar demands rejects most
    infeasible zone combinations without solving them. A combination that neither check settles
    (ADMM stalls on near-degenerate sets at the capacity limit) is settled exactly by an
    active-set QP of least balance miss (:meth:`_settle_exact`: a verified point, or the miss as
    a separating direction); failing that it is re-solved with strict tolerances, then by
    HiGHS' LP; if it still is not settled it counts as infeasible and is reported in
    :attr:`AllocationResult.unsettled`.

    Parameters
    ----------
    regions
        One :class:`ThrustRegion` per actuator, in the vessel's order, all of one failure case.
    eps
        OSQP absolute/relative tolerance on the scaled problem.
    refine_candidates
        How many of the zone combinations of least stage-1 power are refined on the DNV power
        whatever their bound (0: stage 1 only, the dissertation's method); others only where their
        dual power bound says they may hold less (:meth:`_stage2`). Default (None): the best one
        (REFINE_CANDIDATES), or with power rows, where there is no bound, the best three after a
        re-ranking step (POWER_REFINE_CANDIDATES).
    refine_steps, refine_tol
        At most this many refinement steps; stop when a step gains less than ``refine_tol`` of
        the power (relative) or vanishes (the refinement has converged).
    prune, bound_steps
        Skip combinations whose dual power bound (raised by ``bound_steps`` Newton steps)
        exceeds an allocation already found; used when more than
        :attr:`BOUND_MIN_COMBINATIONS` are left after the separating directions.
    power
        The power plant's limits in this failure case (:func:`static_tool.power_plant.power_limits`):
        each zone combination's QP then takes the power rows of :mod:`static_tool.power_limit`,
        and every allocation is checked against the exact power of its groups. ``None``: thrust
        limits only (the problems are then exactly those without a power plant).
    """

    MAX_CUTS = 48
    #: Refined whatever their bound (``refine_candidates`` None): the best, then any combination whose
    #: dual bound is below the least power found (the bound is exact, so the answer is that of
    #: refining all; on 200 random MSV demands 3 -> 1 cut the refined allocation's median ~20 %);
    #: with power rows the best three (no bound there).
    REFINE_CANDIDATES = 1
    POWER_REFINE_CANDIDATES = 3
    #: Bounding pays off only when more combinations are left than this: it costs about 1.5
    #: solves, and of a few combinations differing in one actuator's sector it prunes too few
    #: to gain that back (measured on the RV with Thr1 dead: 7 combinations, 6 → 5 solves).
    BOUND_MIN_COMBINATIONS = 8
    #: Newton steps more for the bounds of combinations the first allocation does not prune.
    BOUND_MORE_STEPS = 2
    #: Smallest thrust used in the re-weighting, as a fraction of capacity (avoids w → ∞ at 0).
    REFINE_FLOOR = 0.005
    #: ε of :meth:`_settle_exact`'s least balance miss (scaled x: the Hessian's other entries are O(1))
    REGULARISATION = 1e-12
    #: KKT solves per round of :meth:`_settle_exact` (from x = 0 it adds about one zone row each),
    #: and its proximal rounds
    EXACT_ITERATIONS = 200
    EXACT_ROUNDS = 4
    #: Half-widths [rad] of :meth:`_power_derivatives`' differences of the loss table: slope, curvature.
    SLOPE_STEP = 1e-4
    CURVATURE_STEP = 1e-2
    _DIFFERENCE_OFFSETS = np.array([[SLOPE_STEP], [-SLOPE_STEP], [CURVATURE_STEP], [-CURVATURE_STEP], [0.0]])
    #: How far inside a ray row :meth:`_off_rays` moves a thrust, a fraction of its capacity.
    RAY_MARGIN = 1e-9
    #: Largest refinement step (scaled thrust, a fraction of capacity) taken as "converged".
    REFINE_STEP_TOL = 1e-10
    #: The refinement with power rows (:meth:`_refine_osqp`): its steps and relative gain to stop.
    OSQP_REFINE_STEPS = 6
    OSQP_REFINE_TOL = 1e-4
    #: ADMM iterations on a problem with power rows before the LP settles it (measured on the RV
    #: with its power plant, starboard switchboard lost: 2000 → 400 cut the run by a fifth).
    POWER_MAX_ITER = 400

    def __init__(self, regions: Sequence[ThrustRegion], *, eps: float = 1e-5, max_iter: int = 2000,
                 refine_steps: int = 40, refine_candidates: int | None = None,
                 refine_tol: float = 1e-9, prune: bool = True, bound_steps: int = 1,
                 power: PowerLimits | None = None) -> None:
        if not regions:
            raise AllocationError("no thrusters to allocate")
        self.regions = tuple(regions)
        self.n = len(regions)
        rows = None if power is None else PowerRows(power, self.regions)
        self.power_rows = rows if rows is not None and rows.m else None
        self.bal = balance_matrix(self.regions)
        cap = np.array([max(r.forward_n, r.reverse_n) for r in self.regions])
        self.scale = np.repeat(cap, 2)
        lever = max(1.0, max(math.hypot(r.thruster.x_m, r.thruster.y_m) for r in self.regions))
        self.row_scale = np.array([cap.sum(), cap.sum(), cap.sum() * lever])
        self.bal_scaled = self.bal / self.row_scale[:, None]
        self.settings = dict(verbose=False, polishing=True, eps_abs=eps, eps_rel=eps, max_iter=max_iter,
                             eps_prim_inf=1e-3, eps_dual_inf=1e-6, warm_starting=True, adaptive_rho=True)
        self.strict = dict(eps_abs=1e-8, eps_rel=1e-8, eps_prim_inf=1e-7, max_iter=5 * max_iter)
        combos = list(itertools.product(*(range(len(r.zones)) for r in self.regions)))
        self.combos = np.array(combos, dtype=int).reshape(len(combos), self.n)
        # with power rows ADMM converges slowly near the boundary; the LP settles what it leaves
        sub_settings = self.settings if self.power_rows is None else {**self.settings, "max_iter": self.POWER_MAX_ITER}
        self.subproblems = [_SubProblem(self.regions, c, self.bal_scaled, self.scale, sub_settings, self.power_rows)
                            for c in combos]
        self.refine_steps = refine_steps
        if refine_candidates is None:
            refine_candidates = self.REFINE_CANDIDATES if self.power_rows is None else self.POWER_REFINE_CANDIDATES
        self.refine_candidates = refine_candidates
        self.refine_tol = refine_tol
        self._last_feasible = 0
        self._cuts = np.zeros((0, 3))
        self._brake_kw = np.array([r.thruster.brake_power_kw for r in self.regions])
        self._prepare_capacity()
        self.prune = prune
        self.bound_steps = bound_steps
        self._bound = PowerBound(self.regions, self.bal, self.combos, self._capacity_at, self._grid_step)
        # every zone's vertices mapped into scaled force space, stacked zone after zone, and a
        # 0/1 matrix that sums one zone per thruster into each combination's support
        mapped: list[Array] = []
        starts: list[int] = []
        owner: list[int] = []
        vertex_owner: list[Array] = []
        vertex_astern: list[Array] = []
        for i, r in enumerate(self.regions):
            for z in r.zones:
                starts.append(sum(len(m) for m in mapped))
                mapped.append((self.bal_scaled[:, 2 * i: 2 * i + 2] @ z.vertices.T).T)
                owner.append(i)
                vertex_owner.append(np.full(len(z.vertices), i))
                vertex_astern.append(z.vertex_astern.astype(int))
        self._vertex_stack = np.vstack(mapped)
        self._vertex_owner = np.concatenate(vertex_owner)
        self._vertex_astern = np.concatenate(vertex_astern)
        self._any_astern_vertex = bool(self._vertex_astern.any())
        self._vertex_starts = np.array(starts)
        self._zone_owner = np.array(owner)
        first_zone = np.cumsum([0] + [len(r.zones) for r in self.regions])[:-1]
        self._zone_select = np.zeros((len(owner), len(combos)))
        for col, combo in enumerate(combos):
            self._zone_select[first_zone + np.array(combo), col] = 1.0
        self._combo_zone = first_zone[None, :] + self.combos  # (L, N): each combination's zone per thruster
        # free coordinates per thruster for the balance projection: u = basis · y
        cols = []
        eye = np.eye(2 * self.n)
        for i, r in enumerate(self.regions):
            if r.dead:
                continue
            if r.thruster.rotates or (r.thruster.type == "shaft" and r.thruster.rudder != "none"):
                cols += [eye[:, 2 * i], eye[:, 2 * i + 1]]
            else:
                e = np.zeros(2 * self.n)
                e[2 * i: 2 * i + 2] = r.segment_axis
                cols.append(e)
        basis = np.stack(cols, axis=1) if cols else np.zeros((2 * self.n, 0))
        self._basis = basis
        self._clean = basis @ basis.T
        self._project = self._projection(basis)
        #: the projection without the units of no capacity (β_vent = 0 both ways), per such set
        self._idle_project: dict[tuple[bool, ...], tuple[Array, Array]] = {}

    def _projection(self, basis: Array) -> Array:
        """Least-change (capacity-weighted) correction onto the balance over ``basis``'s
        coordinates: u += P (τ − B u)."""
        m = self.bal @ basis
        wts = (basis.T @ self.scale) ** 2
        return np.asarray(basis @ (wts[:, None] * m.T) @ np.linalg.pinv((m * wts[None, :]) @ m.T))

    @property
    def n_subproblems(self) -> int:
        return len(self.subproblems)

    def support(self, directions: Array, ventilation: Array) -> Array:
        """Support function of every zone combination's attainable force set, (k, L).

        ``directions`` (k, 3) are in the scaled force space τ / row_scale; ``ventilation`` (N, 2).
        """
        dots = directions @ self._vertex_stack.T
        if self._any_astern_vertex and np.any(ventilation[:, 0] != ventilation[:, 1]):
            # astern vertices scale by their own factor; max(v·d) = v·max(d) for v ≥ 0, so the
            # zones' own factor then is 1
            dots = dots * ventilation[self._vertex_owner, self._vertex_astern][None, :]
            per_zone = np.maximum.reduceat(dots, self._vertex_starts, axis=1)
        else:
            per_zone = np.maximum.reduceat(dots, self._vertex_starts, axis=1) * ventilation[self._zone_owner, 0][None, :]
        if self.power_rows is None:
            return per_zone @ self._zone_select
        # with a power plant: the thrusters without power rows as they are, the rest bounded by
        # what their groups' power lets them deliver together (PowerRows.support)
        h = per_zone[:, self._combo_zone]  # (k, L, N)
        powered = self.power_rows.powered
        return np.sum(h[..., ~powered], axis=-1) + self.power_rows.support(h[..., powered])

    def _separated(self, directions: Array, b_scaled: Array, ventilation: Array) -> Array:
        """(k, L) mask: direction k proves combination l cannot deliver ``b_scaled``."""
        if len(directions) == 0:
            return np.zeros((0, len(self.subproblems)), dtype=bool)
        margin = 1e-9 * np.linalg.norm(directions, axis=1)
        return (directions @ b_scaled)[:, None] > self.support(directions, ventilation) + margin[:, None]

    def _remember(self, direction: Array) -> None:
        unit = direction / np.linalg.norm(direction)
        if len(self._cuts) and np.max(self._cuts @ unit) > 1.0 - 1e-9:
            return
        self._cuts = np.vstack([unit[None, :], self._cuts])[: self.MAX_CUTS]

    def _verify(self, sub: _SubProblem, x: Array, demand: Array, ventilation: Array) -> Array | None:
        """Project the solution onto the balance exactly and check every zone row."""
        # dead thrusters exactly zero, tunnels and shaft lines exactly on their axis
        idle = self._no_capacity(ventilation) if float(np.min(ventilation)) <= 0.0 else None
        if idle is not None and np.any(idle):
            # a unit of no capacity either way (β_vent = 0) is exactly zero, and the balance is
            # projected without it: the solver leaves it the tolerance, where its power reads inf
            key = tuple(idle.tolist())
            if key not in self._idle_project:
                basis = self._basis[:, ~np.any(self._basis[np.repeat(idle, 2)] != 0.0, axis=0)]
                self._idle_project[key] = (basis @ basis.T, self._projection(basis))
            clean, project = self._idle_project[key]
        else:
            clean, project = self._clean, self._project
        u = clean @ (x * self.scale)
        u = u + project @ (demand - self.bal @ u)
        slack = sub.slack(u, ventilation)
        if slack.size and np.max(slack / self.scale[2 * sub.row_owner]) > FEASIBILITY_TOL:
            return None
        if sub.e_all.size and np.max(np.abs(sub.e_all @ u)) > FEASIBILITY_TOL * float(np.min(self.scale)):
            return None
        if np.max(np.abs(self.bal @ u - demand) / self.row_scale) > BALANCE_TOL:
            return None
        # over a group's usable power by the exact DNV power law? (forbidden sectors not masked: the
        # zone rows above hold the thrust out of them, to round-off that would read as u = inf)
        if self.power_rows is not None and not self.power_rows.split(self.power(u, ventilation, forbidden=False)[1])[2]:
            return None
        return u

    @staticmethod
    def _no_capacity(ventilation: Array) -> NDArray[np.bool_]:
        """Per unit: no capacity either way (β_vent ≤ 0 ahead and astern), ``ventilation`` (N, 2)."""
        return np.asarray(np.all(ventilation <= 0.0, axis=1))

    def _off_rays(self, sub: _SubProblem, u: Array, demand: Array, ventilation: Array) -> Array:
        """``u`` (verified) with every thrust that crosses a ray row (a zone edge through the origin,
        towards a forbidden sector) by the solvers' tolerance moved just inside it, the balance
        kept: within the tolerance it thrusts into the sector, where its power reads inf. The least
        such move of the rotating units that thrust (least squares; tunnels stay on their axes,
        idle units at zero), kept only if every check of :meth:`_verify` still holds; else ``u``."""
        if not np.any(sub.is_ray):
            return u
        slack = sub.slack(u, ventilation)
        cap_rows = self.scale[2 * sub.row_owner]
        thrusting = self._rot & (np.hypot(u[0::2], u[1::2]) > 0.0)
        rays = sub.is_ray & thrusting[sub.row_owner]
        over = rays & (slack >= 0.0)
        if not np.any(over):
            return u
        cols = np.repeat(thrusting, 2)
        a = np.vstack([self.bal, sub.g_all[over]])[:, cols]
        rhs = np.concatenate([demand - self.bal @ u, -slack[over] - self.RAY_MARGIN * cap_rows[over]])
        moved = u.copy()
        moved[cols] += np.linalg.lstsq(a, rhs, rcond=None)[0]
        after = sub.slack(moved, ventilation)
        if np.max(after / cap_rows) > FEASIBILITY_TOL or np.any(after[rays] >= 0.0) or \
                np.max(np.abs(self.bal @ moved - demand) / self.row_scale) > BALANCE_TOL:
            return u
        return moved

    def _prepare_capacity(self) -> None:
        """Tables for :meth:`power`: each actuator's exact capacity in a vectorisable form."""
        grid_n = 36001
        self._grid_step = 2.0 * math.pi / (grid_n - 1)
        grid = np.linspace(0.0, 2.0 * math.pi, grid_n)
        self._rot = np.array([r.thruster.rotates and not r.dead for r in self.regions])
        self._all_rows = np.arange(self.n)
        self._dead = np.array([r.dead for r in self.regions])
        self._fan = [i for i, r in enumerate(self.regions)
                     if not r.dead and r.thruster.type == "shaft" and r.thruster.rudder != "none"]
        # rotating units: the continuous loss tabulated, forbidden sectors masked exactly
        self._loss_table = np.array([r.forward_n * r.loss_factor(grid) if rot else np.zeros(grid_n)
                                     for r, rot in zip(self.regions, self._rot)])
        k = max([len(r.sectors) for r in self.regions] + [1])
        self._sector_centre = np.zeros((self.n, k))
        self._sector_half = np.full((self.n, k), -1.0)
        for i, r in enumerate(self.regions):
            for j, sec in enumerate(r.sectors):
                self._sector_centre[i, j] = sec.centre_rad
                self._sector_half[i, j] = sec.half_width_rad - 1e-9
        # tunnels and shaft lines: capacity along +axis and −axis
        self._axis = np.array([r.segment_axis for r in self.regions])
        axis_angle = np.arctan2(self._axis[:, 1], self._axis[:, 0])
        self._seg_cap = np.array([[float(r.capacity_n(a)), float(r.capacity_n(a + math.pi))]
                                  for r, a in zip(self.regions, axis_angle)])

    def _capacity_at(self, theta: Array, i: int) -> Array:
        """Available thrust of actuator ``i`` at the angles ``theta`` [N], as :meth:`capacity`
        reads it (the loss table for rotating units, sectors not masked)."""
        if not self._rot[i]:
            return np.asarray(self.regions[i].capacity_n(theta), dtype=float)
        return self._table_capacity(theta, i)

    def _continuous_capacity(self, theta: Array) -> Array:
        """Rotating units' capacity at ``theta`` [rad] (one angle each) from the loss table,
        sectors not masked."""
        return self._table_capacity(theta, np.arange(self.n))

    def _table_capacity(self, theta: Array, rows: int | NDArray[np.intp]) -> Array:
        """The loss table of actuator(s) ``rows`` read at ``theta`` [rad], linearly interpolated."""
        pos = wrap_2pi(theta) / self._grid_step
        i0 = np.minimum(pos.astype(int), self._loss_table.shape[1] - 2)
        w = pos - i0
        return np.asarray(self._loss_table[rows, i0] * (1.0 - w) + self._loss_table[rows, i0 + 1] * w, dtype=float)

    def capacity(self, u: Array, *, forbidden: bool = True) -> Array:
        """Exact available thrust of each actuator in the direction of its force in ``u`` [N]
        (unit ventilation); for a rotating unit the continuous loss is read from a 0.01° table.
        ``forbidden=False``: a rotating unit's forbidden sectors are not masked (the drive's own
        capacity there, for a thrust a rate-limited slew carries through a sector)."""
        t = u.reshape(self.n, 2)
        theta = wrap_2pi(np.arctan2(t[:, 1], t[:, 0]))
        rot_cap = self._continuous_capacity(theta)
        if forbidden:
            off = np.abs(angle_offset(theta[:, None], self._sector_centre))
            rot_cap = np.where(np.any(off < self._sector_half, axis=1), 0.0, rot_cap)
        along = np.einsum("ij,ij->i", t, self._axis)
        seg_cap = np.where(along >= 0.0, self._seg_cap[:, 0], self._seg_cap[:, 1])
        cap = np.where(self._rot, rot_cap, seg_cap)
        for i in self._fan:
            cap[i] = float(self.regions[i].capacity_n(theta[i]))
        return cap

    def direction_ventilation(self, u: Array, ventilation: Array) -> Array:
        """β_vent of each thruster in the direction of its force in ``u``: astern for a tunnel or
        shaft line pushing along −axis, else ahead. ``ventilation`` (N, 2)."""
        t = u.reshape(self.n, 2)
        astern = (~self._rot) & (np.einsum("ij,ij->i", t, self._axis) < 0.0)
        return np.where(astern, ventilation[:, 1], ventilation[:, 0])

    def power(self, u: Array, ventilation: Array, *, forbidden: bool = True) -> tuple[Array, Array]:
        """(utilisation, power [kW]) per thruster of allocation ``u`` with exact capacities
        (``forbidden``: as :meth:`capacity`; with it, thrust inside a forbidden sector is u = inf).
        ``ventilation``: (N, 2) ahead/astern, or (N,) for both."""
        util, pw, _ = self._power_capacity(u, ventilation_pairs(ventilation, self.n), forbidden)
        return util, pw

    def _power_capacity(self, u: Array, vent: Array, forbidden: bool = True) -> tuple[Array, Array, Array]:
        """:meth:`power` and the capacity it used, β_vent applied [N]; ``vent`` (N, 2)."""
        t = u.reshape(self.n, 2)
        mag = np.hypot(t[:, 0], t[:, 1])
        cap = self.capacity(u, forbidden=forbidden) * self.direction_ventilation(u, vent)
        with np.errstate(divide="ignore", invalid="ignore"):
            util = np.where(mag == 0.0, 0.0, np.where(cap > 0.0, mag / cap, np.inf))
        return util, power_kw(self._brake_kw, util), cap

    def _power_gradient(self, u: Array, vent: Array) -> tuple[Array, Array]:
        """(k_i = P_B / T_avail^1.5, dP/du (2N,)) of the DNV power at ``u``.

        P_i = P_B (|t_i| / c_i(θ_i))^1.5: a radial part, and a tangential part where the
        available thrust c_i changes with the angle (spoiled zones).
        """
        t = u.reshape(self.n, 2)
        floor = self.REFINE_FLOOR * self.scale[::2]
        mag = np.maximum(np.hypot(t[:, 0], t[:, 1]), floor)
        theta = np.arctan2(t[:, 1], t[:, 0])
        c = np.maximum(self.capacity(u) * self.direction_ventilation(u, vent), floor)
        k = self._brake_kw / c**1.5
        # dc/dθ of the continuous loss only: a forbidden-sector edge is a constraint, not a slope
        h = 1e-4
        dc = (self._continuous_capacity(theta + h) - self._continuous_capacity(theta - h)) * vent[:, 0] / (2 * h)
        dc = np.where(self._rot, dc, 0.0)  # tunnels and shaft lines do not turn
        radial = 1.5 * k * np.sqrt(mag)
        tangential = -1.5 * k * mag**0.5 * dc / c
        e_r = np.stack([np.cos(theta), np.sin(theta)], axis=1)
        e_t = np.stack([-np.sin(theta), np.cos(theta)], axis=1)
        return k, (radial[:, None] * e_r + tangential[:, None] * e_t).ravel()

    def _power_derivatives(self, u: Array, vent: Array, cap: Array) -> tuple[Array, Array, Array, Array]:
        """(dP/du (2N,), and per thruster ∂²P/∂Tx², ∂²P/∂Ty², ∂²P/∂Tx∂Ty (N each), the Hessian made
        positive definite) of the DNV power [kW/N, kW/N²] at ``u``, where the capacity with
        β_vent applied is ``cap`` [N] (:meth:`_power_capacity`).

        In polar coordinates of each thrust, P = A r^1.5 with A = P_B / c(θ)^1.5 and c the
        available thrust (continuous loss of rotating units; constant otherwise). With
        γ₁ = c'/c, γ₂ = c''/c (c' = dc/dθ), in the frame e_r, e_t of the thrust::

            ∇P = A √r (1.5 e_r − 1.5 γ₁ e_t)
            ∇²P = A / √r [[0.75, −0.75 γ₁], [−0.75 γ₁, 1.5 + 3.75 γ₁² − 1.5 γ₂]]

        (from P_r, P_rr, P_θ, P_θθ, P_rθ and ∇²f = f_rr e_r e_rᵀ + (f_r/r + f_θθ/r²) e_t e_tᵀ +
        (f_rθ/r − f_θ/r²)(e_r e_tᵀ + e_t e_rᵀ)). A spoiled zone can make the block indefinite
        (γ₂ large): its eigenvalues are raised to at least a tenth of the radial curvature (0.75),
        so that the Newton step stays a descent direction. The Hessian's r (→ ∞ at r = 0) and c
        are floored at REFINE_FLOOR of capacity. c' and c'' are central differences of the loss
        table over ±SLOPE_STEP and ±CURVATURE_STEP.
        """
        tx, ty = u[0::2], u[1::2]
        floor = self.REFINE_FLOOR * self.scale[::2]
        r = np.hypot(tx, ty)
        theta = np.arctan2(ty, tx)
        cos, sin = np.cos(theta), np.sin(theta)
        c = np.maximum(cap, floor)
        a = self._brake_kw / c**1.5
        # c' and c'' by central differences of the loss table (what power() reads). The table is
        # linear between its 0.01° points: c' over ±SLOPE_STEP (about half an interval: exact inside
        # one, an average across a kink, so Newton does not stall on a kink), c'' over the wider
        # ±CURVATURE_STEP (it is zero inside an interval)
        h1, h2 = self.SLOPE_STEP, self.CURVATURE_STEP
        near = self._table_capacity(theta[None, :] + self._DIFFERENCE_OFFSETS, self._all_rows)
        g1 = np.where(self._rot, (near[0] - near[1]) * vent[:, 0] / (2.0 * h1), 0.0) / c
        g2 = np.where(self._rot, (near[2] + near[3] - 2.0 * near[4]) * vent[:, 0] / h2**2, 0.0) / c
        root = 1.5 * a * np.sqrt(r)
        grad = np.empty(2 * self.n)
        grad[0::2] = root * (cos + g1 * sin)
        grad[1::2] = root * (sin - g1 * cos)
        curv = a / np.sqrt(np.maximum(r, floor))
        p00 = 0.75 * curv
        p11 = curv * (1.5 + 3.75 * g1**2 - 1.5 * g2)
        p01 = -0.75 * curv * g1
        # eigenvalues raised to the floor along their eigenvectors (2×2 in closed form)
        half = np.hypot(0.5 * (p00 - p11), p01)
        low, high = 0.5 * (p00 + p11) - half, 0.5 * (p00 + p11) + half
        lift_low = np.maximum(0.075 * curv - low, 0.0)
        if np.any(lift_low > 0.0):
            lift_high = np.maximum(0.075 * curv - high, 0.0)
            # eigenvector of `low` from either row of (P − low I) v = 0, the better conditioned one
            ax, ay, bx, by = p01, low - p00, low - p11, p01
            first = np.hypot(ax, ay) >= np.hypot(bx, by)
            vx, vy = np.where(first, ax, bx), np.where(first, ay, by)
            norm = np.hypot(vx, vy)
            vx, vy = np.where(norm > 0.0, vx, 1.0), np.where(norm > 0.0, vy, 0.0)  # P = low·I: any v
            norm = np.hypot(vx, vy)
            vx, vy = vx / norm, vy / norm  # the other eigenvector is (−vy, vx)
            p00, p11, p01 = (p00 + lift_low * vx * vx + lift_high * vy * vy,
                             p11 + lift_low * vy * vy + lift_high * vx * vx,
                             p01 + (lift_low - lift_high) * vx * vy)
        # from the frame (e_r, e_t) to (x, y): H = F P Fᵀ, F = [[cos, −sin], [sin, cos]]
        cc, ss, cs = cos * cos, sin * sin, cos * sin
        return (grad, p00 * cc - 2.0 * p01 * cs + p11 * ss, p00 * ss + 2.0 * p01 * cs + p11 * cc,
                (p00 - p11) * cs + p01 * (cc - ss))

    def _rows_over_x(self, sub: _SubProblem) -> tuple[Array, Array, Array]:
        """The combination's rows over x = u / s for the exact QPs (built on first use): zone rows G
        (each divided by its thruster's capacity), that capacity per row, and the balance over x
        (3 rows, in scaled τ) above the E rows."""
        if sub.refine_rows is None:
            s = self.scale
            cap_rows = s[2 * sub.row_owner]
            sub.refine_rows = (sub.g_all * s[None, :] / cap_rows[:, None], cap_rows,
                               np.vstack([self.bal_scaled * s[None, :], sub.e_all * s[None, :] / float(np.max(s))]))
        return sub.refine_rows

    def _refine(self, k: int, u: Array, power: float, tau: Array, vent: Array,
                steps: int | None = None) -> tuple[Array, float, int]:
        """Least DNV power inside one zone combination: Newton's method with line search, each step an
        exact QP over the zone polygons and the balance (:func:`static_tool.active_set.solve_qp`).

        In x = u / s the step p minimises the second-order model of P(u) = Σ P_B,i (|t_i|/c_i(θ_i))^1.5
        at the current point (gradient and Hessian of :meth:`_power_derivatives`: exact, with the
        tangential terms where the capacity changes with the angle, the Hessian made positive
        definite) subject to B p = 0, E p = 0 and G (x + p) ≤ h: an exact QP
        (:func:`static_tool.active_set.solve_qp`, its working set kept between steps and calls).
        The step stops where a thrust would cross the line through the origin across its present
        direction (the model of |t|^1.5 is wrong past t = 0: Newton would jump to −t and back) and
        is backtracked (Armijo) on the true power; every point between two allocations of the
        convex polygons is one too. Iterates until the step vanishes, the model's decrease (the
        Newton decrement) or the gain is below ``refine_tol`` of the power, at most
        ``refine_steps`` steps: a fixed point is a KKT point of least DNV power over the
        combination's polygons (to the loss table's slope read across ±SLOPE_STEP).
        Returns the best allocation seen, its power and the number of steps.
        """
        if self.power_rows is not None:
            return self._refine_osqp(k, u, power, tau, vent, steps)
        sub = self.subproblems[k]
        s = self.scale
        g_x, cap_rows, a_eq = self._rows_over_x(sub)
        h_x = sub.h_all * sub.row_ventilation(vent) / cap_rows
        x = u / s
        best_u, best_p, used = u, power, 0
        best_cap = self._power_capacity(best_u, vent)[2]
        n2 = 2 * self.n
        pair_i = np.arange(0, n2, 2)
        idle = np.repeat(self._no_capacity(vent) | self._dead, 2)
        for _ in range(self.refine_steps if steps is None else steps):
            grad, h_xx, h_yy, h_xy = self._power_derivatives(best_u, vent, best_cap)
            hess = np.zeros((n2, n2))  # block diagonal, in x: s_a s_b ∂²P/∂u_a∂u_b
            hess[pair_i, pair_i] = h_xx * s[pair_i] ** 2
            hess[pair_i + 1, pair_i + 1] = h_yy * s[pair_i + 1] ** 2
            hess[pair_i, pair_i + 1] = hess[pair_i + 1, pair_i] = h_xy * s[pair_i] * s[pair_i + 1]
            g = grad * s
            norm = float(np.max(np.diag(hess)))
            res = solve_qp(hess / norm, g / norm, a_eq, g_x, h_x - g_x @ x, sub.working)
            used += 1
            sub.working = res.working
            if not res.converged:
                break
            step_p = np.where(idle, 0.0, res.p)  # a dead or idle unit stays at zero, not round-off
            slope = float(g @ step_p)
            if float(np.max(np.abs(step_p))) <= self.REFINE_STEP_TOL or slope >= 0.0:
                break
            # the quadratic model of |t|^1.5 is wrong past t = 0 (Newton would jump to −t and back):
            # no thrust is carried beyond the line through the origin across its present direction
            t_now = best_u.reshape(self.n, 2)
            along_now = np.einsum("ij,ij->i", t_now, t_now)
            along_move = np.einsum("ij,ij->i", t_now, (step_p * s).reshape(self.n, 2))
            crossing = (along_now > (1e-9 * s[::2]) ** 2) & (along_now + along_move < 0.0)
            alpha = min(1.0, float(np.min(along_now[crossing] / -along_move[crossing], initial=1.0)))
            capped = alpha < 1.0
            if not capped and -(slope + 0.5 * float(step_p @ hess @ step_p)) <= self.refine_tol * best_p:
                break  # the model's own decrease (Newton decrement) says converged
            cand = (x + alpha * step_p) * s
            if capped:  # a thrust that lands on zero (a tunnel's always does) is zero, not round-off
                tiny = np.hypot(cand[0::2], cand[1::2]) <= 1e-9 * s[::2]
                cand[np.repeat(tiny, 2)] = 0.0
            _, pw, cap = self._power_capacity(cand, vent)
            p_new = float(np.sum(pw))
            while p_new > best_p + 1e-4 * alpha * slope and alpha > 1.0 / 64.0:
                alpha *= 0.5
                capped = False
                cand = (x + alpha * step_p) * s
                _, pw, cap = self._power_capacity(cand, vent)
                p_new = float(np.sum(pw))
            if not p_new < best_p:
                break
            gain = best_p - p_new
            x, best_u, best_p, best_cap = cand / s, cand, p_new, cap
            if gain <= self.refine_tol * best_p and not capped:
                break
        if best_u is u:
            return u, power, used
        final = self._verify(sub, x, tau, vent)
        if final is None:
            return u, power, used
        p_final = float(np.sum(self.power(final, vent)[1]))
        return (final, p_final, used) if p_final <= power else (u, power, used)

    def _refine_osqp(self, k: int, u: Array, power: float, tau: Array, vent: Array,
                     steps: int | None = None) -> tuple[Array, float, int]:
        """Sequential QP on the DNV power inside one zone combination with power rows (their extra
        variables have no cost, so the exact active-set step of :meth:`_refine` does not apply).

        Each step replaces the quadratic by one that matches the DNV power's gradient at the
        current point: curvature w_i = 0.75·k_i/√|t_i| (so w_i|t_i|² is tangent radially to
        k_i|t_i|^1.5) plus a linear term for the rest of the gradient (the tangential part in
        spoiled zones). A step is followed by backtracking on the true power: the zone polygons
        are convex and the balance linear, so every point between two verified allocations is
        one too. A fixed point is a KKT point of least DNV power over the zone polygons; it stops
        after OSQP_REFINE_STEPS steps or a gain below OSQP_REFINE_TOL, short of it (as before the
        Newton refinement). Returns the best allocation seen, its power and the number of solves.
        """
        sub = self.subproblems[k]
        best_u, best_p, solves = u, power, 0
        for _ in range(self.OSQP_REFINE_STEPS if steps is None else steps):
            t = best_u.reshape(self.n, 2)
            mag = np.maximum(np.hypot(t[:, 0], t[:, 1]), self.REFINE_FLOOR * self.scale[::2])
            k_coef, grad = self._power_gradient(best_u, vent)
            w = np.repeat(0.75 * k_coef / np.sqrt(mag), 2)
            q = grad - 2.0 * w * best_u
            norm = float(np.max(w * self.scale**2))
            # OSQP minimises ½xᵀPx + qᵀx; in x = u / s the model is w s² x² + (q s)·x
            sub.solver.update(Px=sub.padded(2.0 * w * self.scale**2 / norm), q=sub.padded(q * self.scale / norm))
            _, x, _ = sub.solve()
            solves += 1
            cand = None if x is None else self._verify(sub, x, tau, vent)
            if cand is None:
                break
            step, p = 1.0, float(np.sum(self.power(cand, vent)[1]))
            while p >= best_p and step > 1.0 / 32.0:
                step *= 0.5
                p = float(np.sum(self.power(best_u + step * (cand - best_u), vent)[1]))
            if p >= best_p * (1.0 - self.OSQP_REFINE_TOL):
                break
            best_u, best_p = best_u + step * (cand - best_u), p
        sub.solver.update(Px=sub.p_nominal, q=np.zeros(len(sub.p_nominal)))
        return best_u, best_p, solves

    def _settle(self, k: int, b_scaled: Array, tau: Array, vent: Array) -> tuple[Array | None, bool, int]:
        """Solve combination ``k``: (verified allocation or None, settled?, solves used)."""
        sub = self.subproblems[k]
        sub.set_bounds(b_scaled, vent, self.scale)
        status, x, cert = sub.solve()
        solves = 1
        for attempt in range(2):
            if x is not None:
                u = self._verify(sub, x, tau, vent)
                if u is not None:
                    return u, True, solves
            if cert is not None and np.linalg.norm(cert) > 0:
                if self._separated(cert[None, :] / np.linalg.norm(cert), b_scaled, vent)[0, k]:
                    self._remember(cert)
                    return None, True, solves
                if sub.power is not None and sub.certificate_proves_infeasible():
                    return None, True, solves  # infeasible for want of power: no cut to keep
            if attempt == 0 and sub.power is not None:
                break  # ADMM is slow on the power rows' chords near the boundary: the LP settles it
            if attempt == 0:
                u, settled = self._settle_exact(k, tau, vent)
                solves += 1
                if settled:
                    return u, True, solves
                # unsettled: again from a cold start (a warm start from a distant demand can
                # stall ADMM near the feasibility boundary) with strict tolerances
                sub.solver.update_settings(**self.strict)
                sub.solver.warm_start(np.zeros(len(sub.p_nominal)), np.zeros(len(sub.lower)))
                status, x, cert = sub.solve()
                sub.solver.update_settings(**{key: self.settings[key] for key in self.strict})
                solves += 1
        return self._settle_lp(k, tau, vent, solves)

    def _settle_lp(self, k: int, tau: Array, vent: Array, solves: int) -> tuple[Array | None, bool, int]:
        """Last resort when neither ADMM nor :meth:`_settle_exact` settles a combination (ADMM can
        stall on near-degenerate feasible sets at the capacity limit): the feasibility LP by HiGHS'
        simplex, which ends in a vertex or an infeasibility proof. A feasible point found is
        verified like any other."""
        sub = self.subproblems[k]
        if sub.power is not None:
            return self._settle_lp_power(sub, tau, vent, solves)
        from scipy.optimize import linprog  # here, not at the top: 0.2-0.3 s of import for a last resort

        n2 = 2 * self.n
        eq = [self.bal] + [np.pad(z.E, ((0, 0), (2 * i, n2 - 2 * i - 2))) for i, _, z in sub.zone_rows if len(z.E)]
        b_eq = np.concatenate([tau, np.zeros(sum(len(m) for m in eq) - 3)])
        res = linprog(np.zeros(n2), A_ub=sub.g_all, b_ub=sub.h_all * sub.row_ventilation(vent), A_eq=np.vstack(eq),
                      b_eq=b_eq, bounds=[(None, None)] * n2, method="highs-ds")
        solves += 1
        if res.status == 2:
            return None, True, solves
        if res.status == 0:
            u = self._verify(sub, np.asarray(res.x) / self.scale, tau, vent)
            return u, u is not None, solves
        return None, False, solves

    def _settle_exact(self, k: int, tau: Array, vent: Array) -> tuple[Array | None, bool]:
        """Settle a combination without power rows exactly, as the active-set QP of least balance miss

            min ½‖B̃x − b‖² + ½ε‖x − x_k‖²   subject to   G x ≤ h β,   E x = 0   (x = u / s, b = τ scaled)

        from x₀ = 0, which meets the zone rows (every polygon holds the origin; else unsettled). ε
        (REGULARISATION) makes the Hessian definite (B̃ has three rows); it leaves a miss of order ε
        on a demand the polygons can deliver (about 1e-11 of the scaled demand at the RV's limit),
        which proximal rounds (x_k the last answer, up to EXACT_ROUNDS) shrink by about ε/σ² each (σ:
        B̃'s singular values on the active face) to round-off, 1e-16, in one more. Returns, as
        :meth:`_settle`, (verified allocation or None, settled?): (u, True) when the minimiser
        verifies (u then the least ½ xᵀPx of stage 1's QP from there, exact, if it verifies);
        (None, True) when its miss d = b − B̃x* separates the demand from what the combination can
        deliver (at the minimiser dᵀB̃x ≤ dᵀb − ‖d‖² for every allocation x of the polygons;
        :meth:`_separated` checks it against the exact support, and the direction is kept as a
        cut); else (None, False): the LP decides. Near-degenerate sets at the capacity limit, where ADMM
        stalls, are the case it is for."""
        sub = self.subproblems[k]
        g_x, cap_rows, a_eq = self._rows_over_x(sub)
        h_x = sub.h_all * sub.row_ventilation(vent) / cap_rows
        if h_x.size and float(np.min(h_x)) < 0.0:
            return None, False  # x = 0 outside a polygon: no feasible start
        bal = a_eq[:3]
        b = tau / self.row_scale
        hess = bal.T @ bal + self.REGULARISATION * np.eye(bal.shape[1])
        x = np.zeros(bal.shape[1])
        working: tuple[int, ...] = ()
        last = math.inf
        for _ in range(self.EXACT_ROUNDS):
            res = solve_qp(hess, bal.T @ (bal @ x - b), a_eq[3:], g_x, np.maximum(h_x - g_x @ x, 0.0), working,
                           max_iter=self.EXACT_ITERATIONS)
            if not res.converged:
                return None, False
            x, working = x + res.p, res.working
            miss_norm = float(np.linalg.norm(bal @ x - b))
            if miss_norm <= 1e-15 * float(np.linalg.norm(b)) or miss_norm > 0.1 * last:
                break  # at round-off, or no longer shrinking: the demand's true miss
            last = miss_norm
        u = self._verify(sub, x, tau, vent)
        if u is not None:
            # then stage 1's own objective, ½ xᵀPx, from there (the balance kept): the allocation
            # OSQP would have ended near, so that candidates rank as they did
            w = sub.p_nominal[: sub.n_thrust]
            least = solve_qp(np.diag(w), w * x, a_eq, g_x, np.maximum(h_x - g_x @ x, 0.0),
                             max_iter=self.EXACT_ITERATIONS)
            v = self._verify(sub, x + least.p, tau, vent) if least.converged else None
            return (u if v is None else v), True
        miss = b - bal @ x
        norm = float(np.linalg.norm(miss))
        if norm > 0.0 and self._separated(miss[None, :] / norm, b, vent)[0, k]:
            self._remember(miss)
            return None, True
        return None, False

    def _settle_lp_power(self, sub: _SubProblem, tau: Array, vent: Array, solves: int
                         ) -> tuple[Array | None, bool, int]:
        """:meth:`_settle_lp` with the power rows: the LP over every variable of the QP's own
        constraints l ≤ A x ≤ u (A with the current β_vent in its σ coefficients)."""
        from scipy.optimize import linprog

        a = sub.a_matrix.toarray()
        lo, up = sub.lower, sub.upper
        eq = lo == up
        upper_rows = ~eq & (up < 1e29)
        lower_rows = ~eq & (lo > -1e29)
        res = linprog(np.zeros(a.shape[1]), A_ub=np.vstack([a[upper_rows], -a[lower_rows]]),
                      b_ub=np.concatenate([up[upper_rows], -lo[lower_rows]]), A_eq=a[eq], b_eq=lo[eq],
                      bounds=[(None, None)] * a.shape[1], method="highs-ds")
        solves += 1
        if res.status == 2:
            return None, True, solves
        if res.status == 0:
            u = self._verify(sub, np.asarray(res.x)[: sub.n_thrust], tau, vent)
            return u, u is not None, solves
        return None, False, solves

    def _candidate(self, k: int, u: Array, tau: Array, vent: Array) -> tuple[float, Array, int]:
        """(DNV power, allocation, solves used) of combination ``k``'s verified stage-1 allocation
        ``u``. A thrust a hair inside a forbidden sector (power inf) is moved off the ray
        (:meth:`_off_rays`; without power rows); where ADMM's point leaves other rows so near the
        tolerance that the move pushes one past it, the exact point (:meth:`_settle_exact`, rows
        held to round-off) is moved instead."""
        total = float(np.sum(self.power(u, vent)[1]))
        if total < math.inf or self.power_rows is not None:
            return total, u, 0
        sub = self.subproblems[k]
        u = self._off_rays(sub, u, tau, vent)
        total = float(np.sum(self.power(u, vent)[1]))
        if total < math.inf:
            return total, u, 0
        exact, _ = self._settle_exact(k, tau, vent)
        if exact is not None:
            moved = self._off_rays(sub, exact, tau, vent)
            p = float(np.sum(self.power(moved, vent)[1]))
            if p < math.inf:
                return p, moved, 1
        return total, u, 1

    def _stage2(self, candidates: list[tuple[float, Array, int]], bounds: _Bounds | None, tau: Array,
                vent: Array) -> tuple[tuple[float, Array, int], int]:
        """Refine the stage-1 allocations ``candidates`` (power, u, combination) on the DNV power:
        (least power, u, combination) and the refinement steps used.

        The ``refine_candidates`` of least stage-1 power are refined; any other only when its
        combination's dual bound (:class:`_Bounds`, raised for them if stage 1 had none) is below
        the least power found: no allocation in the others can use less. Stage 1's power ranks
        poorly in spoiled zones (a refinement gains up to 30 % there on the MSV), the bound does not.
        With power rows the refinement is :meth:`_refine_osqp`, not converged: one step each
        re-ranks the candidates, then the best few are refined (the bound is not a bound of a
        refinement that stops early).
        """
        used = 0
        if self.power_rows is not None:
            if len(candidates) > 1:
                ranked = []
                for total, u, k in candidates:
                    u, total, n = self._refine(k, u, total, tau, vent, steps=1)
                    used += n
                    ranked.append((total, u, k))
                candidates = ranked
            candidates.sort(key=lambda c: c[0])
            candidates, bounds = candidates[: self.refine_candidates], None
        else:
            candidates.sort(key=lambda c: c[0])
            rest = [k for _, _, k in candidates[self.refine_candidates:]]
            if rest and bounds is None:
                bounds = _Bounds(self._bound, tau, vent, rest, self.bound_steps + self.BOUND_MORE_STEPS, 0)
        best: tuple[float, Array, int] | None = None
        for rank, (total, u, k) in enumerate(candidates):
            if rank >= self.refine_candidates and bounds is not None and best is not None \
                    and not bounds.lower_bound(k) < best[0]:
                continue
            u, total, n = self._refine(k, u, total, tau, vent)
            used += n
            if best is None or total < best[0]:
                best = (total, u, k)
        assert best is not None
        return best, used

    def allocate(self, demand: ArrayLike, ventilation: ArrayLike | None = None, *,
                 feasibility_only: bool = False) -> AllocationResult:
        """Allocate ``demand`` = (Fx [N], Fy [N], Mz [N·m]) the thrusters must deliver.

        ``ventilation`` scales each actuator's region (β_vent, default 1). With
        ``feasibility_only`` the search stops at the first verified feasible zone combination
        (DP-number stepping needs no optimum); otherwise every combination that is neither
        proven infeasible nor bounded above an allocation found is solved, and the one of least
        DNV power is returned.
        """
        t0 = time.perf_counter()
        tau, vent = self._checked(demand, ventilation)
        best, solves, unsettled = self._search(tau, vent, feasibility_only)
        elapsed = time.perf_counter() - t0
        if best is None:
            return self._result(False, tau, np.zeros(2 * self.n), vent, (), solves, unsettled, elapsed)
        return self._result(True, tau, best[1], vent, self.subproblems[best[2]].combo, solves, unsettled, elapsed)

    def feasible(self, demand: ArrayLike, ventilation: ArrayLike | None = None) -> bool:
        """``allocate(demand, ventilation, feasibility_only=True).feasible``, the same search and
        the same state after it, without building the result (a sweep's bisection asks only this:
        the result's powers and rows were a tenth of its time)."""
        tau, vent = self._checked(demand, ventilation)
        return self._search(tau, vent, True)[0] is not None

    def _checked(self, demand: ArrayLike, ventilation: ArrayLike | None) -> tuple[Array, Array]:
        tau = np.asarray(demand, dtype=float).reshape(3)
        vent = ventilation_pairs(ventilation, self.n)
        if not (np.all(np.isfinite(tau)) and np.all(np.isfinite(vent))):
            raise AllocationError(f"demand {tau.tolist()} or ventilation {vent.tolist()} is not finite")
        return tau, vent

    def _search(self, tau: Array, vent: Array, feasibility_only: bool
                ) -> tuple[tuple[float, Array, int] | None, int, int]:
        """:meth:`allocate`'s search: (best (power, u, combination) or None, solves, unsettled)."""
        b_scaled = tau / self.row_scale
        rejected: NDArray[np.bool_] = np.asarray(self._separated(self._cuts, b_scaled, vent).any(axis=0))
        order = [k for k in range(len(self.subproblems)) if not rejected[k]]
        if feasibility_only and self._last_feasible in order:
            order.remove(self._last_feasible)
            order.insert(0, self._last_feasible)
        bounds = _Bounds(self._bound, tau, vent, order, self.bound_steps, self.BOUND_MORE_STEPS) \
            if self.prune and not feasibility_only and len(order) > self.BOUND_MIN_COMBINATIONS else None
        best: tuple[float, Array, int] | None = None
        candidates: list[tuple[float, Array, int]] = []
        solves = 0
        unsettled = 0
        n_cuts = len(self._cuts)
        for k in (bounds.order() if bounds else order):
            if len(self._cuts) > n_cuts:  # a cut found a moment ago may reject the rest too
                rejected |= self._separated(self._cuts[:1], b_scaled, vent)[0]
                n_cuts = len(self._cuts)
                if rejected[k]:
                    continue
            u, settled, used = self._settle(k, b_scaled, tau, vent)
            solves += used
            unsettled += not settled
            if u is None:
                continue
            if feasibility_only:
                best = (math.nan, u, k)
                break
            total, u, used = self._candidate(k, u, tau, vent)
            solves += used
            candidates.append((total, u, k))
            if bounds:
                bounds.incumbent = min(bounds.incumbent, candidates[-1][0])
        if candidates and self.refine_candidates:
            best, used = self._stage2(candidates, bounds, tau, vent)
            solves += used
        elif candidates:
            best = min(candidates, key=lambda c: c[0])
        if best is not None:
            self._last_feasible = best[2]
        return best, solves, unsettled

    def _result(self, feasible: bool, tau: Array, u: Array, vent: Array, combo: tuple[int, ...], solved: int,
                unsettled: int, elapsed: float) -> AllocationResult:
        util, pw = self.power(u, vent)
        rows = []
        for i, r in enumerate(self.regions):
            tx, ty = float(u[2 * i]), float(u[2 * i + 1])
            rows.append(ThrusterAllocation(r.thruster.name, tx, ty, math.hypot(tx, ty), math.atan2(ty, tx),
                                           float(util[i]), float(pw[i])))
        residual = self.bal @ u - tau
        denom = max(float(np.linalg.norm(tau / self.row_scale)), 1e-12)
        groups: tuple[tuple[str, float, float], ...] = ()
        limits: list[str] = []
        if feasible:
            limits = [f"thrust {r.name}" for r in rows if r.utilisation >= LIMIT_SHARE]
            if self.power_rows is not None:
                _, use, _ = self.power_rows.split(self.power(u, vent, forbidden=False)[1])
                usable = self.power_rows.usable_kw
                groups = tuple((name, float(x), float(c)) for name, x, c in zip(self.power_rows.names, use, usable))
                # the chords leave the thrust up to CHORD_TOLERANCE short, so the power 1.5 times that
                share = LIMIT_SHARE - 1.5 * CHORD_TOLERANCE
                limits += [f"power {name}" for name, x, c in groups if x >= share * c]
        return AllocationResult(feasible, tau, tuple(rows), float(np.sum(pw)) if feasible else math.nan, residual,
                                float(np.linalg.norm(residual / self.row_scale)) / denom if feasible else math.inf,
                                combo, solved, elapsed, unsettled, groups, tuple(limits))

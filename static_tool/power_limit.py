"""The power plant's limits as rows of the allocation QP (a convex, linear inner approximation).

A thruster i that draws the fraction π_i = P_i / P_B,i of its brake power delivers at most
σ_i = π_i^(2/3) of its (ventilated) thrust region, since P = P_B·u^1.5 (reference §8). So with
a variable σ_i per powered thruster and a draw d_f per feed f (a fraction of its thruster's P_B):

    G t_i ≤ σ_i · β_vent · h_i          the zone, scaled about the origin by σ_i (t = s·x)
    0 ≤ σ_i ≤ 1,   0 ≤ d_f ≤ share_f    the thrust limit, and each feed's motor
    σ_i ≤ a_k + b_k Σ_{f of i} d_f      chords of π^(2/3), k = 1…K (concave: chords lie below)
    Σ_{f in g} P_B,i(f) d_f ≤ P_usable,g   per power group

All rows are linear, so the zone combination stays one convex QP. The chords make the set an
inner approximation: a power-limited thrust is at most :data:`CHORD_TOLERANCE` (0.1 %) short of
π^(2/3), and exact at each chord node. Below π = :data:`PI_MIN` (1 ‰ of P_B, 1 % of the thrust)
one chord from 0 is used. Each allocation found is checked against the exact DNV power
(:meth:`PowerRows.split`), not trusted.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray

from .power_plant import PowerLimits
from .qp import QpBuilder
from .regions import ThrustRegion, Zone

Array = NDArray[np.float64]
#: Ratio of neighbouring chord nodes of π^(2/3): the largest relative gap is then 0.092 %.
CHORD_RATIO = 1.2
#: Relative gap of the chords below π^(2/3) at most (measured for CHORD_RATIO; the test checks it).
CHORD_TOLERANCE = 0.001
#: Smallest chord node [-]: below it one chord from the origin.
PI_MIN = 1e-3
#: Exact power may exceed a group's usable power by this (relative) in a verified allocation.
POWER_TOL = 1e-6


def chord_nodes() -> Array:
    """The nodes 0, π_min, π_min·ρ, …, 1 of the chords of π^(2/3)."""
    k = math.ceil(math.log(1.0 / PI_MIN) / math.log(CHORD_RATIO))
    return np.concatenate([[0.0], np.geomspace(PI_MIN, 1.0, k + 1)])


def chord_rows() -> tuple[Array, Array]:
    """(a, b): σ ≤ a_k + b_k·π for every chord k of π^(2/3) between neighbouring nodes."""
    x = chord_nodes()
    y = x ** (2.0 / 3.0)
    b = np.diff(y) / np.diff(x)
    return y[:-1] - b * x[:-1], b


class PowerRows:
    """The power rows of one failure case's QPs (see the module doc), for the thrusters of
    ``limits`` that are not dead.

    Variables after the 2N thrust components: σ (one per powered thruster), then d (one per feed).
    """

    def __init__(self, limits: PowerLimits, regions: Sequence[ThrustRegion]) -> None:
        feeds = [(i, g, kw) for i, g, kw in limits.feeds if not regions[i].dead]
        self.thrusters = tuple(sorted({i for i, _, _ in feeds}))
        self.slot = {i: j for j, i in enumerate(self.thrusters)}
        self.m, self.f = len(self.thrusters), len(feeds)
        self.feed_thruster = np.array([self.slot[i] for i, _, _ in feeds], dtype=int)
        self.feed_group = np.array([g for _, g, _ in feeds], dtype=int)
        #: each powered thruster's P_B, and each feed's motor [kW] (its share of its thruster's P_B)
        self.brake_kw = np.array([regions[i].thruster.brake_power_kw for i in self.thrusters])
        self.feed_brake_kw = self.brake_kw[self.feed_thruster]
        self.feed_cap_kw = np.array([kw for _, _, kw in feeds])
        self.feed_share = self.feed_cap_kw / self.feed_brake_kw
        self.usable_kw = np.array(limits.usable_kw)
        self.names = limits.names
        self.a, self.b = chord_rows()
        # for the support bound: each powered thruster's largest draw (≤ P_B) and, when all its
        # feeds are in one group, that group (else −1: bounded by its motors alone)
        self.max_kw = np.minimum(np.bincount(self.feed_thruster, self.feed_cap_kw, self.m), self.brake_kw)
        self.group_of = np.array([g[0] if len(g := sorted(set(self.feed_group[self.feed_thruster == j].tolist()))) == 1
                                  else -1 for j in range(self.m)], dtype=int)
        self.multi_group = bool(np.any(self.group_of < 0))
        #: (N,) mask of the thrusters with power rows, for the allocator's support function
        self.powered = np.zeros(len(regions), dtype=bool)
        self.powered[list(self.thrusters)] = True

    @property
    def n_variables(self) -> int:
        return self.m + self.f

    def declare(self, qp: QpBuilder) -> None:
        qp.variables("sigma", self.m)
        qp.variables("draw", self.f)

    def zone_sigma(self, i: int, zone: Zone, scale_i: float, n_rows: int) -> Array:
        """The σ block of thruster ``i``'s zone rows (``n_rows``: G and E rows): −h/s on each G
        row with h > 0 at unit ventilation (set per solve), 0 elsewhere."""
        blk = np.zeros((n_rows, self.m))
        blk[: len(zone.G), self.slot[i]] = -zone.h_unit / scale_i
        return blk

    def add_rows(self, qp: QpBuilder) -> None:
        """σ and d boxes, the chords and the group rows (constant: they do not depend on the demand)."""
        qp.rows("sigma box", {"sigma": np.eye(self.m)}, np.zeros(self.m), np.ones(self.m))
        qp.rows("draw box", {"draw": np.eye(self.f)}, np.zeros(self.f), self.feed_share)
        k = len(self.a)
        sig = np.zeros((k * self.m, self.m))
        drw = np.zeros((k * self.m, self.f))
        for j in range(self.m):
            sig[j * k:(j + 1) * k, j] = 1.0
            drw[j * k:(j + 1) * k, self.feed_thruster == j] = -self.b[:, None]
        qp.rows("chords", {"sigma": sig, "draw": drw}, np.full(k * self.m, -np.inf), np.tile(self.a, self.m))
        groups = np.zeros((len(self.usable_kw), self.f))
        groups[self.feed_group, np.arange(self.f)] = self.feed_brake_kw
        total = np.maximum(groups.sum(axis=1), 1e-300)
        qp.rows("groups", {"draw": groups / total[:, None]}, np.full(len(total), -np.inf), self.usable_kw / total)

    def support(self, h: Array) -> Array:
        """An upper bound on Σ_i σ_i h_i over the powered thrusters, h (…, M) ≥ 0 the support of
        each one's zone (ventilated) in one force direction, σ_i = (p_i / P_B,i)^(2/3) ≤ 1 (the
        chords lie below it), p_i within its motors and Σ p_i within each group's usable power.

        Per group the Lagrangian dual D(λ) = λU + Σ_i max_{0≤p≤M_i} [h_i (p/P_B,i)^(2/3) − λp]
        bounds the maximum for every λ > 0 (weak duality); λ is bisected to near the optimum,
        where the inner maximum is p = min(M_i, (a_i/λ)³), a_i = ⅔ h_i P_B,i^(−2/3). A thruster
        fed from several groups is bounded by its motors only (a relaxation, still an upper bound).
        """
        h = np.maximum(h, 0.0)
        total = np.zeros(h.shape[:-1])
        free = self.group_of < 0
        if free.any():
            total += np.sum(h[..., free] * (self.max_kw[free] / self.brake_kw[free]) ** (2.0 / 3.0), axis=-1)
        for g, usable in enumerate(self.usable_kw):
            idx = np.flatnonzero(self.group_of == g)
            if not len(idx):
                continue
            hg, pb, cap = h[..., idx], self.brake_kw[idx], self.max_kw[idx]
            full = np.sum(hg * (cap / pb) ** (2.0 / 3.0), axis=-1)
            if cap.sum() <= usable:
                total += full
                continue
            a = (2.0 / 3.0) * hg * pb ** (-2.0 / 3.0)
            with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
                lo = np.log(np.maximum(np.min(np.where(a > 0, a / cap ** (1.0 / 3.0), np.inf), axis=-1), 1e-300))
                hi = np.log(np.maximum((np.sum(a**3, axis=-1) / max(usable, 1e-300)) ** (1.0 / 3.0), 1e-300))
            hi = np.maximum(hi, lo)
            for _ in range(24):  # Σ p(λ) falls with λ: keep hi on the side Σ p ≤ U (any λ bounds)
                mid = 0.5 * (lo + hi)
                over = np.sum(np.minimum(cap, (a / np.exp(mid)[..., None]) ** 3), axis=-1) > usable
                lo, hi = np.where(over, mid, lo), np.where(over, hi, mid)
            with np.errstate(invalid="ignore", over="ignore"):
                lam = np.exp(hi)[..., None]
                p = np.minimum(cap, (a / lam) ** 3)
                dual = lam[..., 0] * usable + np.sum(hg * (p / pb) ** (2.0 / 3.0) - lam * p, axis=-1)
            # D(λ) is a bound for every λ; where the bisection met no thrust at all (h = 0) it is
            # not finite, and the motors' bound stands
            total += np.where(np.isfinite(dual), np.minimum(dual, full), full)
        return total

    def split(self, power_kw: Array) -> tuple[Array, Array, bool]:
        """(draw per feed [kW], use per group [kW], feasible?) of thruster powers ``power_kw``
        (N,): each powered thruster's exact DNV power put on its feeds, within every feed's
        motor and every group's usable power (to :data:`POWER_TOL`). One group per thruster is
        direct; a thruster fed from several groups is split by a small LP."""
        p = np.array([power_kw[i] for i in self.thrusters])
        cap = self.feed_cap_kw
        slack = POWER_TOL * max(1.0, float(self.usable_kw.max(initial=1.0)))
        if not self.multi_group:
            # one group per thruster: its feeds there share in proportion to their motors
            per_thruster_cap = np.bincount(self.feed_thruster, cap, self.m)
            with np.errstate(invalid="ignore", divide="ignore"):
                draw = np.where(per_thruster_cap[self.feed_thruster] > 0.0,
                                p[self.feed_thruster] * cap / per_thruster_cap[self.feed_thruster], 0.0)
        else:
            from scipy.optimize import linprog  # only for a thruster fed from several groups

            eq = np.zeros((self.m, self.f))
            eq[self.feed_thruster, np.arange(self.f)] = 1.0
            ub = np.zeros((len(self.usable_kw), self.f))
            ub[self.feed_group, np.arange(self.f)] = 1.0
            res = linprog(np.zeros(self.f), A_ub=ub, b_ub=self.usable_kw + slack, A_eq=eq, b_eq=p,
                          bounds=[(0.0, c + slack) for c in cap], method="highs-ds")
            if res.status != 0:
                return np.zeros(self.f), np.zeros(len(self.usable_kw)), False
            draw = np.asarray(res.x, dtype=float)
        use = np.bincount(self.feed_group, draw, len(self.usable_kw)).astype(float)
        ok = bool(np.all(draw <= cap + slack) and np.all(use <= self.usable_kw + slack))
        return draw, use, ok

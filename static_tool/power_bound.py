"""Lower bounds on the least DNV power of each zone combination, for branch and bound.

The least DNV power of combination l, min Σ_i P_B,i (|t_i| / c_i(θ_i))^1.5 over the zone polygons
with B u = τ, is bounded below by its Lagrangian dual (weak duality): for any λ ∈ R³

    LB_l(λ) = λ·τ + Σ_i min_{t ∈ Z̃_i} [ k_i |t|^1.5 − (B_iᵀλ)·t ],   k_i = P_B,i / (β_vent,i c_max,i)^1.5,

where Z̃_i ⊇ the zone polygon is its angular sector cut by the disc through its farthest vertex
and c_max,i ≥ c_i(θ) the zone's largest available thrust, so every inner term under-estimates
the true power. Each inner minimum has a closed form (the direction in the sector nearest to
B_iᵀλ, the radius from the 1.5-power law, clipped to the disc). LB_l is concave in λ and is
raised by a few damped Newton steps for all combinations at once; an infeasible combination's
bound grows without limit. Any allocation found in combination l has DNV power ≥ LB_l(λ) for
every λ, so a combination whose bound exceeds an allocation already found cannot win.

Forces [N], moments [N·m], power [kW], angles [rad] in the §3.8.2 convention (0 = forward,
counter-clockwise); λ in kW/N (rows Fx, Fy) and kW/(N·m) (row Mz).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .regions import ThrustRegion, Zone

Array = NDArray[np.float64]

#: cmax is read from the allocator's capacity table; this margin covers its rounding.
CAPACITY_MARGIN = 1e-9


class PowerBound:
    """Dual lower bounds LB_l(λ) of every zone combination of ``regions``.

    ``capacity_at(theta, i)`` is the allocator's available thrust of actuator i at angle
    ``theta`` (unit ventilation), the same function its power is computed with; ``bal`` the
    balance matrix (3, 2N); ``combos`` (L, N) the zone index per actuator of each combination.
    Combinations with a zone the bound does not model (a rudder fan) get LB = −∞.
    """

    # zone shapes the inner minimum is written for
    SECTOR, FULL, SEGMENT, NONE = 0.0, 1.0, 2.0, 3.0

    def __init__(self, regions: Sequence[ThrustRegion], bal: Array, combos: Array,
                 capacity_at: Callable[[Array, int], Array], grid_step_rad: float) -> None:
        n = len(regions)
        self.n = n
        self.bal = bal
        per_zone = [[self._zone_row(r, i, z, capacity_at, grid_step_rad) for z in r.zones]
                    for i, r in enumerate(regions)]
        table = np.array([[per_zone[i][c[i]] for i in range(n)] for c in combos])  # (L, N, 10)
        (shape, self.lo_x, self.lo_y, self.hi_x, self.hi_y, self.cap_f, self.rad_f, self.cap_r, self.rad_r,
         modelled) = np.moveaxis(table, 2, 0)
        self.full = shape == self.FULL
        self.segment = shape == self.SEGMENT
        self.exact = np.all(modelled > 0.5, axis=1)
        self.bx = np.ascontiguousarray(bal[:, 0::2].T)  # (N, 3): force of a unit Tx_i
        self.by = np.ascontiguousarray(bal[:, 1::2].T)
        blocks = np.stack([bal[:, 2 * i: 2 * i + 2] for i in range(n)])
        self.bbt = np.einsum("nij,nkj->nik", blocks, blocks).reshape(n, 9)
        self.brake_kw = np.array([r.thruster.brake_power_kw for r in regions])
        self._k_f = self.brake_kw / self.cap_f**1.5
        self._k_r = self.brake_kw / self.cap_r**1.5
        # for start(): the zone-free split u = W⁻¹Bᵀ(BW⁻¹Bᵀ)⁻¹τ with w_i = k_i², and λ from a by least squares
        k = self.brake_kw / np.maximum(np.max(self.cap_f, axis=0), 1e-300) ** 1.5
        w_inv = np.repeat(1.0 / np.maximum(k * k, 1e-300), 2)
        self._free_split = (w_inv[:, None] * bal.T) @ np.linalg.pinv((bal * w_inv) @ bal.T)
        self._start_k = 1.5 * k
        self._fit_lambda = np.linalg.pinv(bal.T)

    @classmethod
    def _zone_row(cls, r: ThrustRegion, i: int, z: Zone, capacity_at: Callable[[Array, int], Array],
                  grid_step_rad: float) -> tuple[float, ...]:
        """(shape, first edge x, y, second edge x, y, c_max ahead, radius ahead, c_max astern,
        radius astern, modelled) of one zone."""
        radius = float(np.max(np.hypot(z.vertices[:, 0], z.vertices[:, 1]))) if len(z.vertices) else 0.0
        if r.dead or z.kind == "zero" or radius == 0.0:
            return (cls.NONE, 1.0, 0.0, 1.0, 0.0, 1.0, 0.0, 1.0, 0.0, 1.0)
        if z.kind in ("polygon", "closed"):
            lo, hi = (0.0, 2.0 * math.pi) if z.kind == "closed" else z.theta_range
            nodes = np.arange(math.ceil(lo / grid_step_rad), math.floor(hi / grid_step_rad) + 1)
            angles = np.concatenate([nodes * grid_step_rad, [lo, hi]])
            cmax = float(np.max(capacity_at(angles, i))) * (1.0 + CAPACITY_MARGIN)
            if z.kind == "polygon" and hi - lo > math.pi:
                return (cls.NONE, 1.0, 0.0, 1.0, 0.0, 1.0, 0.0, 1.0, 0.0, 0.0)  # not convex as a cone
            shape = cls.FULL if z.kind == "closed" else cls.SECTOR
            return (shape, math.cos(lo), math.sin(lo), math.cos(hi), math.sin(hi), cmax, radius, cmax, radius, 1.0)
        if z.kind == "segment":
            ax, ay = (float(c) for c in r.segment_axis)
            ang = math.atan2(ay, ax)
            ahead = float(capacity_at(np.array([ang]), i)[0])
            astern = float(capacity_at(np.array([ang + math.pi]), i)[0])
            # its G rows are +axis ≤ ahead limit, −axis ≤ astern limit
            return (cls.SEGMENT, ax, ay, -ax, -ay, max(ahead, 1e-300), float(z.h_unit[-2]), max(astern, 1e-300),
                    float(z.h_unit[-1]), 1.0)
        return (cls.NONE, 1.0, 0.0, 1.0, 0.0, 1.0, 0.0, 1.0, 0.0, 0.0)  # a rudder fan: never pruned

    def coefficients(self, ventilation: Array, rows: NDArray[np.intp] | slice = slice(None)) -> dict[str, NDArray[Any]]:
        """Per-allocation tables of the combinations ``rows`` at ``ventilation`` (N, 2): β_vent
        ahead (every rotating unit's, and a segment's along +axis) and astern (along −axis);
        (N,): the same both ways."""
        v = np.maximum(ventilation, 0.0)
        v = v if v.ndim == 2 else np.stack([v, v], axis=1)
        v_f, v_r = v[:, 0], v[:, 1]
        return dict(lo_x=self.lo_x[rows], lo_y=self.lo_y[rows], hi_x=self.hi_x[rows], hi_y=self.hi_y[rows],
                    full=self.full[rows], seg=self.segment[rows], k_f=self._k_f[rows] * _k_scale(v_f),
                    k_r=self._k_r[rows] * _k_scale(v_r), r_f=v_f * self.rad_f[rows], r_r=v_r * self.rad_r[rows],
                    exact=self.exact[rows])

    def evaluate(self, lam: Array, tau: Array, c: dict[str, NDArray[Any]],
                 curvature: bool = True) -> tuple[Array, Array, Array | None]:
        """(LB (L,), its gradient (L, 3), curvature (L, 3, 3) ≥ 0 of −LB or None) at ``lam`` (L, 3)."""
        a = lam @ self.bal
        ax, ay = a[:, 0::2], a[:, 1::2]  # B_iᵀλ
        na = np.hypot(ax, ay)
        lo_x, lo_y, hi_x, hi_y, seg = c["lo_x"], c["lo_y"], c["hi_x"], c["hi_y"], c["seg"]
        d_lo = ax * lo_x + ay * lo_y
        d_hi = ax * hi_x + ay * hi_y
        inside = ((lo_x * ay - lo_y * ax >= 0.0) & (ax * hi_y - ay * hi_x >= 0.0) | c["full"]) & ~seg
        lo_best = d_lo >= d_hi  # nearest edge of the sector (a segment's edges are ±axis)
        s = np.where(inside, na, np.maximum(np.maximum(d_lo, d_hi), 0.0))
        safe = np.where(na > 0.0, na, 1.0)
        e_x = np.where(inside, ax / safe, np.where(lo_best, lo_x, hi_x))
        e_y = np.where(inside, ay / safe, np.where(lo_best, lo_y, hi_y))
        astern = seg & ~lo_best
        k = np.where(astern, c["k_r"], c["k_f"])
        radius = np.where(astern, c["r_r"], c["r_f"])
        free = (2.0 * s / (3.0 * k)) ** 2
        r = np.minimum(free, radius)
        lb = lam @ tau + np.sum(k * r * np.sqrt(r) - s * r, axis=1)
        t_x, t_y = r * e_x, r * e_y
        grad = tau[None, :] - t_x @ self.bx - t_y @ self.by
        if not curvature:
            return lb, grad, None
        # dt/da = r' e eᵀ + (r/|a|)(I − e eᵀ) inside the sector, r' e eᵀ on its edge
        r_prime = np.where((free < radius) & (s > 0.0), 8.0 * s / (9.0 * k * k), 0.0)
        c_perp = np.where(inside & (na > 0.0), r / safe, 0.0)
        be = e_x[..., None] * self.bx[None] + e_y[..., None] * self.by[None]  # (L, N, 3)
        curv = np.swapaxes(be * (r_prime - c_perp)[..., None], 1, 2) @ be
        curv += (c_perp @ self.bbt).reshape(-1, 3, 3)
        return lb, grad, curv

    def raise_bounds(self, lam: Array, tau: Array, c: dict[str, NDArray[Any]], steps: int) -> tuple[Array, Array]:
        """``steps`` damped Newton steps of every combination's dual from ``lam`` (L, 3).

        Returns (LB (L,), λ (L, 3)); LB never falls below the starting point's value.
        """
        lam = np.array(lam, dtype=float)
        lb, grad, curv = self.evaluate(lam, tau, c, curvature=steps > 0)
        damp = np.ones(len(lam))
        for step_no in range(steps):
            assert curv is not None
            scale = np.trace(curv, axis1=1, axis2=2) / 3.0
            reg = curv + (1e-6 * scale + 1e-30)[:, None, None] * np.eye(3)[None, :, :]
            step = np.linalg.solve(reg, grad[..., None])[..., 0]
            # an unbounded dual (an infeasible combination) has no curvature along the
            # gradient: go along it by the size of λ instead
            flat = ~np.all(np.isfinite(step), axis=1) | (scale <= 0.0)
            if np.any(flat):
                size = np.maximum(np.linalg.norm(lam, axis=1), 1e-12) / np.maximum(np.linalg.norm(grad, axis=1), 1e-300)
                step = np.where(flat[:, None], grad * size[:, None], step)
            trial = lam + step * damp[:, None]
            lb_t, grad_t, curv_t = self.evaluate(trial, tau, c, curvature=step_no + 1 < steps)
            better = lb_t > lb
            lam = np.where(better[:, None], trial, lam)
            lb = np.where(better, lb_t, lb)
            grad = np.where(better[:, None], grad_t, grad)
            if curv_t is not None:
                curv = np.where(better[:, None, None], curv_t, curv)
            damp = np.where(better, np.minimum(1.0, 2.0 * damp), 0.25 * damp)
        return np.where(c["exact"], lb, -np.inf), lam

    def start(self, tau: Array) -> Array:
        """A first λ (3,) for ``tau``: the dual of its zone-free split with power weights k_i²,
        matched to the 1.5-power law per actuator."""
        t = (self._free_split @ tau).reshape(self.n, 2)
        mag = np.hypot(t[:, 0], t[:, 1])
        # the free inner minimiser of k|t|^1.5 − a·t is t = (4/9k²)|a| a: invert it
        a = (self._start_k * np.sqrt(mag) / np.maximum(mag, 1e-300))[:, None] * t
        return self._fit_lambda @ a.ravel()


def _k_scale(v: Array) -> Array:
    """k = P_B / (β c_max)^1.5 relative to β = 1; a switched-off actuator has radius 0, and k = 1
    keeps it finite."""
    on = v > 0.0
    return np.asarray(np.where(on, 1.0 / np.where(on, v, 1.0) ** 1.5, 1.0), dtype=float)

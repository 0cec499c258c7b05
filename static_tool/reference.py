"""Exact nonlinear reference allocation, to measure what the QP's simplifications cost.

Same allocation problem as :mod:`static_tool.allocation` without its approximations: regions
are the *true* ones (circular arcs and the exact DNV loss curves, the rudder's parabola) and
power is the DNV law P_i = P_B,i·ρ_i^1.5 with ρ_i the thrust utilisation. It is written in the
actuators' own coordinates, as dissertation §4.3.1 does for its NSGA-II reference:

* rotating unit: utilisation ρ ∈ [0, 1] and thrust angle θ within one allowed arc (arcs are
  what remains of the circle after the forbidden sectors; no convex split is needed),
  t = ρ·T_avail(θ)·(cos θ, sin θ);
* tunnel / shaft line: signed utilisation ρ ∈ [−1, 1] along its axis;
* shaft line with rudder: ρ ∈ [0, 1] and rudder angle α ahead, or ρ ∈ [−1, 0] astern.

The objective Σ P_B,i ρ_i^1.5 and the box bounds are exact; only the balance (3 equations) is
nonlinear. Every arc/mode combination is solved by SLSQP with analytic gradients from the QP's
solution and from seeded random starts; the least power found wins. About 0.2 s per demand
(rescue vessel, MSV: one combination, four starts; measured on 2 shared cores), more than half
of it in scipy's SLSQP driver: for tests and benchmarks, not for sweeps.
"""

from __future__ import annotations

import itertools
import math
import time
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.optimize import minimize

from .allocation import AllocationResult, balance_matrix
from .interactions import TWO_PI
from .regions import ThrustRegion, allowed_arcs, fan_allowed_pieces
from .thrust import RUDDER_FORMULA_MAX_DEG, rudder_fan

Array = NDArray[np.float64]
_EDGE = 1e-9  # keep θ off the forbidden-sector edges, where the exact capacity drops to zero


@dataclass(frozen=True)
class ReferenceResult:
    """Best allocation found: forces ``u`` [N], DNV power [kW], and whether one was found."""

    feasible: bool
    u: Array
    total_power_kw: float
    solve_time_s: float
    starts: int


@dataclass(frozen=True)
class _Mode:
    """One actuator in one arc or mode: how (ρ, angle) map to force, and their bounds."""

    kind: str  # "rotating", "axis", "rudder", "zero"
    bounds: tuple[tuple[float, float], ...]


@dataclass(frozen=True)
class _Layout:
    """Where each actuator's parameters sit in the solver's vector z, for one mode combination:
    ``slots`` (actuator, mode, first index, count) and ``rho`` (actuator, index of its ρ)."""

    slots: tuple[tuple[int, _Mode, int, int], ...]
    rho: tuple[tuple[int, int], ...]

    @classmethod
    def of(cls, combo: Sequence[_Mode]) -> _Layout:
        starts = list(itertools.accumulate((len(m.bounds) for m in combo), initial=0))
        slots = tuple((i, m, starts[i], len(m.bounds)) for i, m in enumerate(combo))
        return cls(slots, tuple((i, k) for i, _, k, n_p in slots if n_p))


def _modes(region: ThrustRegion) -> list[_Mode]:
    t = region.thruster
    if region.dead:
        return [_Mode("zero", ())]
    if t.rotates:
        arcs = allowed_arcs(region.sectors)
        if arcs is None:
            return [_Mode("rotating", ((0.0, 1.0), (0.0, TWO_PI)))]
        return [_Mode("rotating", ((0.0, 1.0), (s + _EDGE, s + ln - _EDGE))) for s, ln in arcs]
    if t.type == "shaft" and t.rudder != "none":
        a = math.radians(min(t.rudder_max_deg, RUDDER_FORMULA_MAX_DEG))
        _, ends = rudder_fan(t, 2)  # the fan's force at −α_max and +α_max
        first, last = (math.atan2(float(y), float(x)) for x, y in ends)
        # one mode per part of the fan outside the forbidden sectors, in rudder angle
        modes = [_Mode("rudder", ((0.0, 1.0), (-a if lo == first else math.radians(region.rudder_angle_at(lo)) + _EDGE,
                                                a if hi == last else math.radians(region.rudder_angle_at(hi)) - _EDGE)))
                 for lo, hi in fan_allowed_pieces(first, last, region.sectors)]
        if region.reverse_n > 0:
            modes.append(_Mode("axis", ((-1.0, 0.0),)))
        return modes or [_Mode("zero", ())]
    return [_Mode("axis", ((-1.0, 1.0),))]


class ExactAllocator:
    """Exact-region, exact-power allocation by multi-start SLSQP."""

    def __init__(self, regions: Sequence[ThrustRegion], *, starts: int = 4, seed: int = 0) -> None:
        self.regions = tuple(regions)
        self.n = len(regions)
        self.bal = balance_matrix(self.regions)
        cap = np.array([max(r.forward_n, r.reverse_n, 1.0) for r in self.regions])
        lever = max(1.0, max(math.hypot(r.thruster.x_m, r.thruster.y_m) for r in self.regions))
        self.row_scale = np.array([cap.sum(), cap.sum(), cap.sum() * lever])
        self.brake = np.array([r.thruster.brake_power_kw for r in self.regions])
        self.starts = starts
        self.seed = seed
        self.mode_sets = [_modes(r) for r in self.regions]
        self._brake = self.brake.tolist()
        # a tunnel's or shaft line's axis and its capacity ahead and astern along it [N]
        self._axis = [(float(r.segment_axis[0]), float(r.segment_axis[1])) for r in self.regions]
        self._axis_cap = [(float(r.capacity_n(math.atan2(ay, ax))), float(r.capacity_n(math.atan2(ay, ax) + math.pi)))
                          for r, (ax, ay) in zip(self.regions, self._axis)]

    # ---- mapping (ρ, angle) → force, with derivatives -----------------------------------

    def _force(self, i: int, mode: _Mode, p: Sequence[float], vent: float, jacobian: bool
               ) -> tuple[tuple[float, float], tuple[tuple[float, float], ...]]:
        """Force (fx, fy) of actuator ``i`` and, if ``jacobian``, its Jacobian's columns, one per
        parameter (else none).

        Python floats throughout: the solver calls this thousands of times per demand with one
        angle per actuator, where numpy's per-call cost would be most of the time.
        """
        r = self.regions[i]
        if mode.kind == "zero":
            return (0.0, 0.0), ()
        if mode.kind == "axis":
            ax, ay = self._axis[i]
            cap = self._axis_cap[i][0 if p[0] >= 0 else 1] * vent
            return (p[0] * cap * ax, p[0] * cap * ay), ((cap * ax, cap * ay),) if jacobian else ()
        rho, ang = p[0], p[1]
        if mode.kind == "rotating":
            c = r.capacity_at(ang) * vent
            cos, sin = math.cos(ang), math.sin(ang)
            f = (rho * c * cos, rho * c * sin)
            if not jacobian:
                return f, ()
            h = 1e-7
            dc = (r.capacity_at(ang + h) - r.capacity_at(ang - h)) * vent / (2 * h)
            return f, ((c * cos, c * sin), (rho * (dc * cos + c * -sin), rho * (dc * sin + c * cos)))
        # rudder fan, §3.10: α in degrees inside the formula
        c_y, c_x = r.rudder
        a_deg = math.degrees(ang)
        dx, dy = 1.0 - c_x * a_deg**2, c_y * a_deg
        cap = r.forward_n * r.loss_factor_at(math.atan2(dy, dx)) * vent
        f = (rho * cap * dx, rho * cap * dy)
        if not jacobian:
            return f, ()
        ddx, ddy = -2.0 * c_x * a_deg * (180.0 / math.pi), c_y * (180.0 / math.pi)
        return f, ((cap * dx, cap * dy), (rho * cap * ddx, rho * cap * ddy))

    def _u(self, layout: _Layout, z: Array, vent: Sequence[float]) -> Array:
        """Forces u (2N,)."""
        zs = z.tolist()
        u: list[float] = []
        for i, m, k, n_p in layout.slots:
            u += self._force(i, m, zs[k: k + n_p], vent[i], False)[0]
        return np.array(u)

    def _du_dz(self, layout: _Layout, z: Array, vent: Sequence[float]) -> Array:
        """Jacobian du/dz (2N, len(z)) of :meth:`_u`."""
        jac = np.zeros((2 * self.n, len(z)))
        zs = z.tolist()
        for i, m, k, n_p in layout.slots:
            for c, (jx, jy) in enumerate(self._force(i, m, zs[k: k + n_p], vent[i], True)[1]):
                jac[2 * i, k + c], jac[2 * i + 1, k + c] = jx, jy
        return jac

    def _power(self, layout: _Layout, z: Array) -> float:
        """Σ P_B ρ^1.5 [kW]."""
        total = 0.0
        zs = z.tolist()
        for i, k in layout.rho:
            total += self._brake[i] * abs(zs[k])**1.5
        return total

    def _power_grad(self, layout: _Layout, z: Array) -> Array:
        """Gradient of :meth:`_power` [kW per unit of z]."""
        zs = z.tolist()
        grad = [0.0] * len(zs)
        for i, k in layout.rho:
            grad[k] = 1.5 * self._brake[i] * math.sqrt(abs(zs[k])) * math.copysign(1.0, zs[k])
        return np.array(grad)

    # ---- starts ----------------------------------------------------------------------------

    def _start_from(self, combo: Sequence[_Mode], u: Array, vent: Array) -> Array | None:
        """Parameters that reproduce force ``u``, or None if ``u`` lies outside this combination."""
        z = []
        for i, m in enumerate(combo):
            r = self.regions[i]
            t = u[2 * i: 2 * i + 2]
            mag = math.hypot(t[0], t[1])
            if m.kind == "zero":
                continue
            if m.kind == "axis":
                axis = r.segment_axis
                along = float(t @ axis)
                angle = math.atan2(axis[1], axis[0]) + (0.0 if along >= 0 else math.pi)
                cap = float(r.capacity_n(angle)) * vent[i]
                rho = along / cap if cap > 0 else 0.0
                lo, hi = m.bounds[0]
                if not lo - 1e-9 <= rho <= hi + 1e-9:
                    return None
                z.append(min(max(rho, lo), hi))
            elif m.kind == "rotating":
                lo, hi = m.bounds[1]
                ang = math.atan2(t[1], t[0]) if mag > 0 else 0.5 * (lo + hi)
                off = (ang - lo) % TWO_PI
                if off > hi - lo:  # outside the arc, or on an edge within round-off
                    if off - (hi - lo) < 1e-6:
                        off = hi - lo
                    elif TWO_PI - off < 1e-6:
                        off = 0.0
                    elif mag > 1e-9 * r.forward_n:
                        return None
                    else:
                        off = 0.5 * (hi - lo)
                ang = lo + off
                cap = float(r.capacity_n(ang)) * vent[i]
                z += [min(mag / cap, 1.0) if cap > 0 else 0.0, ang]
            else:
                lo, hi = m.bounds[1]
                if t[0] < 0:
                    return None
                c_y, c_x = r.rudder
                ratio = t[1] / t[0] if t[0] > 0 else 0.0
                a = 0.0 if abs(ratio) < 1e-15 else 2 * ratio / (c_y + math.sqrt(c_y**2 + 4 * c_x * ratio**2))
                a_rad = min(max(math.radians(a), lo), hi)
                cap = float(r.capacity_n(math.atan2(t[1], t[0]))) * vent[i]
                z += [min(mag / cap, 1.0) if cap > 0 else 0.0, a_rad]
        return np.array(z)

    def _random_start(self, combo: Sequence[_Mode], rng: np.random.Generator) -> Array:
        return np.array([rng.uniform(lo, hi) for m in combo for lo, hi in m.bounds])

    # ---- solve -----------------------------------------------------------------------------

    def allocate(self, demand: ArrayLike, ventilation: ArrayLike | None = None,
                 qp_result: AllocationResult | None = None) -> ReferenceResult:
        """Least-power exact allocation of ``demand`` (Fx [N], Fy [N], Mz [N·m]).

        ``qp_result`` (the QP's answer to the same demand) adds its solution as a start.
        """
        t0 = time.perf_counter()
        tau = np.asarray(demand, dtype=float).reshape(3)
        vent = np.ones(self.n) if ventilation is None else np.asarray(ventilation, dtype=float)
        rng = np.random.default_rng(self.seed)
        target = tau / self.row_scale
        bal = self.bal / self.row_scale[:, None]
        best: tuple[float, Array] | None = None
        brake_total = float(self.brake.sum())
        vents = vent.tolist()
        tried = 0
        for combo in itertools.product(*self.mode_sets):
            layout = _Layout.of(combo)
            bounds = [b for m in combo for b in m.bounds]
            starts = []
            if qp_result is not None and qp_result.feasible:
                z0 = self._start_from(combo, qp_result.u, vent)
                if z0 is not None:
                    starts.append(z0)
            starts += [self._random_start(combo, rng) for _ in range(self.starts)]

            # objective and gradient apart, not jac=True: scipy's memoising wrapper costs more
            # per call than the power itself
            def fun(z: Array, layout: _Layout = layout) -> float:
                return self._power(layout, z) / brake_total

            def grad(z: Array, layout: _Layout = layout) -> Array:
                return self._power_grad(layout, z) / brake_total

            # the line search asks for the balance about ten times as often as for its Jacobian
            def eq(z: Array, layout: _Layout = layout) -> Array:
                return bal @ self._u(layout, z, vents) - target

            def eq_jac(z: Array, layout: _Layout = layout) -> Array:
                return bal @ self._du_dz(layout, z, vents)

            for z0 in starts:
                tried += 1
                if np.max(np.abs(eq(z0))) <= 1e-9:  # a start may already be the best point
                    p0 = self._power(layout, z0)
                    if best is None or p0 < best[0]:
                        best = (p0, self._u(layout, z0, vents))
                res = minimize(fun, z0, jac=grad, method="SLSQP", bounds=bounds,
                               constraints=[{"type": "eq", "fun": eq, "jac": eq_jac}],
                               options={"maxiter": 200, "ftol": 1e-12})
                z = np.clip(res.x, [b[0] for b in bounds], [b[1] for b in bounds])
                if np.max(np.abs(eq(z))) > 1e-9:
                    continue
                p = self._power(layout, z)
                if best is None or p < best[0]:
                    best = (p, self._u(layout, z, vents))
        elapsed = time.perf_counter() - t0
        if best is None:
            return ReferenceResult(False, np.zeros(2 * self.n), math.nan, elapsed, tried)
        return ReferenceResult(True, best[1], best[0], elapsed, tried)


def sample_feasible_demands(regions: Sequence[ThrustRegion], n: int, seed: int) -> list[Array]:
    """``n`` force demands that are certainly feasible, for tests and benchmarks.

    Each is B·u with u_i a random point of a random zone polygon of each actuator (a Dirichlet
    mix of its vertices) shrunk by a factor in [0.2, 0.95]; polygons are inscribed in the true
    regions, so the demand is feasible for the QP and the exact reference alike.
    """
    rng = np.random.default_rng(seed)
    bal = balance_matrix(regions)
    out = []
    for _ in range(n):
        u = np.zeros(2 * len(regions))
        for i, r in enumerate(regions):
            z = r.zones[rng.integers(len(r.zones))]
            u[2 * i: 2 * i + 2] = rng.uniform(0.2, 0.95) * (rng.dirichlet(np.ones(len(z.vertices))) @ z.vertices)
        out.append(bal @ u)
    return out

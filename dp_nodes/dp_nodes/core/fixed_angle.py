"""The test stand's thrust allocation: fixed azimuth angles, lumped tunnels, pseudo-inverse (Eqs. 7.1–7.3).

Before each run the azimuths are set to fixed angles β (Table 7.2: 315°/252° or 40°/320°) and only
the thrust magnitudes are controlled. The tunnels are treated as one lumped actuator whose thrust
is split between them by weights. With one unknown per azimuth and one per lumped group the
balance τ = L(β) T (Eq. 7.1) has, for the MSV, three unknowns for three DOF, solved by
T = L⁺ τ with L⁺ = Lᵀ(L Lᵀ)⁻¹ (Eq. 7.3; for a square L it is L⁻¹)::

    L(β) column of an actuator at (x, y) thrusting along β:  [cos β, sin β, x sin β − y cos β]
    column of a lumped group with weights w_j:               Σ_j w_j [cos β_j, sin β_j, x_j sin β_j − y_j cos β_j]

Eq. (7.2) as printed has zeros for the tunnels in the Fy row; a tunnel thrusts along +y, so the
entry is sin 90° = 1 (a misprint: with zeros the tunnels would make a moment without a side force).

Signs: a tunnel's thrust is signed along +y (port), an azimuth's along its fixed angle β. The
square system gives signed thrusts; an azimuth whose drive runs astern (the stand's servo drives
do: ``astern_thrust_n``) takes a negative one with its propeller reversed, at the same angle (the
stand controlled revolutions only during a run). A unit that cannot run astern and is asked for
negative thrust, or any unit asked for more than its capacity: the dissertation does not say what
the stand's software did. Here the unknowns are bounded (−astern ≤ T ≤ ahead capacity) and, only
when the pseudo-inverse answer violates a bound, the bounded least-squares
problem min ‖L T − τ‖ is solved instead (:mod:`.box_lsq` for up to four unknowns, else scipy
``nnls``/``lsq_linear``); the result reports
``feasible = False`` and the residual. Failed thrusters are left out (a lumped group's weights are
renormalised over its working members).
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.optimize import lsq_linear, nnls

from static_tool.vessel import Vessel

from .arrays import frozen
from .box_lsq import MAX_UNKNOWNS, BoxLeastSquares

Array = NDArray[np.float64]

#: Table 7.2: fixed thrust angles of the port / starboard azimuth [deg] in tests 21–25 and 27–30.
STAND_ANGLES_DEG = {"tests_21_25": (315.0, 252.0), "tests_27_30": (40.0, 320.0)}


def _axis_angle(vessel: Vessel, i: int) -> float | None:
    """Fixed thrust direction of a non-rotating unit [rad]: tunnel +y, shaft line +x; None if it rotates."""
    t = vessel.thrusters[i]
    if t.rotates:
        return None
    return math.pi / 2 if t.type == "tunnel" else 0.0


@dataclass(frozen=True, eq=False)
class FixedAngleParams:
    """Per thruster (vessel order): thrust angle β [rad], lumped group index (−1 = own unknown),
    weight within its group, and the bounds of its signed thrust [N] (lower −inf/0, upper +inf)."""

    angles_rad: Array
    group: tuple[int, ...]
    weights: Array
    min_thrust_n: Array
    max_thrust_n: Array

    def __post_init__(self) -> None:
        for name in ("angles_rad", "weights", "min_thrust_n", "max_thrust_n"):
            object.__setattr__(self, name, frozen(getattr(self, name)))

    @classmethod
    def for_vessel(cls, vessel: Vessel, azimuth_angles_rad: Sequence[float] | dict[str, float], *,
                   lumped: Sequence[Sequence[str]] | None = None, weights: dict[str, float] | None = None,
                   max_thrust_n: dict[str, float] | None = None,
                   astern_thrust_n: dict[str, float] | None = None) -> FixedAngleParams:
        """Parameters for ``vessel``: angles of its rotating units (in vessel order or by name).

        ``lumped`` lists groups of thruster names solved as one unknown (default: all tunnels,
        the stand's choice); ``weights`` their split (default equal; normalised per group);
        ``max_thrust_n`` optional ahead capacities by name; ``astern_thrust_n`` astern capacities
        by name [N] (0: the unit does not run astern). A unit without an astern capacity reverses
        as the vessel file says (a steerable unit never: DNV's ``reverse`` is for fixed units),
        down to −its ahead capacity.
        """
        names = [t.name for t in vessel.thrusters]
        rot = [i for i, t in enumerate(vessel.thrusters) if t.rotates]
        if isinstance(azimuth_angles_rad, dict):
            angle_of = dict(azimuth_angles_rad)
        else:
            angle_of = {names[i]: float(a) for i, a in zip(rot, azimuth_angles_rad)}
        angles = np.zeros(len(names))
        for i, name in enumerate(names):
            fixed = _axis_angle(vessel, i)
            if fixed is None:
                if name not in angle_of:
                    raise ValueError(f"no fixed angle given for rotating thruster {name}")
                angles[i] = float(angle_of[name])
            else:
                angles[i] = fixed
        groups = [list(g) for g in lumped] if lumped is not None else \
            [[t.name for t in vessel.thrusters if t.type == "tunnel"]]
        group = [-1] * len(names)
        w = np.ones(len(names))
        for gi, members in enumerate(g for g in groups if g):
            for name in members:
                group[names.index(name)] = gi
            raw = np.array([(weights or {}).get(n, 1.0) for n in members], dtype=float)
            for n, v in zip(members, raw / raw.sum()):
                w[names.index(n)] = v
        lo = np.array([-math.inf if t.reverse and not t.rotates else 0.0 for t in vessel.thrusters])
        hi = np.array([(max_thrust_n or {}).get(n, math.inf) for n in names], dtype=float)
        lo = np.where(np.isfinite(hi) & (lo < 0), -hi, lo)
        for i, n in enumerate(names):
            if astern_thrust_n is not None and n in astern_thrust_n:
                lo[i] = -float(astern_thrust_n[n])
        return cls(angles, tuple(group), w, lo, hi)


@dataclass(frozen=True, eq=False)
class FixedAngleResult:
    """Per thruster (vessel order): signed thrust T along its fixed direction β [N] (negative only
    for reversible units), |T| [N], β [rad] (the azimuth's fixed setting; +y for a tunnel), and
    tx = T cos β, ty = T sin β [N] (body frame); ``tau_allocated`` = L T, ``residual`` = allocated − demand [N, N, N·m];
    ``bounded`` marks units held at a bound by the bounded least-squares fallback; ``feasible`` is True when the demand is met."""

    thrust_signed_n: Array
    thrust_n: Array
    beta_rad: Array
    tx_n: Array
    ty_n: Array
    tau_demand: Array
    tau_allocated: Array
    residual: Array
    feasible: bool
    bounded: tuple[bool, ...]
    solve_time_s: float
    method: str = "fixed-angle pseudo-inverse (Eqs. 7.1-7.3)"


@dataclass(frozen=True, eq=False)
class _Prepared:
    """What :meth:`FixedAngleAllocator.allocate` needs for one failure mask: L (3, m), member
    weights (n,), thrusters of each unknown, pinv(L), bounds of the unknowns, the k = S z map of
    the non-negative least-squares fallback (None when bounds need BVLS), the exact few-unknown
    solver, thrust per thruster = expand @ k; and, as floats for the per-call checks, the
    pseudo-inverse's bounds with their 1e-12 margin, each bound with its "at the bound"
    tolerance (NaN for an infinite bound, never at it) and each thruster's unknown (-1: none)."""

    L: Array
    w: Array
    unknowns: list[list[int]]
    pinv: Array
    lo: Array
    hi: Array
    split: Array | None
    box: BoxLeastSquares | None
    expand: Array
    lo_check: list[float]
    hi_check: list[float]
    at_lo: list[tuple[float, float]]
    at_hi: list[tuple[float, float]]
    unknown_of: list[int]


class FixedAngleAllocator:
    """Eqs. (7.1)–(7.3) for a vessel at its own scale (positions from the vessel file)."""

    def __init__(self, vessel: Vessel, params: FixedAngleParams) -> None:
        self.vessel = vessel
        self.params = params
        self.n = len(vessel.thrusters)
        self._x = np.array([t.x_m for t in vessel.thrusters])
        self._y = np.array([t.y_m for t in vessel.thrusters])
        self._cos, self._sin = np.cos(params.angles_rad), np.sin(params.angles_rad)
        self._cache: dict[tuple[bool, ...] | None, _Prepared] = {}

    def columns(self, failed: Sequence[bool] | None = None) -> tuple[Array, Array, list[list[int]]]:
        """(L (3, k), member weights (n,), thrusters of each unknown): Eq. (7.2) with the lumping."""
        p = self.params
        dead = np.zeros(self.n, dtype=bool) if failed is None else np.asarray(failed, dtype=bool).reshape(self.n)
        b = p.angles_rad
        per = np.stack([np.cos(b), np.sin(b), self._x * np.sin(b) - self._y * np.cos(b)])
        unknowns: list[list[int]] = []
        seen: dict[int, int] = {}
        for i in range(self.n):
            if dead[i]:
                continue
            g = p.group[i]
            if g < 0:
                unknowns.append([i])
            elif g in seen:
                unknowns[seen[g]].append(i)
            else:
                seen[g] = len(unknowns)
                unknowns.append([i])
        w = np.where(dead, 0.0, p.weights)
        for members in unknowns:
            w[members] = w[members] / w[members].sum()
        L = np.stack([per[:, m] @ w[m] for m in unknowns], axis=1) if unknowns else np.zeros((3, 0))
        return L, w, unknowns

    def _prepared(self, failed: Sequence[bool] | None) -> _Prepared:
        """Per failure mask (cached): the matrices and bounds of :meth:`allocate`."""
        key = None if failed is None else tuple(map(bool, failed))
        if key not in self._cache:
            L, w, unknowns = self.columns(failed)
            p = self.params
            # a lumped unknown's bounds are the tightest of its members' bounds divided by their weights
            lo = np.array([max(p.min_thrust_n[i] / w[i] for i in m) for m in unknowns])
            hi = np.array([min(p.max_thrust_n[i] / w[i] for i in m) for m in unknowns])
            split = None
            if np.all(np.isinf(hi) & (hi > 0)) and np.all((lo == 0.0) | np.isneginf(lo)):
                cols = []
                for j in range(len(unknowns)):
                    e = np.zeros(len(unknowns))
                    e[j] = 1.0
                    cols.append(e)
                    if np.isneginf(lo[j]):
                        cols.append(-e)
                split = np.stack(cols, axis=1) if cols else np.zeros((0, 0))
            expand = np.zeros((self.n, len(unknowns)))  # signed thrust per thruster = expand @ k
            unknown_of = [-1] * self.n
            for j, members in enumerate(unknowns):
                expand[members, j] = w[members]
                for i in members:
                    unknown_of[i] = j
            lo_f, hi_f = np.where(np.isfinite(lo), lo, np.nan), np.where(np.isfinite(hi), hi, np.nan)
            self._cache[key] = _Prepared(
                L, w, unknowns, np.asarray(np.linalg.pinv(L), dtype=float) if len(unknowns) else np.zeros((0, 3)), lo, hi, split,
                BoxLeastSquares(L, lo, hi) if 0 < len(unknowns) <= MAX_UNKNOWNS else None, expand,
                (lo - 1e-12).tolist(), (hi + 1e-12).tolist(),
                list(zip(lo_f.tolist(), (1e-12 + 1e-9 * np.abs(lo_f)).tolist())),
                list(zip(hi_f.tolist(), (1e-12 + 1e-9 * np.abs(hi_f)).tolist())), unknown_of)
        return self._cache[key]

    def allocate(self, demand: ArrayLike, failed: Sequence[bool] | None = None) -> FixedAngleResult:
        """Thrust per thruster for the body-frame ``demand`` (Fx [N], Fy [N], Mz [N·m]); never raises
        on an unreachable demand (bounded least squares, ``feasible = False``)."""
        t0 = time.perf_counter()
        tau = np.asarray(demand, dtype=float).reshape(3)
        t_x, t_y, t_n = tau.tolist()
        pr = self._prepared(failed)
        lo, hi = pr.lo, pr.hi
        finite = math.isfinite(t_x) and math.isfinite(t_y) and math.isfinite(t_n)
        k = np.zeros(len(pr.unknowns))
        bounded_solve = False
        if finite and len(pr.unknowns):
            k = pr.pinv @ tau
            if any(v < below or v > above for v, below, above in zip(k.tolist(), pr.lo_check, pr.hi_check)):
                exact = pr.box.solve(tau) if pr.box is not None else None
                if exact is not None:
                    k = exact  # every active set of the few unknowns tried at once (box_lsq)
                elif pr.split is not None:
                    # bounds only 0 or -inf below and none above (the usual case): non-negative
                    # least squares on k = k+ - k- for the free unknowns, much cheaper than BVLS
                    z, _ = nnls(pr.L @ pr.split, tau)
                    k = pr.split @ z
                else:
                    k = lsq_linear(pr.L, tau, bounds=(lo, hi), method="bvls").x
                bounded_solve = True
        signed = pr.expand @ k
        tx, ty = signed * self._cos, signed * self._sin
        allocated = pr.L @ k if len(pr.unknowns) else np.zeros(3)
        residual = allocated - tau if finite else np.full(3, math.nan)
        per_thr: tuple[bool, ...] = (False,) * self.n
        if bounded_solve:
            # NaN stands for an infinite bound, which is never "at the bound"
            at_bound = [abs(v - lower) <= lo_tol or abs(v - upper) <= hi_tol
                        for v, (lower, lo_tol), (upper, hi_tol) in zip(k.tolist(), pr.at_lo, pr.at_hi)]
            per_thr = tuple(j >= 0 and at_bound[j] for j in pr.unknown_of)
        feasible = finite and max(abs(v) for v in residual.tolist()) <= 1e-9 * max(1.0, abs(t_x), abs(t_y), abs(t_n))
        return FixedAngleResult(signed, np.abs(signed), self.params.angles_rad.copy(), tx, ty, tau, allocated, residual,
                                feasible, per_thr, time.perf_counter() - t0)

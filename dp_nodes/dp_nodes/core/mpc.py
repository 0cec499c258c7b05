"""Model predictive DP controller (dissertation §5.3.2, Eqs. 5.18–5.21), beside the PID.

Prediction model, Eq. (5.18) linearised: the state is x = [e, ν] with e the pose error in the body
frame at the start of the horizon (e = Rᵀ(ψ)(η − η_ref) in x, y; e_ψ = ψ − ψ_ref wrapped) and ν the
body velocity [m/s, m/s, rad/s]::

    ė = ν,    M ν̇ = −D_L ν + u + d

M = M_RB + M_A and D_L the linear damping of the vessel file (the observer's; the quadratic damping
of Eq. 5.18 is left out of the prediction so that the QP keeps one matrix: at DP speeds it is the
smaller term and the receding horizon corrects for it), u the body force [N, N, N·m], d a constant
disturbance over the horizon. The rotation of the body frame within the horizon is neglected (yaw
rates of a few deg/s over 10 s). Discretised exactly for a zero-order hold of ``step_s``
(matrix exponential), stacked over ``horizon`` steps (condensed: the QP's variables are the forces
U = [u_0 … u_{N−1}] and six slacks σ).

Cost, Eq. (5.19): Σ_j x_jᵀ Q x_j + Σ_j Δu_jᵀ R Δu_j over the horizon (x_ref = 0), Δu_0 = u_0 − u of the
last tick. As printed: Q = diag(``state_weight``), by default ones on the SI state (squares of
metres, radians and m/s unweighted), and R = diag(λ_MPC) [N⁻²] with λ_MPC the prototype's Δu penalty
(``delta_weight``). Bryson's rule (each term over its bound) was tried first and dropped: it made the
Δu penalty 10⁵ times weaker relative to the state (``docs/level3.md``, "Weights"). The bounds only
scale the QP's variables and rows (for ADMM's convergence), not the cost.

Constraints: Eq. (5.20) u_min ≤ u_j ≤ u_max, the prototype's bounds intersected with what the
allocation can give along each axis (:func:`force_box`: the fixed-angle allocation's directions, or
the QP's thrust regions, without the failed units); Eq. (5.21) |e_j|, |ν_j| ≤ x_max, **soft**: a slack
σ ≥ 0 per component, penalised linearly and quadratically. Hard state bounds make the QP infeasible
exactly when the load builds up faster than the thrusters can follow. That is how the prototype's MPC
diverged (§6.2). With the slack the problem always has a solution, and the forces stay in their box.

Disturbance d: estimated on the fly, so that a steady load (current, mean drift, the build-up)
leaves no offset. The force that explains the last tick's change of ν̂ beyond the model,
M(ν̂_k − ν̂_{k−1})/dt + D_L ν̂_{k−1} − u_{k−1}, is low-pass filtered with ``disturbance_time_s``. It is
clipped to the force box (more than the thrusters give cannot be compensated). The QP is built once
(:mod:`static_tool.qp`, the allocators' builder and OSQP adapter); each tick changes only q and the
bounds and warm-starts from the last solution.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.linalg import expm

from static_tool.kinematics import wrap_pi_scalar
from static_tool.qp import Osqp, QpBuilder
from static_tool.regions import build_regions
from static_tool.vessel import Vessel

from .arrays import frozen

Array = NDArray[np.float64]

#: The prototype's MPC (msv_1to36.md): horizon 20, step 0.5 s, force bounds 40/70/70, position
#: 0.2/0.2/3, speed 0.3/0.3/2, Δu penalty 0.1/0.5/0.1. ASSUMPTION (units not printed): N, N, N·m;
#: m, m, deg; m/s, m/s, deg/s.
PROTOTYPE_HORIZON = 20
PROTOTYPE_STEP_S = 0.5
PROTOTYPE_FORCE_MAX = (40.0, 70.0, 70.0)
PROTOTYPE_POSITION_MAX = (0.2, 0.2, math.radians(3.0))
PROTOTYPE_SPEED_MAX = (0.3, 0.3, math.radians(2.0))
PROTOTYPE_DELTA_WEIGHT = (0.1, 0.5, 0.1)
DEFAULT_DISTURBANCE_TIME_S = 20.0
DEFAULT_SLACK_WEIGHT = 1e3


@dataclass(frozen=True, eq=False)
class MpcParams:
    """The MPC's model and tuning. ``mass`` M and ``damping`` D_L (3×3, body, the vessel file's,
    D positive), ``horizon`` N steps of ``step_s`` [s], bounds ``force_max`` [N, N, N·m],
    ``position_max`` [m, m, rad], ``speed_max`` [m/s, m/s, rad/s], ``delta_weight`` λ_MPC per axis,
    ``slack_weight`` (state-bound violation, per unit of normalised state), ``disturbance_time_s`` [s]
    (the disturbance estimate's time constant; inf: no estimate)."""

    mass: Array
    damping: Array
    horizon: int = PROTOTYPE_HORIZON
    step_s: float = PROTOTYPE_STEP_S
    force_max: Array = field(default_factory=lambda: np.array(PROTOTYPE_FORCE_MAX))
    position_max: Array = field(default_factory=lambda: np.array(PROTOTYPE_POSITION_MAX))
    speed_max: Array = field(default_factory=lambda: np.array(PROTOTYPE_SPEED_MAX))
    delta_weight: Array = field(default_factory=lambda: np.array(PROTOTYPE_DELTA_WEIGHT))
    state_weight: Array = field(default_factory=lambda: np.ones(6))
    slack_weight: float = DEFAULT_SLACK_WEIGHT
    disturbance_time_s: float = DEFAULT_DISTURBANCE_TIME_S
    #: OSQP tolerance on the normalised problem (a force to 0.1 % of its bound is more than enough)
    eps: float = 1e-3
    max_iter: int = 4000

    def __post_init__(self) -> None:
        for name in ("mass", "damping"):
            object.__setattr__(self, name, frozen(np.asarray(getattr(self, name), dtype=float).reshape(3, 3)))
        for name, size in (("force_max", 3), ("position_max", 3), ("speed_max", 3), ("delta_weight", 3),
                           ("state_weight", 6)):
            v = np.asarray(getattr(self, name), dtype=float).reshape(size)
            if not np.all(v > 0.0):
                raise ValueError(f"{name} = {v.tolist()} must be {size} numbers > 0")
            object.__setattr__(self, name, frozen(v))
        if self.horizon < 1 or not self.step_s > 0.0:
            raise ValueError(f"horizon {self.horizon} and step_s {self.step_s} must be >= 1 and > 0")


def discrete_model(params: MpcParams) -> tuple[Array, Array]:
    """(A_d 6×6, B_d 6×3) of x_{k+1} = A_d x_k + B_d (u_k + d) for a zero-order hold of ``step_s``:
    the exponential of [[A_c, B_c], [0, 0]]·h with A_c = [[0, I], [0, −M⁻¹D]], B_c = [[0], [M⁻¹]]."""
    minv = np.linalg.inv(params.mass)
    ac = np.zeros((6, 6))
    ac[:3, 3:] = np.eye(3)
    ac[3:, 3:] = -minv @ params.damping
    bc = np.zeros((6, 3))
    bc[3:, :] = minv
    big = np.zeros((9, 9))
    big[:6, :6], big[:6, 6:] = ac, bc
    e = expm(big * params.step_s)
    return e[:6, :6], e[:6, 6:]


def prediction_matrices(params: MpcParams) -> tuple[Array, Array]:
    """(S_x 6N×6, S_u 6N×3N) with X = [x_1 … x_N] = S_x x_0 + S_u (U + 1⊗d)."""
    ad, bd = discrete_model(params)
    n = params.horizon
    sx = np.zeros((6 * n, 6))
    su = np.zeros((6 * n, 3 * n))
    power = np.eye(6)
    for j in range(n):
        power = ad @ power if j else ad.copy()
        sx[6 * j: 6 * j + 6] = power
    for j in range(n):
        block = bd.copy()
        for i in range(j, -1, -1):  # x_{j+1} depends on u_i through A^{j−i} B
            su[6 * j: 6 * j + 6, 3 * i: 3 * i + 3] = block
            block = ad @ block
    return sx, su


def force_box(vessel: Vessel, *, capacity_n: ArrayLike, failed: Sequence[bool] = (),
              fixed_angles_rad: ArrayLike | None = None, min_thrust_n: ArrayLike | None = None,
              max_thrust_n: ArrayLike | None = None) -> tuple[Array, Array]:
    """(lower, upper) body force [N, N, N·m] the allocation can give along each axis alone, without
    the ``failed`` units: its support function in ±x, ±y, ±N.

    With ``fixed_angles_rad`` (the stand's fixed-angle allocation) unit i pushes along its fixed
    direction β_i with signed thrust in [min_thrust_n_i, max_thrust_n_i] (infinite ends replaced by
    ±capacity). Without it (the QP), over static_tool's thrust regions of the vessel (its zones'
    vertices, losses and forbidden sectors included) at the vessel's scale.
    """
    n = len(vessel.thrusters)
    dead = np.zeros(n, dtype=bool) if not len(failed) else np.asarray(failed, dtype=bool)
    cap = np.asarray(capacity_n, dtype=float)
    lo, hi = np.zeros(3), np.zeros(3)
    x = np.array([t.x_m for t in vessel.thrusters])
    y = np.array([t.y_m for t in vessel.thrusters])
    if fixed_angles_rad is not None:
        b = np.asarray(fixed_angles_rad, dtype=float)
        tmin = np.maximum(np.asarray(min_thrust_n, dtype=float), -cap)
        tmax = np.minimum(np.asarray(max_thrust_n, dtype=float), cap)
        cols = np.stack([np.cos(b), np.sin(b), x * np.sin(b) - y * np.cos(b)])  # (3, n) force per unit thrust
        for i in range(n):
            if dead[i]:
                continue
            ends = np.outer(cols[:, i], [tmin[i], tmax[i]])
            lo += ends.min(axis=1)
            hi += ends.max(axis=1)
        return lo, hi
    full = vessel.full_scale()
    regions = build_regions(full, frozenset(np.flatnonzero(dead).tolist()), level=2)
    scale = np.array(vessel.load_scale)
    for i, r in enumerate(regions):
        if dead[i] or not r.zones:
            continue
        v = np.vstack([z.vertices for z in r.zones])  # (k, 2) full-scale thrust vectors
        t = full.thrusters[i]
        f = np.stack([v[:, 0], v[:, 1], t.x_m * v[:, 1] - t.y_m * v[:, 0]]) / scale[:, None]
        lo += f.min(axis=1)
        hi += f.max(axis=1)
    return lo, hi


@dataclass
class MpcState:
    """What the controller carries from tick to tick: last force [N, N, N·m], last ν̂, the
    disturbance estimate d̂ [N, N, N·m, body] and counters of QP solves and fallbacks."""

    u_prev: Array = field(default_factory=lambda: np.zeros(3))
    nu_prev: Array | None = None
    disturbance: Array = field(default_factory=lambda: np.zeros(3))
    solves: int = 0
    fallbacks: int = 0


class MpcController:
    """One QP per control tick (see the module doc); :meth:`step` gives the body force."""

    def __init__(self, params: MpcParams, dt_s: float, force_lower: ArrayLike, force_upper: ArrayLike) -> None:
        self.params = params
        self.dt = dt_s
        n = params.horizon
        self.sx, self.su = prediction_matrices(params)
        self.sd = self.su @ np.tile(np.eye(3), (n, 1))  # a constant d over the horizon: S_u (1⊗I), 6N×3
        xmax = np.concatenate([params.position_max, params.speed_max])
        self.xmax = np.tile(xmax, n)
        qbar = np.tile(params.state_weight, n)
        r = params.delta_weight
        rbar = np.tile(r, n)
        diff = np.eye(3 * n) - np.eye(3 * n, k=-3)  # Δu_j = u_j − u_{j−1}
        self.r0 = r
        # the QP in normalised variables (it converges in far fewer ADMM iterations): v = u / u_max,
        # the state rows divided by their bounds, so that the slacks are in units of the bounds
        self.fscale = np.tile(params.force_max, n)
        su_v = self.su * self.fscale[None, :] / self.xmax[:, None]
        self.h_state = 2.0 * self.fscale[:, None] * self.su.T * qbar  # F S_uᵀ Q̄ (×2)
        p = 2.0 * (self.su.T @ (qbar[:, None] * self.su) + diff.T @ (rbar[:, None] * diff))
        qp = QpBuilder()
        qp.variables("u", 3 * n)
        qp.variables("slack", 6)
        qp.quadratic_cost("u", "u", self.fscale[:, None] * p * self.fscale[None, :])
        qp.diagonal_cost("slack", np.full(6, 2.0 * params.slack_weight))
        qp.linear_cost("slack", np.full(6, params.slack_weight))
        qp.rows("force", {"u": np.eye(3 * n)}, np.zeros(3 * n), np.zeros(3 * n))
        pick = np.tile(np.eye(6), (n, 1))  # each state row's own slack
        qp.rows("state upper", {"u": su_v, "slack": -pick}, np.full(6 * n, -np.inf), np.zeros(6 * n))
        qp.rows("state lower", {"u": su_v, "slack": pick}, np.zeros(6 * n), np.full(6 * n, np.inf))
        qp.rows("slack", {"slack": np.eye(6)}, np.zeros(6), np.full(6, np.inf))
        self.data = qp.build()
        self.solver = Osqp(self.data, verbose=False, eps_abs=params.eps, eps_rel=params.eps, max_iter=params.max_iter,
                           polishing=False, warm_starting=True, adaptive_rho=True, alpha=1.8)
        self.set_force_box(force_lower, force_upper)
        self.state = MpcState()

    def set_force_box(self, lower: ArrayLike, upper: ArrayLike) -> None:
        """Eq. (5.20)'s bounds: the prototype's ±force_max within the allocation's box [N, N, N·m]."""
        fm = self.params.force_max
        self.u_lo = np.maximum(np.asarray(lower, dtype=float), -fm)
        self.u_hi = np.minimum(np.asarray(upper, dtype=float), fm)
        self.u_lo = np.minimum(self.u_lo, self.u_hi)

    def reset(self) -> None:
        """Not in DP: forget the last force, velocity and disturbance (DP starts again without a kick)."""
        self.state = MpcState(solves=self.state.solves, fallbacks=self.state.fallbacks)

    def error_state(self, eta_tank: ArrayLike, nu_body: ArrayLike, reference: ArrayLike) -> Array:
        """x_0 = [Rᵀ(ψ)(η − η_ref) in x, y; wrap(ψ − ψ_ref); ν] [m, m, rad, m/s, m/s, rad/s]."""
        eta, ref = np.asarray(eta_tank, dtype=float), np.asarray(reference, dtype=float)
        c, s = math.cos(eta[2]), math.sin(eta[2])
        dx, dy = eta[0] - ref[0], eta[1] - ref[1]
        return np.array([c * dx + s * dy, -s * dx + c * dy, wrap_pi_scalar(eta[2] - ref[2]), *np.asarray(nu_body)])

    def _update_disturbance(self, nu: Array) -> None:
        st, p = self.state, self.params
        if st.nu_prev is not None and math.isfinite(p.disturbance_time_s):
            explained = p.mass @ (nu - st.nu_prev) / self.dt + p.damping @ st.nu_prev - st.u_prev
            a = min(1.0, self.dt / p.disturbance_time_s)
            st.disturbance = np.clip(st.disturbance + a * (explained - st.disturbance), -p.force_max, p.force_max)
        st.nu_prev = nu.copy()

    def step(self, eta_tank: ArrayLike, nu_body: ArrayLike, reference: ArrayLike) -> Array:
        """The body force [N, N, N·m] of this tick: u_0 of the optimal plan."""
        n = self.params.horizon
        x0 = self.error_state(eta_tank, nu_body, reference)
        self._update_disturbance(x0[3:])
        st = self.state
        free = self.sx @ x0 + self.sd @ st.disturbance  # the states with U = 0
        q = np.zeros(self.data.n_variables)
        q[: 3 * n] = self.h_state @ free
        q[:3] -= 2.0 * self.r0 * st.u_prev * self.params.force_max
        q[3 * n:] = self.params.slack_weight
        lo, up = self.data.lower.copy(), self.data.upper.copy()
        rows = self.data.rows
        lo[rows["force"]] = np.tile(self.u_lo, n) / self.fscale
        up[rows["force"]] = np.tile(self.u_hi, n) / self.fscale
        up[rows["state upper"]] = 1.0 - free / self.xmax
        lo[rows["state lower"]] = -1.0 - free / self.xmax
        self.solver.update(q=q, lower=lo, upper=up)
        sol = self.solver.solve()
        st.solves += 1
        if sol.solved and np.all(np.isfinite(sol.x[:3])):
            u = np.clip(sol.x[:3] * self.params.force_max, self.u_lo, self.u_hi)
        else:  # keep the last force within the box; counted
            st.fallbacks += 1
            u = np.clip(st.u_prev, self.u_lo, self.u_hi)
        st.u_prev = u
        return u

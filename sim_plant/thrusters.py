"""Thrusters: thrust from rpm and back, rate-limited actuator dynamics, thrust vector and moment.

Dissertation §3.2.2: T = a_thr·n² (Eq. 3.9, n in rpm), written T = a·n|n| so that a reversing
unit pushes the other way; first-order lags on rpm and azimuth, Eqs. (3.10)–(3.11), here with
the rate limits of the stand's drives (rpm rate, azimuth slew). The thrust of unit i acts along
β_i (from body +x towards +y, port) at (x_i, y_i): τ_i = T_i·[cos β, sin β, x sin β − y cos β].

Optional DNV-ST-0111 interaction losses (static_tool.interactions: skeg, dead-thruster flushing,
or the thruster's Level 2 ``loss_table``) multiply the thrust as a function of β.

Public functions are vectorised over thrusters (arrays in the vessel file's order); the
simulator uses the scalar twins in :class:`ActuatorBank` for speed, cross-checked in the tests.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from static_tool.kinematics import TWO_PI, wrap_2pi, wrap_neg_pi, wrap_neg_pi_scalar

Array = NDArray[np.float64]
LOSS_GRID = 1440  # samples of a loss factor over 360° (0.25°); losses are piecewise linear in β


@dataclass(frozen=True)
class ThrusterParams:
    """Parameters of all thrusters, arrays in the vessel file's order.

    Attributes
    ----------
    thrust_coefficient_n_per_rpm2, reverse_thrust_coefficient_n_per_rpm2
        a of T = a·n|n| for n ≥ 0 and n < 0 [N/rpm²].
    rpm_min, rpm_max
        Drive limits [rpm] (rpm_min = 0 for units that do not reverse).
    rpm_rate_rpm_s, rpm_time_constant_s
        Largest |dn/dt| [rpm/s] and the time constant of Eq. (3.10) [s].
    azimuthing
        True where the thrust direction is steered; else it stays at ``fixed_azimuth_rad``.
    azimuth_rate_rad_s, azimuth_time_constant_s
        Slew-rate limit [rad/s] and time constant of Eq. (3.11) [s].
    loss_factor
        (n, LOSS_GRID) thrust-efficiency factor sampled uniformly over β ∈ [0, 2π) [-]; all ones
        without interaction losses.
    azimuth_offset_rad
        The thrust's true direction minus the reported one [rad] (a zero error of the angle
        sensor, the ``azimuth_offset`` effect); the loss factor is read at the true direction.
    ventilation_rpm, ventilation_loss
        Above |n| = ``ventilation_rpm`` [rpm] the thrust is (1 − ``ventilation_loss``) of itself
        (the ``ventilation`` effect, design note A8: air drawn to the propeller at high loading);
        None: no ventilation.
    interaction
        Thruster–thruster losses (the ``thruster_interaction`` effect, A5): (j, λ_j, width w_j [rad])
        per downstream unit j, see :func:`interaction_factor`; empty: none.
    """

    names: tuple[str, ...]
    x_m: Array
    y_m: Array
    thrust_coefficient_n_per_rpm2: Array
    reverse_thrust_coefficient_n_per_rpm2: Array
    rpm_min: Array
    rpm_max: Array
    rpm_rate_rpm_s: Array
    rpm_time_constant_s: Array
    azimuthing: NDArray[np.bool_]
    fixed_azimuth_rad: Array
    azimuth_rate_rad_s: Array
    azimuth_time_constant_s: Array
    loss_factor: Array
    azimuth_offset_rad: Array | None = None
    ventilation_rpm: Array | None = None
    ventilation_loss: Array | None = None
    interaction: tuple[tuple[int, float, float], ...] = ()

    @property
    def offset_rad(self) -> Array:
        """:attr:`azimuth_offset_rad`, zeros when not given."""
        return np.zeros(self.count) if self.azimuth_offset_rad is None else self.azimuth_offset_rad

    @property
    def count(self) -> int:
        return len(self.names)


def thrust_from_rpm(rpm: ArrayLike, params: ThrusterParams) -> Array:
    """Effective thrust T = a·n|n| [N] (Eq. 3.9) at propeller speeds ``rpm``, before losses."""
    n = np.asarray(rpm, dtype=float)
    a = np.where(n >= 0.0, params.thrust_coefficient_n_per_rpm2, params.reverse_thrust_coefficient_n_per_rpm2)
    return np.asarray(a * n * np.abs(n), dtype=float)


def rpm_for_thrust(thrust_n: ArrayLike, params: ThrusterParams, *, saturate: bool = False) -> Array:
    """Inverse of :func:`thrust_from_rpm`: n = sign(T)·√(|T|/a) [rpm].

    With ``saturate`` the result is clipped to each drive's [rpm_min, rpm_max] (a negative
    thrust demand on a unit that does not reverse then gives 0 rpm).
    """
    t = np.asarray(thrust_n, dtype=float)
    a = np.where(t >= 0.0, params.thrust_coefficient_n_per_rpm2, params.reverse_thrust_coefficient_n_per_rpm2)
    n = np.sign(t) * np.sqrt(np.abs(t) / a)
    if saturate:
        n = np.clip(n, params.rpm_min, params.rpm_max)
    return np.asarray(n, dtype=float)


def actuator_state_between(rpm0: ArrayLike, azimuth0_rad: ArrayLike, rpm1: ArrayLike, azimuth1_rad: ArrayLike,
                           fraction: float) -> tuple[Array, Array]:
    """Actual (rpm, azimuth [rad]) at ``fraction`` ∈ [0, 1] of the way between two samples of the
    actuators' feedback: linear in rpm, the short way round in azimuth (result on [−π, π)).

    Used to impose recorded 10 Hz feedback on the plant's finer steps (replay against the plant).
    """
    if not 0.0 <= fraction <= 1.0:
        raise ValueError(f"fraction {fraction} is not in [0, 1]")
    n0, n1 = np.asarray(rpm0, dtype=float), np.asarray(rpm1, dtype=float)
    b0 = np.asarray(azimuth0_rad, dtype=float)
    turn = wrap_neg_pi(np.asarray(azimuth1_rad, dtype=float) - b0)
    return n0 + fraction * (n1 - n0), wrap_neg_pi(b0 + fraction * turn)


def rate_limited_lag(value: ArrayLike, target: ArrayLike, dt_s: float, time_constant_s: ArrayLike,
                     rate_limit: ArrayLike) -> Array:
    """One step of ẋ = clip((x_set − x)/T, ±rate), Eqs. (3.10)–(3.11) with a rate limit.

    Exact in the two regimes (the unlimited lag: Δx = (x_set − x)(1 − e^{−dt/T}); the saturated
    slew: Δx = ±rate·dt) and never faster than the rate: |Δx| ≤ rate·dt. T = 0 is a pure
    rate limiter.
    """
    x = np.asarray(value, dtype=float)
    err = np.asarray(target, dtype=float) - x
    tc = np.asarray(time_constant_s, dtype=float)
    gain = np.where(tc > 0.0, -np.expm1(-dt_s / np.where(tc > 0.0, tc, 1.0)), 1.0)
    lim = np.asarray(rate_limit, dtype=float) * dt_s
    return np.asarray(x + np.clip(err * gain, -lim, lim), dtype=float)


def actuator_step(rpm: ArrayLike, azimuth_rad: ArrayLike, rpm_command: ArrayLike, azimuth_command_rad: ArrayLike,
                  dt_s: float, params: ThrusterParams) -> tuple[Array, Array]:
    """Actual (rpm, azimuth) after one step towards the commands.

    The rpm command is first clipped to the drive's range; azimuths turn the short way round
    (result wrapped onto [−π, π)); fixed units keep their direction.
    """
    target = np.clip(np.asarray(rpm_command, dtype=float), params.rpm_min, params.rpm_max)
    n = rate_limited_lag(rpm, target, dt_s, params.rpm_time_constant_s, params.rpm_rate_rpm_s)
    beta = np.asarray(azimuth_rad, dtype=float)
    err = wrap_neg_pi(np.asarray(azimuth_command_rad, dtype=float) - beta)
    turned = wrap_neg_pi(rate_limited_lag(beta, beta + err, dt_s, params.azimuth_time_constant_s,
                                         params.azimuth_rate_rad_s))
    return n, np.where(params.azimuthing, turned, params.fixed_azimuth_rad)


def loss_factor(azimuth_rad: ArrayLike, params: ThrusterParams) -> Array:
    """Interaction-loss factor of each thruster at its thrust direction (1 without losses) [-]."""
    beta = wrap_2pi(azimuth_rad)
    grid = np.arange(LOSS_GRID + 1) * (TWO_PI / LOSS_GRID)
    table = np.hstack([params.loss_factor, params.loss_factor[:, :1]])
    return np.array([np.interp(b, grid, row) for b, row in zip(np.broadcast_to(beta, (params.count,)), table)])


def interaction_factor(thrust_n: Array, beta_rad: Array, params: ThrusterParams) -> Array:
    """Each unit's factor (..., n) for the other units' slipstreams (design note A5):

        f_j = 1 − λ_j Σ_{i≠j} g_i · exp((cos(γ_i − ϑ_ij) − 1) / w_j²),   g_i = min(|T_i| / T_max,i, 1),

    γ_i the direction unit i's jet goes (β_i + π for forward thrust, β_i astern), ϑ_ij the bearing
    of unit j from unit i (body frame), T_max,i = a_i·n_max,i²; clipped at 0. ``thrust_n`` and
    ``beta_rad`` (..., n): thrust before the interaction [N] and the true direction [rad]."""
    t = np.asarray(thrust_n, dtype=float)
    b = np.asarray(beta_rad, dtype=float)
    out = np.ones_like(t)
    t_max = params.thrust_coefficient_n_per_rpm2 * params.rpm_max**2
    g = np.minimum(np.abs(t) / t_max, 1.0)
    jet = b + np.where(t >= 0.0, math.pi, 0.0)
    for j, lam, width in params.interaction:
        total = np.zeros(t.shape[:-1])
        for i in range(params.count):
            if i == j:
                continue
            bearing = math.atan2(params.y_m[j] - params.y_m[i], params.x_m[j] - params.x_m[i])
            total = total + g[..., i] * np.exp((np.cos(jet[..., i] - bearing) - 1.0) / width**2)
        out[..., j] = np.maximum(1.0 - lam * total, 0.0)
    return out


def ventilation_factor(rpm: ArrayLike, params: ThrusterParams) -> Array | float:
    """1 − λ where |n| is above the ventilation onset, else 1 (``ventilation``; 1.0 without it)."""
    if params.ventilation_rpm is None or params.ventilation_loss is None:
        return 1.0
    return np.where(np.abs(np.asarray(rpm, dtype=float)) > params.ventilation_rpm, 1.0 - params.ventilation_loss, 1.0)


def thruster_forces(rpm: ArrayLike, azimuth_rad: ArrayLike, params: ThrusterParams) -> tuple[Array, Array]:
    """(effective thrust of each unit [N], total τ_thr = Σ T_i [cos β, sin β, x sin β − y cos β] [N, N, N·m]),
    β the reported direction plus the thruster's :attr:`~ThrusterParams.azimuth_offset_rad`."""
    beta = np.asarray(azimuth_rad, dtype=float)
    if params.azimuth_offset_rad is not None:
        beta = beta + params.azimuth_offset_rad
    thrust = thrust_from_rpm(rpm, params) * loss_factor(beta, params)
    thrust = thrust * ventilation_factor(rpm, params)
    if params.interaction:
        thrust = thrust * interaction_factor(thrust, np.broadcast_to(beta, thrust.shape), params)
    fx, fy = thrust * np.cos(beta), thrust * np.sin(beta)
    tau = np.array([fx.sum(), fy.sum(), float(np.sum(params.x_m * fy - params.y_m * fx))])
    return thrust, tau


def thruster_forces_series(rpm: ArrayLike, azimuth_rad: ArrayLike, params: ThrusterParams) -> Array:
    """τ_thr (T, 3) [N, N, N·m] for rpm and reported azimuth of shape (T, n): :func:`thruster_forces`
    over a time series at once (the same formulas; loss factor at the true direction)."""
    n = np.asarray(rpm, dtype=float)
    beta = np.asarray(azimuth_rad, dtype=float) + params.offset_rad
    a = np.where(n >= 0.0, params.thrust_coefficient_n_per_rpm2, params.reverse_thrust_coefficient_n_per_rpm2)
    thrust = a * n * np.abs(n)
    grid = np.arange(LOSS_GRID + 1) * (TWO_PI / LOSS_GRID)
    for i in range(params.count):
        row = params.loss_factor[i]
        if np.any(row != 1.0):
            thrust[:, i] *= np.interp(np.mod(beta[:, i], TWO_PI), grid, np.append(row, row[0]))
    thrust = thrust * ventilation_factor(rpm, params)
    if params.interaction:
        thrust = thrust * interaction_factor(thrust, beta, params)
    fx, fy = thrust * np.cos(beta), thrust * np.sin(beta)
    return np.stack([fx.sum(axis=1), fy.sum(axis=1), (params.x_m * fy - params.y_m * fx).sum(axis=1)], axis=1)


class ActuatorBank:
    """Scalar (per-thruster float) twin of :func:`actuator_step` and :func:`thruster_forces` for a fixed dt.

    The same formulas in plain Python floats: for four thrusters this is several times faster
    than numpy on 4-element arrays, and it runs once per simulation step. ``failed`` units are
    held at 0 rpm.
    """

    def __init__(self, params: ThrusterParams, failed: tuple[bool, ...], dt_s: float) -> None:
        p = params
        self.n = p.count
        self.failed = failed
        self.x = p.x_m.tolist()
        self.y = p.y_m.tolist()
        self.a_fwd = p.thrust_coefficient_n_per_rpm2.tolist()
        self.a_rev = p.reverse_thrust_coefficient_n_per_rpm2.tolist()
        self.n_min = p.rpm_min.tolist()
        self.n_max = p.rpm_max.tolist()
        self.az = p.azimuthing.tolist()
        self.az_fixed = p.fixed_azimuth_rad.tolist()

        def gain(tc: float) -> float:
            return -math.expm1(-dt_s / tc) if tc > 0.0 else 1.0

        self.n_gain = [gain(tc) for tc in p.rpm_time_constant_s.tolist()]
        self.n_step = [rate * dt_s for rate in p.rpm_rate_rpm_s.tolist()]
        self.az_gain = [gain(tc) for tc in p.azimuth_time_constant_s.tolist()]
        self.az_step = [rate * dt_s for rate in p.azimuth_rate_rad_s.tolist()]
        self.loss = [row.tolist() + row[:1].tolist() for row in p.loss_factor]
        self.has_loss = [bool(np.any(row != 1.0)) for row in p.loss_factor]
        self.offset = p.offset_rad.tolist()
        self.has_offset = any(o != 0.0 for o in self.offset)
        self.vent = (None if p.ventilation_rpm is None or p.ventilation_loss is None
                     else list(zip(p.ventilation_rpm.tolist(), (1.0 - p.ventilation_loss).tolist())))
        self.params = p  # the interaction (rare, an effect's) is taken on arrays: interaction_factor

    def step(self, rpm: list[float], beta: list[float], rpm_cmd: list[float],
             beta_cmd: list[float]) -> tuple[list[float], list[float]]:
        """Actual (rpm, azimuth) one dt later (see :func:`actuator_step`)."""
        n_out, b_out = [], []
        for i in range(self.n):
            if self.failed[i]:
                n_out.append(0.0)
            else:
                target = min(max(rpm_cmd[i], self.n_min[i]), self.n_max[i])
                lim = self.n_step[i]
                d = (target - rpm[i]) * self.n_gain[i]
                n_out.append(rpm[i] + (lim if d > lim else -lim if d < -lim else d))
            if self.az[i]:
                b = beta[i]
                d = wrap_neg_pi_scalar(beta_cmd[i] - b) * self.az_gain[i]
                lim = self.az_step[i]
                b_out.append((b + (lim if d > lim else -lim if d < -lim else d) + math.pi) % TWO_PI - math.pi)
            else:
                b_out.append(self.az_fixed[i])
        return n_out, b_out

    def rpm_for_thrust(self, thrust_n: list[float]) -> list[float]:
        """Set-point rpm for each unit's thrust [N], saturated (see :func:`rpm_for_thrust` with
        ``saturate``; NaN passes through)."""
        out = []
        for i in range(self.n):
            t = thrust_n[i]
            n = math.sqrt(abs(t) / (self.a_fwd[i] if t >= 0.0 else self.a_rev[i]))
            n = n if t > 0.0 else -n if t < 0.0 else n * 0.0  # sign(T)·√(|T|/a); n·0 keeps a NaN
            out.append(min(max(n, self.n_min[i]), self.n_max[i]))
        return out

    def forces(self, rpm: list[float], beta: list[float]) -> tuple[list[float], tuple[float, float, float]]:
        """(effective thrust of each unit [N], τ_thr [N, N, N·m]) (see :func:`thruster_forces`)."""
        if self.params.interaction:  # each unit's thrust depends on all the others': the array path
            t, tau = thruster_forces(np.asarray(rpm, dtype=float), np.asarray(beta, dtype=float), self.params)
            return t.tolist(), (float(tau[0]), float(tau[1]), float(tau[2]))
        thrust = []
        fx_sum = fy_sum = mz_sum = 0.0
        for i in range(self.n):
            n = rpm[i]
            t = (self.a_fwd[i] if n >= 0.0 else self.a_rev[i]) * n * abs(n)
            b = beta[i] + self.offset[i] if self.has_offset else beta[i]  # no +0.0: keep a −0.0 as it was
            if self.has_loss[i]:
                pos = (b % TWO_PI) * (LOSS_GRID / TWO_PI)
                k = min(int(pos), LOSS_GRID - 1)
                w = pos - k
                row = self.loss[i]
                t *= row[k] * (1.0 - w) + row[k + 1] * w
            if self.vent is not None and abs(n) > self.vent[i][0]:
                t *= self.vent[i][1]
            thrust.append(t)
            fx = t * math.cos(b)
            fy = t * math.sin(b)
            fx_sum += fx
            fy_sum += fy
            mz_sum += self.x[i] * fy - self.y[i] * fx
        return thrust, (fx_sum, fy_sum, mz_sum)

"""DP quality indicators of dissertation §8.1 (Eqs. 8.1–8.7) against the DNV station-keeping limits.

Per sample i of the evaluated window (t ≥ ``start_s``, the end of the load build-up)::

    r_i  = √((x_i − x_ref)² + (y_i − y_ref)²)        Δψ_i = ψ_i − ψ_ref, wrapped onto (−π, π]
    r_max = max r_i (8.1)     Δψ_max = max |Δψ_i| (8.2; the thesis writes max Δψ_i, DNV means the size)
    RMS_r = √(mean r_i²) (8.3)     RMS_Δψ = √(mean Δψ_i²) (8.4)
    T_j  = mean |T_j,i| per thruster (8.6)     T_total = Σ_j T_j (8.5)
    P_ratio = Σ_j mean P_j,i / P_max,total · 100 % (8.7)

Means are over samples (the thesis' 1/n Σ), so the samples should be equally spaced. Kept: r_max ≤
``radius_limit_m`` and Δψ_max ≤ ``heading_limit_rad``; defaults are the model-scale limits of
Table 7.3 (0.14 m, 3°). :func:`indicators` evaluates whole arrays; :func:`accumulate` is the same
computation one sample at a time for the live DP status, equal to the batch result to round-off.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from static_tool.kinematics import wrap_pi, wrap_pi_scalar

from .arrays import frozen

Array = NDArray[np.float64]



@dataclass(frozen=True, eq=False)
class IndicatorParams:
    """Reference pose (tank: x [m], y [m], ψ [rad]), limits (radius [m], heading [rad]; the
    scenario's ``evaluation:`` section gives them), the evaluation start [s] and the total
    installed power [W] for the power ratio (None: not computed)."""

    eta_ref_tank: Array
    radius_limit_m: float
    heading_limit_rad: float
    start_s: float = 0.0
    max_total_power_w: float | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "eta_ref_tank", frozen(np.asarray(self.eta_ref_tank, dtype=float).reshape(3)))


@dataclass(frozen=True, eq=False)
class Indicators:
    """Indicators over the evaluated samples (NaN while there are none), plus the latest sample's
    radius and heading error (also during the build-up). Thrust [N], power [W], ratio [%]."""

    n_samples: int
    duration_s: float
    radius_m: float
    heading_error_rad: float
    radius_max_m: float
    heading_error_max_rad: float
    rms_radius_m: float
    rms_heading_error_rad: float
    mean_thrust_n: Array
    total_thrust_n: float
    mean_power_w: Array
    power_ratio_percent: float
    position_kept: bool
    heading_kept: bool

    @property
    def within_limits(self) -> bool:
        """Station kept: both limits held over the evaluated window (True while it is empty)."""
        return self.position_kept and self.heading_kept


@dataclass(frozen=True, eq=False)
class IndicatorState:
    """Running sums of :func:`accumulate` over the evaluated samples."""

    n: int
    t_first: float
    t_last: float
    r_max: float
    dpsi_max: float
    sum_r2: float
    sum_dpsi2: float
    sum_thrust: Array
    sum_power: Array
    last_r: float = math.nan
    last_dpsi: float = math.nan

    @classmethod
    def initial(cls, n_thrusters: int = 0) -> IndicatorState:
        z = frozen(np.zeros(n_thrusters))
        return cls(0, math.nan, math.nan, 0.0, 0.0, 0.0, 0.0, z, z)


def deviation(eta: Array, ref: Array) -> tuple[Array, Array]:
    """(r [m], Δψ [rad] wrapped) per sample of ``eta`` (k, 3)."""
    r = np.hypot(eta[:, 0] - ref[0], eta[:, 1] - ref[1])
    return r, np.asarray(wrap_pi(eta[:, 2] - ref[2]))


_NONE = frozen(np.zeros(0))  # no per-thruster samples


def _result(n: int, duration: float, last_r: float, last_dpsi: float, r_max: float, dpsi_max: float, sum_r2: float,
            sum_dpsi2: float, sum_thrust: Array, sum_power: Array, params: IndicatorParams) -> Indicators:
    if n == 0:
        nan = math.nan
        empty = np.full(len(sum_thrust), nan)
        return Indicators(0, 0.0, last_r, last_dpsi, nan, nan, nan, nan, empty, nan, empty.copy(), nan, True, True)
    ratio = math.nan
    if len(sum_thrust) == 0:  # no per-thruster samples (read-only, so shared)
        mean_t, mean_p, total_t = _NONE, _NONE, 0.0
    else:
        mean_t = sum_thrust / n
        mean_p = sum_power / n
        total_t = float(np.sum(mean_t))
        if params.max_total_power_w is not None and len(mean_p):
            ratio = float(np.sum(mean_p)) / params.max_total_power_w * 100.0
    return Indicators(n, duration, last_r, last_dpsi, r_max, dpsi_max, math.sqrt(sum_r2 / n), math.sqrt(sum_dpsi2 / n),
                      mean_t, total_t, mean_p, ratio, r_max <= params.radius_limit_m,
                      dpsi_max <= params.heading_limit_rad)


def indicators(t_s: ArrayLike, eta_tank: ArrayLike, params: IndicatorParams, thrust_n: ArrayLike | None = None,
               power_w: ArrayLike | None = None) -> Indicators:
    """Eqs. (8.1)–(8.7) over a whole record.

    Parameters
    ----------
    t_s
        Sample times (k,) [s]; samples before ``params.start_s`` are not evaluated.
    eta_tank
        Poses (k, 3): x [m], y [m], ψ [rad] in the tank frame.
    thrust_n, power_w
        Optional per-thruster thrust magnitude (k, N) [N] and power (k, N) [W].
    """
    t = np.asarray(t_s, dtype=float).reshape(-1)
    eta = np.asarray(eta_tank, dtype=float).reshape(len(t), 3)
    thrust = np.zeros((len(t), 0)) if thrust_n is None else np.abs(np.asarray(thrust_n, dtype=float)).reshape(len(t), -1)
    power = np.zeros((len(t), thrust.shape[1])) if power_w is None else np.asarray(power_w, dtype=float).reshape(len(t), -1)
    r_all, dpsi_all = deviation(eta, params.eta_ref_tank)
    last_r = float(r_all[-1]) if len(t) else math.nan
    last_dpsi = float(dpsi_all[-1]) if len(t) else math.nan
    keep = t >= params.start_s
    r, dpsi = r_all[keep], dpsi_all[keep]
    n = int(np.count_nonzero(keep))
    if n == 0:
        return _result(0, 0.0, last_r, last_dpsi, 0.0, 0.0, 0.0, 0.0, np.zeros(thrust.shape[1]),
                       np.zeros(power.shape[1]), params)
    tk = t[keep]
    return _result(n, float(tk[-1] - tk[0]), last_r, last_dpsi, float(np.max(r)), float(np.max(np.abs(dpsi))),
                   float(np.sum(r * r)), float(np.sum(dpsi * dpsi)), np.sum(thrust[keep], axis=0),
                   np.sum(power[keep], axis=0), params)


def accumulate(state: IndicatorState, t_s: float, eta_tank: ArrayLike, params: IndicatorParams,
               thrust_n: ArrayLike | None = None, power_w: ArrayLike | None = None) -> tuple[Indicators, IndicatorState]:
    """Add one sample (time [s], pose, optional per-thruster |T| [N] and power [W]); returns the
    indicators so far and the new state (``state`` is not changed)."""
    x, y, psi = np.asarray(eta_tank, dtype=float).reshape(3).tolist()
    x_ref, y_ref, psi_ref = params.eta_ref_tank.tolist()
    r, dpsi = float(np.hypot(x - x_ref, y - y_ref)), wrap_pi_scalar(psi - psi_ref)  # as deviation, one sample
    if thrust_n is None and power_w is None:
        thrust = power = _NONE
    else:
        thrust = np.abs(np.asarray(thrust_n, dtype=float)).reshape(-1) if thrust_n is not None else np.zeros(0)
        power = np.asarray(power_w, dtype=float).reshape(-1) if power_w is not None else np.zeros(len(thrust))
    if state.n == 0 and len(state.sum_thrust) != len(thrust):
        state = IndicatorState.initial(len(thrust))
    if t_s < params.start_s:
        new = IndicatorState(state.n, state.t_first, state.t_last, state.r_max, state.dpsi_max, state.sum_r2,
                             state.sum_dpsi2, state.sum_thrust, state.sum_power, r, dpsi)
    else:
        sums = (state.sum_thrust, state.sum_power) if len(thrust) == 0 else \
            (frozen(state.sum_thrust + thrust), frozen(state.sum_power + power))
        new = IndicatorState(state.n + 1, t_s if state.n == 0 else state.t_first, t_s, max(state.r_max, r),
                             max(state.dpsi_max, abs(dpsi)), state.sum_r2 + r * r, state.sum_dpsi2 + dpsi * dpsi,
                             *sums, r, dpsi)
    duration = new.t_last - new.t_first if new.n else 0.0
    out = _result(new.n, duration, r, dpsi, new.r_max, new.dpsi_max, new.sum_r2, new.sum_dpsi2,
                  new.sum_thrust, new.sum_power, params)
    return out, new


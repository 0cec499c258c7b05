"""The plant's right-hand side ẋ = f(t, x, u, params), assembled from the enabled effects.

x = (x, y, ψ, u, v, r): pose in the tank frame and velocity in the body frame; u = τ_thr
(X, Y, N) held over a step; params = :class:`PlantParams`. Eq. (3.1) solved for ν̇:

    ν̇ = M⁻¹ (τ_thr + Σ loads),   M = M_RB + M_A,   η̇ = R(ψ) ν,

where each load is one effect's right-hand-side term (hull.py for the hull; waves and wind
here). :func:`plant_derivative` is the hot path (plain floats, one pass, nothing allocated but
the result); :func:`plant_loads` computes the same terms one by one, by name, for outputs and
checks — the tests verify that both agree.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray

from .environment import EnvironmentSpec
from .hull import coriolis_added_mass_xyz, coriolis_rigid_body_xyz, current_acceleration_xyz, damping_xyz
from .model import PlantModel
from .waves import WaveExcitation
from .wind import GRID as WIND_GRID
from .wind import WindModel, sampled_wind_coefficients

TWO_PI = 2.0 * math.pi
Load = tuple[float, float, float]
Array = NDArray[np.float64]


class WaveTerm:
    """First-order force, mean and slowly varying drift at the vessel's relative wave direction.

    α = ψ − (direction the waves come from, tank) is the DNV relative direction; the loads are
    interpolated linearly between the two neighbouring tabulated directions of the
    precomputed excitation (which holds the total of the enabled parts) and multiplied by the
    load ramp. ``drift_gain`` is the multiplier the excitation's weights give the mean and slow
    drift (WaveModel.drift_gain): :meth:`parts` applies it too.

    With the mean drift the only part (what ``compare`` predicts: it depends on the sea state
    alone, not on the unmeasured realisation) the load is the tabulated mean at α, without the
    excitation's per-sample blocks.
    """

    def __init__(self, excitation: WaveExcitation, from_rad: float, names: tuple[str, ...], *,
                 drift_gain: float = 1.0) -> None:
        self.exc = excitation
        self.from_rad = from_rad
        self.n_d = excitation.n_directions
        self.per_rad = self.n_d / TWO_PI
        self.names = names
        self.drift_gain = drift_gain
        self.mean_only = names == ("wave_drift_mean",)

    def load(self, j: int, psi: float, ramp: float) -> Load:
        a = ((psi - self.from_rad) * self.per_rad) % self.n_d
        d = int(a)
        w = a - d
        if d >= self.n_d:  # a rounds up to n_d for tiny negative arguments
            d, w = self.n_d - 1, 1.0
        if self.mean_only:
            m0, m1 = self.exc.mean_pair(d)
            g1 = w * ramp * self.drift_gain
            g0 = ramp * self.drift_gain - g1
            return g0 * m0[0] + g1 * m1[0], g0 * m0[1] + g1 * m1[1], g0 * m0[2] + g1 * m1[2]
        v = self.exc.pair(j, d)
        w1 = w * ramp
        w0 = ramp - w1
        return w0 * v[0] + w1 * v[3], w0 * v[1] + w1 * v[4], w0 * v[2] + w1 * v[5]

    def parts(self, j: int, psi: float, ramp: float) -> dict[str, Load]:
        a = ((psi - self.from_rad) * self.per_rad) % self.n_d
        d = int(a)
        w = a - d
        if d >= self.n_d:
            d, w = self.n_d - 1, 1.0
        v = self.exc.parts_pair(j, d)
        m0, m1 = self.exc.mean_pair(d)
        w1 = w * ramp
        w0 = ramp - w1
        g1 = w1 * self.drift_gain
        g0 = w0 * self.drift_gain
        out: dict[str, Load] = {
            "wave_first_order": (w0 * v[3] + w1 * v[12], w0 * v[4] + w1 * v[13], w0 * v[5] + w1 * v[14]),
            "wave_drift_mean": (g0 * m0[0] + g1 * m1[0], g0 * m0[1] + g1 * m1[1], g0 * m0[2] + g1 * m1[2]),
            "wave_drift_slow": (g0 * v[6] + g1 * v[15], g0 * v[7] + g1 * v[16], g0 * v[8] + g1 * v[17]),
        }
        return {k: out[k] for k in self.names}


class WindTerm:
    """Steady wind load at the relative wind direction α = ψ − (direction the wind comes from);
    ``fan`` = (q [Pa], direction from [rad]): a second, fan-made wind of the ``wind`` effect."""

    def __init__(self, model: WindModel, speed_m_s: float, from_rad: float, fan: tuple[float, float] = (0.0, 0.0)) -> None:
        self.q = 0.5 * model.air_density_kg_m3 * speed_m_s**2
        self.from_rad = from_rad
        self.fan_q, self.fan_from_rad = fan
        self.grid = sampled_wind_coefficients(model)
        self.per_rad = WIND_GRID / TWO_PI

    def _at(self, psi: float, from_rad: float, f: float) -> Load:
        a = ((psi - from_rad) * self.per_rad) % WIND_GRID
        k = min(int(a), WIND_GRID - 1)
        w = a - k
        r0, r1 = self.grid[k], self.grid[k + 1]
        return (f * (r0[0] + w * (r1[0] - r0[0])), f * (r0[1] + w * (r1[1] - r0[1])), f * (r0[2] + w * (r1[2] - r0[2])))

    def load(self, psi: float, ramp: float) -> Load:
        own = self._at(psi, self.from_rad, self.q * ramp)
        if not self.fan_q:
            return own
        fan = self._at(psi, self.fan_from_rad, self.fan_q * ramp)
        return own[0] + fan[0], own[1] + fan[1], own[2] + fan[2]


class PlantParams:
    """Everything :func:`plant_derivative` reads, flattened for speed (immutable after construction)."""

    def __init__(self, model: PlantModel, env: EnvironmentSpec, *, t0_s: float, dt_s: float,
                 waves: WaveTerm | None, wind: WindTerm | None) -> None:
        self.model = model
        self.t0 = float(t0_s)
        self.inv_half_step = 2.0 / dt_s
        m = model.mass_matrix
        inv = np.linalg.inv(m[1:, 1:])
        self.m11_inv = 1.0 / float(m[0, 0])
        self.m22_inv, self.m26_inv = float(inv[0, 0]), float(inv[0, 1])
        self.m62_inv, self.m66_inv = float(inv[1, 0]), float(inv[1, 1])
        self.damping = model.damping
        self.rigid = model.rigid_body
        self.added = model.added_mass
        self.coriolis_rb = model.coriolis_rigid_body
        self.coriolis_a = model.coriolis_added_mass
        self.current_accel = model.current_acceleration
        vx, vy = env.water_velocity_tank_m_s
        mx, my = model.current_tank_m_s
        self.vcx, self.vcy = (vx + mx, vy + my) if (mx, my) != (0.0, 0.0) else (vx, vy)
        self.has_current = self.vcx != 0.0 or self.vcy != 0.0
        self.ramp_time = float(env.ramp_time_s)
        self.waves = waves
        self.wind = wind
        self.names = tuple(e.name for e in model.effects)

    def ramp(self, t: float) -> tuple[float, float]:
        """Load ramp factor and its rate: ½(1 − cos(π τ/T_r)) for τ = t − t0 < T_r, then 1."""
        tau = t - self.t0
        if tau >= self.ramp_time:
            return 1.0, 0.0
        if tau <= 0.0:
            return 0.0, 0.0
        arg = math.pi * tau / self.ramp_time
        return 0.5 * (1.0 - math.cos(arg)), 0.5 * math.pi / self.ramp_time * math.sin(arg)


def plant_derivative(t: float, x: Sequence[float], tau: Sequence[float], p: PlantParams) -> tuple[float, ...]:
    """ẋ = f(t, x, τ_thr, params) of Eq. (3.1) with the enabled effects (see the module docstring).

    ``t`` [s] is absolute time; the wave loads exist on the half-step grid t0 + j·dt/2 (the RK4
    stages), and ``t`` is rounded to it. Units: x, y [m], ψ [rad], u, v [m/s], r [rad/s]; τ in
    N, N, N·m; returns the time derivative of x in the same units per second.
    """
    psi, u, v, r = x[2], x[3], x[4], x[5]
    c = math.cos(psi)
    s = math.sin(psi)
    ramp, ramp_rate = p.ramp(t) if t - p.t0 < p.ramp_time else (1.0, 0.0)
    fx, fy, fn = tau[0], tau[1], tau[2]
    if p.has_current:
        uc0 = c * p.vcx + s * p.vcy           # ν_c = ramp · R(ψ)ᵀ v_c
        vc0 = c * p.vcy - s * p.vcx
        uc, vc = ramp * uc0, ramp * vc0
        ur, vr = u - uc, v - vc
        if p.current_accel:
            a, b, d = current_acceleration_xyz(ramp_rate * uc0 + r * vc, ramp_rate * vc0 - r * uc, p.added)
            fx += a
            fy += b
            fn += d
    else:
        ur, vr = u, v
    a, b, d = damping_xyz(ur, vr, r, p.damping)
    fx += a
    fy += b
    fn += d
    if p.coriolis_rb:
        a, b, d = coriolis_rigid_body_xyz(u, v, r, p.rigid)
        fx += a
        fy += b
        fn += d
    if p.coriolis_a:
        a, b, d = coriolis_added_mass_xyz(ur, vr, r, p.added)
        fx += a
        fy += b
        fn += d
    if p.waves is not None:
        a, b, d = p.waves.load(int(round((t - p.t0) * p.inv_half_step)), psi, ramp)
        fx += a
        fy += b
        fn += d
    if p.wind is not None:
        a, b, d = p.wind.load(psi, ramp)
        fx += a
        fy += b
        fn += d
    return (c * u - s * v, s * u + c * v, r,
            p.m11_inv * fx, p.m22_inv * fy + p.m26_inv * fn, p.m62_inv * fy + p.m66_inv * fn)


def plant_loads(t: float, x: Sequence[float], p: PlantParams) -> dict[str, Load]:
    """Each enabled effect's load at (t, x), by name (the terms :func:`plant_derivative` sums)."""
    psi, u, v, r = x[2], x[3], x[4], x[5]
    c, s = math.cos(psi), math.sin(psi)
    ramp, ramp_rate = p.ramp(t)
    uc0, vc0 = c * p.vcx + s * p.vcy, c * p.vcy - s * p.vcx
    uc, vc = ramp * uc0, ramp * vc0
    ur, vr = u - uc, v - vc
    zero = (0.0, 0.0, 0.0)
    out: dict[str, Load] = {"damping": damping_xyz(ur, vr, r, p.damping)}
    if p.coriolis_rb:
        out["coriolis_rigid_body"] = coriolis_rigid_body_xyz(u, v, r, p.rigid)
    if p.coriolis_a:
        out["coriolis_added_mass"] = coriolis_added_mass_xyz(ur, vr, r, p.added)
    if p.current_accel:
        out["current_acceleration"] = (current_acceleration_xyz(ramp_rate * uc0 + r * vc, ramp_rate * vc0 - r * uc,
                                                                p.added) if p.has_current else zero)
    j = int(round((t - p.t0) * p.inv_half_step))
    wave_parts = p.waves.parts(j, psi, ramp) if p.waves is not None else {}
    for name in ("wave_first_order", "wave_drift_mean", "wave_drift_slow"):
        if name in p.names:
            out[name] = wave_parts.get(name, zero)
    if "wind" in p.names:
        out["wind"] = p.wind.load(psi, ramp) if p.wind is not None else zero
    return out


def load_sum_series(t_s: Array, x: Array, p: PlantParams) -> Array:
    """Σ loads (T, 3) [N, N, N·m] over a time series of states x (T, 6): the sum
    :func:`plant_derivative` adds to τ_thr, at every sample at once (hull, current; the same
    hull.py formulas on arrays). Wave and wind terms (not vectorised) are taken one by one."""
    t = np.asarray(t_s, dtype=float)
    psi, u, v, r = x[:, 2], x[:, 3], x[:, 4], x[:, 5]
    c, s = np.cos(psi), np.sin(psi)
    tau = t - p.t0
    arg = np.pi * np.clip(tau, 0.0, p.ramp_time) / p.ramp_time if p.ramp_time > 0.0 else np.zeros_like(t)
    ramping = (tau < p.ramp_time) & (tau > 0.0)
    ramp = np.where(tau >= p.ramp_time, 1.0, np.where(ramping, 0.5 * (1.0 - np.cos(arg)), 0.0))
    ramp_rate = np.where(ramping, 0.5 * np.pi / p.ramp_time * np.sin(arg), 0.0) if p.ramp_time > 0.0 else 0.0 * t
    total = np.zeros((len(t), 3))
    if p.has_current:
        uc0, vc0 = c * p.vcx + s * p.vcy, c * p.vcy - s * p.vcx
        uc, vc = ramp * uc0, ramp * vc0
        ur, vr = u - uc, v - vc
        if p.current_accel:
            total += np.stack(current_acceleration_xyz(ramp_rate * uc0 + r * vc, ramp_rate * vc0 - r * uc, p.added), axis=1)
    else:
        ur, vr = u, v
    total += np.stack(damping_xyz(ur, vr, r, p.damping), axis=1)
    if p.coriolis_rb:
        total += np.stack(coriolis_rigid_body_xyz(u, v, r, p.rigid), axis=1)
    if p.coriolis_a:
        total += np.stack(coriolis_added_mass_xyz(ur, vr, r, p.added), axis=1)
    if p.waves is not None or p.wind is not None:
        for k in range(len(t)):
            rmp = float(ramp[k])
            if p.waves is not None:
                total[k] += p.waves.load(int(round((t[k] - p.t0) * p.inv_half_step)), float(psi[k]), rmp)
            if p.wind is not None:
                total[k] += p.wind.load(float(psi[k]), rmp)
    return total

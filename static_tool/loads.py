"""Environmental loads: DNV-ST-0111 Level 1 formulas and Level 2 coefficient tables.

All functions work at **full scale** (see :meth:`Vessel.full_scale`), are vectorised over the
environment direction ``beta_rad`` and return loads as arrays ``(..., 3)`` = (Fx [N], Fy [N],
Mz [N·m]) in the body frame (x forward, y port, Mz counter-clockwise seen from above).
``beta_rad`` is the direction the environment comes **from**, clockwise from the bow
(0 = head, π/2 = from starboard), DNV-ST-0111 §2.8.2. Loads are unfactored; the dynamic
allowance is applied by the caller.

References are to ``shared/reference/dnv_st_0111_level1.md`` (sections 3.1-3.3).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .dnv_tables import G_M_S2, RHO_AIR_KG_M3, RHO_SEA_KG_M3, TP_OVER_TZ
from .errors import InputError
from .kinematics import wrap_2pi
from .tables import read_angle_table, read_table
from .vessel import Hull

Array = NDArray[np.float64]


def fold_direction(beta_rad: ArrayLike) -> Array:
    """DNV ``dir``: β folded onto [0, π] (β for β ≤ π, 2π − β otherwise) [rad]."""
    b = wrap_2pi(beta_rad)
    return np.where(b <= np.pi, b, 2.0 * np.pi - b)


def _stack(fx: Array, fy: Array, mz: Array) -> Array:
    return np.stack(np.broadcast_arrays(fx, fy, mz), axis=-1)


def wind_load_l1(hull: Hull, wind_speed_m_s: float, beta_rad: ArrayLike) -> Array:
    """Level 1 wind load, DNV-ST-0111 §3.5 (reference §3.1) [N, N, N·m]."""
    beta = np.asarray(beta_rad, dtype=float)
    d = fold_direction(beta)
    q = 0.5 * RHO_AIR_KG_M3 * wind_speed_m_s**2
    fx = q * hull.frontal_wind_area_m2 * (-0.7 * np.cos(beta))
    fy = q * hull.lateral_wind_area_m2 * (0.9 * np.sin(beta))
    mz = fy * (hull.x_lateral_wind_m + 0.3 * (1.0 - 2.0 * d / np.pi) * hull.lpp_m)
    return _stack(fx, fy, mz)


def current_load_l1(hull: Hull, current_m_s: float, beta_rad: ArrayLike) -> Array:
    """Level 1 current load, DNV-ST-0111 §3.6 (reference §3.2) [N, N, N·m]."""
    beta = np.asarray(beta_rad, dtype=float)
    d = fold_direction(beta)
    q = 0.5 * RHO_SEA_KG_M3 * current_m_s**2
    fx = q * hull.breadth_m * hull.draft_m * (-0.07 * np.cos(beta))
    fy = q * hull.lateral_current_area_m2 * (0.6 * np.sin(beta))
    lever = np.clip(0.4 * (1.0 - 2.0 * d / np.pi), -0.2, 0.25) * hull.lpp_m
    mz = fy * (hull.x_lateral_current_m + lever)
    return _stack(fx, fy, mz)


def _period_factor(t_rel: Array) -> Array:
    """f(T') of §3.7: 1 below T' = 1, T'^-3 exp(1 - T'^-3) above (continuous at 1)."""
    t = np.asarray(t_rel, dtype=float)
    inv3 = np.where(t >= 1.0, 1.0 / np.maximum(t, 1.0) ** 3, 1.0)
    return np.where(t < 1.0, 1.0, inv3 * np.exp(1.0 - inv3))


def wave_drift_load_l1(hull: Hull, hs_m: float, tp_s: float, beta_rad: ArrayLike) -> Array:
    """Level 1 mean wave-drift load, DNV-ST-0111 §3.7 (reference §3.3) [N, N, N·m].

    Zero for ``hs_m == 0`` whatever ``tp_s`` (DP number 0 has no Tp).
    """
    beta = np.asarray(beta_rad, dtype=float)
    if hs_m == 0.0:
        z = np.zeros_like(beta)
        return _stack(z, z, z)
    d = fold_direction(beta)
    q = 0.5 * RHO_SEA_KG_M3 * G_M_S2 * hs_m**2
    c_wl = np.clip(hull.c_wl_aft, 0.85, 1.15)
    bow = np.deg2rad(hull.bow_angle_deg)
    h1a = 0.8 * bow**0.45
    h1b = 0.7 * c_wl**2
    h1 = h1a + (d / np.pi) * (h1b - h1a)
    h2 = 0.05 + 0.95 * np.arctan(1.45 * (d - 1.75))
    tz = tp_s / TP_OVER_TZ
    f_surge = _period_factor(np.asarray(tz / (0.9 * hull.lpp_m**0.33)))
    f_sway = _period_factor(np.asarray(tz / (0.75 * hull.breadth_m**0.5)))
    fx = q * hull.breadth_m * 0.09 * h1 * h2 * f_surge
    fy = q * hull.los_m * 0.09 * np.sin(beta) * f_sway
    mz = fy * (hull.x_los_m + (0.05 - 0.14 * d / np.pi) * hull.los_m)
    return _stack(fx, fy, mz)


# --------------------------------------------------------------------------------------------
# Level 2 tables


@dataclass(frozen=True)
class CoefficientTable:
    """Non-dimensional load coefficients vs environment direction (wind or current).

    Normalisation (IMCA M 140 style): Fx = q·A_x·cx, Fy = q·A_y·cy, Mz = q·A_y·Lpp·cn with
    q = ½ρV². Wind: A_x = A_F,wind, A_y = A_L,wind. Current: A_x = B·T, A_y = A_L,current.
    Directions are "coming from", clockwise from the bow [deg], as in Level 1.
    """

    angle_deg: Array
    cx: Array
    cy: Array
    cn: Array
    source: str

    @classmethod
    def from_csv(cls, path: str) -> CoefficientTable:
        data = read_angle_table(path, ("angle", "cx", "cy", "cn"))
        return cls(data[:, 0], data[:, 1], data[:, 2], data[:, 3], path)

    def coefficients(self, beta_rad: ArrayLike) -> Array:
        """(cx, cy, cn) interpolated periodically at ``beta_rad``."""
        b = np.rad2deg(wrap_2pi(beta_rad))
        cols = [np.interp(b, self.angle_deg, c, period=360.0) for c in (self.cx, self.cy, self.cn)]
        return np.stack(cols, axis=-1)

    def load(self, rho: float, speed: float, area_x: float, area_y: float, lpp: float, beta_rad: ArrayLike) -> Array:
        q = 0.5 * rho * speed**2
        c = self.coefficients(beta_rad)
        return np.stack([q * area_x * c[..., 0], q * area_y * c[..., 1], q * area_y * lpp * c[..., 2]], axis=-1)


@dataclass(frozen=True)
class WaveDriftTable:
    """Mean wave-drift load per Hs² vs direction and peak period (Level 2).

    CSV columns ``angle;tp;fx;fy;mz``: direction [deg, from, clockwise from bow], Tp [s], and
    Fx/Hs² [N/m²], Fy/Hs² [N/m²], Mz/Hs² [N·m/m²] at full scale. The grid must be complete
    (every angle at every Tp); values are interpolated bilinearly (periodic in angle, clamped
    in Tp).
    """

    angle_deg: Array
    tp_s: Array
    per_hs2: Array  # (n_angle, n_tp, 3)
    source: str

    @classmethod
    def from_csv(cls, path: str) -> WaveDriftTable:
        data = read_table(path, ("angle", "tp", "fx", "fy", "mz"))
        angles = np.unique(data[:, 0])
        tps = np.unique(data[:, 1])
        if len(angles) * len(tps) != len(data):
            raise InputError(path, "<rows>", len(data), f"need a full grid of {len(angles)} angles x {len(tps)} periods")
        grid = np.full((len(angles), len(tps), 3), np.nan)
        for row in data:
            grid[np.searchsorted(angles, row[0]), np.searchsorted(tps, row[1])] = row[2:]
        if np.isnan(grid).any():
            raise InputError(path, "<rows>", len(data), "duplicate (angle, tp) rows leave holes in the grid")
        return cls(angles, tps, grid, path)

    def load(self, hs_m: float, tp_s: float, beta_rad: ArrayLike) -> Array:
        b = np.rad2deg(wrap_2pi(beta_rad))
        if hs_m == 0.0:
            return np.zeros(b.shape + (3,))
        if len(self.tp_s) == 1:
            at_tp = self.per_hs2[:, 0, :]
        else:
            j = np.clip(np.searchsorted(self.tp_s, tp_s) - 1, 0, len(self.tp_s) - 2)
            w = np.clip((tp_s - self.tp_s[j]) / (self.tp_s[j + 1] - self.tp_s[j]), 0.0, 1.0)
            at_tp = (1 - w) * self.per_hs2[:, j, :] + w * self.per_hs2[:, j + 1, :]
        cols = [np.interp(b, self.angle_deg, at_tp[:, k], period=360.0) for k in range(3)]
        return hs_m**2 * np.stack(cols, axis=-1)


@dataclass(frozen=True)
class Environment:
    """One environmental condition, full scale.

    Wind, current and waves come from ``beta_rad`` plus their own relative offset
    (all zero = collinear, as Level 1 requires) [rad, from, clockwise from bow].
    """

    wind_speed_m_s: float
    hs_m: float
    tp_s: float
    current_m_s: float
    wind_offset_rad: float = 0.0
    current_offset_rad: float = 0.0
    waves_offset_rad: float = 0.0


@dataclass(frozen=True)
class LoadBreakdown:
    """Unfactored environmental loads per component, each ``(..., 3)`` [N, N, N·m]."""

    wind: Array
    current: Array
    waves: Array

    @property
    def total(self) -> Array:
        return self.wind + self.current + self.waves


@dataclass(frozen=True)
class LoadModel:
    """Which model gives each load component: a Level 2 table where one is set, else Level 1."""

    hull: Hull
    wind_table: CoefficientTable | None = None
    current_table: CoefficientTable | None = None
    wave_table: WaveDriftTable | None = None

    @property
    def description(self) -> dict[str, str]:
        return {
            "wind": self.wind_table.source if self.wind_table else "DNV-ST-0111 L1 §3.5",
            "current": self.current_table.source if self.current_table else "DNV-ST-0111 L1 §3.6",
            "waves": self.wave_table.source if self.wave_table else "DNV-ST-0111 L1 §3.7",
        }

    def loads(self, env: Environment, beta_rad: ArrayLike) -> LoadBreakdown:
        beta = np.asarray(beta_rad, dtype=float)
        h = self.hull
        b_wind = beta + env.wind_offset_rad
        b_cur = beta + env.current_offset_rad
        b_wave = beta + env.waves_offset_rad
        if self.wind_table is None:
            wind = wind_load_l1(h, env.wind_speed_m_s, b_wind)
        else:
            wind = self.wind_table.load(
                RHO_AIR_KG_M3, env.wind_speed_m_s, h.frontal_wind_area_m2, h.lateral_wind_area_m2, h.lpp_m, b_wind
            )
        if self.current_table is None:
            current = current_load_l1(h, env.current_m_s, b_cur)
        else:
            current = self.current_table.load(
                RHO_SEA_KG_M3, env.current_m_s, h.breadth_m * h.draft_m, h.lateral_current_area_m2, h.lpp_m, b_cur
            )
        if self.wave_table is None:
            waves = wave_drift_load_l1(h, env.hs_m, env.tp_s, b_wave)
        else:
            waves = self.wave_table.load(env.hs_m, env.tp_s, b_wave)
        return LoadBreakdown(wind, current, waves)

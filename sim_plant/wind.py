"""Wind load on the superstructure from coefficient tables (dissertation §3.4.2).

Fx = q·A_F·c_x(α), Fy = q·A_L·c_y(α), Mz = q·A_L·Lpp·c_n(α), q = ½ρ_air V², with α the relative
wind direction (coming from, clockwise from the bow) and the coefficients from the vessel's
Level 2 wind table (static_tool.loads.CoefficientTable, IMCA normalisation), or the DNV-ST-0111
Level 1 formula (static_tool.loads.wind_load_l1) when the vessel has none. The wind is steady
and uniform; the vessel's own velocity is neglected in the relative wind (DP speeds).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from static_tool.dnv_tables import RHO_AIR_KG_M3
from static_tool.loads import CoefficientTable, wind_load_l1
from static_tool.vessel import Hull

Array = NDArray[np.float64]
GRID = 1440  # samples over 360° (0.25°), a multiple of the tables' 10° steps: sampling is exact


@dataclass(frozen=True)
class WindModel:
    """Wind load parameters: hull areas, optional coefficient table, air density [kg/m³]."""

    hull: Hull
    table: CoefficientTable | None = None
    air_density_kg_m3: float = RHO_AIR_KG_M3

    @property
    def description(self) -> str:
        return self.table.source if self.table is not None else "DNV-ST-0111 L1 §3.5"


def wind_load(model: WindModel, speed_m_s: float, alpha_rad: ArrayLike) -> Array:
    """Wind load (..., 3) [N, N, N·m] at relative directions ``alpha_rad`` (from, clockwise from bow)."""
    h = model.hull
    if model.table is None:
        # the Level 1 formula uses the standard's air density; rescale to the model's
        return wind_load_l1(h, speed_m_s, alpha_rad) * (model.air_density_kg_m3 / RHO_AIR_KG_M3)
    return model.table.load(model.air_density_kg_m3, speed_m_s, h.frontal_wind_area_m2, h.lateral_wind_area_m2,
                            h.lpp_m, alpha_rad)


def sampled_wind_coefficients(model: WindModel) -> list[list[float]]:
    """Load per unit dynamic pressure q, [[Fx/q, Fy/q, Mz/q] for α = 0, Δ, …, 2π] (GRID + 1 rows)."""
    alpha = np.arange(GRID + 1) * (2.0 * math.pi / GRID)
    unit_speed = math.sqrt(2.0 / model.air_density_kg_m3)       # q = 1 Pa
    return wind_load(model, unit_speed, alpha).tolist()

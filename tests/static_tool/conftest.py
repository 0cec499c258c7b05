"""Shared fixtures: the "Round hull" of reference §9.1 (dnv_st_0111_level1.md)."""

import math

import pytest

from static_tool.vessel import Hull

#: Reference §9.1 inputs. Lpp/2 · B = 720 m², so A_WL,aft = 648 m² gives C_WLaft = 0.90.
ROUND_HULL = dict(
    lpp_m=80.0,
    breadth_m=18.0,
    draft_m=6.0,
    los_m=86.0,
    x_los_m=-1.0,
    bow_angle_deg=math.degrees(0.4),  # the table gives 0.4 rad
    c_wl_aft=648.0 / (80.0 / 2.0 * 18.0),
    frontal_wind_area_m2=200.0,
    lateral_wind_area_m2=800.0,
    x_lateral_wind_m=5.0,
    lateral_current_area_m2=490.0,
    x_lateral_current_m=-1.5,
)


@pytest.fixture
def round_hull() -> Hull:
    return Hull(**ROUND_HULL)

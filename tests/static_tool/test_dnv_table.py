"""DNV-ST-0111 Table 2-1 (Level 1 environment) row by row against the standard.

The rows below are typed from ``shared/reference/dnv_st_0111_level1.md`` §2, not copied from
``static_tool/dnv_tables.py``: they are the independent truth the code's table is checked against.
"""

from __future__ import annotations

import math

import pytest

from static_tool import dnv_tables as T
from static_tool.environment import dp_environment

#: (DP capability number = Beaufort, wind U10 [m/s], Hs [m], Tp [s] (None: NA), current [m/s])
TABLE_2_1 = (
    (0, 0.0, 0.0, None, 0.0),
    (1, 1.5, 0.1, 3.5, 0.25),
    (2, 3.4, 0.4, 4.5, 0.50),
    (3, 5.4, 0.8, 5.5, 0.75),
    (4, 7.9, 1.3, 6.5, 0.75),
    (5, 10.7, 2.1, 7.5, 0.75),
    (6, 13.8, 3.1, 8.5, 0.75),
    (7, 17.1, 4.2, 9.0, 0.75),
    (8, 20.7, 5.7, 10.0, 0.75),
    (9, 24.4, 7.4, 10.5, 0.75),
    (10, 28.4, 9.5, 11.5, 0.75),
    (11, 32.6, 12.1, 12.0, 0.75),
)
#: §2: Pierson–Moskowitz, Tp = 1.4049 Tz
TP_OVER_TZ = 1.4049


def test_the_table_has_exactly_the_standards_rows() -> None:
    assert T.DP_NUMBERS.tolist() == [row[0] for row in TABLE_2_1]
    for name in ("WIND_SPEED_M_S", "HS_M", "TP_S", "CURRENT_M_S"):
        assert getattr(T, name).shape == (len(TABLE_2_1),), name
    with pytest.raises(ValueError):
        dp_environment(12.0)  # Beaufort 12 has no DP number


@pytest.mark.parametrize("row", TABLE_2_1, ids=[f"DP{r[0]}" for r in TABLE_2_1])
def test_table_2_1_row(row) -> None:
    """Beaufort number, wind speed, Hs, Tp (and Tz = Tp/1.4049), current of one row: in the table
    module and in the environment the sweep uses at that DP number."""
    k, wind, hs, tp, current = row
    assert T.DP_NUMBERS[k] == k
    assert T.WIND_SPEED_M_S[k] == wind
    assert T.HS_M[k] == hs
    assert T.CURRENT_M_S[k] == current
    env = dp_environment(float(k))
    assert (env.wind_speed_m_s, env.hs_m, env.current_m_s) == (wind, hs, current)
    if tp is None:
        assert math.isnan(T.TP_S[k])
        assert env.hs_m == 0.0  # no sea, so no period is needed
    else:
        assert T.TP_S[k] == tp and env.tp_s == tp
        assert T.TP_S[k] / T.TP_OVER_TZ == pytest.approx(tp / TP_OVER_TZ, rel=1e-15)


def test_fractional_dp_number_interpolates_between_the_standards_rows() -> None:
    """Between rows (the continuous capability only) each quantity is linear in the DP number."""
    for (k, w0, h0, p0, c0), (_, w1, h1, p1, c1) in zip(TABLE_2_1[1:], TABLE_2_1[2:]):
        env = dp_environment(k + 0.25)
        assert env.wind_speed_m_s == pytest.approx(0.75 * w0 + 0.25 * w1, rel=1e-12)
        assert env.hs_m == pytest.approx(0.75 * h0 + 0.25 * h1, rel=1e-12)
        assert env.tp_s == pytest.approx(0.75 * p0 + 0.25 * p1, rel=1e-12)
        assert env.current_m_s == pytest.approx(0.75 * c0 + 0.25 * c1, rel=1e-12)
    assert dp_environment(0.5).tp_s == 3.5  # below DP 1 the period of DP 1 (DP 0 has none)

"""Environmental loads: DNV-ST-0111 Level 1 formulas (reference §3) and Level 2 coefficient tables.

Expected numbers are the reference's §9.1 test vectors (dnv_st_0111_level1.md) or hand
computations written out below; nothing here was copied from running the package.
"""

import math
from dataclasses import replace

import numpy as np
import pytest

from static_tool import loads
from static_tool.dnv_tables import DNV_DYNAMIC_ALLOWANCE
from static_tool.environment import dp_environment
from static_tool.errors import InputError
from static_tool.loads import (
    CoefficientTable,
    Environment,
    LoadModel,
    current_load_l1,
    wave_drift_load_l1,
    wind_load_l1,
)

REL = 1e-6  # the table's digits
ABS_N = 1e-6  # for entries the table gives as exactly 0


def _check(actual, expected):
    """Compare (Fx, Fy, Mz) with a row of the table; ``None`` marks a "—" (not given) cell."""
    for a, e in zip(actual, expected):
        if e is not None:
            assert a == pytest.approx(e, rel=REL, abs=ABS_N)


# ---------------------------------------------------------------------------------------------
# §9.1 "Round hull" table


@pytest.mark.parametrize(
    "beta_deg, expected",
    [
        (0.0, (-8582.0, 0.0, 0.0)),
        (45.0, (-6068.39, 31208.87, 530550.7)),
        (90.0, (0.0, 44136.0, 220680.0)),
    ],
)
def test_wind_round_hull(round_hull, beta_deg, expected):
    """Level 1 wind load at U = 10 m/s matches the §9.1 round-hull vector."""
    _check(wind_load_l1(round_hull, 10.0, math.radians(beta_deg)), expected)


@pytest.mark.parametrize(
    "beta_deg, expected",
    [
        (0.0, (-3878.28, 0.0, 0.0)),
        (30.0, (-3358.689, 75411.0, 1395103.5)),  # lever clipped at 0.25·Lpp: 18.5 m from x_L,current
        (90.0, (0.0, 150822.0, -226233.0)),
        (150.0, (3358.689, 75411.0, -1319692.5)),  # lever clipped at −0.2·Lpp
    ],
)
def test_current_round_hull(round_hull, beta_deg, expected):
    """Level 1 current load at 1 m/s matches the §9.1 round-hull vector (incl. the lever clip)."""
    _check(current_load_l1(round_hull, 1.0, math.radians(beta_deg)), expected)


@pytest.mark.parametrize(
    "hs, tp, beta_deg, expected",
    [
        (2.0, 3.5, 0.0, (-18752.4833, None, None)),
        (2.0, 3.5, 90.0, (-3424.5931, 155807.1288, -423795.3903)),
        (2.0, 3.5, 135.0, (13367.2678, 110172.2773, -631287.1491)),
        (2.0, 3.5, 180.0, (20434.5981, None, None)),
        (4.0, 10.0, 0.0, (-27034.2779, None, None)),
        (4.0, 10.0, 90.0, (None, 138411.5230, -376479.3425)),
    ],
)
def test_wave_drift_round_hull(round_hull, hs, tp, beta_deg, expected):
    """Level 1 mean wave drift matches the §9.1 round-hull vector for both sea states."""
    _check(wave_drift_load_l1(round_hull, hs, tp, math.radians(beta_deg)), expected)


def test_period_factor_hs4_tp10(round_hull):
    """f(T'surge) = 0.360409 and f(T'sway) = 0.222088 for Tp 10 s on the round hull (§9.1)."""
    tz = 10.0 / 1.4049
    t_surge = tz / (0.9 * 80.0**0.33)
    t_sway = tz / (0.75 * 18.0**0.5)
    assert t_surge > 1.0 and t_sway > 1.0  # both on the decaying branch of f(T')
    assert float(loads._period_factor(t_surge)) == pytest.approx(0.360409, rel=2e-6)
    assert float(loads._period_factor(t_sway)) == pytest.approx(0.222088, rel=2e-6)
    # the same factors seen through the loads: head-sea Fx and beam-sea Fy at Tp 10 vs Tp 3.5 (f = 1)
    short = wave_drift_load_l1(round_hull, 4.0, 3.5, np.radians([0.0, 90.0]))
    long_ = wave_drift_load_l1(round_hull, 4.0, 10.0, np.radians([0.0, 90.0]))
    assert long_[0, 0] / short[0, 0] == pytest.approx(0.360409, rel=2e-6)
    assert long_[1, 1] / short[1, 1] == pytest.approx(0.222088, rel=2e-6)


def test_period_factor_is_continuous_at_one():
    """f(T') = 1 below T' = 1 and T'^-3·exp(1 − T'^-3) above, which is 1 at T' = 1."""
    assert float(loads._period_factor(0.5)) == 1.0
    assert float(loads._period_factor(1.0)) == pytest.approx(1.0, abs=1e-15)
    t = 1.5
    assert float(loads._period_factor(t)) == pytest.approx(t**-3 * math.exp(1.0 - t**-3), rel=1e-12)


@pytest.mark.parametrize(
    "beta_deg, expected_kn",
    [
        (0.0, (-62.1, 0.0, 0.0)),
        (90.0, (-5.5, 358.0, 509.0)),
        (180.0, (64.0, 0.0, 0.0)),
    ],
)
def test_wb_config_hull_bf6_factored_total(round_hull, beta_deg, expected_kn):
    """[WB] config hull at DP 6 (Table 2-1), wind + current + waves × 1.25, matches §9.1 in kN/kNm."""
    hull = replace(
        round_hull,
        bow_angle_deg=math.degrees(math.atan(0.45)),
        frontal_wind_area_m2=280.0,
        lateral_wind_area_m2=700.0,
        x_lateral_wind_m=12.0,
    )
    env = dp_environment(6)
    assert (env.wind_speed_m_s, env.hs_m, env.tp_s, env.current_m_s) == (13.8, 3.1, 8.5, 0.75)
    total = LoadModel(hull).loads(env, math.radians(beta_deg)).total
    factored_kn = DNV_DYNAMIC_ALLOWANCE * total / 1000.0
    assert DNV_DYNAMIC_ALLOWANCE == 1.25
    for a, e in zip(factored_kn, expected_kn):
        assert a == pytest.approx(e, abs=0.06)


# ---------------------------------------------------------------------------------------------
# Invariants

_BETAS_DEG = np.arange(5.0, 360.0, 10.0)  # avoids 0 and 180 where a mirror is the angle itself


@pytest.mark.parametrize(
    "load",
    [
        lambda h, b: wind_load_l1(h, 12.0, b),
        lambda h, b: current_load_l1(h, 0.8, b),
        lambda h, b: wave_drift_load_l1(h, 3.0, 8.0, b),
    ],
    ids=["wind", "current", "waves"],
)
def test_port_starboard_mirror(round_hull, load):
    """Environment from β and from 360° − β: same Fx, opposite Fy and Mz (hull symmetric in y)."""
    a = load(round_hull, np.radians(_BETAS_DEG))
    b = load(round_hull, np.radians(360.0 - _BETAS_DEG))
    scale = np.max(np.abs(a), axis=0)
    np.testing.assert_allclose(b[:, 0], a[:, 0], rtol=1e-12, atol=1e-12 * scale[0])
    np.testing.assert_allclose(b[:, 1], -a[:, 1], rtol=1e-12, atol=1e-12 * scale[1])
    np.testing.assert_allclose(b[:, 2], -a[:, 2], rtol=1e-12, atol=1e-12 * scale[2])
    # and the starboard-coming load pushes to port (Fy > 0 for 0 < β < 180°, §1 conventions)
    assert np.all(a[_BETAS_DEG < 180.0, 1] > 0.0)


def test_wind_scales_with_speed_squared(round_hull):
    """Wind load ∝ U²: tripling U multiplies every component by 9."""
    b = np.radians(_BETAS_DEG)
    np.testing.assert_allclose(wind_load_l1(round_hull, 21.0, b), 9.0 * wind_load_l1(round_hull, 7.0, b),
                               rtol=1e-12, atol=1e-6)


def test_current_scales_with_speed_squared(round_hull):
    """Current load ∝ Vc²: doubling Vc multiplies every component by 4."""
    b = np.radians(_BETAS_DEG)
    np.testing.assert_allclose(current_load_l1(round_hull, 1.5, b), 4.0 * current_load_l1(round_hull, 0.75, b),
                               rtol=1e-12, atol=1e-6)


@pytest.mark.parametrize("tp", [3.5, 8.5, 12.0])
def test_wave_drift_scales_with_hs_squared(round_hull, tp):
    """Wave drift ∝ Hs² at fixed Tp: Hs 1.3 → 3.9 m multiplies every component by 9."""
    b = np.radians(_BETAS_DEG)
    np.testing.assert_allclose(wave_drift_load_l1(round_hull, 3.9, tp, b),
                               9.0 * wave_drift_load_l1(round_hull, 1.3, tp, b), rtol=1e-12, atol=1e-6)


def test_zero_environment_gives_zero_load(round_hull):
    """No wind, no current, Hs = 0 (DP 0, whose Tp is NA) gives exactly zero load, not NaN."""
    b = np.radians(_BETAS_DEG)
    assert np.all(wind_load_l1(round_hull, 0.0, b) == 0.0)
    assert np.all(current_load_l1(round_hull, 0.0, b) == 0.0)
    assert np.all(wave_drift_load_l1(round_hull, 0.0, float("nan"), b) == 0.0)
    total = LoadModel(round_hull).loads(dp_environment(0), b).total
    assert total.shape == (len(b), 3)
    assert np.all(total == 0.0)


# ---------------------------------------------------------------------------------------------
# Level 2 coefficient tables


def _write_l1_wind_table(path, hull):
    """CSV whose cx, cy, cn reproduce the Level 1 wind formula at 10° steps.

    Level 1: Fx = q·A_F·(−0.7 cos β), Fy = q·A_L·0.9 sin β,
    Mz = Fy·(x_L,air + 0.3(1 − 2 dir/π)Lpp) = q·A_L·Lpp·[0.9 sin β (x_L,air/Lpp + 0.3(1 − 2 dir/π))].
    """
    lines = ["angle;cx;cy;cn"]
    for deg in range(0, 360, 10):
        b = math.radians(deg)
        d = b if b <= math.pi else 2 * math.pi - b
        cx = -0.7 * math.cos(b)
        cy = 0.9 * math.sin(b)
        cn = cy * (hull.x_lateral_wind_m / hull.lpp_m + 0.3 * (1 - 2 * d / math.pi))
        lines.append(f"{deg};{cx!r};{cy!r};{cn!r}")
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return path


def test_coefficient_table_reproduces_level1_wind(round_hull, tmp_path):
    """A Level 2 wind table holding the Level 1 coefficients gives the Level 1 load at its angles."""
    csv = _write_l1_wind_table(tmp_path / "wind.csv", round_hull)
    table = CoefficientTable.from_csv(str(csv))
    betas = np.radians(np.arange(0.0, 360.0, 10.0))
    from_formula = wind_load_l1(round_hull, 15.0, betas)
    model = LoadModel(round_hull, wind_table=table)
    env = Environment(wind_speed_m_s=15.0, hs_m=0.0, tp_s=0.0, current_m_s=0.0)
    from_table = model.loads(env, betas).wind
    np.testing.assert_allclose(from_table, from_formula, rtol=1e-9, atol=1e-6)
    assert model.description["wind"] == str(csv)


def test_coefficient_table_non_numeric_cell(tmp_path):
    """A non-numeric cell is an InputError naming the file, the line and the column."""
    csv = tmp_path / "bad.csv"
    csv.write_text("angle;cx;cy;cn\n0;-0.7;0;0\n90;0;0.9;abc\n180;0.7;0;0\n", encoding="utf-8")
    with pytest.raises(InputError) as info:
        CoefficientTable.from_csv(str(csv))
    msg = str(info.value)
    assert str(csv) in msg
    assert "line 3" in msg
    assert "cn" in msg
    assert "abc" in msg


def test_coefficient_table_error_line_counts_blank_lines(tmp_path):
    """The line named in the error is the file's physical line, blank lines included."""
    csv = tmp_path / "bad_after_blank.csv"
    # line 1 header, 2 data, 3 blank, 4 data, 5 bad cell in column cy
    csv.write_text("angle;cx;cy;cn\n0;-0.7;0;0\n\n90;0;0.9;0\n180;0.7;x;0\n", encoding="utf-8")
    with pytest.raises(InputError) as info:
        CoefficientTable.from_csv(str(csv))
    msg = str(info.value)
    assert str(csv) in msg
    assert "line 5" in msg
    assert "cy" in msg


def test_wave_drift_table_reproduces_level1_and_interpolates_tp(round_hull, tmp_path):
    """A Level 2 drift table (per Hs², at two periods) holding the Level 1 values gives the Level 1
    load at its grid points and Tp-interpolates linearly between them."""
    from static_tool.loads import WaveDriftTable, wave_drift_load_l1

    angles = np.arange(0.0, 360.0, 15.0)
    rows = ["angle;tp;fx;fy;mz"]
    for tp in (6.0, 10.0):
        per_hs2 = wave_drift_load_l1(round_hull, 1.0, tp, np.deg2rad(angles))
        rows += [f"{a:g};{tp:g};{f[0]:.12g};{f[1]:.12g};{f[2]:.12g}" for a, f in zip(angles, per_hs2)]
    (tmp_path / "drift.csv").write_text("\n".join(rows) + "\n")
    table = WaveDriftTable.from_csv(str(tmp_path / "drift.csv"))
    beta = np.deg2rad(angles)
    assert np.allclose(table.load(3.0, 6.0, beta), wave_drift_load_l1(round_hull, 3.0, 6.0, beta), rtol=1e-9, atol=1e-6)
    mid = 0.5 * (wave_drift_load_l1(round_hull, 3.0, 6.0, beta) + wave_drift_load_l1(round_hull, 3.0, 10.0, beta))
    assert np.allclose(table.load(3.0, 8.0, beta), mid, rtol=1e-9, atol=1e-6)
    assert np.all(table.load(0.0, 8.0, beta) == 0.0)
    (tmp_path / "holes.csv").write_text("\n".join(rows[:-1]) + "\n")
    with pytest.raises(InputError, match="full grid"):
        WaveDriftTable.from_csv(str(tmp_path / "holes.csv"))


def _drift_rows(tps, angles):
    """A synthetic drift table whose value tells where it came from: fx = 1000 + angle, fy = tp,
    mz = angle · tp (per Hs²)."""
    return ["angle;tp;fx;fy;mz"] + [f"{a:g};{tp:g};{1000.0 + a:g};{tp:g};{a * tp:g}" for tp in tps for a in angles]


def test_wave_drift_table_interpolation_by_hand(tmp_path):
    """Three periods, 30° steps: linear in Tp between the two rows around it (here the 2nd and 3rd),
    held at the end rows outside the range, periodic in angle across 360°/0°, times Hs²; a table
    with a single period holds at every Tp; Hs = 0 is no load."""
    from static_tool.loads import WaveDriftTable

    angles = np.arange(0.0, 360.0, 30.0)
    path = tmp_path / "drift.csv"
    path.write_text("\n".join(_drift_rows((6.0, 8.0, 12.0), angles)) + "\n")
    table = WaveDriftTable.from_csv(str(path))
    assert table.source == str(path)
    b = np.deg2rad([60.0, 345.0])

    def at(tp: float) -> np.ndarray:  # fx, fy, mz per Hs² at 60° and at 345° (between 330° and 0°)
        return np.array([[1060.0, tp, 60.0 * tp], [0.5 * (1330.0 + 1000.0), tp, 0.5 * 330.0 * tp]])

    assert table.load(1.0, 10.0, b) == pytest.approx(at(10.0))          # w = 0.5 between 8 and 12 s
    assert table.load(2.0, 7.0, b) == pytest.approx(4.0 * at(7.0))
    assert table.load(1.0, 3.0, b) == pytest.approx(at(6.0))            # below the table: its first row
    assert table.load(1.0, 20.0, b) == pytest.approx(at(12.0))          # above: its last
    assert table.load(1.0, 8.0, 0.5 * b[:1]).shape == (1, 3)
    assert np.array_equal(table.load(0.0, 10.0, b), np.zeros((2, 3)))
    single = tmp_path / "single.csv"
    single.write_text("\n".join(_drift_rows((9.0,), angles)) + "\n")
    assert WaveDriftTable.from_csv(str(single)).load(1.0, 4.0, b) == pytest.approx(at(9.0))


def test_wave_drift_table_errors_name_the_file_the_rows_and_their_count(tmp_path):
    from static_tool.loads import WaveDriftTable

    angles = (0.0, 90.0, 180.0, 270.0)
    rows = _drift_rows((6.0, 8.0), angles)
    for name, text, reason in (("holes", rows[:-1], "full grid"), ("dup", rows[:-1] + [rows[1]], "duplicate")):
        path = tmp_path / f"{name}.csv"
        path.write_text("\n".join(text) + "\n")
        with pytest.raises(InputError, match=reason) as info:
            WaveDriftTable.from_csv(str(path))
        assert info.value.source == str(path) and info.value.field == "<rows>" and info.value.value == len(text) - 1


def test_coefficient_table_is_periodic_across_north(tmp_path):
    """Between the last tabulated angle (330°) and 360° = 0° the coefficients are interpolated
    linearly towards the 0° row."""
    path = tmp_path / "wind.csv"
    path.write_text("angle;cx;cy;cn\n" + "\n".join(f"{a};{a / 100};{-a / 100};{a / 1000}" for a in range(0, 360, 30)) + "\n")
    c = CoefficientTable.from_csv(str(path)).coefficients(np.deg2rad([345.0, 15.0]))
    assert c == pytest.approx(np.array([[1.65, -1.65, 0.165], [0.15, -0.15, 0.015]]))


def test_current_table_holding_the_level1_coefficients_gives_the_level1_current(round_hull, tmp_path):
    """Level 2 current table, normalised as Fx = q·B·T·cx, Fy = q·A_L,c·cy, Mz = q·A_L,c·Lpp·cn,
    holding the Level 1 coefficients (§3.2): the Level 1 current load at its angles."""
    h = round_hull
    lines = ["angle;cx;cy;cn"]
    for deg in range(0, 360, 10):
        b = math.radians(deg)
        d = b if b <= math.pi else 2 * math.pi - b
        cy = 0.6 * math.sin(b)
        lever = min(max(0.4 * (1 - 2 * d / math.pi), -0.2), 0.25)
        lines.append(f"{deg};{-0.07 * math.cos(b)!r};{cy!r};{cy * (h.x_lateral_current_m / h.lpp_m + lever)!r}")
    (tmp_path / "current.csv").write_text("\n".join(lines) + "\n")
    model = LoadModel(h, current_table=CoefficientTable.from_csv(str(tmp_path / "current.csv")))
    betas = np.radians(np.arange(0.0, 360.0, 10.0))
    got = model.loads(Environment(wind_speed_m_s=0.0, hs_m=0.0, tp_s=0.0, current_m_s=1.3), betas).current
    np.testing.assert_allclose(got, current_load_l1(h, 1.3, betas), rtol=1e-9, atol=1e-6)


def test_each_component_comes_from_beta_plus_its_own_offset(round_hull):
    """Non-collinear environments (Level 2-site): wind, current and waves come from β plus their
    own offsets (Environment's docstring)."""
    beta = np.radians([0.0, 70.0, 200.0])
    offsets = dict(wind_offset_rad=math.radians(20.0), current_offset_rad=math.radians(-35.0),
                   waves_offset_rad=math.radians(50.0))
    env = Environment(wind_speed_m_s=12.0, hs_m=2.0, tp_s=8.0, current_m_s=0.8, **offsets)
    got = LoadModel(round_hull).loads(env, beta)
    np.testing.assert_allclose(got.wind, wind_load_l1(round_hull, 12.0, beta + offsets["wind_offset_rad"]), rtol=1e-12)
    np.testing.assert_allclose(got.current, current_load_l1(round_hull, 0.8, beta + offsets["current_offset_rad"]),
                               rtol=1e-12)
    np.testing.assert_allclose(got.waves, wave_drift_load_l1(round_hull, 2.0, 8.0, beta + offsets["waves_offset_rad"]),
                               rtol=1e-12)

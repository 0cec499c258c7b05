"""Capability sweeps: symmetry, failures, factors, scaling, levels and notation."""

from __future__ import annotations

import dataclasses
import math
import shutil

import numpy as np
import pytest

from static_tool import CapabilityOptions, build_regions, builtin_vessel_path, capability, load_vessel
from static_tool.environment import Site, dp_environment
from static_tool.errors import InputError
from static_tool.sweep import CaseEvaluator, load_model_for

RES = CapabilityOptions().fraction_resolution


@pytest.fixture(scope="module")
def rv_all():
    """RV Level 1 with every failure case (single thrusters, groups, worst)."""
    return capability(load_vessel(builtin_vessel_path("rescue_vessel")), CapabilityOptions(failure="all"))


def test_symmetric_vessel_gives_mirror_symmetric_capability(rv_all) -> None:
    """The RV is port/starboard symmetric: capability from β equals capability from 360° − β."""
    intact = rv_all.cases["intact"]
    deg = intact.directions_deg
    mirror = [int(np.argmin(np.abs((360.0 - d) % 360.0 - deg))) for d in deg]
    assert np.array_equal(intact.dp_numbers, intact.dp_numbers[mirror])
    assert np.allclose(intact.fractions, intact.fractions[mirror], atol=2 * RES)
    assert np.allclose(intact.power_utilisation, intact.power_utilisation[mirror], rtol=1e-3, equal_nan=True)


def test_failure_never_increases_capability(rv_all) -> None:
    """Losing thrusters can only lower the DP number and the continuous capability."""
    intact = rv_all.cases["intact"]
    assert len(rv_all.cases) == 1 + 5 + 2 + 1
    for name, case in rv_all.cases.items():
        if name == "intact":
            continue
        assert np.all(case.dp_numbers <= intact.dp_numbers), name
        assert np.all(case.fractions <= intact.fractions + RES), name


def test_worst_case_is_the_minimum_over_the_failure_groups(rv_all) -> None:
    """`worst` is the per-direction minimum over the redundancy-group failures (DNV §2.4.7)."""
    groups = [rv_all.cases[g.name] for g in rv_all.vessel.failure_groups]
    expect = np.min([g.dp_numbers for g in groups], axis=0)
    worst = rv_all.cases["worst"]
    assert worst.name == "worst" and set(worst.worst_of) == {g.name for g in groups}
    assert np.array_equal(worst.dp_numbers, expect)
    # its power polar: per direction the largest utilisation of the groups (NaN where one cannot
    # hold the power DP number), and the allocation shown is that case's
    power = np.array([g.power_utilisation for g in groups])
    want = np.where(np.isnan(power).any(axis=0), np.nan, np.nanmax(np.nan_to_num(power, nan=-1.0), axis=0))
    assert np.array_equal(worst.power_utilisation, want, equal_nan=True)
    for k in range(len(worst.directions)):
        top = max(groups, key=lambda g: np.nan_to_num(g.power_utilisation[k], nan=np.inf))
        assert worst.power_allocations[k] is top.power_allocations[k]


def test_notation_follows_its_definition(rv_all) -> None:
    """L1(A, B, C, D): A/C the minimum within ±30° of the bow, B/D over 360°, intact / worst."""
    a, b, c, d = rv_all.notation
    intact, worst = rv_all.cases["intact"], rv_all.cases["worst"]
    deg = intact.directions_deg
    bow = (deg >= 330) | (deg <= 30)
    assert (a, b) == (intact.dp_numbers[bow].min(), intact.dp_numbers.min())
    assert (c, d) == (worst.dp_numbers[bow].min(), worst.dp_numbers.min())
    assert a >= b and c >= d and c <= a and d <= b
    assert rv_all.notation_text == f"DP capability-L1({a}, {b}, {c}, {d})"


def test_dp_number_is_last_before_first_failure(rv_all) -> None:
    """The fraction lies in [DP, DP+1) and the DP number's own environment holds."""
    intact = rv_all.cases["intact"]
    for d in intact.directions:
        assert d.dp_number <= d.fraction < d.dp_number + 1 or d.fraction == 11.0
        assert d.allocation.feasible
        assert d.environment == dp_environment(d.dp_number)


def test_larger_dynamic_factor_never_helps() -> None:
    """f_dyn > 1 (or the DNV allowance on) can only lower capability."""
    v = load_vessel(builtin_vessel_path("msv"))
    base = capability(v, CapabilityOptions(dnv_allowance=False)).cases["intact"]
    dnv = capability(v, CapabilityOptions()).cases["intact"]
    harsh = capability(v, CapabilityOptions(f_dyn=1.5)).cases["intact"]
    assert np.all(dnv.fractions <= base.fractions + RES)
    assert np.all(harsh.fractions <= dnv.fractions + RES)
    assert np.any(harsh.dp_numbers < base.dp_numbers)


def test_model_scale_file_gives_full_scale_capability() -> None:
    """msv_1to36 is msv Froude-scaled: the same DP numbers; loads scale with ρ ratio·36³ (·36 for
    the moment), power with ρ ratio·36^3.5 and wind speed with √36."""
    full = capability(load_vessel(builtin_vessel_path("msv"))).cases["intact"]
    model_vessel = load_vessel(builtin_vessel_path("msv_1to36"))
    model = capability(model_vessel).cases["intact"]
    assert np.array_equal(full.dp_numbers, model.dp_numbers)
    f = model_vessel.force_scale
    for a, b in zip(full.directions, model.directions):
        assert np.allclose(a.allocation.demand, b.allocation.demand * [f, f, 36 * f], rtol=2e-4, atol=1.0)
        assert b.allocation.total_power_kw * model_vessel.power_scale == pytest.approx(a.allocation.total_power_kw,
                                                                                     rel=2e-3, abs=1e-3)
        assert b.limiting_wind_m_s == pytest.approx(a.limiting_wind_m_s / 6.0)


def test_level2_table_equal_to_level1_formula_changes_nothing(tmp_path) -> None:
    """A Level 2 wind table holding the Level 1 coefficients reproduces Level 1 exactly."""
    src = builtin_vessel_path("rescue_vessel").read_text()
    ang = np.arange(0, 360, 5.0)
    h = load_vessel(builtin_vessel_path("rescue_vessel")).hull
    d = np.where(ang <= 180, ang, 360 - ang)
    lever = (h.x_lateral_wind_m + 0.3 * (1 - 2 * d / 180) * h.lpp_m) / h.lpp_m
    cy = 0.9 * np.sin(np.deg2rad(ang))
    rows = "\n".join(f"{a:g};{-0.7 * np.cos(np.deg2rad(a)):.15g};{y:.15g};{y * lv:.15g}" for a, y, lv in zip(ang, cy, lever))
    (tmp_path / "wind.csv").write_text("angle;cx;cy;cn\n" + rows + "\n")
    (tmp_path / "rv.yaml").write_text(src + "\nlevel2:\n  wind: wind.csv\n")
    v2 = load_vessel(tmp_path / "rv.yaml")
    dirs = tuple(float(a) for a in range(0, 360, 30))
    l1 = capability(v2, CapabilityOptions(level="1", directions_deg=dirs)).cases["intact"]
    l2 = capability(v2, CapabilityOptions(level="2", directions_deg=dirs)).cases["intact"]
    assert np.array_equal(l1.dp_numbers, l2.dp_numbers)
    assert np.allclose(l1.fractions, l2.fractions, atol=RES)


def test_site_at_a_dp_condition_agrees_with_level1() -> None:
    """A site equal to Table 2-1 row 5 holds wherever Level 1 holds DP 5, and its factor
    brackets the Level 1 result: factor ≥ 1 ⇔ the site holds."""
    v = load_vessel(builtin_vessel_path("rescue_vessel"))
    e = dp_environment(5)
    dirs = tuple(float(a) for a in range(0, 360, 20))
    site = Site("DP 5", e.wind_speed_m_s, e.hs_m, e.tp_s, e.current_m_s, dirs)
    s = capability(v, CapabilityOptions(level="2-site", site=site, directions_deg=dirs)).cases["intact"]
    l1 = capability(v, CapabilityOptions(directions_deg=dirs)).cases["intact"]
    for a, b in zip(l1.directions, s.directions):
        assert b.holds == (b.fraction >= 1.0)
        if a.dp_number >= 5:
            assert b.holds
        if a.dp_number < 4:
            assert not b.holds
    assert capability(v, CapabilityOptions(level="2-site", site=site, directions_deg=dirs)).notation is None


def test_options_reject_bad_values() -> None:
    """Level, site and factors are validated with the field named."""
    from static_tool import InputError

    with pytest.raises(InputError, match="level"):
        CapabilityOptions(level="3")
    with pytest.raises(InputError, match="site"):
        CapabilityOptions(level="2-site")
    with pytest.raises(InputError, match="f_dyn"):
        CapabilityOptions(f_dyn=float("nan"))
    with pytest.raises(InputError, match="failure"):
        capability(load_vessel(builtin_vessel_path("msv")), dataclasses.replace(CapabilityOptions(), failure="Thr9"))


def test_level2_measured_thrust_and_loss_table(tmp_path) -> None:
    """Level 2 thruster data: a measured bollard pull replaces the nominal thrust (capacity scales
    with it) and a flat loss table of 1.0 removes the skeg loss; Level 1 ignores both."""
    from static_tool import build_region

    src = builtin_vessel_path("msv").read_text()
    shutil.copy(builtin_vessel_path("msv").parent / "msv_wind_coefficients.csv", tmp_path)
    (tmp_path / "flat.csv").write_text("angle;factor\n0;1.0\n180;1.0\n")
    extra = "    thrust_n: 300000\n    loss_table: flat.csv\n"
    src = src.replace("    brake_power_kw: 2250\n", "    brake_power_kw: 2250\n" + extra, 1)
    (tmp_path / "msv.yaml").write_text(src)
    v = load_vessel(tmp_path / "msv.yaml").full_scale()
    l1 = build_region(v, 0, level=1)
    l2 = build_region(v, 0, level=2)
    assert l2.forward_n == pytest.approx(300000 * 0.9)
    assert l1.forward_n != pytest.approx(l2.forward_n)
    skeg_angle = np.deg2rad(115.7)
    assert float(l1.loss_factor(skeg_angle)) < 0.5
    assert float(l2.loss_factor(skeg_angle)) == pytest.approx(1.0)


def _four_azimuths(z_m: float):
    """Four identical open azimuths (D 2 m, 1000 kW) at height ``z_m`` above the base line of the
    §9.1 round hull (draft 6 m), no skegs: the same β_vent for all four."""
    from static_tool import vessel_from_mapping

    hull = {"lpp_m": 80.0, "breadth_m": 18.0, "draft_m": 6.0, "los_m": 86.0, "x_los_m": -1.0, "bow_angle_deg": 23.0,
            "c_wl_aft": 0.9, "frontal_wind_area_m2": 200.0, "lateral_wind_area_m2": 800.0, "x_lateral_wind_m": 5.0,
            "lateral_current_area_m2": 490.0, "x_lateral_current_m": -1.5}
    return vessel_from_mapping({"name": f"four azimuths at z {z_m} m", "hull": hull, "thrusters": [
        {"name": f"A{i}", "type": "azimuth", "propeller": "open", "x_m": x, "y_m": y, "z_m": z_m, "diameter_m": 2.0,
         "brake_power_kw": 1000.0} for i, (x, y) in enumerate(((-30, 5), (-30, -5), (30, 5), (30, -5)))]})


def _phi(x: float) -> float:
    return 0.5 * math.erfc(-x / math.sqrt(2.0))


def test_ventilation_lowers_the_site_factor_by_the_square_root_of_beta_vent() -> None:
    """A calm site (Hs 0: only the propeller-loading term of §3.9.4 is left, the same at every
    factor) in wind and current, whose loads grow as factor². Four equal azimuths at 4 m above the
    base line ventilate by β (reference §4.2, by hand below), every region shrinks by β, so the
    largest factor held shrinks by √β against the same vessel with its azimuths on the base line
    (β = 1 to double precision). The calm beam case held by the deep units is lost by the shallow."""
    t_nom = 800.0 * (2.0 * 1000.0 * 0.93) ** (2.0 / 3.0)  # η1 open azimuth, η_M 0.93 (Tables 3-1, 3-4)
    sigma = 0.25 * max(math.sqrt(t_nom / 2.0**3) / 15.2 - 1.0, 0.0)
    beta_deep, beta_shallow = (_phi(2.0 * 2.0 * (6.0 - z) / 2.0 - 1.5 * sigma) for z in (0.0, 4.0))
    assert beta_deep == 1.0 and 0.85 < beta_shallow < 0.95
    dirs = (0.0, 60.0, 90.0, 150.0)
    site = Site("calm, windy", 20.0, 0.0, 0.0, 1.0, dirs)
    opts = CapabilityOptions(level="2-site", site=site, directions_deg=dirs, fraction_resolution=1e-4)
    deep = capability(_four_azimuths(0.0), opts).cases["intact"]
    shallow = capability(_four_azimuths(4.0), opts).cases["intact"]
    assert np.all(deep.fractions > 0.5) and np.all(deep.fractions < opts.max_site_factor)
    assert shallow.fractions == pytest.approx(math.sqrt(beta_shallow) * deep.fractions, abs=3e-4)
    beam = dirs.index(90.0)
    assert deep.directions[beam].holds and not shallow.directions[beam].holds


def test_a_model_scale_site_is_froude_scaled_to_full_scale() -> None:
    """Site files are written at the vessel's scale λ: speeds × √λ, Hs × λ, Tp × √λ; the site
    factor multiplies wind, current and Hs (not Tp); the offsets come in radians."""
    site = Site("tank", 2.0, 0.04, 0.92, 0.03, (0.0,), wind_offset_deg=10.0, current_offset_deg=-20.0,
                waves_offset_deg=30.0)
    env = site.environment(36.0)
    assert (env.wind_speed_m_s, env.hs_m, env.tp_s, env.current_m_s) == pytest.approx((12.0, 1.44, 5.52, 0.18))
    assert (env.wind_offset_rad, env.current_offset_rad, env.waves_offset_rad) == \
        pytest.approx((math.radians(10.0), math.radians(-20.0), math.radians(30.0)))
    half = site.environment(36.0, 0.5)
    assert (half.wind_speed_m_s, half.hs_m, half.tp_s, half.current_m_s) == pytest.approx((6.0, 0.72, 5.52, 0.09))


# ---------------------------------------------------------------------------------------------
# What-if switches (issue 16) and the notation's bow directions


def _switched(vessel, **off):
    return dataclasses.replace(vessel, interactions=dataclasses.replace(vessel.interactions, **off))


def test_switches_take_out_exactly_their_loss() -> None:
    """flushing off: no §3.11.3 sector left (the RV's azimuths flush each other by default);
    dead_flushing off: no §3.11.4 loss on a working unit beside a dead one; skeg_loss off: no
    Table 3-7/3-8 loss. Everything else in the region stays as it was."""
    rv = load_vessel(builtin_vessel_path("rescue_vessel")).full_scale()
    base = build_regions(rv)
    assert any(s.name.startswith("flushes") for r in base for s in r.sectors)
    no_flush = build_regions(_switched(rv, flushing=False))
    assert not any(s.name.startswith("flushes") for r in no_flush for s in r.sectors)
    assert [[loss.name for loss in r.losses] for r in no_flush] == [[loss.name for loss in r.losses] for r in base]
    dead = frozenset({1})
    with_dead = build_regions(rv, dead)
    assert any(loss.name.startswith("flushes dead") for loss in with_dead[0].losses)
    no_dead = build_regions(_switched(rv, dead_flushing=False), dead)
    assert not any(loss.name.startswith("flushes dead") for r in no_dead for loss in r.losses)
    assert [r.sectors for r in no_dead] == [r.sectors for r in with_dead]
    skeg = [r for r in base if any(loss.name.startswith("skeg") for loss in r.losses)]
    assert skeg, "the RV has a skeg loss"
    assert not any(loss.name.startswith("skeg") for r in build_regions(_switched(rv, skeg_loss=False))
                   for loss in r.losses)


def test_ventilation_switch_sets_beta_vent_to_one_and_can_only_raise_capability() -> None:
    rv = load_vessel(builtin_vessel_path("rescue_vessel"))
    opts = CapabilityOptions(directions_deg=(0.0, 60.0, 90.0, 180.0))
    full = rv.full_scale()
    ev_on = CaseEvaluator(full, frozenset(), opts, load_model_for(full, "1"))
    ev_off = CaseEvaluator(_switched(full, ventilation=False), frozenset(), opts, load_model_for(full, "1"))
    _, vent_on, _ = ev_on.demand(dp_environment(8), math.radians(90.0))
    _, vent_off, _ = ev_off.demand(dp_environment(8), math.radians(90.0))
    assert np.sum(vent_on < 1.0) >= 8 and np.all(vent_off == 1.0)
    on = capability(rv, opts).cases["intact"]
    off = capability(_switched(rv, ventilation=False), opts).cases["intact"]
    assert np.all(off.fractions >= on.fractions) and np.any(off.fractions > on.fractions)


def test_notation_needs_a_direction_near_the_bow() -> None:
    """The notation's A and C are minima within ±30° of the bow: without such a direction it is an
    error naming the directions (it used to fall back to the overall minimum in silence); a
    sweep that asks for no notation runs."""
    with pytest.raises(InputError) as exc:
        CapabilityOptions(directions_deg=(90.0, 180.0, 270.0))
    assert exc.value.field == "directions_deg" and "30 deg of the bow" in str(exc.value)
    CapabilityOptions(directions_deg=(335.0, 180.0))
    CapabilityOptions(level="2", directions_deg=(90.0,))
    res = capability(load_vessel(builtin_vessel_path("rescue_vessel")),
                     CapabilityOptions(directions_deg=(90.0,), notation=False))
    assert res.notation is None and res.notation_text == "n/a (no notation asked for)"

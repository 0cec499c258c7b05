"""DNV quality indicators (§8.1, Eqs. 8.1–8.7): hand-computed series, wrap, build-up, online = batch."""

from __future__ import annotations

import math

import numpy as np
import pytest

from dp_nodes.config.sections import read_evaluation
from dp_nodes.core.indicators import IndicatorParams, IndicatorState, accumulate, indicators
from static_tool.errors import InputError

T = np.array([0.0, 1.0, 2.0, 3.0, 4.0])
ETA = np.array([[0.1, 0.0, 0.0],        # before the build-up ends (start_s = 1): not evaluated
                [0.03, 0.04, 0.01],     # r = 0.05, Δψ = 0.01
                [0.0, 0.0, -0.02],      # r = 0,    Δψ = −0.02
                [0.06, -0.08, 0.03],    # r = 0.1,  Δψ = 0.03
                [0.0, 0.0, 0.0]])       # r = 0,    Δψ = 0
THRUST = np.array([[9.0, 9.0], [1.0, 2.0], [3.0, -4.0], [5.0, 6.0], [7.0, 8.0]])   # |T| is used
POWER = np.array([[9.0, 9.0], [1.0, 1.0], [2.0, 2.0], [3.0, 3.0], [4.0, 4.0]])

LIMITS = {"radius_limit_m": 0.14, "heading_limit_rad": math.radians(3.0)}  # the stand's, Table 7.3


def test_hand_computed_series() -> None:
    p = IndicatorParams(np.zeros(3), **LIMITS, start_s=1.0, max_total_power_w=20.0)
    ind = indicators(T, ETA, p, THRUST, POWER)
    assert ind.n_samples == 4 and ind.duration_s == 3.0
    assert ind.radius_max_m == pytest.approx(0.1)
    assert ind.heading_error_max_rad == pytest.approx(0.03)
    assert ind.rms_radius_m == pytest.approx(math.sqrt((0.05**2 + 0.1**2) / 4))          # 0.0559017
    assert ind.rms_heading_error_rad == pytest.approx(math.sqrt((1e-4 + 4e-4 + 9e-4) / 4))  # 0.0187083
    assert ind.mean_thrust_n.tolist() == pytest.approx([4.0, 5.0])
    assert ind.total_thrust_n == pytest.approx(9.0)
    assert ind.mean_power_w.tolist() == pytest.approx([2.5, 2.5])
    assert ind.power_ratio_percent == pytest.approx(25.0)
    assert ind.position_kept and ind.heading_kept and ind.within_limits
    assert ind.radius_m == 0.0 and ind.heading_error_rad == 0.0


def test_limits_decide_kept_or_failed() -> None:
    eta = ETA.copy()
    eta[3, 2] = math.radians(3.5)
    ind = indicators(T, eta, IndicatorParams(np.zeros(3), **LIMITS, start_s=1.0))
    assert ind.position_kept and not ind.heading_kept and not ind.within_limits
    eta[2, :2] = [0.1, 0.1]  # r = 0.141 > 0.14 m
    ind = indicators(T, eta, IndicatorParams(np.zeros(3), **LIMITS, start_s=1.0))
    assert not ind.position_kept
    # the build-up is excluded: the same excursion before start_s does not count
    ind = indicators(T, eta, IndicatorParams(np.zeros(3), **LIMITS, start_s=3.5))
    assert ind.n_samples == 1 and ind.within_limits


def test_heading_deviation_wraps() -> None:
    ref = np.array([0.5, -0.5, math.pi - 0.01])
    ind = indicators([0.0], [[0.5, -0.5, -math.pi + 0.01]], IndicatorParams(ref, **LIMITS))
    assert ind.heading_error_max_rad == pytest.approx(0.02, abs=1e-12)
    assert ind.heading_error_rad == pytest.approx(0.02, abs=1e-12)


def test_online_accumulator_equals_the_batch_result() -> None:
    rng = np.random.default_rng(2)
    n = 300
    t = np.arange(n) * 0.1
    eta = np.column_stack([0.05 * rng.standard_normal(n), 0.05 * rng.standard_normal(n),
                           math.pi + 0.03 * rng.standard_normal(n)])
    thrust = np.abs(rng.normal(1.0, 0.3, (n, 4)))
    power = rng.uniform(0.0, 5.0, (n, 4))
    p = IndicatorParams(np.array([0.0, 0.0, math.pi]), **LIMITS, start_s=5.0, max_total_power_w=27.0)
    state = IndicatorState.initial(4)
    fields = ("radius_m", "heading_error_rad", "radius_max_m", "heading_error_max_rad", "rms_radius_m",
              "rms_heading_error_rad", "total_thrust_n", "power_ratio_percent", "duration_s")
    for k in range(n):
        live, state = accumulate(state, t[k], eta[k], p, thrust[k], power[k])
        batch = indicators(t[: k + 1], eta[: k + 1], p, thrust[: k + 1], power[: k + 1])
        assert live.n_samples == batch.n_samples
        assert live.within_limits == batch.within_limits
        for f in fields:
            a, b = getattr(live, f), getattr(batch, f)
            assert (math.isnan(a) and math.isnan(b)) or abs(a - b) <= 1e-12 * max(1.0, abs(b)), (k, f, a, b)
        assert np.allclose(live.mean_thrust_n, batch.mean_thrust_n, rtol=1e-12, atol=1e-12, equal_nan=True)
    assert live.n_samples == n - 50


def test_no_samples_yet() -> None:
    p = IndicatorParams(np.zeros(3), **LIMITS, start_s=10.0)
    live, state = accumulate(IndicatorState.initial(), 0.5, [0.02, 0.0, 0.0], p)
    assert live.n_samples == 0 and math.isnan(live.radius_max_m) and live.within_limits
    assert live.radius_m == pytest.approx(0.02) and state.n == 0


def test_from_mapping() -> None:
    p = read_evaluation({"radius_limit_m": 5.0, "heading_limit_deg": 3.0, "start_s": 60.0}, "s.yaml",
                                     "evaluation", [0.0, 0.0, 0.0])
    assert p.radius_limit_m == 5.0 and p.heading_limit_rad == pytest.approx(math.radians(3.0)) and p.start_s == 60.0
    with pytest.raises(InputError) as exc:
        read_evaluation({"start_s": -1.0}, "s.yaml", "evaluation", [0.0, 0.0, 0.0])
    assert exc.value.field == "evaluation.start_s"


def test_the_reference_is_subtracted_on_every_axis() -> None:
    """The hand-computed series moved by a reference (x, y, ψ) away from the origin gives the same
    indicators, batch and online (Eqs. 8.1–8.2 measure from the reference)."""
    ref = np.array([0.5, -0.3, 1.0])
    p = IndicatorParams(ref, **LIMITS, start_s=1.0, max_total_power_w=20.0)
    base = indicators(T, ETA, IndicatorParams(np.zeros(3), **LIMITS, start_s=1.0, max_total_power_w=20.0), THRUST, POWER)
    moved = indicators(T, ETA + ref, p, THRUST, POWER)
    state = IndicatorState.initial()
    for k in range(len(T)):
        live, state = accumulate(state, T[k], ETA[k] + ref, p, THRUST[k], POWER[k])
        assert live.radius_m == pytest.approx(math.hypot(ETA[k, 0], ETA[k, 1]), abs=1e-12)
        assert live.heading_error_rad == pytest.approx(ETA[k, 2], abs=1e-12)
    for ind in (moved, live):
        assert ind.radius_max_m == pytest.approx(base.radius_max_m, abs=1e-12) == pytest.approx(0.1)
        assert ind.heading_error_max_rad == pytest.approx(0.03, abs=1e-12)
        assert ind.rms_radius_m == pytest.approx(base.rms_radius_m, abs=1e-12)
        assert ind.rms_heading_error_rad == pytest.approx(base.rms_heading_error_rad, abs=1e-12)
        assert ind.mean_thrust_n.tolist() == pytest.approx([4.0, 5.0]) and ind.power_ratio_percent == pytest.approx(25.0)


def test_a_deviation_exactly_at_the_limit_is_kept() -> None:
    """The limits are inclusive: r_max and |Δψ|max (0.1 m, 0.03 rad to round-off) exactly at them
    are kept, the next float below them is not."""
    first = indicators(T, ETA, IndicatorParams(np.zeros(3), **LIMITS, start_s=1.0))
    r_max, dpsi_max = first.radius_max_m, first.heading_error_max_rad
    assert r_max == pytest.approx(0.1) and dpsi_max == pytest.approx(0.03)
    at = indicators(T, ETA, IndicatorParams(np.zeros(3), radius_limit_m=r_max, heading_limit_rad=dpsi_max, start_s=1.0))
    assert at.position_kept and at.heading_kept
    below = IndicatorParams(np.zeros(3), radius_limit_m=math.nextafter(r_max, 0.0),
                            heading_limit_rad=math.nextafter(dpsi_max, 0.0), start_s=1.0)
    ind = indicators(T, ETA, below)
    assert not ind.position_kept and not ind.heading_kept


def test_without_thrusters_or_samples_the_optional_indicators_are_empty() -> None:
    """No thrust given: no per-thruster means, total thrust 0, no power ratio; no evaluated sample
    (batch or online): count and duration 0, every statistic NaN with one entry per thruster;
    no sample at all: the latest deviation is NaN too."""
    p = IndicatorParams(np.zeros(3), **LIMITS, start_s=1.0, max_total_power_w=20.0)
    ind = indicators(T, ETA, p)
    assert ind.mean_thrust_n.shape == (0,) and ind.mean_power_w.shape == (0,)
    assert ind.total_thrust_n == 0.0 and math.isnan(ind.power_ratio_percent)
    ind = indicators(T, ETA, IndicatorParams(np.zeros(3), **LIMITS, start_s=1.0), THRUST, POWER)
    assert ind.total_thrust_n == pytest.approx(9.0) and math.isnan(ind.power_ratio_percent)  # no installed power given
    late = IndicatorParams(np.zeros(3), **LIMITS, start_s=10.0)
    state = IndicatorState.initial()
    for k in range(len(T)):
        live, state = accumulate(state, T[k], ETA[k], late, THRUST[k], POWER[k])
    for ind in (indicators(T, ETA, late, THRUST, POWER), live):
        assert ind.n_samples == 0 and ind.duration_s == 0.0 and ind.within_limits
        assert math.isnan(ind.radius_max_m) and math.isnan(ind.rms_radius_m) and math.isnan(ind.total_thrust_n)
        assert ind.mean_thrust_n.shape == ind.mean_power_w.shape == (2,)
        assert np.all(np.isnan(ind.mean_thrust_n)) and np.all(np.isnan(ind.mean_power_w))
        assert ind.radius_m == 0.0 and ind.heading_error_rad == 0.0  # the last sample, at the reference
    none = indicators(np.zeros(0), np.zeros((0, 3)), late)
    assert none.n_samples == 0 and math.isnan(none.radius_m) and math.isnan(none.heading_error_rad)


@pytest.mark.parametrize("given", ["thrust and power", "thrust", "neither"])
def test_online_from_a_fresh_state_takes_the_thruster_count_of_the_first_sample(given: str) -> None:
    """IndicatorState.initial() without a thruster count (as the controller node starts it): the
    first sample's thrust fixes the count, and the result equals the batch one."""
    thrust = THRUST if given != "neither" else None
    power = POWER if given == "thrust and power" else None
    p = IndicatorParams(np.zeros(3), **LIMITS, start_s=1.0, max_total_power_w=20.0)
    state = IndicatorState.initial()
    for k in range(len(T)):
        live, state = accumulate(state, T[k], ETA[k], p, None if thrust is None else thrust[k],
                                 None if power is None else power[k])
    batch = indicators(T, ETA, p, thrust, power)
    assert live.n_samples == batch.n_samples == 4 and live.duration_s == batch.duration_s == 3.0
    assert live.mean_thrust_n.tolist() == pytest.approx(batch.mean_thrust_n.tolist())
    assert live.mean_power_w.tolist() == pytest.approx(batch.mean_power_w.tolist())
    assert live.total_thrust_n == pytest.approx(batch.total_thrust_n)
    assert (math.isnan(live.power_ratio_percent) and math.isnan(batch.power_ratio_percent)) or \
        live.power_ratio_percent == pytest.approx(batch.power_ratio_percent)


def test_the_reference_is_kept_as_a_read_only_array() -> None:
    ref = [0.5, -0.3, 1.0]
    p = IndicatorParams(ref, **LIMITS)
    ref[0] = 9.0  # the caller's list changes; the parameters do not
    assert isinstance(p.eta_ref_tank, np.ndarray) and p.eta_ref_tank.tolist() == [0.5, -0.3, 1.0]
    with pytest.raises(ValueError):
        p.eta_ref_tank[0] = 1.0

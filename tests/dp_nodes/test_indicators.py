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

"""Both control-computer allocators deliver the demanded moment by the hand formula
Mz = Σ (x_i·Ty_i − y_i·Tx_i), positions from the vessel file (not from the allocators' own
balance rows, which a sign error would leave self-consistent)."""

from __future__ import annotations

import numpy as np
import pytest

from dp_nodes.core.dynamic_allocation import AllocatorState, DynamicAllocationParams, DynamicAllocator
from dp_nodes.core.fixed_angle import STAND_ANGLES_DEG, FixedAngleAllocator, FixedAngleParams
from static_tool import builtin_vessel_path, load_vessel

VESSEL = load_vessel(builtin_vessel_path("msv_1to36"))
X = np.array([t.x_m for t in VESSEL.thrusters])
Y = np.array([t.y_m for t in VESSEL.thrusters])
#: demands [N, N, N·m] at model scale with surge, sway and yaw together, all within the 1:36 model's reach
DEMANDS = ([1.0, 0.5, 0.2], [-0.6, 0.3, -0.15], [0.8, -0.7, 0.05], [0.2, 0.1, -0.3])


def moment(tx: np.ndarray, ty: np.ndarray) -> float:
    return float(np.sum(X * ty - Y * tx))


@pytest.mark.parametrize("failed", [None, [False, False, True, False], [True, False, False, False]])
def test_rate_limited_qp_delivers_the_demanded_moment(failed) -> None:
    alloc = DynamicAllocator(VESSEL, DynamicAllocationParams.unlimited(len(VESSEL.thrusters)))
    for demand in DEMANDS:
        res, _ = alloc.step(AllocatorState.zero(len(X)), demand, 0.1, failed=failed)
        assert res.feasible, (demand, res.method)
        assert np.sum(res.tx_n) == pytest.approx(demand[0], abs=1e-7)
        assert np.sum(res.ty_n) == pytest.approx(demand[1], abs=1e-7)
        assert moment(res.tx_n, res.ty_n) == pytest.approx(demand[2], abs=1e-7)
        assert res.tau_allocated[2] == pytest.approx(moment(res.tx_n, res.ty_n), abs=1e-9)


@pytest.mark.parametrize("angles_deg", list(STAND_ANGLES_DEG.values()))
def test_fixed_angle_delivers_the_demanded_moment(angles_deg) -> None:
    """Demands made by hand from non-negative azimuth thrusts and a tunnel thrust along the fixed
    directions are met, with the moment of the hand formula; a demand the angles cannot meet (least
    squares) still reports the hand moment of what it allocates."""
    beta = np.radians([*angles_deg, 90.0, 90.0])
    alloc = FixedAngleAllocator(VESSEL, FixedAngleParams.for_vessel(VESSEL, beta[:2].tolist()))
    rng = np.random.default_rng(4)
    met = 0
    for demand in [*DEMANDS, *([None] * 6)]:
        if demand is None:
            t1, t2, t34 = *rng.uniform(0.0, 2.0, 2), rng.uniform(-1.0, 1.0)
            thrust = np.array([t1, t2, t34 / 2, t34 / 2])
            tx, ty = thrust * np.cos(beta), thrust * np.sin(beta)
            demand = [float(tx.sum()), float(ty.sum()), moment(tx, ty)]
        res = alloc.allocate(demand)
        assert res.tau_allocated[2] == pytest.approx(moment(res.tx_n, res.ty_n), abs=1e-12)
        assert res.tau_allocated[:2] == pytest.approx([np.sum(res.tx_n), np.sum(res.ty_n)], abs=1e-12)
        if res.feasible:
            met += 1
            assert moment(res.tx_n, res.ty_n) == pytest.approx(demand[2], abs=1e-9)
    assert met >= 6

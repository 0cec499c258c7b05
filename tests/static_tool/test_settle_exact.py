"""The exact settlement of a zone combination that ADMM leaves unsettled (QpAllocator._settle_exact,
the active-set QP of least balance miss): against the capacity limit of each combination along a
demand's direction, found by HiGHS' LP (scipy), it verifies every demand 1 % inside the limit,
proves every demand 1 % outside it infeasible with a separating direction, and decides the demand
on the limit itself one way or the other, its answer checked row by row."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import linprog

from static_tool import QpAllocator, build_regions, builtin_vessel_path, load_vessel
from static_tool.allocation import FEASIBILITY_TOL, ventilation_pairs
from static_tool.reference import sample_feasible_demands


def _limit(qp: QpAllocator, k: int, tau: np.ndarray, vent: np.ndarray) -> float:
    """Largest λ with λ·τ deliverable by combination ``k`` (LP over (u, λ))."""
    sub = qp.subproblems[k]
    n2 = 2 * qp.n
    a_eq = [np.hstack([qp.bal, -tau[:, None]])]
    if len(sub.e_all):
        a_eq.append(np.hstack([sub.e_all, np.zeros((len(sub.e_all), 1))]))
    c = np.zeros(n2 + 1)
    c[-1] = -1.0
    res = linprog(c, A_ub=np.hstack([sub.g_all, np.zeros((len(sub.g_all), 1))]),
                  b_ub=sub.h_all * sub.row_ventilation(vent), A_eq=np.vstack(a_eq), b_eq=np.zeros(len(np.vstack(a_eq))),
                  bounds=[(None, None)] * n2 + [(0.0, 10.0)], method="highs-ds")
    assert res.status == 0
    return float(res.x[-1])


def _check_allocation(qp: QpAllocator, k: int, u: np.ndarray, tau: np.ndarray, vent: np.ndarray) -> None:
    sub = qp.subproblems[k]
    over = (sub.g_all @ u - sub.h_all * sub.row_ventilation(vent)) / qp.scale[2 * sub.row_owner]
    assert np.max(over, initial=-1.0) <= FEASIBILITY_TOL
    if len(sub.e_all):
        assert np.max(np.abs(sub.e_all @ u)) <= FEASIBILITY_TOL * np.min(qp.scale)
    np.testing.assert_allclose(qp.bal @ u, tau, rtol=0, atol=1e-9 * np.max(qp.row_scale))


@pytest.mark.parametrize("name, dead, beta", [("rescue_vessel", None, 1.0), ("msv", None, 1.0),
                                              ("msv", 0, 1.0), ("rescue_vessel", None, 0.7)])
def test_exact_settlement_verifies_inside_the_limit_and_proves_outside(name: str, dead: int | None,
                                                                       beta: float) -> None:
    regions = build_regions(load_vessel(builtin_vessel_path(name)).full_scale())
    qp = QpAllocator(regions)
    vent = ventilation_pairs(None, qp.n) * beta
    if dead is not None:
        vent[dead] = 0.0
    decided_on_limit = 0
    for tau in sample_feasible_demands(regions, 6, seed=11):
        for k in range(len(qp.subproblems)):
            lam = _limit(qp, k, tau, vent)
            if lam < 1e-6:
                continue
            inside, settled = qp._settle_exact(k, lam * 0.99 * tau, vent)
            assert settled and inside is not None, (tau, k, lam)
            _check_allocation(qp, k, inside, lam * 0.99 * tau, vent)
            outside, settled = qp._settle_exact(k, lam * 1.01 * tau, vent)
            assert settled and outside is None, (tau, k, lam)
            # its separating direction is kept (or one within 1e-9 of it): a cut past which no
            # allocation of the combination reaches
            assert np.any(qp._separated(qp._cuts, lam * 1.01 * tau / qp.row_scale, vent)[:, k])
            on, settled = qp._settle_exact(k, lam * tau, vent)
            if settled:
                decided_on_limit += 1
                if on is not None:
                    _check_allocation(qp, k, on, lam * tau, vent)
    assert decided_on_limit > 0


def test_a_start_outside_a_polygon_is_left_to_the_lp() -> None:
    """x = 0 must meet every zone row (the active-set solver starts there); a negative capacity
    bound (no real polygon has one) leaves it unsettled, not wrongly answered."""
    regions = build_regions(load_vessel(builtin_vessel_path("rescue_vessel")).full_scale())
    qp = QpAllocator(regions)
    vent = ventilation_pairs(None, qp.n)
    sub = qp.subproblems[0]
    tau = sample_feasible_demands(regions, 1, seed=3)[0]
    assert qp._settle_exact(0, 0.5 * tau, vent)[1]
    sub.h_all = sub.h_all.copy()
    sub.h_all[0] = -abs(sub.h_all[0]) - 1.0
    assert qp._settle_exact(0, 0.5 * tau, vent) == (None, False)

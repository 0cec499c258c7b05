"""The refinement on DNV power converges: its answer is a minimum of the true DNV power over the
winning combination's polygons, and the combination is the best of all that stage 1 found."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import minimize

from static_tool import QpAllocator, build_regions, builtin_vessel_path, load_vessel
from static_tool.allocation import ventilation_pairs
from static_tool.reference import sample_feasible_demands

VESSELS = ("rescue_vessel", "msv")


def _setup(name: str) -> tuple[QpAllocator, list[np.ndarray]]:
    regions = build_regions(load_vessel(builtin_vessel_path(name)).full_scale())
    return QpAllocator(regions), sample_feasible_demands(regions, 30, seed=5)


def _combination(qp: QpAllocator, zones: tuple[int, ...]) -> int:
    return next(k for k, sub in enumerate(qp.subproblems) if tuple(sub.combo) == tuple(zones))


@pytest.mark.parametrize("name", VESSELS)
def test_the_refined_allocation_is_a_fixed_point(name: str) -> None:
    """Refining the answer again gains less than 1e-8 of its power (the refinement stops when
    Newton's model promises less than ``refine_tol`` = 1e-9; the sequential QP it replaced
    stopped up to 1 % short)."""
    qp, demands = _setup(name)
    vent = ventilation_pairs(None, qp.n)
    for tau in demands:
        res = qp.allocate(tau)
        k = _combination(qp, res.zones)
        _, again, _ = qp._refine(k, res.u, res.total_power_kw, tau, vent)
        assert again >= res.total_power_kw * (1.0 - 1e-8), (tau, res.total_power_kw, again)


def _slsqp_in_combination(qp: QpAllocator, sub, tau: np.ndarray, u0: np.ndarray) -> float | None:
    """Least true DNV power SLSQP finds over ``sub``'s zone polygons and the balance, from ``u0``
    (None if it ends outside them)."""
    vent = ventilation_pairs(None, qp.n)
    s = qp.scale
    h = sub.h_all * sub.row_ventilation(vent)

    def power(x: np.ndarray) -> float:
        return float(np.sum(qp.power(x * s, vent)[1]))

    cons = [{"type": "eq", "fun": lambda x: qp.bal @ (x * s) - tau},
            {"type": "ineq", "fun": lambda x: h - sub.g_all @ (x * s)}]
    if len(sub.e_all):
        cons.append({"type": "eq", "fun": lambda x: sub.e_all @ (x * s)})
    x = minimize(power, u0 / s, method="SLSQP", constraints=cons, options={"ftol": 1e-12, "maxiter": 300}).x
    inside = (np.all(sub.g_all @ (x * s) <= h + 1e-7 * np.max(s))
              and np.allclose(qp.bal @ (x * s), tau, atol=1e-7 * np.max(np.abs(tau))))
    return power(x) if inside else None


@pytest.mark.parametrize("name", VESSELS)
def test_no_lower_power_in_the_combination_by_an_independent_solver(name: str) -> None:
    """SLSQP on the true DNV power, over the same zone polygons and balance, started at the answer,
    finds no allocation more than 1e-5 lower. (Not 1e-9: the loss curve is a table, linear between
    0.01° points; the refinement reads its slope across ±0.006°, which can leave ~2e-6 next to a
    kink, where SLSQP's finite differences see the interval's own slope.)"""
    qp, demands = _setup(name)
    checked = 0
    for tau in demands[:12]:
        res = qp.allocate(tau)
        other = _slsqp_in_combination(qp, qp.subproblems[_combination(qp, res.zones)], tau, res.u)
        if other is not None:
            checked += 1
            assert other >= res.total_power_kw * (1.0 - 1e-5), (tau, res.total_power_kw, other)
    assert checked >= 8


def test_the_bound_keeps_the_best_combination() -> None:
    """Refining every feasible combination fully finds nothing better than the default, which
    refines the best by stage-1 power and skips the rest by their dual bound (the MSV: up to 7
    feasible combinations)."""
    qp, demands = _setup("msv")
    every = QpAllocator(qp.regions, refine_candidates=100)
    for tau in demands:
        a, b = qp.allocate(tau), every.allocate(tau)
        assert a.feasible and b.feasible
        assert a.total_power_kw <= b.total_power_kw * (1.0 + 1e-9), (tau, a.total_power_kw, b.total_power_kw)

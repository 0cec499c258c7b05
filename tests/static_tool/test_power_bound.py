"""Dual lower bounds on each zone combination's DNV power, and the branch and bound built on them."""

from __future__ import annotations

import numpy as np
import pytest

from static_tool import QpAllocator, build_regions, builtin_vessel_path, load_vessel
from static_tool.reference import sample_feasible_demands

CASES = [("rescue_vessel", frozenset(), None), ("msv", frozenset(), None),
         ("rescue_vessel", frozenset({0}), np.array([1.0, 0.7, 0.9, 0.5, 1.0])),
         ("msv", frozenset({2}), np.array([0.8, 1.0, 1.0, 0.0]))]


def _allocator(name: str, dead: frozenset[int], **kw) -> QpAllocator:
    return QpAllocator(build_regions(load_vessel(builtin_vessel_path(name)).full_scale(), dead), **kw)


def _point_in_combo(qp: QpAllocator, combo: np.ndarray, vent: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """A random allocation u inside the zone polygons of ``combo`` (a Dirichlet mix of vertices)."""
    u = np.zeros(2 * qp.n)
    for i, (r, z) in enumerate(zip(qp.regions, combo)):
        verts = r.zones[z].vertices
        u[2 * i: 2 * i + 2] = vent[i] * rng.uniform(0.0, 1.0) * (rng.dirichlet(np.ones(len(verts)) * 0.3) @ verts)
    return u


@pytest.mark.parametrize("name,dead,vent", CASES)
def test_bound_never_exceeds_the_power_of_an_allocation_in_the_combination(name, dead, vent) -> None:
    """Weak duality: LB_l(λ) ≤ DNV power of every allocation in combination l that meets τ, for
    random λ, the start λ and λ after Newton steps (which may only raise the bound)."""
    qp = _allocator(name, dead)
    vent = np.ones(qp.n) if vent is None else vent
    rng = np.random.default_rng(5)
    bound = qp._bound
    coef = bound.coefficients(vent)
    checked = 0
    for _ in range(40):
        # one demand per draw, met by an allocation in every combination in turn
        for l, combo in enumerate(qp.combos):
            u = _point_in_combo(qp, combo, vent, rng)
            tau = qp.bal @ u
            power = float(np.sum(qp.power(u, vent)[1]))
            rows = np.array([l])
            c = bound.coefficients(vent, rows)
            start = bound.start(tau)[None, :]
            lb0, _ = bound.raise_bounds(start, tau, c, 0)
            lb5, _ = bound.raise_bounds(start, tau, c, 5)
            scale = np.linalg.norm(start) if np.linalg.norm(start) > 0 else 1e-4
            lbr, _ = bound.raise_bounds(rng.normal(size=(8, 3)) * scale * rng.uniform(0, 3, size=(8, 1)), tau,
                                        {k: np.repeat(v, 8, axis=0) for k, v in c.items()}, 0)
            assert lb5[0] >= lb0[0]
            for lb in (lb0[0], lb5[0], *lbr):
                assert lb <= power * (1 + 1e-9) + 1e-9, (combo, lb, power)
            checked += 1
    assert checked == 40 * len(qp.combos) and coef["k_f"].shape == (len(qp.combos), qp.n)


@pytest.mark.parametrize("name", ["rescue_vessel", "msv"])
def test_bound_grows_without_limit_for_an_impossible_demand(name: str) -> None:
    """A demand beyond every combination's reach: after a few steps every bound exceeds the power
    of all thrusters at full load, so no combination would be solved against any incumbent."""
    qp = _allocator(name, frozenset())
    total_capacity = sum(max(r.forward_n, r.reverse_n) for r in qp.regions)
    tau = np.array([1.5 * total_capacity, 0.0, 0.0])
    lb, _ = qp._bound.raise_bounds(np.tile(qp._bound.start(tau), (len(qp.combos), 1)), tau,
                                   qp._bound.coefficients(np.ones(qp.n)), 8)
    assert np.all(lb > np.sum(qp._brake_kw))


@pytest.mark.parametrize("name,dead,vent", CASES)
def test_pruning_keeps_the_least_power_combination_and_solves_fewer(name, dead, vent) -> None:
    """Stage 1 with the bound picks the same combination at the same power as solving all of
    them, and needs far fewer QP solves; with refinement it is never worse than without."""
    qp_all = _allocator(name, dead, refine_candidates=0, prune=False)
    qp_bb = _allocator(name, dead, refine_candidates=0)
    ref_all = _allocator(name, dead, prune=False)
    ref_bb = _allocator(name, dead)
    demands = sample_feasible_demands(qp_bb.regions, 60, seed=17)
    if vent is not None:
        demands = [0.5 * t for t in demands]  # mostly still feasible with the reduced regions
    solves_all = solves_bb = 0
    feasible = 0
    for tau in demands:
        a, b = qp_all.allocate(tau, vent), qp_bb.allocate(tau, vent)
        assert a.feasible == b.feasible
        if not a.feasible:
            continue
        feasible += 1
        # to ADMM's own tolerance (eps 1e-5): their warm starts differ, so one may take the exact
        # settlement where the other has ADMM's point (1.1e-6 apart on the MSV with Thr3 dead)
        assert b.total_power_kw == pytest.approx(a.total_power_kw, rel=1e-5)
        solves_all += a.subproblems_solved
        solves_bb += b.subproblems_solved
        c, d = ref_all.allocate(tau, vent), ref_bb.allocate(tau, vent)
        # a pruned combination cannot be the one the refinement ends in
        assert d.total_power_kw <= c.total_power_kw * (1 + 1e-6)
    assert feasible >= 30
    if not dead:  # 16 combinations: most are pruned (with few left, bounding is skipped)
        assert solves_bb <= 0.5 * solves_all, (solves_bb, solves_all)
    else:  # few combinations: bounding mostly skipped; the two allocators' cut histories differ by a few solves
        assert solves_bb <= 1.05 * solves_all, (solves_bb, solves_all)

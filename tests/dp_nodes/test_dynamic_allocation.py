"""Rate-limited per-tick QP allocation (Eqs. 5.22–5.24) on the 1:36 MSV."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
from scipy.optimize import minimize

from dp_nodes.config.sections import read_dynamic_allocation
from dp_nodes.core.dynamic_allocation import AllocatorState, DynamicAllocationParams, DynamicAllocator
from static_tool import QpAllocator, builtin_vessel_path, load_vessel
from static_tool.errors import InputError
from static_tool.reference import sample_feasible_demands

VESSEL = load_vessel(builtin_vessel_path("msv_1to36"))
N = len(VESSEL.thrusters)
DT = 0.1
LOAD = np.array(VESSEL.load_scale)
FS = VESSEL.force_scale


@pytest.fixture(scope="module")
def limited() -> DynamicAllocator:
    a = DynamicAllocator(VESSEL, DynamicAllocationParams.for_vessel(VESSEL))
    a.warm_up()
    return a


@pytest.fixture(scope="module")
def free() -> DynamicAllocator:
    a = DynamicAllocator(VESSEL, DynamicAllocationParams.unlimited(N))
    a.warm_up()
    return a


def static_stage1(alloc: DynamicAllocator, demand: np.ndarray):
    """static_tool's own allocation (stage 1, every zone combination) at model scale."""
    qp = QpAllocator(alloc.case().regions, refine_candidates=0)
    res = qp.allocate(np.asarray(demand) * LOAD)
    return res, res.u / FS


def feasible_demands(alloc: DynamicAllocator, n: int, seed: int) -> list[np.ndarray]:
    return [d / LOAD for d in sample_feasible_demands(alloc.case().regions, n, seed)]


def assert_within_rates(params: DynamicAllocationParams, prev: AllocatorState, res, atol: float = 1e-12) -> None:
    rotating = [t.rotates for t in VESSEL.thrusters]
    for i in range(N):
        dT = params.thrust_rate_n_s[i] * DT
        if rotating[i]:
            r0, r1 = math.hypot(prev.tx_n[i], prev.ty_n[i]), res.thrust_n[i]
            assert abs(r1 - r0) <= dT + atol, f"thruster {i}: |T| {r0} -> {r1}"
            if r1 > 1e-12:
                d = (res.beta_rad[i] - prev.angle_rad[i] + math.pi) % (2 * math.pi) - math.pi
                assert abs(d) <= params.slew_rad_s[i] * DT + 1e-12, f"thruster {i} slews {math.degrees(d)} deg"
                assert math.atan2(res.ty_n[i], res.tx_n[i]) == pytest.approx(
                    math.atan2(math.sin(res.beta_rad[i]), math.cos(res.beta_rad[i])), abs=1e-12)
        else:
            assert res.tx_n[i] == 0.0
            assert abs(res.ty_n[i] - prev.ty_n[i]) <= dT + atol


def test_matches_static_tool_when_the_rate_limits_are_off(free: DynamicAllocator) -> None:
    """Without rate limits every zone combination is solved: the answer is static_tool's stage-1
    QP optimum (same zones, weights and ranking by DNV power)."""
    state = AllocatorState.zero(N)
    for demand in feasible_demands(free, 12, seed=5):
        res, _ = free.step(state, demand, DT)
        ref, u_ref = static_stage1(free, demand)
        assert res.feasible and ref.feasible
        assert np.allclose(np.column_stack([res.tx_n, res.ty_n]).ravel(), u_ref, atol=2e-4 * 5.0)
        assert res.total_power_w == pytest.approx(ref.total_power_kw * 1000 / VESSEL.power_scale, rel=2e-3)


def test_matches_static_tool_when_the_rate_limits_do_not_bind(limited: DynamicAllocator, free: DynamicAllocator) -> None:
    """Starting from the static optimum of a demand, the rate-limited tick for the same demand
    returns that optimum: the limits are inactive there."""
    for demand in feasible_demands(free, 8, seed=7):
        opt, _ = free.step(AllocatorState.zero(N), demand, DT)
        res, _ = limited.step(opt.state, demand, DT)
        assert res.feasible
        assert np.allclose(res.tx_n, opt.tx_n, atol=1e-3) and np.allclose(res.ty_n, opt.ty_n, atol=1e-3)


def test_balance_met_when_reachable(limited: DynamicAllocator, free: DynamicAllocator) -> None:
    opt, _ = free.step(AllocatorState.zero(N), np.array([1.5, 0.8, 0.2]), DT)
    state = opt.state
    for k in range(40):  # a slowly changing demand stays reachable tick by tick
        demand = np.array([1.5 + 0.01 * k, 0.8 - 0.01 * k, 0.2 + 0.002 * k])
        res, state = limited.step(state, demand, DT)
        assert res.feasible, res.method
        assert res.balance_error < 1e-9
        assert np.allclose(res.tau_allocated, demand, atol=1e-8)
        assert np.allclose(res.residual, res.tau_allocated - demand, atol=1e-15)


def test_rate_limits_are_never_violated(limited: DynamicAllocator) -> None:
    """Rotating and jumping demands, some beyond capacity: every tick respects thrust rate and slew."""
    params = limited.params
    state = AllocatorState.zero(N)
    rng = np.random.default_rng(11)
    infeasible = 0
    for k in range(400):
        ang = 2 * math.pi * k * DT / 30.0
        demand = np.array([3.0 * math.cos(ang), 3.0 * math.sin(ang), 0.5 * math.sin(2 * ang)])
        if k % 50 == 25:
            demand = rng.uniform(-12.0, 12.0, 3)  # a jump, often out of reach
        res, new = limited.step(state, demand, DT)
        assert_within_rates(params, state, res)
        assert np.all(res.utilisation <= 1.0 + 1e-4)
        infeasible += not res.feasible
        state = new
    assert 0 < infeasible < 400  # both paths were exercised


def test_only_reachable_zone_combinations_are_solved(limited: DynamicAllocator, free: DynamicAllocator) -> None:
    """At 90°/s and 0.1 s each azimuth reaches one zone, or two at a zone edge: at most 4 of the
    16 combinations per tick once the demand is met."""
    state = AllocatorState.zero(N)
    counts = []
    for k in range(300):
        ang = 2 * math.pi * k * DT / 60.0
        res, state = limited.step(state, [2.0 * math.cos(ang), 2.0 * math.sin(ang), 0.0], DT)
        if res.feasible:
            counts.append(res.combos_solved)
    assert counts and max(counts) <= 4 and min(counts) == 1
    res, _ = free.step(AllocatorState.zero(N), [1.0, 0.0, 0.0], DT)
    assert res.combos_solved == 16


def least_squares_reference(alloc: DynamicAllocator, demand: np.ndarray) -> float:
    """Smallest scaled balance error over every zone combination by SLSQP (independent of OSQP)."""
    c = alloc.case()
    B = c.bal / c.row_scale[:, None]
    b = np.asarray(demand) * LOAD / c.row_scale
    best = math.inf
    for combo in itertools.product(*(range(len(r.zones)) for r in c.regions)):
        G = np.zeros((0, 2 * N))
        h = np.zeros(0)
        E = np.zeros((0, 2 * N))
        for i, (r, k) in enumerate(zip(c.regions, combo)):
            z = r.zones[k]
            g = np.zeros((len(z.G), 2 * N))
            g[:, 2 * i: 2 * i + 2] = z.G
            G, h = np.vstack([G, g]), np.concatenate([h, z.h_unit])
            e = np.zeros((len(z.E), 2 * N))
            e[:, 2 * i: 2 * i + 2] = z.E
            E = np.vstack([E, e])
        s = c.scale
        cons = [{"type": "ineq", "fun": lambda x, G=G, h=h, s=s: h - G @ (x * s)}]
        if len(E):
            cons.append({"type": "eq", "fun": lambda x, E=E, s=s: E @ (x * s)})
        res = minimize(lambda x, s=s: float(np.sum((B @ (x * s) - b) ** 2)), np.zeros(2 * N), method="SLSQP",
                       constraints=cons, options={"ftol": 1e-15, "maxiter": 500})
        # each combination is a convex problem: SLSQP's last point is its optimum to round-off even
        # when it ends on "positive directional derivative" (status 8, seen with single-thread BLAS)
        if res.status in (0, 8) and np.all(G @ (res.x * s) <= h + 1e-6 * np.max(s)):
            best = min(best, math.sqrt(float(np.sum((B @ (res.x * s) - b) ** 2))))
    return best


def test_unreachable_demand_gives_the_least_squares_allocation(free: DynamicAllocator) -> None:
    demand = np.array([30.0, 4.0, -2.0])  # several times the fleet's capacity
    res, _ = free.step(AllocatorState.zero(N), demand, DT)
    assert not res.feasible and "least squares" in res.method
    assert np.allclose(res.residual, res.tau_allocated - demand)
    assert res.balance_error == pytest.approx(least_squares_reference(free, demand), rel=1e-4)
    # with the rate limits, from rest: only the first ramp step is reachable, and it points the right way
    limited = DynamicAllocator(VESSEL, DynamicAllocationParams.for_vessel(VESSEL))
    res, _ = limited.step(AllocatorState.zero(N), demand, DT)
    assert not res.feasible
    assert np.all(res.thrust_n <= limited.params.thrust_rate_n_s * DT + 1e-12)
    assert res.tau_allocated[0] > 0.0 and res.balance_error < np.linalg.norm(demand / limited.case().row_scale * LOAD)


def test_failed_thruster_gets_exactly_zero(free: DynamicAllocator, limited: DynamicAllocator) -> None:
    failed = [True, False, False, False]
    demand = np.array([1.0, 0.5, 0.2])
    res, _ = free.step(AllocatorState.zero(N), demand, DT, failed=failed)
    assert res.feasible and res.balance_error < 1e-9
    assert res.tx_n[0] == 0.0 and res.ty_n[0] == 0.0 and res.power_w[0] == 0.0
    # the rate-limited allocator drops a thruster that fails mid-run at once
    opt, _ = free.step(AllocatorState.zero(N), demand, DT)
    assert opt.thrust_n[0] > 0.1
    res, _ = limited.step(opt.state, demand, DT, failed=failed)
    assert res.thrust_n[0] == 0.0


def test_never_raises_on_bad_demands(limited: DynamicAllocator) -> None:
    state = AllocatorState(np.array([0.5, 0.5, 0.0, 0.0]), np.zeros(4), np.zeros(4))
    res, new = limited.step(state, [math.nan, 0.0, 0.0], DT)
    assert not res.feasible and res.method.startswith("hold")
    assert np.all(np.isfinite(new.tx_n)) and np.allclose(res.tx_n, state.tx_n)
    res, _ = limited.step(state, [1e9, -1e9, 1e9], DT)
    assert not res.feasible and np.all(np.isfinite(res.tx_n))


def test_from_mapping() -> None:
    p = read_dynamic_allocation({"slew_deg_s": {"Thr1": 45, "Thr2": 45}, "thrust_rate_n_s": 2.0},
                                             "scenario.yaml", "allocation", VESSEL)
    assert np.degrees(p.slew_rad_s).tolist() == pytest.approx([45, 45, 90, 90])
    assert p.thrust_rate_n_s.tolist() == [2.0] * 4
    with pytest.raises(InputError) as exc:
        read_dynamic_allocation({"thrust_rate_n_s": {"Thr9": 1.0}}, "scenario.yaml", "allocation", VESSEL)
    assert exc.value.field == "allocation.thrust_rate_n_s.Thr9"


def test_a_combination_proven_infeasible_is_not_handed_to_slsqp(monkeypatch: pytest.MonkeyPatch) -> None:
    """A Level 3 cell's closed loop (DP 6 from 90°, the 65-s build-up and 75 s), where the demand often
    outruns the rate limits (the least-squares path): skipping SLSQP where OSQP certifies that a
    combination's rows have no common point saves calls and changes nothing. The same run with that
    certificate ignored is the reference, every record bit for bit."""
    import dp_nodes.core.dynamic_allocation as da
    from dp_nodes.level3 import cells
    from dp_nodes.loop.inprocess import run_inprocess
    from static_tool.vessel import builtin_vessel_path

    vessel = str(builtin_vessel_path("msv_1to36").with_name("msv_1to36_cfd.yaml"))
    spec = cells.CellSpec(vessel, 90.0, 6, None, "pid", None, exposure_s=75.0, radius_limit_m=0.14,
                          heading_limit_deg=3.0, seed=1)
    sc, _, _ = cells.scenario(spec)
    slsqp, solve = da.DynamicAllocator._least_squares_slsqp, da._Problem.solve

    def run(trust_certificate: bool) -> tuple[dict[str, np.ndarray], int]:
        calls = 0

        def counted(self, *a):  # type: ignore[no-untyped-def]
            nonlocal calls
            calls += 1
            return slsqp(self, *a)

        def solve_as_told(self, *a):  # type: ignore[no-untyped-def]
            x = solve(self, *a)
            self.infeasible = self.infeasible and trust_certificate
            return x

        with monkeypatch.context() as m:
            m.setattr(da.DynamicAllocator, "_least_squares_slsqp", counted)
            m.setattr(da._Problem, "solve", solve_as_told)
            rec = run_inprocess(sc).arrays()
        return rec, calls

    skipped, fewer = run(True)
    reference, more = run(False)
    assert fewer < more
    for k in reference:
        np.testing.assert_array_equal(skipped[k], reference[k], err_msg=k)

"""QP thrust allocation: balance, exactness against the nonlinear reference, infeasibility."""

from __future__ import annotations

import math

import numpy as np
import pytest

from static_tool import ExactAllocator, QpAllocator, build_regions, builtin_vessel_path, load_vessel, vessel_from_mapping
from static_tool.errors import AllocationError
from static_tool.reference import sample_feasible_demands
from static_tool.regions import ThrustRegion
from static_tool.thrust import ventilation_factors

VESSELS = ("rescue_vessel", "msv")


def _regions(name: str, dead: frozenset[int] = frozenset()) -> tuple[ThrustRegion, ...]:
    return build_regions(load_vessel(builtin_vessel_path(name)).full_scale(), dead)


def assert_physically_valid(regions: tuple[ThrustRegion, ...], res, vent: np.ndarray | None = None) -> None:
    """Every force lies in its exact region: within capacity, outside forbidden sectors, on its axis."""
    vent = np.ones(len(regions)) if vent is None else vent
    for r, t, v in zip(regions, res.thrusters, vent):
        mag = math.hypot(t.tx_n, t.ty_n)
        if r.dead:
            assert mag == 0.0
            continue
        if mag == 0.0:
            continue
        theta = math.atan2(t.ty_n, t.tx_n)
        assert bool(r.allowed(theta)), f"{r.thruster.name} thrusts into a forbidden sector at {math.degrees(theta):.2f} deg"
        assert mag <= v * float(r.capacity_n(theta)) * (1 + 1e-6), f"{r.thruster.name} over capacity"
        if r.thruster.type == "tunnel":
            assert t.tx_n == 0.0


@pytest.mark.parametrize("name", VESSELS)
def test_balance_met_to_1e6_when_feasible(name: str) -> None:
    """Σ thruster forces and moments equal the demand to 1e-6 relative, and every force is valid."""
    regions = _regions(name)
    qp = QpAllocator(regions)
    for tau in sample_feasible_demands(regions, 60, seed=1):
        res = qp.allocate(tau)
        assert res.feasible
        delivered = qp.bal @ res.u
        assert np.linalg.norm(delivered - tau) <= 1e-6 * np.linalg.norm(tau)
        assert res.balance_error <= 1e-6
        assert_physically_valid(regions, res)


@pytest.mark.slow
@pytest.mark.parametrize("name", VESSELS)
def test_qp_power_close_to_exact_reference(name: str) -> None:
    """On 200 random feasible demands the QP's DNV power is within 2 % (median 0.5 %) of the
    exact nonlinear optimum (true circles and loss curves, P ∝ T^1.5, multi-start SLSQP)."""
    regions = _regions(name)
    qp = QpAllocator(regions)
    # starts: the QP's point (exactly feasible, since polygons are inscribed) and 3 seeded random
    # points, so that a basin the QP misses is still found
    exact = ExactAllocator(regions, starts=3, seed=3)
    ratios = []
    for tau in sample_feasible_demands(regions, 200, seed=2):
        a = qp.allocate(tau)
        b = exact.allocate(tau, qp_result=a)
        assert a.feasible and b.feasible
        ratios.append(a.total_power_kw / b.total_power_kw)
    ratios = np.array(ratios)
    assert np.median(ratios) <= 1.005, f"median {np.median(ratios):.4f}"
    assert ratios.max() <= 1.02, f"worst {ratios.max():.4f}"
    assert ratios.min() >= 1.0 - 1e-6, "the QP beat the exact optimum: the reference did not converge"


@pytest.mark.parametrize("name", VESSELS)
def test_impossible_demands_are_infeasible(name: str) -> None:
    """Demands beyond what all thrusters together can push in a direction are reported infeasible."""
    regions = _regions(name)
    qp = QpAllocator(regions)
    total_surge = sum(max(r.forward_n, r.reverse_n) for r in regions)
    for demand in ([1.05 * total_surge, 0, 0], [-1.05 * total_surge, 0, 0], [0, 1.05 * total_surge, 0]):
        res = qp.allocate(demand)
        assert not res.feasible
        assert math.isnan(res.total_power_kw)


@pytest.mark.parametrize("name", VESSELS)
def test_feasible_answers_are_never_wrong_near_the_boundary(name: str) -> None:
    """Demands scaled up towards and past the capacity limit: whatever the QP calls feasible is a
    valid allocation of the exact regions that meets the balance; scaling further never regains
    feasibility once lost by a wide margin."""
    regions = _regions(name)
    qp = QpAllocator(regions)
    rng = np.random.default_rng(5)
    for _ in range(12):
        direction = rng.normal(size=3) * np.array([1.0, 1.0, 30.0])
        lo, hi = 0.0, 1e8
        for _ in range(30):
            mid = 0.5 * (lo + hi)
            res = qp.allocate(mid * direction / np.linalg.norm(direction))
            if res.feasible:
                assert_physically_valid(regions, res)
                assert np.linalg.norm(qp.bal @ res.u - res.demand) <= 1e-6 * np.linalg.norm(res.demand)
                lo = mid
            else:
                hi = mid
        assert not qp.allocate(1.2 * hi * direction / np.linalg.norm(direction)).feasible


def test_dead_thruster_delivers_nothing_and_others_take_over() -> None:
    """With RV Thr1 dead its force is exactly zero and a demand it could help with still balances."""
    regions = _regions("rescue_vessel", frozenset({0}))
    qp = QpAllocator(regions)
    res = qp.allocate([5e4, 1e4, 0.0])
    assert res.feasible
    assert res.thrusters[0].tx_n == 0.0 and res.thrusters[0].ty_n == 0.0
    assert np.allclose(qp.bal @ res.u, [5e4, 1e4, 0.0], rtol=0, atol=1e-6 * 5e4)


def test_ventilation_shrinks_capacity() -> None:
    """A demand just feasible at full capacity becomes infeasible with every region scaled by 0.8."""
    regions = _regions("msv")
    qp = QpAllocator(regions)
    direction = np.array([0.0, 1.0, 0.0])
    lo, hi = 0.0, 2e6
    for _ in range(30):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if qp.allocate(mid * direction).feasible else (lo, mid)
    assert qp.allocate(0.99 * lo * direction).feasible
    assert not qp.allocate(0.99 * lo * direction, np.full(len(regions), 0.8)).feasible


def test_power_is_dnv_law_of_utilisation() -> None:
    """Reported power per thruster is P_B·u^1.5 and the total is their sum."""
    regions = _regions("rescue_vessel")
    res = QpAllocator(regions).allocate([2e4, 8e4, 1e6])
    for r, t in zip(regions, res.thrusters):
        assert t.power_kw == pytest.approx(r.thruster.brake_power_kw * t.utilisation**1.5, rel=1e-12)
    assert res.total_power_kw == pytest.approx(sum(t.power_kw for t in res.thrusters), rel=1e-12)


def test_symmetric_demand_gives_mirrored_allocation() -> None:
    """RV is port/starboard symmetric: a pure surge demand loads the two main azimuths as mirror images."""
    regions = _regions("rescue_vessel")
    res = QpAllocator(regions).allocate([-1.5e5, 0.0, 0.0])
    t1, t2 = res.thrusters[0], res.thrusters[1]
    assert t1.tx_n == pytest.approx(t2.tx_n, rel=1e-4, abs=1.0)
    assert t1.ty_n == pytest.approx(-t2.ty_n, rel=1e-4, abs=1.0)


TWIN_SCREW = {
    "name": "twin-screw test vessel",
    "hull": {"lpp_m": 80, "breadth_m": 16, "draft_m": 5, "los_m": 84, "x_los_m": 0, "bow_angle_deg": 25,
             "c_wl_aft": 1.0, "frontal_wind_area_m2": 300, "lateral_wind_area_m2": 900, "x_lateral_wind_m": 3,
             "lateral_current_area_m2": 400, "x_lateral_current_m": 0},
    "thrusters": [
        {"name": name, "type": "shaft", "propeller": "open", "pitch": "cpp", "reverse": True, "rudder": "flap",
         "rudder_area_m2": 9.0, "rudder_max_deg": 35, "x_m": -38, "y_m": y, "z_m": 2, "diameter_m": 3.5,
         "brake_power_kw": 2000}
        for name, y in (("PS", 4.0), ("SB", -4.0))
    ] + [{"name": "BT", "type": "tunnel", "tunnel_inlet": "rounded", "x_m": 35, "y_m": 0, "z_m": 2,
          "diameter_m": 2, "brake_power_kw": 800}],
}


@pytest.mark.slow
def test_propellers_with_rudders_against_exact_reference() -> None:
    """Shaft lines with flap rudders (fan ahead, CPP reverse astern, Fig. 4.4) and a tunnel: every
    allocation lies in the true regions (ahead within the §3.10 fan, astern on the shaft axis) and
    its power is within 2 % of the exact optimum."""
    from static_tool import vessel_from_mapping

    regions = build_regions(vessel_from_mapping(TWIN_SCREW))
    assert [z.kind for z in regions[0].zones] == ["fan", "segment"]
    assert regions[0].reverse_n == pytest.approx(0.65 * regions[0].forward_n)  # CPP open, Table 3-3
    qp = QpAllocator(regions)
    exact = ExactAllocator(regions, starts=3, seed=4)
    for tau in sample_feasible_demands(regions, 30, seed=6):
        a = qp.allocate(tau)
        assert a.feasible
        assert_physically_valid(regions, a)
        for t in a.thrusters[:2]:
            if t.tx_n < 0:
                assert abs(t.ty_n) <= 1e-9 * abs(t.tx_n)  # astern: no rudder force
            else:
                assert abs(t.ty_n) <= t.tx_n * math.tan(math.radians(35.0))
        b = exact.allocate(tau, qp_result=a)
        assert a.total_power_kw <= 1.02 * b.total_power_kw


def _moment_by_hand(thrusters, allocation) -> float:
    """Σ (x_i·Ty_i − y_i·Tx_i) over the allocated forces, positions from the vessel file (§1 of
    the DNV reference: a force (fx, fy) at (x, y) gives Mz = x·fy − y·fx)."""
    return sum(th.x_m * t.ty_n - th.y_m * t.tx_n for th, t in zip(thrusters, allocation.thrusters))


def test_balance_matrix_is_the_hand_written_sum_of_forces_and_moments() -> None:
    """τ = B u for a u with every component set: Fx = ΣTx, Fy = ΣTy, Mz = Σ(x·Ty − y·Tx)."""
    from static_tool.allocation import balance_matrix

    for name in VESSELS:
        thrusters = load_vessel(builtin_vessel_path(name)).full_scale().thrusters
        u = np.random.default_rng(2).normal(size=2 * len(thrusters)) * 1e4
        tx, ty = u[0::2], u[1::2]
        want = [tx.sum(), ty.sum(), sum(t.x_m * fy - t.y_m * fx for t, fx, fy in zip(thrusters, tx, ty))]
        assert balance_matrix(_regions(name)) @ u == pytest.approx(want, rel=1e-12), name


@pytest.mark.parametrize("name", VESSELS)
def test_allocated_moment_is_the_sum_of_the_thrusters_moments(name: str) -> None:
    """The QP's forces, intact and with a dead unit, deliver the demanded Mz by the hand formula
    (a wrong sign of y·Tx in the allocator's balance row would still meet its own balance)."""
    thrusters = load_vessel(builtin_vessel_path(name)).full_scale().thrusters
    for dead in (frozenset(), frozenset({0})):
        regions = _regions(name, dead)
        qp = QpAllocator(regions)
        for tau in sample_feasible_demands(regions, 8, seed=9):
            res = qp.allocate(tau)
            assert res.feasible
            tx = sum(t.tx_n for t in res.thrusters)
            ty = sum(t.ty_n for t in res.thrusters)
            scale = float(np.abs(tau).max())
            assert abs(tx - tau[0]) <= 1e-6 * scale and abs(ty - tau[1]) <= 1e-6 * scale
            assert _moment_by_hand(thrusters, res) == pytest.approx(tau[2], rel=1e-6, abs=1e-6 * scale)


def test_astern_ventilation_factor_bounds_astern_thrust_only() -> None:
    """A shaft line on the centreline takes its ahead β_vent ahead and its astern β_vent astern
    (§3.9.4's PLF per direction): an astern demand just inside the astern factor is feasible,
    and it would not be with the ahead factor on both ways (the former reading)."""
    hull = {"lpp_m": 80, "breadth_m": 16, "draft_m": 5, "los_m": 84, "x_los_m": 0, "bow_angle_deg": 25,
            "c_wl_aft": 1.0, "frontal_wind_area_m2": 300, "lateral_wind_area_m2": 900, "x_lateral_wind_m": 3,
            "lateral_current_area_m2": 400, "x_lateral_current_m": 0}
    shaft = {"name": "S", "type": "shaft", "propeller": "ducted", "pitch": "fpp", "reverse": True, "x_m": -35.0,
             "y_m": 0.0, "z_m": 2.5, "diameter_m": 3.0, "brake_power_kw": 2000.0}
    vessel = vessel_from_mapping({"name": "one shaft", "hull": hull, "thrusters": [shaft]})
    (region,) = build_regions(vessel, frozenset())
    vent = ventilation_factors(vessel.thrusters, vessel.hull, 4.0, 9.0, 0.0)
    ahead, astern = vent[0]
    assert astern > ahead * 1.005
    qp = QpAllocator((region,))
    want = -0.999 * astern * region.reverse_n
    res = qp.allocate([want, 0.0, 0.0], vent)
    assert res.feasible and res.thrusters[0].tx_n == pytest.approx(want, rel=1e-9)
    assert res.thrusters[0].utilisation == pytest.approx(0.999, rel=1e-9)
    assert not qp.allocate([want, 0.0, 0.0], np.array([[ahead, ahead]])).feasible
    # ahead the ahead factor bounds: just above it is infeasible whatever the astern factor
    assert not qp.allocate([1.001 * ahead * region.forward_n, 0.0, 0.0], vent).feasible
    assert qp.allocate([0.999 * ahead * region.forward_n, 0.0, 0.0], vent).feasible


@pytest.mark.parametrize("name", VESSELS)
def test_feasible_is_allocate_feasibility_only_and_leaves_the_same_state(name: str) -> None:
    """Two allocators, one asked ``feasible``, the other ``allocate(feasibility_only=True)``, over
    the same bisections towards the capacity limit: the same answers, and afterwards the same
    allocation of the same demand, bit for bit (the same cuts, warm starts and last combination)."""
    regions = _regions(name)
    qa, qb = QpAllocator(regions), QpAllocator(regions)
    rng = np.random.default_rng(8)
    answers = []
    for _ in range(6):
        direction = rng.normal(size=3) * np.array([1.0, 1.0, 30.0])
        lo, hi = 0.0, 1e8
        for _ in range(20):
            tau = 0.5 * (lo + hi) * direction / np.linalg.norm(direction)
            a = qa.feasible(tau)
            assert a == qb.allocate(tau, feasibility_only=True).feasible
            answers.append(a)
            lo, hi = (0.5 * (lo + hi), hi) if a else (lo, 0.5 * (lo + hi))
        ra, rb = qa.allocate(0.9 * lo * direction / np.linalg.norm(direction)), \
            qb.allocate(0.9 * lo * direction / np.linalg.norm(direction))
        assert np.array_equal(ra.u, rb.u) and ra.zones == rb.zones
    assert any(answers) and not all(answers)
    with pytest.raises(AllocationError):
        qa.feasible([np.nan, 0.0, 0.0])

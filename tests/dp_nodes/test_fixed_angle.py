"""The stand's fixed-angle allocation, Eqs. (7.1)–(7.3)."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

from dp_nodes.config.sections import read_fixed_angle
from dp_nodes.core.fixed_angle import STAND_ANGLES_DEG, FixedAngleAllocator, FixedAngleParams
from static_tool import builtin_vessel_path, load_vessel
from static_tool.errors import InputError

VESSEL = load_vessel(builtin_vessel_path("msv_1to36"))
X1, Y1 = -1.37083, 0.19444   # Thr1 (port azimuth), msv_1to36.yaml
X3, X4 = 1.07333, 1.18028    # the bow tunnels


def allocator(angles_deg: tuple[float, float], **kw) -> FixedAngleAllocator:
    return FixedAngleAllocator(VESSEL, FixedAngleParams.for_vessel(VESSEL, [math.radians(a) for a in angles_deg], **kw))


@pytest.mark.parametrize("angles", list(STAND_ANGLES_DEG.values()))
def test_reproduces_a_solvable_demand_exactly(angles: tuple[float, float]) -> None:
    """Any demand made by non-negative azimuth thrusts and any tunnel thrust is met exactly and the
    thrusts are recovered (L is square and invertible for the stand's angles)."""
    a = allocator(angles)
    b = np.radians(angles)
    rng = np.random.default_rng(3)
    for _ in range(20):
        t1, t2 = rng.uniform(0.0, 3.0, 2)
        t34 = rng.uniform(-3.0, 3.0)
        demand = np.array([
            t1 * math.cos(b[0]) + t2 * math.cos(b[1]),
            t1 * math.sin(b[0]) + t2 * math.sin(b[1]) + t34,
            X1 * (t1 * math.sin(b[0]) + t2 * math.sin(b[1])) - Y1 * (t1 * math.cos(b[0]) - t2 * math.cos(b[1]))
            + 0.5 * t34 * (X3 + X4),
        ])
        res = a.allocate(demand)
        assert res.feasible and res.bounded == (False,) * 4
        assert np.allclose(res.tau_allocated, demand, atol=1e-12)
        assert np.allclose(res.thrust_signed_n, [t1, t2, t34 / 2, t34 / 2], atol=1e-12)
        assert np.allclose(res.tx_n, res.thrust_signed_n * np.cos(res.beta_rad))


def test_hand_computed_case() -> None:
    """Both azimuths ahead (β = 0), tunnels lumped 50/50 (moment arm (x3 + x4)/2 = 1.126805 m),
    demand (2 N, 1 N, 1 N·m):
      Fy: T34 = 1 → T3 = T4 = 0.5;  Fx: T1 + T2 = 2;
      Mz: −y1 T1 − y2 T2 + 1.126805 T34 = 1 → T1 − T2 = 0.126805 / 0.19444 = 0.6521549063…
      → T1 = 1.3260774532, T2 = 0.6739225468."""
    res = allocator((0.0, 0.0)).allocate([2.0, 1.0, 1.0])
    assert res.feasible
    assert res.thrust_signed_n == pytest.approx([1.3260774532, 0.6739225468, 0.5, 0.5], abs=1e-9)
    assert res.beta_rad.tolist() == pytest.approx([0.0, 0.0, math.pi / 2, math.pi / 2])


def test_weights_split_the_lumped_tunnels() -> None:
    res = allocator((0.0, 0.0), weights={"Thr3": 3.0, "Thr4": 1.0}).allocate([2.0, 1.0, 1.0])
    assert res.feasible
    assert res.thrust_signed_n[2] == pytest.approx(0.75) and res.thrust_signed_n[3] == pytest.approx(0.25)
    assert np.allclose(res.residual, 0.0, atol=1e-12)


def test_non_reversing_azimuth_is_held_at_zero_and_the_rest_is_least_squares() -> None:
    """Demand (2, 1, 0.5) with both azimuths ahead needs T2 = −0.612 N: an azimuth that cannot
    reverse is held at 0 and the other two unknowns solve the 3×2 system in least squares."""
    a = allocator((0.0, 0.0))
    demand = np.array([2.0, 1.0, 0.5])
    res = a.allocate(demand)
    assert not res.feasible
    assert res.thrust_signed_n[1] == 0.0 and res.bounded[1] and not res.bounded[0]
    L, _, _ = a.columns()
    k, *_ = np.linalg.lstsq(L[:, [0, 2]], demand, rcond=None)
    assert res.thrust_signed_n[0] == pytest.approx(k[0], abs=1e-9)
    assert res.thrust_signed_n[2] + res.thrust_signed_n[3] == pytest.approx(k[1], abs=1e-9)
    assert np.allclose(res.residual, L[:, [0, 2]] @ k - demand, atol=1e-9)


def test_capacity_limit_and_failed_tunnel() -> None:
    a = allocator((0.0, 0.0), max_thrust_n={"Thr1": 1.0})
    res = a.allocate([2.0, 1.0, 1.0])
    assert not res.feasible and res.thrust_signed_n[0] == pytest.approx(1.0) and res.bounded[0]
    # Thr4 failed: Thr3 carries the lumped thrust alone, with its own moment arm
    res = allocator((0.0, 0.0)).allocate([2.0, 1.0, 1.0], failed=[False, False, False, True])
    assert res.feasible and res.thrust_signed_n[3] == 0.0 and res.thrust_signed_n[2] == pytest.approx(1.0)
    assert res.thrust_signed_n[0] - res.thrust_signed_n[1] == pytest.approx((X3 - 1.0) / Y1, abs=1e-9)


def test_never_raises_on_a_non_finite_demand() -> None:
    res = allocator((315.0, 252.0)).allocate([math.nan, 0.0, 0.0])
    assert not res.feasible and np.all(res.thrust_n == 0.0)
    assert res.residual.shape == (3,) and np.all(np.isnan(res.residual))


def test_from_mapping() -> None:
    p = read_fixed_angle({"angles_deg": {"Thr1": 40, "Thr2": 320}, "weights": {"Thr3": 2, "Thr4": 2}},
                                      "test27.yaml", "allocation", VESSEL)
    assert np.degrees(p.angles_rad[:2]).tolist() == pytest.approx([40.0, 320.0])
    assert p.weights[2:].tolist() == [0.5, 0.5] and p.group[2] == p.group[3] >= 0
    with pytest.raises(InputError) as exc:
        read_fixed_angle({"angles_deg": {"Thr1": 40}}, "test27.yaml", "allocation", VESSEL)
    assert exc.value.field == "allocation.angles_deg.Thr2"
    with pytest.raises(InputError) as exc:
        read_fixed_angle({"angles_deg": {"Thr1": 40, "Thr2": 320}, "lumped": [["Thr1", "Thr3"]]},
                                      "test27.yaml", "allocation", VESSEL)
    assert exc.value.field == "allocation.lumped[0]"


def test_one_allocator_serves_every_failure_mask() -> None:
    """The allocator keeps per-mask matrices: asking it for the intact case, then failure masks
    (the first thruster too), then intact again gives what a fresh allocator gives for each."""
    masks = [None, [True, False, False, False], [False, False, False, True], [False, True, True, False], None]
    demand = np.array([0.3, 0.1, 0.05])
    shared = allocator((40.0, 320.0))
    for failed in masks:
        got = shared.allocate(demand, failed)
        want = allocator((40.0, 320.0)).allocate(demand, failed)
        assert np.array_equal(got.thrust_signed_n, want.thrust_signed_n), failed
        assert got.bounded == want.bounded
        if failed is not None:
            assert np.all(got.thrust_signed_n[np.array(failed)] == 0.0)
            assert np.any(got.thrust_signed_n[~np.array(failed)] != 0.0)


def test_every_thruster_failed_gives_no_thrust_and_no_error() -> None:
    res = allocator((315.0, 252.0)).allocate([0.1, 0.0, 0.0], failed=[True] * 4)
    assert not res.feasible and np.all(res.thrust_n == 0.0) and np.array_equal(res.tau_allocated, np.zeros(3))
    assert res.residual == pytest.approx([-0.1, 0.0, 0.0])
    assert allocator((315.0, 252.0)).allocate([0.0, 0.0, 0.0], failed=[True] * 4).feasible


def bounded_least_squares_by_faces(L: np.ndarray, b: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """L k of min ‖L k − b‖, lo ≤ k ≤ hi, by brute force: every face of the box (each unknown free
    or at a finite bound) whose free columns are independent, least squares on the free ones,
    the best point inside the box. Some optimum has independent free columns (a vertex of the set
    of optima), so this finds the optimum; L k is unique there."""
    best, best_force = math.inf, None
    choices = [["free"] + (["lo"] if math.isfinite(lo[j]) else []) + (["hi"] if math.isfinite(hi[j]) else [])
               for j in range(L.shape[1])]
    for face in itertools.product(*choices):
        k = np.array([lo[j] if c == "lo" else hi[j] if c == "hi" else 0.0 for j, c in enumerate(face)])
        free = [j for j, c in enumerate(face) if c == "free"]
        if free:
            if np.linalg.matrix_rank(L[:, free]) < len(free):
                continue
            k[free] = np.linalg.lstsq(L[:, free], b - L @ k, rcond=None)[0]
        scale = 1e-9 * np.maximum(1.0, np.abs(k))
        if np.all(k >= lo - scale) and np.all(k <= hi + scale) and np.linalg.norm(L @ k - b) < best:
            best, best_force = float(np.linalg.norm(L @ k - b)), L @ k
    assert best_force is not None
    return best_force


@pytest.mark.parametrize("capped", [False, True])
def test_more_unknowns_than_the_exact_solver_takes_give_the_bounded_least_squares_optimum(capped: bool) -> None:
    """The Rescue Vessel (three non-reversing azimuths, two tunnels) with every unit its own
    unknown: five, beyond box_lsq's four, so the non-negative (no capacities) or the BVLS
    (capacities) fallback runs. The allocated force is the bounded least-squares optimum of a
    brute-force search over the box's faces, every thrust within its bounds, and ``feasible``
    says whether that optimum meets the demand."""
    rv = load_vessel(builtin_vessel_path("rescue_vessel"))
    caps = {"Thr1": 2.0e5, "Thr2": 2.0e5, "Thr3": 1.0e5, "Thr4": 5.0e4, "Thr5": 5.0e4} if capped else None
    params = FixedAngleParams.for_vessel(rv, np.radians([200.0, 160.0, 90.0]).tolist(), lumped=[], max_thrust_n=caps)
    a = FixedAngleAllocator(rv, params)
    L, _, unknowns = a.columns()
    assert len(unknowns) == 5
    rng = np.random.default_rng(8)
    met = 0
    for _ in range(10):
        demand = rng.normal(size=3) * np.array([2e5, 2e5, 5e6])
        res = a.allocate(demand)
        want = bounded_least_squares_by_faces(L, demand, params.min_thrust_n, params.max_thrust_n)
        tol = 1e-7 * np.abs(demand).max()
        assert res.tau_allocated == pytest.approx(want, rel=0.0, abs=tol)
        assert np.all(res.thrust_signed_n >= params.min_thrust_n - 1e-6)
        assert np.all(res.thrust_signed_n <= params.max_thrust_n + 1e-6)
        assert res.feasible == bool(np.all(np.abs(want - demand) <= tol))
        met += res.feasible
        t = res.thrust_signed_n
        at_bound = [any(math.isfinite(b) and abs(v - b) <= 1e-6 * max(1.0, abs(b)) for b in (lo, hi))
                    for v, lo, hi in zip(t.tolist(), params.min_thrust_n.tolist(), params.max_thrust_n.tolist())]
        assert res.bounded == tuple(bool(b) for b in at_bound) or res.feasible
    assert 0 < met < 10  # both the exact and the least-squares case


def test_an_azimuth_that_runs_astern_takes_the_square_systems_negative_thrust() -> None:
    """The demand of the non-reversing case above with astern capacities: T = L⁻¹τ exactly, T2 < 0,
    down to −astern; beyond it the unit is held there and the rest is least squares."""
    demand = np.array([2.0, 1.0, 0.5])
    a = allocator((0.0, 0.0), astern_thrust_n={"Thr1": 4.0, "Thr2": 4.0})
    res = a.allocate(demand)
    L, _, _ = a.columns()
    k = np.linalg.solve(L, demand)
    assert res.feasible and k[1] < 0.0
    assert res.thrust_signed_n[:2] == pytest.approx(k[:2], abs=1e-12)
    assert np.allclose(res.tau_allocated, demand, atol=1e-12)
    capped = allocator((0.0, 0.0), astern_thrust_n={"Thr2": 0.25}).allocate(demand)
    assert not capped.feasible and capped.thrust_signed_n[1] == pytest.approx(-0.25) and capped.bounded[1]


def test_the_scenario_gives_the_drives_astern_limits_to_the_stand_allocation() -> None:
    """test29 (40°/320°): the azimuths' astern bound is the drive's astern thrust (a_rev·n_min²), the
    tunnels' is their ahead one; so the pair makes astern force and the MPC's box reaches −x."""
    from dp_nodes.config.scenario import load_scenario
    from dp_nodes.loop.runners import allocation_force_box
    from sim_plant.config import load_plant_model

    sc = load_scenario("test29")
    tp = load_plant_model(sc.vessel_path).thrusters
    fa = sc.allocation.fixed_angle
    assert fa is not None
    want = -tp.reverse_thrust_coefficient_n_per_rpm2 * tp.rpm_min**2
    assert fa.min_thrust_n.tolist() == pytest.approx(want.tolist(), rel=1e-12)
    assert fa.min_thrust_n[0] < 0.0 and fa.min_thrust_n[2] == -fa.max_thrust_n[2]
    lo, hi = allocation_force_box(sc.allocation)
    # the most astern surge: both azimuths astern along 40° and 320° (the tunnels give no x)
    assert lo[0] == pytest.approx((fa.min_thrust_n[0] + fa.min_thrust_n[1]) * math.cos(math.radians(40.0)), rel=1e-9)


def test_the_bridge_keeps_the_fixed_angle_and_reverses_the_propeller() -> None:
    """Under the stand's allocation a thrust vector against an azimuth's fixed angle is negative rpm
    at the same angle (−√(|T|/a_rev)), not a 180° turn; the QP's bridge turns the unit instead."""
    from dp_nodes.config.scenario import load_scenario
    from dp_nodes.loop.runners import BridgeRunner

    sc = load_scenario("test29")
    b = BridgeRunner(sc)
    tp = b.params
    beta = math.radians(40.0)
    tx = np.array([-2.0 * math.cos(beta), 1.0 * math.cos(math.radians(320.0)), 0.0, 0.0])
    ty = np.array([-2.0 * math.sin(beta), 1.0 * math.sin(math.radians(320.0)), -1.0, 0.5])
    rpm, az = b.setpoints(tx, ty, 10.0)
    assert [math.remainder(a - w, 2 * math.pi) for a, w in zip(az[:2], (beta, math.radians(320.0)))] == \
        pytest.approx([0.0, 0.0], abs=1e-12)
    assert rpm[0] == pytest.approx(-math.sqrt(2.0 / tp.reverse_thrust_coefficient_n_per_rpm2[0]), rel=1e-12)
    assert rpm[1] == pytest.approx(math.sqrt(1.0 / tp.thrust_coefficient_n_per_rpm2[1]), rel=1e-12)
    assert rpm[2] < 0.0 < rpm[3]
    # beyond the drive's astern limit: clipped there
    rpm, _ = b.setpoints(tx * 10.0, ty * 10.0, 10.0)
    assert rpm[0] == tp.rpm_min[0]
    qp = BridgeRunner(load_scenario("test29", overrides=["allocation.method=qp"]))
    rpm, az = qp.setpoints(tx, ty, 10.0)
    assert rpm[0] > 0.0 and az[0] == pytest.approx(beta - math.pi, abs=1e-12)

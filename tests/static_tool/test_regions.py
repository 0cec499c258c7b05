"""Thrust regions: exact capacity, forbidden sectors, interaction losses and the convex zones.

Geometry is checked independently of the package's own ``G``/``h`` rows: convexity by cross
products of the stored vertices, the radial extent of the zones from half-planes rebuilt here.
Loss factors are hand computations of reference §6 (dnv_st_0111_level1.md).
"""

import dataclasses
import math

import numpy as np
import pytest

from static_tool import ExactAllocator, QpAllocator
from static_tool.interactions import table_loss
from static_tool.kinematics import angle_offset
from static_tool.regions import build_region, build_regions
from static_tool.vessel import builtin_vessel_path, load_vessel, vessel_from_mapping

VESSELS = ["rescue_vessel", "msv"]
N_SAMPLES = 2000
#: Offset so that the samples never sit exactly on a zone ray or a sector edge.
SAMPLE_ANGLES = (np.arange(N_SAMPLES) + 0.37) * 2.0 * math.pi / N_SAMPLES


@pytest.fixture(scope="module", params=VESSELS)
def regions(request):
    vessel = load_vessel(builtin_vessel_path(request.param)).full_scale()
    return build_regions(vessel)


def _ring(zone):
    """The zone's vertices as a closed CCW polygon (for 'polygon' the origin is the first vertex)."""
    return np.asarray(zone.vertices, dtype=float)


def _boundary_vertices(zone):
    """Vertices that should lie on the exact capacity boundary (the origin of a fan excluded)."""
    v = np.asarray(zone.vertices, dtype=float)
    return v[1:] if zone.kind == "polygon" else v


def _radial_extent(ring, theta):
    """Largest t ≥ 0 with t·(cos θ, sin θ) inside the convex CCW polygon ``ring`` (0 if none)."""
    a = ring
    b = np.roll(ring, -1, axis=0)
    d = b - a
    n = np.stack([d[:, 1], -d[:, 0]], axis=-1)  # outward normals of a CCW ring
    length = np.hypot(n[:, 0], n[:, 1])
    keep = length > 0
    n, a = n[keep] / length[keep, None], a[keep]
    c = np.einsum("ij,ij->i", n, a)  # n·p ≤ c on the inside; c ≥ 0 since the origin is in the zone
    u = np.stack([np.cos(theta), np.sin(theta)], axis=-1)
    nu = u @ n.T  # (samples, edges)
    scale = np.max(np.abs(ring))
    with np.errstate(divide="ignore", invalid="ignore"):
        t = np.where(nu > 1e-12, c[None, :] / nu, np.inf)
    # a ray leaving the zone through an edge that passes through the origin gets t = 0
    t = np.where((nu > 1e-12) & (np.abs(c[None, :]) <= 1e-9 * scale), 0.0, t)
    return np.clip(np.min(t, axis=1), 0.0, None)


def _union_extent(region, theta):
    ext = np.zeros_like(theta)
    for zone in region.zones:
        if zone.kind in ("polygon", "closed"):
            ext = np.maximum(ext, _radial_extent(_ring(zone), theta))
    return ext


# ---------------------------------------------------------------------------------------------
# Zones against the exact region


def test_zones_are_convex(regions):
    """Every polygon zone is convex and counter-clockwise: no vertex turns clockwise."""
    for r in regions:
        for zone in r.zones:
            if zone.kind not in ("polygon", "closed"):
                continue
            p = _ring(zone)
            prev, nxt = np.roll(p, 1, axis=0), np.roll(p, -1, axis=0)
            e1, e2 = p - prev, nxt - p
            cross = e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0]
            scale = np.max(np.abs(p)) ** 2
            assert np.all(cross >= -1e-9 * scale), (r.thruster.name, zone.kind, cross.min() / scale)
            area2 = np.sum(p[:, 0] * nxt[:, 1] - nxt[:, 0] * p[:, 1])
            assert area2 > 0.0, (r.thruster.name, "zone is not counter-clockwise")


def test_zone_vertices_lie_on_exact_boundary(regions):
    """Each zone vertex (origin excluded) is at radius = exact capacity in its direction."""
    for r in regions:
        for zone in r.zones:
            v = _boundary_vertices(zone)
            radius = np.hypot(v[:, 0], v[:, 1])
            exact = r.capacity_n(np.arctan2(v[:, 1], v[:, 0]))
            assert np.all(radius > 0.0), r.thruster.name
            np.testing.assert_allclose(radius, exact, rtol=1e-9, err_msg=f"{r.thruster.name} {zone.kind}")


def test_approximation_error_within_one_percent(regions):
    """Reported polygon error ≤ 1 %, and 2000 sampled directions confirm it for each rotating unit."""
    for r in regions:
        assert r.approximation_error <= 0.01, r.thruster.name
        if not r.thruster.rotates:
            continue
        exact = r.capacity_n(SAMPLE_ANGLES)
        poly = _union_extent(r, SAMPLE_ANGLES)
        usable = exact > 0.0
        assert usable.sum() > N_SAMPLES // 2, r.thruster.name
        rel = np.abs(poly[usable] - exact[usable]) / exact[usable]
        assert rel.max() <= 0.01, (r.thruster.name, float(rel.max()),
                                   float(np.degrees(SAMPLE_ANGLES[usable][np.argmax(rel)])))
        # directions with no exact capacity (forbidden sectors) get no polygon thrust either
        assert np.all(poly[~usable] <= 1e-9 * r.forward_n), r.thruster.name


def test_no_zone_reaches_into_a_forbidden_sector(regions):
    """Zone vertices and the directions spanned by each fan are all allowed thrust angles."""
    for r in regions:
        for zone in r.zones:
            v = _boundary_vertices(zone)
            assert np.all(r.allowed(np.arctan2(v[:, 1], v[:, 0]))), (r.thruster.name, zone.kind)
            if zone.kind == "polygon":
                lo, hi = zone.theta_range
                inside = np.linspace(lo, hi, 201)[1:-1]
                assert np.all(r.allowed(inside)), (r.thruster.name, np.degrees(zone.theta_range))


def test_tunnel_segments_follow_the_y_axis(regions):
    """A tunnel's zone is the ±y segment of its nominal thrust × β_misc, both ways (Table 3-2)."""
    for r in regions:
        if r.thruster.type != "tunnel":
            continue
        (zone,) = r.zones
        assert zone.kind == "segment"
        v = np.asarray(zone.vertices)
        np.testing.assert_allclose(v[:, 0], 0.0, atol=1e-9)
        assert sorted(v[:, 1]) == pytest.approx([-r.reverse_n, r.forward_n], rel=1e-12)
        assert r.forward_n == r.reverse_n > 0.0


# ---------------------------------------------------------------------------------------------
# Rescue Vessel: forbidden sector, skeg loss, symmetry


@pytest.fixture(scope="module")
def rv():
    return load_vessel(builtin_vessel_path("rescue_vessel")).full_scale()


def test_rv_thr1_forbidden_sector(rv):
    """RV Thr1 may not flush Thr2: sector at 90° with half-width atan(0.1 + 3.1/9.38) = 23.3° (§6.1)."""
    r = build_region(rv, rv.thruster_index("Thr1"))
    half = math.atan(0.1 + 3.1 / 9.38)
    assert math.degrees(half) == pytest.approx(23.3, abs=0.05)
    (sector,) = r.sectors
    assert math.degrees(sector.centre_rad) == pytest.approx(90.0, abs=1e-9)
    assert sector.half_width_rad == pytest.approx(half, rel=1e-12)
    edge_lo, edge_hi = 90.0 - math.degrees(half), 90.0 + math.degrees(half)
    inside = np.radians([90.0, edge_lo + 0.1, edge_hi - 0.1])
    outside = np.radians([edge_lo - 0.1, edge_hi + 0.1, 0.0, 180.0, 270.0])
    assert np.all(r.capacity_n(inside) == 0.0)
    assert np.all(r.capacity_n(outside) > 0.0)


def test_rv_port_azimuth_skeg_loss(rv):
    """RV Thr1 flushing the skeg: Table 3-7 breakpoints and the dip 2α_maxloss/π − 1, linear between."""
    i = rv.thruster_index("Thr1")
    t, skeg = rv.thrusters[i], rv.skegs[0]
    dx, dy = skeg.x_m - t.x_m, skeg.y_m - t.y_m  # (3.276, −4.69): skeg is aft-most point ahead of Thr1
    assert skeg.x_m > t.x_m and t.y_m > skeg.y_m and t.z_m > 0.0
    s = math.hypot(dx, dy)
    assert s < 15.0 * t.diameter_m  # open propeller: applies within 15·D
    a_jet = math.atan(0.6 * t.diameter_m / s)
    a_flush = math.pi / 2 - math.atan(dx / dy)
    a_max = min(max(a_flush + a_jet, math.pi / 2), math.pi)
    dip = 2.0 * a_max / math.pi - 1.0
    start = max(a_flush - a_jet, 0.0)
    end = min(a_max + 4.0 * a_jet, math.pi)
    # the race of a thrust at α_flush points from the thruster straight at the skeg
    assert math.degrees(a_flush) == pytest.approx(math.degrees(math.atan2(dy, dx)) + 360.0 - 180.0, abs=1e-9)

    r = build_region(rv, i)
    f = lambda deg: float(r.loss_factor(math.radians(deg)))  # noqa: E731
    assert float(r.loss_factor(a_max)) == pytest.approx(dip, rel=1e-12)
    assert 0.5 < dip < 0.7  # a sizeable dip, hand value 0.588
    assert float(r.loss_factor(start)) == pytest.approx(1.0, abs=1e-12)
    assert float(r.loss_factor(end)) == pytest.approx(1.0, abs=1e-12)
    assert f(0.0) == 1.0 and f(math.degrees(start) - 1.0) == 1.0 and f(270.0) == 1.0
    mid_in = 0.5 * (start + a_max)
    mid_out = 0.5 * (a_max + end)
    assert float(r.loss_factor(mid_in)) == pytest.approx(0.5 * (1.0 + dip), rel=1e-12)
    assert float(r.loss_factor(mid_out)) == pytest.approx(0.5 * (1.0 + dip), rel=1e-12)
    # the capacity carries the loss: nominal thrust × β_misc × factor
    assert float(r.capacity_n(a_max)) == pytest.approx(r.forward_n * dip, rel=1e-12)


@pytest.mark.parametrize("name", VESSELS)
def test_symmetric_vessel_gives_mirror_regions(name):
    """Port and starboard azimuths are mirror images: capacity of Thr1 at θ = capacity of Thr2 at −θ."""
    v = load_vessel(builtin_vessel_path(name)).full_scale()
    r1 = build_region(v, v.thruster_index("Thr1"))
    r2 = build_region(v, v.thruster_index("Thr2"))
    c1 = r1.capacity_n(SAMPLE_ANGLES)
    c2 = r2.capacity_n(-SAMPLE_ANGLES)
    np.testing.assert_allclose(c2, c1, rtol=1e-9, atol=1e-9 * r1.forward_n)
    assert np.any(c1 == 0.0) and np.any(c1 < 0.99 * r1.forward_n)  # both features present to mirror


# ---------------------------------------------------------------------------------------------
# Working thruster flushing a dead one (§6.2)


def _two_azimuths(spacing_m=10.0, diameter_m=2.0):
    hull = dict(lpp_m=80.0, breadth_m=18.0, draft_m=6.0, los_m=86.0, x_los_m=-1.0, bow_angle_deg=22.9,
                c_wl_aft=0.9, frontal_wind_area_m2=200.0, lateral_wind_area_m2=800.0, x_lateral_wind_m=5.0,
                lateral_current_area_m2=490.0, x_lateral_current_m=-1.5)
    az = dict(type="azimuth", propeller="open", y_m=0.0, z_m=-1.0, diameter_m=diameter_m, brake_power_kw=1000.0)
    return vessel_from_mapping({
        "name": "two azimuths",
        "hull": hull,
        "thrusters": [dict(az, name="Aft", x_m=-spacing_m / 2), dict(az, name="Fwd", x_m=spacing_m / 2)],
    })


def test_dead_thruster_flushing_loss():
    """Aft unit pushing astern flushes the dead forward unit: β = 1 − 1/(0.02(s/D)² + 0.25 s/D + 1.2)."""
    s, d = 10.0, 2.0
    v = _two_azimuths(s, d)
    r = build_region(v, 0, dead=frozenset({1}))
    centre = math.pi  # thrust astern sends the race forward, onto the dead unit
    beta_c = 1.0 - 1.0 / (0.02 * (s / d) ** 2 + 0.25 * (s / d) + 1.2)
    phi = math.atan(0.6 * d / s)
    assert float(r.loss_factor(centre)) == pytest.approx(beta_c, rel=1e-12)
    assert beta_c == pytest.approx(1.0 - 1.0 / 2.95, rel=1e-12)
    for off in (phi + 1e-6, phi + 0.05, math.pi / 2, math.pi):
        assert float(r.loss_factor(centre + off)) == 1.0
        assert float(r.loss_factor(centre - off)) == 1.0
    assert r.sectors == ()  # flushing a dead unit is a loss, not a forbidden sector
    assert float(r.capacity_n(centre)) == pytest.approx(r.forward_n * beta_c, rel=1e-12)


def test_dead_thruster_loss_is_a_straight_chord():
    """Between the sector centre and its edge the boundary is a straight line (Cartesian, Fig. 3-6)."""
    s, d = 10.0, 2.0
    r = build_region(_two_azimuths(s, d), 0, dead=frozenset({1}))
    beta_c = 1.0 - 1.0 / (0.02 * (s / d) ** 2 + 0.25 * (s / d) + 1.2)
    phi = math.atan(0.6 * d / s)
    # in a frame turned so the centre is at angle 0: chord from β_c·(1, 0) to (cos φ, sin φ)
    p0, p1 = np.array([beta_c, 0.0]), np.array([math.cos(phi), math.sin(phi)])
    for delta in (0.25 * phi, 0.5 * phi, 0.8 * phi):
        u = np.array([math.cos(delta), math.sin(delta)])
        rho, _ = np.linalg.solve(np.column_stack([u, p0 - p1]), p0)  # ρ·u = p0 + t(p1 − p0)
        assert float(r.loss_factor(math.pi + delta)) == pytest.approx(rho, rel=1e-12)
        assert float(r.loss_factor(math.pi - delta)) == pytest.approx(rho, rel=1e-12)


def test_working_neighbour_gives_forbidden_sector_instead():
    """With both units working the same direction is forbidden (§6.1), half-width atan(0.1 + D/s)."""
    r = build_region(_two_azimuths(10.0, 2.0), 0)
    (sector,) = r.sectors
    assert abs(math.cos(sector.centre_rad) + 1.0) < 1e-12  # centred astern
    assert sector.half_width_rad == pytest.approx(math.atan(0.1 + 2.0 / 10.0), rel=1e-12)
    assert float(r.capacity_n(math.pi)) == 0.0
    assert r.losses == ()


# ---------------------------------------------------------------------------------------------
# One angle at a time: the scalar twins the nonlinear reference uses


def _shaft_with_rudder():
    hull = dict(lpp_m=80.0, breadth_m=16.0, draft_m=5.0, los_m=84.0, x_los_m=0.0, bow_angle_deg=25.0,
                c_wl_aft=1.0, frontal_wind_area_m2=300.0, lateral_wind_area_m2=900.0, x_lateral_wind_m=3.0,
                lateral_current_area_m2=400.0, x_lateral_current_m=0.0)
    shaft = dict(type="shaft", propeller="open", pitch="cpp", reverse=True, rudder="flap", rudder_area_m2=9.0,
                 rudder_max_deg=35.0, x_m=-38.0, z_m=2.0, diameter_m=3.5, brake_power_kw=2000.0)
    tunnel = dict(type="tunnel", tunnel_inlet="rounded", x_m=35.0, y_m=0.0, z_m=2.0, diameter_m=2.0,
                  brake_power_kw=800.0)
    return vessel_from_mapping({"name": "twin screw", "hull": hull, "thrusters": [
        dict(shaft, name="PS", y_m=4.0), dict(shaft, name="SB", y_m=-4.0), dict(tunnel, name="BT")]})


def _twin_case_regions():
    """Every kind of region and loss: the built-in vessels intact and with each unit dead (sectors,
    skeg and dead-flushing losses, tunnels), shaft lines with rudders, a periodic Level 2 table."""
    out = []
    for name in VESSELS:
        v = load_vessel(builtin_vessel_path(name)).full_scale()
        out += build_regions(v)
        for dead in range(len(v.thrusters)):
            out += build_regions(v, frozenset({dead}))
    out += build_regions(_shaft_with_rudder())
    out.append(build_region(_two_azimuths(10.0, 2.0), 0, dead=frozenset({1})))
    table = table_loss("table", [0.0, 45.0, 90.0, 180.0, 270.0, 330.0], [1.0, 0.8, 0.9, 0.7, 0.95, 1.0])
    out.append(dataclasses.replace(out[0], losses=(table,)))
    return out


def test_scalar_capacity_loss_and_allowed_equal_the_array_path():
    """capacity_at / loss_factor_at / allowed_at on one float equal capacity_n / loss_factor /
    allowed on an array to 1e-12 relative, on random angles of several turns either way and on
    the sector edges, loss breakpoints and segment axes, each hit and missed by 1e-12 to 2e-9."""
    rng = np.random.default_rng(11)
    seen = {"forbidden": 0, "loss": 0, "fan": 0}
    for r in _twin_case_regions():
        eps = np.array([0.0, 1e-12, -1e-12, 1e-9, -1e-9, 2e-9, -2e-9])
        edges = [s.centre_rad + side * s.half_width_rad for s in r.sectors for side in (-1.0, 1.0)]
        kinks = [b for loss in r.losses for b in loss.breakpoints_rad]
        axes = [0.0, 0.5 * math.pi, math.pi, 1.5 * math.pi]
        special = (np.array(edges + kinks + axes)[:, None] + eps[None, :]).ravel()
        theta = np.concatenate([rng.uniform(-4 * math.pi, 4 * math.pi, 2000), rng.uniform(-0.6, 0.6, 200),
                                special, special + 2 * math.pi, special - 4 * math.pi])
        cap, loss, ok = r.capacity_n(theta), r.loss_factor(theta), r.allowed(theta)
        cap_at = np.array([r.capacity_at(t) for t in theta.tolist()])
        loss_at = np.array([r.loss_factor_at(t) for t in theta.tolist()])
        ok_at = np.array([r.allowed_at(t) for t in theta.tolist()])
        name = r.thruster.name
        np.testing.assert_allclose(cap_at, cap, rtol=1e-12, atol=0.0, err_msg=name)
        np.testing.assert_allclose(loss_at, loss, rtol=1e-12, atol=0.0, err_msg=name)
        np.testing.assert_array_equal(ok_at, ok, err_msg=name)
        seen["forbidden"] += int(np.sum(~ok))
        seen["loss"] += int(np.sum(loss < 0.999))
        seen["fan"] += int(np.sum((cap > 0) & (np.abs(np.sin(theta)) > 0.01))) if r.rudder != (0.0, 0.0) else 0
    assert min(seen.values()) > 100, seen  # every feature was exercised


def test_a_level2_loss_table_is_linear_in_angle_and_periodic():
    """angle;factor rows at 0, 90, 180, 270°: halfway values between them, across 360°/0° too."""
    from static_tool.interactions import table_loss

    loss = table_loss("measured", [0.0, 90.0, 180.0, 270.0], [1.0, 0.8, 0.6, 0.4])
    assert loss.name == "measured"
    assert loss.breakpoints_rad == pytest.approx((0.0, math.pi / 2, math.pi, 3 * math.pi / 2))
    assert loss.evaluate(np.deg2rad([45.0, 315.0, -45.0, 360.0])) == pytest.approx([0.9, 0.7, 0.7, 1.0])


def _pair(spacing_m: float, propeller: str, dead_type: str = "azimuth"):
    hull = dict(lpp_m=80.0, breadth_m=18.0, draft_m=6.0, los_m=86.0, x_los_m=-1.0, bow_angle_deg=22.9,
                c_wl_aft=0.9, frontal_wind_area_m2=200.0, lateral_wind_area_m2=800.0, x_lateral_wind_m=5.0,
                lateral_current_area_m2=490.0, x_lateral_current_m=-1.5)
    aft = dict(name="Aft", type="azimuth", propeller=propeller, x_m=-spacing_m / 2, y_m=0.0, z_m=-1.0, diameter_m=2.0,
               brake_power_kw=1000.0)
    fwd = dict(name="Fwd", type=dead_type, x_m=spacing_m / 2, y_m=0.0, z_m=-1.0, diameter_m=2.0, brake_power_kw=1000.0)
    fwd.update({"propeller": "open"} if dead_type != "tunnel" else {"tunnel_inlet": "broken"})
    return vessel_from_mapping({"name": "pair", "hull": hull, "thrusters": [aft, fwd]})


@pytest.mark.parametrize("propeller, reach_d, spread", [("open", 8.0, 0.6), ("ducted", 4.0, 0.35)])
def test_dead_thruster_flushing_reach_and_width_by_propeller(propeller: str, reach_d: float, spread: float):
    """§3.11.4: the loss applies below 8 D (open) / 4 D (ducted) and spans ±atan(0.6 D/s) / ±atan(0.35 D/s)
    about the direction towards the dead unit (its sector edges are the breakpoints, the boundary a
    chord); at the edge the factor is back to 1. A dead tunnel is never flushed."""
    from static_tool.interactions import dead_flushing_loss

    d = 2.0
    s = 0.75 * reach_d * d
    loss = dead_flushing_loss(_pair(s, propeller), 0, 1)
    assert loss is not None and loss.cartesian and "Fwd" in loss.name
    phi = math.atan(spread * d / s)
    assert loss.breakpoints_rad == pytest.approx((math.pi - phi, math.pi, math.pi + phi))
    beta_c = 1.0 - 1.0 / (0.02 * (s / d) ** 2 + 0.25 * (s / d) + 1.2)
    assert loss.evaluate(np.array([math.pi, math.pi + 0.999 * phi, math.pi - 1.001 * phi])) == \
        pytest.approx([beta_c, 1.0, 1.0], abs=2e-3)
    assert dead_flushing_loss(_pair(1.01 * reach_d * d, propeller), 0, 1) is None
    assert dead_flushing_loss(_pair(0.99 * reach_d * d, propeller), 0, 1) is not None
    assert dead_flushing_loss(_pair(s, propeller, dead_type="tunnel"), 0, 1) is None


# ---------------------------------------------------------------------------------------------
# A rudder fan with forbidden zones (§3.10 with Table A-6)


def _one_shaft_with_rudder(zones_deg):
    """A shaft line with a flap rudder on the centreline, without astern, with user zones, and
    the bow tunnel (so that a demand fixes the shaft line's force, and nothing more)."""
    base = _shaft_with_rudder()
    shaft = dataclasses.replace(base.thrusters[0], name="S", y_m=0.0, reverse=False,
                                forbidden_zones_deg=tuple(tuple(z) for z in zones_deg))
    return dataclasses.replace(base, thrusters=(shaft, base.thrusters[2]))


def _fan_demand(region, theta_deg, fraction=0.5):
    """(Fx, Fy, Mz) of the shaft line pushing ``fraction`` of its capacity at ``theta_deg`` with
    the tunnel idle: the only allocation of it (three equations, three unknowns)."""
    th = math.radians(theta_deg)
    t = fraction * float(region._fan_capacity(np.array(th)) * region.loss_factor(th))
    x = region.thruster.x_m
    return np.array([t * math.cos(th), t * math.sin(th), x * t * math.sin(th)])


@pytest.mark.parametrize("zones_deg, blocked_deg, open_deg", [
    ([[355.0, 5.0]], (0.0, 3.0, -4.0), (8.0, -8.0, 20.0)),       # on the shaft direction: the fan splits
    ([[10.0, 20.0]], (12.0, 15.0, 19.0), (0.0, 5.0, 22.0, -15.0)),  # around a deflected force
])
def test_rudder_fan_honours_forbidden_zones(zones_deg, blocked_deg, open_deg):
    """The fan's zones leave out a user zone: no vertex inside it, the exact capacity there is 0,
    a demand that needs it is proven infeasible and one beside it is allocated within capacity
    (finite utilisation); the exact reference agrees. Before, the fan ignored the zone: the QP
    delivered thrust inside it, reported with infinite utilisation and power."""
    vessel = _one_shaft_with_rudder(zones_deg).full_scale()
    regions = build_regions(vessel)
    region = regions[0]
    sector = region.sectors[-1]
    for z in region.zones:
        ang = np.arctan2(z.vertices[:, 1], z.vertices[:, 0])
        inside = np.abs(angle_offset(ang, sector.centre_rad)) < sector.half_width_rad - 1e-9
        assert not np.any(inside & (np.hypot(z.vertices[:, 0], z.vertices[:, 1]) > 0.0)), zones_deg
    qp = QpAllocator(regions)
    exact = ExactAllocator(regions)
    for th in blocked_deg:
        assert float(region.capacity_n(math.radians(th))) == 0.0
        res = qp.allocate(_fan_demand(region, th))
        assert not res.feasible and res.unsettled == 0, th
        assert not exact.allocate(_fan_demand(region, th)).feasible, th
    for th in open_deg:
        res = qp.allocate(_fan_demand(region, th))
        assert res.feasible, th
        assert 0.49 < res.thrusters[0].utilisation < 0.52 and math.isfinite(res.total_power_kw), th
        assert exact.allocate(_fan_demand(region, th)).feasible, th


def test_rudder_fan_wholly_forbidden_gives_nothing():
    """A user zone over the whole fan of a shaft line without astern leaves it a zero region."""
    regions = build_regions(_one_shaft_with_rudder([[300.0, 60.0]]).full_scale())
    assert [z.kind for z in regions[0].zones] == ["zero"]
    assert not QpAllocator(regions).allocate(_fan_demand(regions[0], 0.0)).feasible

"""The power plant in Level 1: power-limited allocation against hand calculations, derating by a
lost switchboard, the chords of π^(2/3), and the power_plant section's validation."""

from __future__ import annotations

import copy

import numpy as np
import pytest
import yaml

from static_tool import CapabilityOptions, QpAllocator, build_regions, builtin_vessel_path, capability, vessel_from_mapping
from static_tool.errors import InputError
from static_tool.power_limit import CHORD_TOLERANCE, chord_nodes, chord_rows
from static_tool.power_plant import power_limits
from static_tool.sweep import allocate_demand, failure_cases
from static_tool.vessel import load_vessel

HULL = {"lpp_m": 80, "breadth_m": 16, "draft_m": 5, "los_m": 84, "x_los_m": 0, "bow_angle_deg": 25,
        "c_wl_aft": 1.0, "frontal_wind_area_m2": 300, "lateral_wind_area_m2": 900, "x_lateral_wind_m": 3,
        "lateral_current_area_m2": 400, "x_lateral_current_m": 0}
AZ = {"name": "A", "type": "azimuth", "propeller": "open", "x_m": 0.0, "y_m": 0.0, "z_m": 2.0, "diameter_m": 3.0,
      "brake_power_kw": 2000.0}


def _vessel(thrusters, plant, groups=()):
    return vessel_from_mapping({"name": "plant test", "hull": HULL, "thrusters": thrusters, "power_plant": plant,
                                "failure_groups": list(groups)})


def _largest(allocate, direction):
    """The largest multiple of ``direction`` that ``allocate`` finds feasible (bisection, 1e-6)."""
    lo, hi = 0.0, 1.0
    while allocate(hi * direction).feasible:
        lo, hi = hi, 2.0 * hi
    while hi - lo > 1e-6 * hi:
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if allocate(mid * direction).feasible else (lo, mid)
    return lo


def test_chords_lie_below_the_power_law_within_their_tolerance():
    """σ ≤ a + b·π is below π^(2/3) everywhere on [0, 1], equal at every node, and at most
    CHORD_TOLERANCE short above the first node."""
    a, b = chord_rows()
    x = np.concatenate([np.linspace(0.0, 1.0, 20001), np.geomspace(1e-3, 1.0, 20001)])
    sigma = np.min(a[:, None] + b[:, None] * x[None, :], axis=0)
    exact = x ** (2.0 / 3.0)
    assert np.all(sigma <= exact + 1e-15)
    above = x >= 1e-3
    assert np.max(1.0 - sigma[above] / exact[above]) <= CHORD_TOLERANCE
    nodes = chord_nodes()
    assert np.allclose(np.min(a[:, None] + b[:, None] * nodes[None, :], axis=0), nodes ** (2.0 / 3.0), rtol=1e-12)


@pytest.mark.parametrize("plant, usable_kw", [
    # one generator of 1000 kW on one switchboard: 10 % reserve (DNV-ST-0111 3.12.3) leaves 900 kW
    ({"switchboards": [{"name": "SB1"}], "generators": [{"name": "G1", "switchboard": "SB1", "rated_kw": 1000}],
      "feeds": {"A": "SB1"}}, 900.0),
    # a hotel load of 150 kW is more than the 100 kW reserve: it takes the rest
    ({"switchboards": [{"name": "SB1"}], "generators": [{"name": "G1", "switchboard": "SB1", "rated_kw": 1000}],
      "consumers": [{"name": "hotel", "switchboard": "SB1", "power_kw": 150}], "feeds": {"A": "SB1"}}, 850.0),
    # a battery of 500 kWh counts 0.6·500/0.5 h = 600 kW, below its 800 kW discharge limit (3.12.2)
    ({"switchboards": [{"name": "SB1"}], "generators": [{"name": "G1", "switchboard": "SB1", "rated_kw": 400}],
      "batteries": [{"name": "B1", "switchboard": "SB1", "energy_kwh": 500, "max_discharge_kw": 800}],
      "feeds": {"A": "SB1"}}, 900.0),
    # a diesel driving the azimuth directly keeps no reserve
    ({"switchboards": [{"name": "SB1"}], "direct_drives": [{"name": "ME1", "thruster": "A", "rated_kw": 900}]},
     900.0),
])
def test_single_thruster_power_limit_is_exact(plant, usable_kw):
    """One azimuth at the origin pushing ahead (a vertex of its polygon): the power-limited thrust
    is T_max·(P_usable / P_B)^(2/3) (P = P_B·u^1.5) to the chords' 0.1 %, the power drawn at the
    limit is the usable power, and the binding limit is the group's power, not the thrust."""
    vessel = _vessel([AZ], plant)
    dead, limits = power_limits(vessel.power_plant, ["A"], [2000.0])
    assert dead == frozenset() and limits is not None and limits.usable_kw == pytest.approx((usable_kw,))
    regions = build_regions(vessel)
    qp = QpAllocator(regions, power=limits)
    want = regions[0].forward_n * (usable_kw / 2000.0) ** (2.0 / 3.0)
    got = _largest(qp.allocate, np.array([1.0, 0.0, 0.0]))
    assert want * (1.0 - CHORD_TOLERANCE) <= got <= want * (1.0 + 1e-5)
    res = qp.allocate([0.9999 * got, 0.0, 0.0])
    assert res.feasible and res.thrusters[0].power_kw <= usable_kw * (1 + 1e-6)
    (name, used, usable), = res.power_groups
    assert usable == pytest.approx(usable_kw) and used == pytest.approx(res.thrusters[0].power_kw)
    assert res.limits == (f"power {name}",) and used > 0.99 * usable_kw
    assert not qp.allocate([1.001 * want, 0.0, 0.0]).feasible
    # without the plant the same thruster goes to its full thrust
    assert _largest(QpAllocator(regions).allocate, np.array([1.0, 0.0, 0.0])) == pytest.approx(
        regions[0].forward_n, rel=1e-5)


def test_a_plant_that_covers_every_thruster_changes_nothing():
    """A group whose usable power covers every feed cannot bind: it adds no rows, and the
    allocation is bit for bit the one without a plant."""
    vessel = _vessel([AZ], {"switchboards": [{"name": "SB1"}], "feeds": {"A": "SB1"},
                            "generators": [{"name": "G1", "switchboard": "SB1", "rated_kw": 3000}]})
    assert power_limits(vessel.power_plant, ["A"], [2000.0]) == (frozenset(), None)
    regions = build_regions(vessel)
    a = allocate_demand(vessel, np.array([1e5, 3e4, 0.0]))
    b = QpAllocator(regions).allocate([1e5, 3e4, 0.0])
    assert np.array_equal(a.u, b.u) and a.power_groups == ()


TWO = [dict(AZ, name="P", y_m=5.0), dict(AZ, name="S", y_m=-5.0)]
TWO_BOARDS = {"switchboards": [{"name": "SB1"}, {"name": "SB2"}],
              "bus_ties": [{"between": ["SB1", "SB2"], "closed": True}],
              "generators": [{"name": "G1", "switchboard": "SB1", "rated_kw": 1000},
                             {"name": "G2", "switchboard": "SB2", "rated_kw": 1000}],
              "feeds": {"P": {"SB1": 0.5, "SB2": 0.5}, "S": {"SB1": 0.5, "SB2": 0.5}}}


def test_losing_one_of_two_switchboards_halves_the_power():
    """Two azimuths side by side, each with a motor on either board, two 1000 kW generators on a
    closed bus-tie: ahead they share the load, so F_max = 2·T_max·(P_usable / 2 P_B)^(2/3) with
    1800 kW intact and 900 kW without SB1 (its generator gone, the thrusters derated to their SB2
    motors). The limit falls by (1/2)^(2/3), and at it each case draws all its usable power."""
    vessel = _vessel(TWO, TWO_BOARDS, [{"name": "port board", "switchboards": ["SB1"]}])
    region = build_regions(vessel)[0]
    t_max = region.forward_n
    # ahead is not a vertex here (the flushing sectors start the polygons): its chord error too
    short = CHORD_TOLERANCE + region.approximation_error
    ahead = np.array([1.0, 0.0, 0.0])
    got = {}
    for lost, usable in ((frozenset(), 1800.0), (frozenset({"SB1"}), 900.0)):
        want = 2.0 * t_max * (usable / 4000.0) ** (2.0 / 3.0)

        def alloc(tau, lost=lost):
            return allocate_demand(vessel, tau, lost=lost)

        got[lost] = _largest(alloc, ahead)
        assert want * (1.0 - short) <= got[lost] <= want * (1.0 + 1e-5), lost
        res = alloc(0.9999 * got[lost] * ahead)
        assert sum(used for _, used, _ in res.power_groups) == pytest.approx(usable, rel=3e-3)
    assert got[frozenset({"SB1"})] / got[frozenset()] == pytest.approx(0.5 ** (2.0 / 3.0), rel=short)
    # the failure group and the single failure of SB1 are the same case
    cases = {name: (dead, lost) for name, dead, lost in failure_cases(vessel, "all")}
    assert cases["SB1"] == (frozenset(), frozenset({"SB1"})) and cases["port board"] == cases["SB1"]
    assert {"G1", "G2", "SB2"} <= set(cases)


def test_a_thruster_without_power_is_dead_and_one_with_part_of_its_feeds_is_derated():
    plant = copy.deepcopy(TWO_BOARDS)
    plant["bus_ties"][0]["closed"] = False
    plant["feeds"]["P"] = "SB1"
    vessel = _vessel(TWO, plant)
    dead, limits = power_limits(vessel.power_plant, ["P", "S"], [2000.0, 2000.0], frozenset({"SB1"}))
    assert dead == frozenset({0}) and limits is not None
    assert limits.feeds == ((1, 0, 1000.0),) and limits.usable_kw == (900.0,) and limits.names == ("SB2",)
    # G1 lost: SB1 is alive with nothing to give, so P (on SB1 only) is dead and S keeps its SB2
    # motor, 1000 kW on SB2's 900 kW usable
    dead, limits = power_limits(vessel.power_plant, ["P", "S"], [2000.0, 2000.0], frozenset({"G1"}))
    assert dead == frozenset({0}) and limits is not None and limits.names == ("SB2",)
    assert limits.usable_kw == (900.0,) and limits.feeds == ((1, 0, 1000.0),)  # group 0 of the binding ones
    res = allocate_demand(vessel, np.array([1e5, 0.0, 5e5]), lost=frozenset({"G1"}))  # S alone, at y = -5 m
    assert res.feasible and res.thrusters[0].thrust_n == 0.0 and res.power_groups[0][0] == "SB2"


# ---------------------------------------------------------------------------------------------
# The section's validation: one line naming file, field and value


def _error(tmp_path, plant, groups=None):
    raw = {"name": "plant test", "hull": HULL, "thrusters": TWO, "power_plant": plant}
    if groups is not None:
        raw["failure_groups"] = groups
    path = tmp_path / "v.yaml"
    path.write_text(yaml.safe_dump(raw), encoding="utf-8")
    with pytest.raises(InputError) as exc:
        load_vessel(path)
    msg = str(exc.value)
    assert str(path) in msg and "\n" not in msg
    return exc.value


def _with(**changes):
    plant = copy.deepcopy(TWO_BOARDS)
    plant.update(changes)
    return plant


@pytest.mark.parametrize("plant, field, value", [
    (_with(feeds={"P": "SB3", "S": "SB1"}), "power_plant.feeds.P.SB3", 1.0),
    (_with(feeds={"P": "SB1"}), "power_plant.feeds.S", "<missing>"),
    (_with(feeds={"P": {"SB1": 0.5, "SB2": 0.4}, "S": "SB1"}), "power_plant.feeds.P", {"SB1": 0.5, "SB2": 0.4}),
    (_with(feeds={"P": "SB1", "S": "SB1", "X": "SB1"}), "power_plant.feeds.X", "SB1"),
    (_with(generators=[{"name": "G1", "switchboard": "SB9", "rated_kw": 1000}]), "power_plant.generators[0].switchboard",
     "SB9"),
    (_with(generators=[{"name": "G1", "switchboard": "SB1", "rated_kw": -5}]), "power_plant.generators[0].rated_kw",
     -5.0),
    (_with(bus_ties=[{"between": ["SB1", "SB1"]}]), "power_plant.bus_ties[0].between", ["SB1", "SB1"]),
    (_with(batteries=[{"name": "B", "switchboard": "SB1", "power_kw": 100, "energy_kwh": 50}]),
     "power_plant.batteries[0]", ["energy_kwh", "power_kw"]),
    (_with(reserve_fraction=1.2), "power_plant.reserve_fraction", 1.2),
    (_with(switchboard=[]), "power_plant.switchboard", []),
])
def test_bad_power_plant_is_refused_in_one_line(tmp_path, plant, field, value):
    err = _error(tmp_path, plant)
    assert err.field == field and err.value == value


def test_failure_group_names_unknown_switchboard_or_prime_mover(tmp_path):
    err = _error(tmp_path, TWO_BOARDS, [{"name": "g", "switchboards": ["SB7"]}])
    assert err.field == "failure_groups[0].switchboards[0]" and err.value == "SB7"
    err = _error(tmp_path, TWO_BOARDS, [{"name": "g", "prime_movers": ["G9"]}])
    assert err.field == "failure_groups[0].prime_movers[0]" and "G1, G2" in str(err)
    err = _error(tmp_path, TWO_BOARDS, [{"name": "g"}])
    assert err.field == "failure_groups[0].thrusters"


def test_model_scale_plant_is_froude_scaled():
    """A model's plant is at its own scale: full_scale() multiplies every power by λ^3.5."""
    plant = copy.deepcopy(TWO_BOARDS)
    v = vessel_from_mapping({"name": "model", "scale": 36.0, "hull": HULL, "thrusters": TWO, "power_plant": plant})
    full = v.full_scale().power_plant
    assert full is not None and full.generators[0].rated_kw == pytest.approx(1000.0 * 36.0**3.5, rel=1e-12)


def test_worked_example_starboard_switchboard_failure_is_power_limited():
    """static_tool/vessels/rescue_vessel_power.yaml: losing the starboard board leaves the port
    board's 1980 kW usable (2 x 1100 kW, 10 % reserve) for 3105 kW of thrusters, so the continuous
    capability falls below the same failure counted in thrusters only (rescue_vessel.yaml) in each
    of 0/90/180/270 deg; at the largest side force it can hold, the port board's power binds."""

    dirs = (0.0, 90.0, 180.0, 270.0)
    opts = CapabilityOptions(directions_deg=dirs, failure="starboard_switchboard")
    thrust = capability(load_vessel(builtin_vessel_path("rescue_vessel")), opts).cases["starboard_switchboard"]
    plant_vessel = load_vessel(builtin_vessel_path("rescue_vessel_power"))
    power = capability(plant_vessel, opts).cases["starboard_switchboard"]
    assert power.dead == thrust.dead == ("Thr2", "Thr5")
    assert np.all(power.fractions < thrust.fractions - 0.05)
    def alloc(tau):
        return allocate_demand(plant_vessel, tau, lost=frozenset({"SB_stbd"}))

    sway = _largest(alloc, np.array([0.0, 1.0, 0.0]))  # the most side force the port board can give
    res = alloc(np.array([0.0, 0.9999 * sway, 0.0]))
    assert res.feasible and "power SB_port" in res.limits
    (name, used, usable), = res.power_groups
    assert name == "SB_port" and usable == pytest.approx(2 * 1100 * 0.9) and used <= usable * (1 + 1e-6)

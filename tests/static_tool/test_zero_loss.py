"""A thrust direction of no capacity: DNV-ST-0111 Tables 3-7/3-8 give a loss factor of 0 where the
angle of largest skeg loss is clamped at 90°/270° (an azimuth forward of the skeg's aft end, close
beside it). The allocator gives no thrust that way, never divides by the zero, and allocate and
capability run and report."""

from __future__ import annotations

import json
import math
import subprocess
import sys

import numpy as np
import pytest
import yaml

from static_tool import ExactAllocator, QpAllocator, build_regions, vessel_from_mapping
from static_tool.reference import sample_feasible_demands
from static_tool.sweep import CapabilityOptions, capability

HULL = {"lpp_m": 80, "breadth_m": 16, "draft_m": 5, "los_m": 84, "x_los_m": 0, "bow_angle_deg": 25,
        "c_wl_aft": 1.0, "frontal_wind_area_m2": 300, "lateral_wind_area_m2": 900, "x_lateral_wind_m": 3,
        "lateral_current_area_m2": 400, "x_lateral_current_m": 0}
SKEG = {"x_m": -37.8, "y_m": 0.0}
#: 2.8 m forward of the skeg's aft end, 3 m to port of it: a_flush + a_jet = 69° < 90°, so Table 3-7's
#: angle of largest loss is clamped at 90° and the factor there is 2·90°/180° − 1 = 0 (thrust to port).
AZP = {"name": "AzP", "type": "azimuth", "propeller": "open", "x_m": -35.0, "y_m": 3.0, "z_m": 2.0,
       "diameter_m": 2.0, "brake_power_kw": 1000.0}
AZF = dict(AZP, name="AzF", x_m=30.0, y_m=0.0)  # far from the skeg and from AzP: no loss, no sector
BT = {"name": "BT", "type": "tunnel", "tunnel_inlet": "rounded", "x_m": 35.0, "y_m": 0.0, "z_m": 2.0,
      "diameter_m": 2.0, "brake_power_kw": 800.0}


def _mapping(*thrusters: dict, skeg: bool = True) -> dict:
    return {"name": "skeg test", "hull": HULL, "skegs": [SKEG] if skeg else [], "thrusters": list(thrusters)}


def _regions(*thrusters: dict, skeg: bool = True):
    return build_regions(vessel_from_mapping(_mapping(*thrusters, skeg=skeg)).full_scale())


def test_the_dnv_loss_is_zero_in_one_direction_of_the_azimuth():
    (azp, _) = _regions(AZP, BT)
    assert float(azp.loss_factor(math.pi / 2)) == 0.0 and float(azp.capacity_n(math.pi / 2)) == 0.0
    assert float(azp.loss_factor(3 * math.pi / 2)) == 1.0 and azp.sectors == ()
    assert all(z.power_loss > 0.0 for z in azp.zones)


def test_no_thrust_into_the_dead_direction():
    """AzP and a bow tunnel: (0, F, −35F) can only be AzP pushing (0, F) at 90°, which it cannot:
    infeasible, proven; (0, −F, 35F), the same at 270°, is feasible."""
    regions = _regions(AZP, BT)
    qp = QpAllocator(regions)
    f = 1e4
    dead = qp.allocate([0.0, f, -35.0 * f])
    assert not dead.feasible and dead.unsettled == 0
    ok = qp.allocate([0.0, -f, 35.0 * f])
    assert ok.feasible
    assert ok.thrusters[0].tx_n == pytest.approx(0.0, abs=1e-6 * f) and ok.thrusters[0].ty_n == pytest.approx(-f)
    # towards the dead direction the deliverable thrust shrinks to nothing: 10° off 90°, a little
    azp = regions[0]
    near = math.radians(80.0)
    cap = float(azp.capacity_n(near))
    assert 0.0 < cap < 0.2 * azp.forward_n
    bt_y = 0.5 * cap * math.sin(near)  # a demand AzP can meet only at 80°, within its capacity there
    t = np.array([math.cos(near), math.sin(near)]) * 0.5 * cap
    res = qp.allocate([t[0], t[1] + bt_y, -35.0 * t[1] - 3.0 * t[0] + 35.0 * bt_y])
    assert res.feasible and abs(res.thrusters[0].angle_rad - near) < 1e-6


def test_allocation_with_a_dead_direction_is_valid_and_near_the_exact_optimum():
    regions = _regions(AZP, AZF, BT)
    qp = QpAllocator(regions)
    exact = ExactAllocator(regions, starts=3, seed=4)
    azp = regions[0]
    for tau in [np.array([0.0, 1e5, 0.0]), np.array([0.0, 2e4, -7e5])] + sample_feasible_demands(regions, 20, seed=6):
        a = qp.allocate(tau)
        assert a.feasible
        t = a.thrusters[0]
        if t.thrust_n > 0.0:  # within the exact capacity at its angle: none at all at 90°
            assert t.thrust_n <= float(azp.capacity_n(t.angle_rad)) * (1 + 1e-6)
            assert math.isfinite(t.utilisation) and t.utilisation <= 1 + 1e-6
        assert a.total_power_kw <= 1.02 * exact.allocate(tau, qp_result=a).total_power_kw


def _write(tmp_path, mapping) -> str:
    path = tmp_path / "vessel.yaml"
    path.write_text(yaml.safe_dump(mapping, sort_keys=False), encoding="utf-8")
    return str(path)


def _cli(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "static_tool", *args], capture_output=True, text=True, timeout=300)


def test_allocate_cli_reports_instead_of_a_traceback(tmp_path):
    two = _write(tmp_path, _mapping(AZP, BT))
    p = _cli("allocate", two, "--force", "0", "10000", "-350000")
    assert p.returncode == 1 and "Traceback" not in p.stderr, p.stderr
    assert p.stdout.startswith("INFEASIBLE")
    p = _cli("allocate", two, "--force", "0", "-10000", "350000", "--json")
    assert p.returncode == 0 and "Traceback" not in p.stderr, p.stderr
    azp = json.loads(p.stdout)["thrusters"][0]
    assert azp["angle_deg"] == pytest.approx(270.0, abs=1e-6) and azp["thrust_n"] == pytest.approx(1e4)


def test_capability_runs_and_the_dead_direction_costs_capability(tmp_path):
    dirs = (90.0, 270.0)  # environment from starboard / from port (the latter needs thrust to port)
    opts = CapabilityOptions(directions_deg=dirs, failure="all", power_dp_number=1, notation=False)
    with_skeg = capability(vessel_from_mapping(_mapping(AZP, AZF, BT)), opts)
    without = capability(vessel_from_mapping(_mapping(AZP, AZF, BT, skeg=False)), opts)
    for name, case in with_skeg.cases.items():
        assert np.all(case.dp_numbers <= without.cases[name].dp_numbers), name  # a loss never adds capability
    intact = with_skeg.cases["intact"]
    assert intact.dp_numbers[1] < intact.dp_numbers[0] and intact.dp_numbers[1] < without.cases["intact"].dp_numbers[1]
    # held at DP 1 both ways: the power polar has a finite utilisation, at most 100 %
    assert np.all(intact.dp_numbers >= 1) and np.all(np.isfinite(intact.power_utilisation))
    assert np.all(intact.power_utilisation <= 1.0 + 1e-6)
    out = tmp_path / "cap"
    p = _cli("capability", _write(tmp_path, _mapping(AZP, AZF, BT)), "--no-plots", "--out", str(out))
    assert p.returncode == 0 and "Traceback" not in p.stderr, p.stderr
    assert json.loads((out / "capability.json").read_text())


def test_a_loss_table_without_thrust_over_a_range_of_directions(tmp_path):
    """A Level 2 loss table of 0 from 60° to 120°: no zone covers those directions (a zone there
    would be the bare cone of its rays, of unlimited thrust), and a demand only they could meet
    is infeasible."""
    (tmp_path / "blocked.csv").write_text("angle;factor\n0;1.0\n60;0.0\n120;0.0\n180;1.0\n", encoding="utf-8")
    vessel = vessel_from_mapping(_mapping(dict(AZP, loss_table="blocked.csv"), BT, skeg=False), "v.yaml", tmp_path)
    regions = build_regions(vessel.full_scale(), level=2)
    azp = regions[0]
    assert float(azp.capacity_n(math.pi / 2)) == 0.0 and all(z.power_loss > 0.0 for z in azp.zones)
    for z in azp.zones:
        radius = np.hypot(z.vertices[:, 0], z.vertices[:, 1])
        assert radius.max() > 0.0 and len(z.edges_G) > 0  # every zone is bounded and gives thrust somewhere
    qp = QpAllocator(regions)
    f = 1e4
    assert not qp.allocate([0.0, f, -35.0 * f]).feasible  # AzP at 90°
    a = qp.allocate([0.0, -f, 35.0 * f])  # AzP at 270°
    assert a.feasible and a.thrusters[0].ty_n == pytest.approx(-f)
